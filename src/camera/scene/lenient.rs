//! Imperfect OBJ and MTL text read as assimp and Blender read it: bytes that are not UTF-8 as Latin-1,
//! numbers with trailing characters up to them, one-number colours as grey; each with a warning that
//! names the file and line.

use std::path::Path;

/// The file's text: UTF-8, or else Latin-1 with a warning naming the first line that is not UTF-8.
pub(super) fn text_of(path: &Path, bytes: Vec<u8>, warnings: &mut Vec<String>) -> String {
    match String::from_utf8(bytes) {
        Ok(text) => text,
        Err(e) => {
            let bytes = e.into_bytes();
            let line = bytes
                .split(|&b| b == b'\n')
                .position(|l| std::str::from_utf8(l).is_err())
                .map_or(0, |i| i + 1);
            warnings.push(format!(
                "{}:{line}: not UTF-8; read as Latin-1 (ISO 8859-1)",
                path.display()
            ));
            bytes.iter().map(|&b| char::from(b)).collect()
        }
    }
}

/// The longest prefix of `token` that is a number (as assimp reads one), if it is not all of it.
fn number_prefix(token: &str) -> Option<&str> {
    if token.parse::<f32>().is_ok() {
        return None;
    }
    (1..token.len())
        .rev()
        .filter(|&n| token.is_char_boundary(n))
        .map(|n| &token[..n])
        .find(|p| p.parse::<f32>().is_ok() && !p.ends_with(['e', 'E', '+', '-']))
}

/// Rewrites numbers with trailing characters on the `v`, `vt`, `vn` lines of an OBJ or the colour lines
/// of an MTL (`keys`) to the number they start with, and (with `grey`) one-number colours to three;
/// a warning per line changed.
pub(super) fn lenient_numbers(
    path: &Path,
    text: &str,
    keys: &[&str],
    grey: bool,
    warnings: &mut Vec<String>,
) -> String {
    let mut out = String::with_capacity(text.len());
    for (i, line) in text.lines().enumerate() {
        let mut parts = line.split_whitespace();
        let key = parts.next();
        let Some(key) = key.filter(|k| keys.contains(k)) else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        let mut tokens: Vec<String> = Vec::new();
        for token in parts {
            match number_prefix(token) {
                Some(p) if !p.is_empty() => {
                    warnings.push(format!(
                        "{}:{}: number {token:?} read as {p} (as assimp reads it)",
                        path.display(),
                        i + 1
                    ));
                    tokens.push(p.to_string());
                }
                _ => tokens.push(token.to_string()),
            }
        }
        if grey && tokens.len() == 1 && tokens[0].parse::<f32>().is_ok() {
            let v = tokens[0].clone();
            tokens = vec![v.clone(), v.clone(), v];
        }
        out.push_str(key);
        for t in tokens {
            out.push(' ');
            out.push_str(&t);
        }
        out.push('\n');
    }
    out
}
