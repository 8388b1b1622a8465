//! A run's identity: what shapes its bytes, recorded in `run.json` and checked before a run writes into
//! a folder that already holds one.
//!
//! The identity is the record's `eyeglare_version`, `command`, `seed`, `fps`, resolved `config`, the
//! command's `options` (`--mono`, `--save-aperture`, `--no-glare`, the input's field of view …) and
//! `inputs`: every input file (the `apply` images, the scene file with its OBJ/MTL files, the config's
//! spectrum CSV or aperture image) with a 64-bit FNV-1a hash of its bytes (Fowler, Noll & Vo; a change
//! detector, not a cryptographic hash). `run.json` is written when a run starts and again when it ends.
//!
//! - `--resume` refuses a folder whose identity differs (exit 2, one line naming the first difference)
//!   or whose frames outnumber this run's; with more frames it extends the run.
//! - `--force` removes the files a run writes ([`is_own_file`]) before it starts, and nothing else.
//! - An output folder that is, or lies inside, an input's folder tree is refused.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::Value;

use crate::error::Error;

/// An input file and the hash of its bytes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InputHash {
    /// The path as given.
    pub path: String,
    /// FNV-1a (64-bit) of its bytes, hex.
    pub fnv1a64: String,
}

/// The 64-bit FNV-1a hash of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The hash record of the file at `path`.
pub fn hash_file(path: &Path) -> Result<InputHash, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(InputHash {
        path: path.display().to_string(),
        fnv1a64: format!("{:016x}", fnv1a64(&bytes)),
    })
}

/// The keys of `run.json` that make a run's identity.
pub const IDENTITY_KEYS: [&str; 7] = [
    "command",
    "config",
    "eyeglare_version",
    "fps",
    "inputs",
    "options",
    "seed",
];

/// The identity part of a `run.json` value.
pub fn identity_of(record: &Value) -> Value {
    let mut out = serde_json::Map::new();
    for key in IDENTITY_KEYS {
        out.insert(
            key.to_string(),
            record.get(key).cloned().unwrap_or(Value::Null),
        );
    }
    Value::Object(out)
}

/// The first place where `there` (the folder's) and `here` (this run's) differ, as `key: A in the
/// folder, B here`; None when they are equal.
pub fn first_difference(there: &Value, here: &Value, at: &str) -> Option<String> {
    let show = |v: &Value| {
        let s = v.to_string();
        if s.len() > 60 {
            format!("{}…", &s[..s.floor_char_boundary(57)])
        } else {
            s
        }
    };
    match (there, here) {
        (Value::Object(a), Value::Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                first_difference(
                    a.get(k).unwrap_or(&Value::Null),
                    b.get(k).unwrap_or(&Value::Null),
                    &path,
                )
            })
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => a
            .iter()
            .zip(b)
            .enumerate()
            .find_map(|(i, (x, y))| first_difference(x, y, &format!("{at}[{i}]"))),
        _ if there == here => None,
        _ => Some(format!(
            "{at}: {} in the folder, {} here",
            show(there),
            show(here)
        )),
    }
}

/// Whether a file name is one a run writes (the files `--force` may remove).
pub fn is_own_file(name: &str) -> bool {
    const FIXED: [&str; 6] = [
        "state.csv",
        "state.png",
        "run.json",
        "preview.gif",
        "contact.png",
        crate::io::lock::LOCK_FILE,
    ];
    if FIXED.contains(&name) {
        return true;
    }
    let Some((stem, ext)) = name.rsplit_once('.') else {
        return false;
    };
    let numbered = |prefix: &str| {
        stem.strip_prefix(prefix)
            .is_some_and(|n| n.len() >= 4 && n.bytes().all(|b| b.is_ascii_digit()))
    };
    matches!(ext, "exr" | "png")
        && (numbered("frame_")
            || numbered("psf_")
            || numbered("psf_wide_")
            || numbered("glare_")
            || numbered("aperture_"))
}

