//! The `nmm` command line. A usage or input error is one line on stderr and exit code 2; a
//! run with failed steps, or a model that fails its checks, exits with 1.

#![forbid(unsafe_code)]

mod cli;

fn main() {
    std::process::exit(cli::main());
}
