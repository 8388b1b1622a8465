//! One run per output folder: an exclusive advisory lock (`File::try_lock`, flock on Unix) on `DIR/.eyeglare.lock`, held for the
//! whole run. A second run into the same folder is refused, naming the holder's pid; a run killed with
//! SIGKILL releases the lock with its process (the file stays, and a later run takes it over).

use std::fs::File;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use crate::error::Error;

/// The lock file's name inside an output folder.
pub const LOCK_FILE: &str = ".eyeglare.lock";

/// A held lock on an output folder; released (and its file removed) when dropped.
#[derive(Debug)]
pub struct OutputLock {
    file: File,
    path: PathBuf,
}

impl OutputLock {
    /// Takes the lock of folder `dir` (which must exist), or refuses when another run holds it.
    pub fn acquire(dir: &Path) -> Result<Self, Error> {
        let path = dir.join(LOCK_FILE);
        let write_error = |source| Error::Write {
            path: path.clone(),
            source,
        };
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(write_error)?;
        // std's advisory lock (flock on Unix), released when the file is closed or the process dies.
        if let Err(e) = file.try_lock() {
            if let std::fs::TryLockError::Error(source) = e {
                return Err(write_error(source));
            }
            let mut holder = String::new();
            let _ = file.read_to_string(&mut holder);
            let holder = holder.trim();
            return Err(Error::Usage(format!(
                "{}: another eyeglare run (pid {}) is writing this folder: allowed one run per folder",
                dir.display(),
                if holder.is_empty() { "unknown" } else { holder }
            )));
        }
        file.set_len(0).map_err(write_error)?;
        file.rewind().map_err(write_error)?;
        writeln!(file, "{}", std::process::id()).map_err(write_error)?;
        file.flush().map_err(write_error)?;
        Ok(Self { file, path })
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        // Closing the file releases the flock.
        let _ = self.file.flush();
    }
}
