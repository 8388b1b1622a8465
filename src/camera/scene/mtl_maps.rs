//! The textures an MTL file names (`map_Kd`, `map_Ke`) with their options, read from the MTL text so
//! that a warning can name its line; each image is decoded once per OBJ.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::Vec2;

use crate::camera::scene::texture::{self, Decoded, Texture, Wrap};
use crate::camera::scene::types::FileReader;

/// The textures of an OBJ's materials by name (`map_Kd`, `map_Ke`), decoded once per file.
#[derive(Default)]
pub(super) struct MaterialMaps {
    /// Material name → (albedo texture, emission texture).
    by_name: HashMap<String, (Option<Texture>, Option<Texture>)>,
}

impl MaterialMaps {
    /// Reads the texture statements of every MTL text and the images they name; what cannot be read is
    /// left out with a warning naming the MTL's line.
    pub(super) fn read(
        mtls: &[(PathBuf, String)],
        read: &FileReader,
        warnings: &mut Vec<String>,
    ) -> Self {
        let mut maps = Self::default();
        let mut decoded: HashMap<PathBuf, Option<Decoded>> = HashMap::new();
        for (mtl, text) in mtls {
            let dir = mtl.parent().unwrap_or(Path::new(""));
            let mut current: Option<String> = None;
            for (i, line) in text.lines().enumerate() {
                let mut parts = line.split_whitespace();
                let key = parts.next();
                if key == Some("newmtl") {
                    current = Some(parts.collect::<Vec<_>>().join(" "));
                    continue;
                }
                let slot = match key {
                    Some("map_Kd") => 0,
                    Some("map_Ke") => 1,
                    _ => continue,
                };
                let Some(name) = current.clone() else {
                    continue;
                };
                let at = format!("{}:{}", mtl.display(), i + 1);
                let Some(statement) = MapStatement::parse(parts.collect(), &at, warnings) else {
                    continue;
                };
                let file = dir.join(statement.file.replace('\\', "/"));
                let image = decoded.entry(file.clone()).or_insert_with(|| {
                    let bytes = read(&file).map_err(|e| e.to_string());
                    match bytes.and_then(|b| texture::decode(&b)) {
                        Ok(decoded) => Some(decoded),
                        Err(e) => {
                            warnings.push(format!(
                                "{at}: texture {}: cannot load ({e}); left out",
                                file.display()
                            ));
                            None
                        }
                    }
                });
                if let Some((w, h, texels)) = image {
                    let mut t = Texture::new(*w, *h, texels.clone());
                    // MTL offsets and scales act on OBJ coordinates (v up): v' = o + s v, flipped.
                    t.offset = Vec2::new(
                        statement.offset.x,
                        1.0 - statement.offset.y - statement.scale.y,
                    );
                    t.scale = statement.scale;
                    if statement.clamp {
                        t.wrap = [Wrap::Clamp; 2];
                    }
                    let entry = maps.by_name.entry(name).or_default();
                    if slot == 0 {
                        entry.0 = Some(t);
                    } else {
                        entry.1 = Some(t);
                    }
                }
            }
        }
        maps
    }

    /// The albedo and emission textures of material `name`.
    pub(super) fn of(&self, name: &str) -> (Option<&Texture>, Option<&Texture>) {
        self.by_name
            .get(name)
            .map_or((None, None), |(kd, ke)| (kd.as_ref(), ke.as_ref()))
    }
}

/// One `map_Kd` / `map_Ke` statement: its options and file name.
struct MapStatement {
    file: String,
    offset: Vec2,
    scale: Vec2,
    clamp: bool,
}

impl MapStatement {
    /// Parses the words after the key: options (`-o u [v [w]]`, `-s u [v [w]]`, `-clamp on|off`, the others
    /// skipped with their arguments), then the file name (which may hold spaces).
    fn parse(words: Vec<&str>, at: &str, warnings: &mut Vec<String>) -> Option<Self> {
        let mut s = Self {
            file: String::new(),
            offset: Vec2::ZERO,
            scale: Vec2::ONE,
            clamp: false,
        };
        let mut k = 0;
        while k < words.len() && words[k].starts_with('-') && words[k].len() > 1 {
            let option = words[k];
            k += 1;
            let numbers: Vec<f32> = words[k..]
                .iter()
                .take(3)
                .map_while(|w| w.parse::<f32>().ok().filter(|x| x.is_finite()))
                .collect();
            match option {
                "-o" | "-s" | "-t" => {
                    k += numbers.len();
                    // Offsets default to 0, scales to 1 (the MTL definition).
                    let default = if option == "-s" { 1.0 } else { 0.0 };
                    let v = Vec2::new(
                        numbers.first().copied().unwrap_or(default),
                        numbers.get(1).copied().unwrap_or(default),
                    );
                    match option {
                        "-o" => s.offset = v,
                        "-s" => s.scale = v,
                        _ => {}
                    }
                }
                "-clamp" => {
                    s.clamp = words.get(k) == Some(&"on");
                    k += 1;
                }
                "-mm" => k += 2,
                "-blendu" | "-blendv" | "-bm" | "-boost" | "-cc" | "-imfchan" | "-texres"
                | "-type" => k += 1,
                _ => warnings.push(format!("{at}: texture option {option}: not known; skipped")),
            }
        }
        s.file = words.get(k..).unwrap_or_default().join(" ");
        if s.file.is_empty() {
            warnings.push(format!(
                "{at}: texture statement without a file name; left out"
            ));
            return None;
        }
        Some(s)
    }
}