/// Removes the files of an earlier run from `out` (and its `psf/` folder): only files
/// [`is_own_file`] recognises.
pub fn remove_own_files(out: &Path) -> Result<(), Error> {
    for dir in [out.to_path_buf(), out.join("psf")] {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if entry.path().is_file() && is_own_file(&name) && name != crate::io::lock::LOCK_FILE {
                std::fs::remove_file(entry.path()).map_err(|source| Error::Write {
                    path: entry.path(),
                    source,
                })?;
            }
        }
    }
    Ok(())
}

/// Whether `out` holds files of a run: any file [`is_own_file`] recognises (the lock aside).
fn holds_run_files(out: &Path) -> bool {
    std::fs::read_dir(out).is_ok_and(|entries| {
        entries.flatten().any(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name != crate::io::lock::LOCK_FILE && (is_own_file(&name) || name == "psf")
        })
    })
}

/// `--resume`: refuses unless `out` holds this very run (`record`, this run's `run.json` value) with no
/// more frames than it.
pub fn check_resume(out: &Path, record: &Value) -> Result<(), Error> {
    let path = out.join("run.json");
    let refuse = |why: String| Error::Usage(format!("{}: --resume: {why}", out.display()));
    let Ok(text) = std::fs::read_to_string(&path) else {
        if holds_run_files(out) {
            return Err(refuse(
                "the folder has frames but no run.json, so which run wrote them is unknown: allowed a \
                 folder of this run (or --force)"
                    .into(),
            ));
        }
        return Ok(());
    };
    let there: Value = serde_json::from_str(&text).map_err(|e| {
        refuse(format!(
            "run.json is not readable ({e}): allowed a folder of this run"
        ))
    })?;
    if let Some(diff) = first_difference(&identity_of(&there), &identity_of(record), "") {
        return Err(refuse(format!(
            "the folder holds another run ({diff}): allowed a folder of this run (or --force)"
        )));
    }
    let (old, new) = (
        there.get("frames").and_then(Value::as_u64).unwrap_or(0),
        record.get("frames").and_then(Value::as_u64).unwrap_or(0),
    );
    if new < old {
        return Err(refuse(format!(
            "--frames {new} is fewer than the folder's {old}: allowed --frames >= {old} (extends the run), \
             or --force"
        )));
    }
    Ok(())
}

/// Refuses an output folder that is an input's folder or holds an input (so a run cannot overwrite or
/// mix with what it reads).
pub fn check_inputs_outside(out: &Path, inputs: &[PathBuf]) -> Result<(), Error> {
    let Ok(out_abs) = std::fs::canonicalize(out) else {
        return Ok(());
    };
    for input in inputs {
        let Ok(abs) = std::fs::canonicalize(input) else {
            continue;
        };
        if abs == out_abs || abs.starts_with(&out_abs) {
            return Err(Error::Usage(format!(
                "{}: the output folder holds the input {}: allowed an output folder apart from the inputs",
                out.display(),
                input.display()
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_has_its_published_values() {
        // The FNV test vectors (Fowler, Noll & Vo): "" and "a".
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn the_first_difference_is_named() {
        let a: Value =
            serde_json::json!({"seed": 1, "config": {"aperture": {"grid": 64}, "pupil": {"d": 3}}});
        let b: Value = serde_json::json!({"seed": 1, "config": {"aperture": {"grid": 128}, "pupil": {"d": 3}}});
        assert_eq!(
            first_difference(&a, &b, "").unwrap(),
            "config.aperture.grid: 64 in the folder, 128 here"
        );
        assert_eq!(first_difference(&a, &a, ""), None);
    }

    #[test]
    fn only_a_runs_own_files_are_its_own() {
        for own in [
            "frame_0003.exr",
            "psf_0000.png",
            "psf_wide_0012.exr",
            "glare_0001.exr",
            "run.json",
        ] {
            assert!(is_own_file(own), "{own}");
        }
        for other in [
            "frame_3.exr",
            "notes.txt",
            "psf_abcd.exr",
            "frame_0001.jpg",
            "my.exr",
        ] {
            assert!(!is_own_file(other), "{other}");
        }
    }
}
