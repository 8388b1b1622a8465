//! Typed errors. Every error that user input can cause names the file, the field, the value and what is
//! allowed, and renders as one line. [`Error::exit_code`] maps input and usage errors to 2 and runtime
//! failures (disk, permissions) to 1.

use std::path::PathBuf;

/// A config value that is out of range or of the wrong kind.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key} = {}: allowed {allowed}", compact_number(value))]
pub struct ConfigError {
    /// Dotted key, e.g. `pupil.diameter_mm`.
    pub key: String,
    /// The value as given.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

/// Everything that can go wrong in eyeglare.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A config file that is not valid TOML or has unknown keys or wrong types.
    #[error("{file}:{line}:{col}: {message}")]
    ConfigSyntax {
        /// The config file.
        file: String,
        /// 1-based line of the offending text (0 if unknown).
        line: usize,
        /// 1-based column.
        col: usize,
        /// The parser's message (names the key).
        message: String,
    },
    /// A config value out of range.
    #[error("{file}: {source}")]
    Config {
        /// The config file (or `--option` for a command-line value).
        file: String,
        /// Which key and value.
        source: ConfigError,
    },
    /// A bad command-line combination.
    #[error("{0}")]
    Usage(String),
    /// A file that could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file or folder that could not be written.
    #[error("{path}: cannot write: {source}")]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// An output folder that already holds files.
    #[error("{path}: output folder is not empty (use --force to overwrite)")]
    OutputNotEmpty {
        /// The folder.
        path: PathBuf,
    },
    /// An image or plot that could not be encoded.
    #[error("{path}: cannot encode: {message}")]
    Encode {
        /// The file being written.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

impl Error {
    /// The process exit code: 2 for input and usage errors, 1 for runtime failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::ConfigSyntax { .. }
            | Error::Config { .. }
            | Error::Usage(_)
            | Error::Read { .. } => 2,
            Error::OutputNotEmpty { .. } => 2,
            Error::Write { .. } | Error::Encode { .. } => 1,
        }
    }
}

/// A number as a message shows it: at most 6 significant digits (1e308 as `1e308`, not 309 digits).
/// Text that is not one number, or is short already, is returned as it is.
pub fn compact_number(text: &str) -> String {
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && text.len() > 8 => {
            let a = v.abs();
            if (1e-4..1e6).contains(&a) {
                let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
                trim(format!("{v:.decimals$}"))
            } else {
                let short = format!("{v:.5e}");
                let (mantissa, exponent) = short.split_once('e').unwrap_or((&short, "0"));
                format!("{}e{exponent}", trim(mantissa.to_string()))
            }
        }
        _ => text.to_string(),
    }
}

/// `text` on one line: its lines trimmed and joined by spaces (library messages sometimes end in or
/// contain newlines).
pub fn one_line(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::compact_number;

    #[test]
    fn numbers_in_messages_have_at_most_six_significant_digits() {
        assert_eq!(compact_number(&1e308f64.to_string()), "1e308");
        assert_eq!(compact_number(&(-2.5e-300f64).to_string()), "-2.5e-300");
        assert_eq!(compact_number(&1234567.891f64.to_string()), "1.23457e6");
        assert_eq!(compact_number("0.123456789"), "0.123457");
        assert_eq!(compact_number("123456.789"), "123457");
        assert_eq!(compact_number("42"), "42");
        assert_eq!(compact_number("1.5"), "1.5");
        assert_eq!(compact_number("[0.3, 9.0]"), "[0.3, 9.0]");
        assert_eq!(compact_number("\"moon\""), "\"moon\"");
    }
}
