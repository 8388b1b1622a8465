//! Typed errors. Every error that user input can cause names the file, the field, the value and what is
//! allowed, and renders as one line. [`Error::exit_code`] maps input and usage errors to 2 and runtime
//! failures (disk, permissions) to 1.

use std::path::PathBuf;

/// A config value that is out of range or of the wrong kind.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key} = {value}: allowed {allowed}")]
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

/// `text` on one line: its lines trimmed and joined by spaces (library messages sometimes end in or
/// contain newlines).
pub fn one_line(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}
