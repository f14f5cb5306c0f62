//! The `nmm` command line. Every failure is one line on stderr and exit code 2.

#![forbid(unsafe_code)]

mod cli;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Err(e) = cli::run(&args) {
        eprintln!("nmm: error: {e}");
        std::process::exit(2);
    }
}
