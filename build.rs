//! Generates one module per model file in `models/` into OUT_DIR (see nmm-codegen).

use std::path::Path;

fn main() {
    println!("cargo::rerun-if-changed=models");
    let out = std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR for build scripts");
    match nmm_codegen::write::generate_dir(Path::new("models"), Path::new(&out)) {
        Ok((files, warnings)) => {
            for file in files {
                println!("cargo::rerun-if-changed={}", file.display());
            }
            for w in warnings {
                println!("cargo::warning={w}");
            }
        }
        Err(e) => {
            // Cargo prints this as one `error:` line and fails the build.
            println!("cargo::error={e}");
        }
    }
}
