//! The `eyeglare` command-line tool; see `eyeglare --help`.

fn main() {
    #[cfg(unix)]
    // SAFETY: setting signal dispositions before any thread starts.
    unsafe {
        // Past a file-size limit (`ulimit -f`) the kernel would kill the process with SIGXFSZ
        // mid-write; ignored, the write fails with EFBIG instead and eyeglare reports it like a full
        // disk, leaving no partial file.
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
        // A closed stdout (`eyeglare config | head`) ends the process quietly with SIGPIPE (exit 141
        // in a shell), as command-line tools do, instead of a panic.
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // A stdout that cannot be written (a full device): print! panics with "failed printing to
    // stdout"; that is not a bug to report, so the process exits 1 with one line on stderr.
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") {
            eprintln!(
                "eyeglare: error: stdout: cannot write: {}",
                message.rsplit(": ").next().unwrap_or("")
            );
            std::process::exit(1);
        }
        default(info);
    }));
    let code = eyeglare::app::cli::main();
    // For the memory tests: the process's own peak resident memory (VmHWM of this program's address
    // space, which starts at exec, so a parent's pages never count).
    if std::env::var_os("EYEGLARE_REPORT_PEAK_RSS").is_some()
        && let Some(kib) = std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("VmHWM:"))
                    .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
            })
    {
        eprintln!("eyeglare: peak resident memory {} bytes", kib * 1024);
    }
    std::process::exit(code);
}
