//! The `eyeglare` command-line tool; see `eyeglare --help`.

fn main() {
    // Past a file-size limit (`ulimit -f`) the kernel would kill the process with SIGXFSZ mid-write;
    // ignored, the write fails with EFBIG instead and eyeglare reports it like a full disk, leaving no
    // partial file.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_IGN before any thread starts.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    std::process::exit(eyeglare::app::cli::main());
}
