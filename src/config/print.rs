//! `eyeglare config`: the complete default config as commented TOML, printed from [`KEYS`].

use std::fmt::Write as _;

use super::Config;
use super::keys::{KEYS, describe, lookup};

impl Config {
    /// The complete default config as commented TOML: every key, its unit and range, its default.
    pub fn default_toml() -> String {
        let value =
            toml::Value::try_from(Config::default()).expect("the default config serialises");
        let mut out = String::from(
            "# eyeglare configuration: every key, its unit and allowed range, and its default value.\n\
             # All keys are optional. Keys marked (unset) are commented out: remove the '#' to set them.\n",
        );
        let mut section = "";
        for spec in KEYS {
            let (table, name) = spec.key.split_once('.').expect("keys are dotted");
            if table != section {
                let _ = write!(out, "\n[{table}]\n");
                section = table;
            }
            let allowed = describe(spec.allowed);
            match lookup(&value, spec.key) {
                Some(v) => {
                    let _ = writeln!(out, "# {} ({allowed})", spec.doc);
                    let _ = writeln!(out, "{name} = {}", render(v));
                }
                None => {
                    let _ = writeln!(out, "# {} ({allowed}) (unset)", spec.doc);
                    let _ = writeln!(out, "# {name} = {}", spec.example.unwrap_or(""));
                }
            }
        }
        out
    }
}

/// A value as the default file prints it.
fn render(v: &toml::Value) -> String {
    match v {
        toml::Value::Array(a) if a.is_empty() => "[]".into(),
        other => other.to_string(),
    }
}
