//! The `nmm` command line (nmm-tools' `cli`) on nmm's built-in models. A usage or input error
//! is one line on stderr and exit code 2; a run with failed steps, or a model that fails its
//! checks, exits with 1.

#![forbid(unsafe_code)]

fn main() {
    std::process::exit(nmm::cli::main(&nmm::models::REGISTRY));
}
