//! The `eyeglare` command-line tool; see `eyeglare --help`.

fn main() {
    std::process::exit(eyeglare::cli::main());
}
