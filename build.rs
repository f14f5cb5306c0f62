//! Generates one module per model file in `models/` into OUT_DIR, through the same builder
//! a user's crate calls (see nmm-codegen's `Builder`), plus the registry behind the command
//! line and one derivative-check test per model for `tests/derivatives.rs`. The files that
//! `partition.rs` names (every built-in model) are nmm-paper's, nmm-catalog's and
//! nmm-robots' to generate and compile: this script generates a new file until it is listed.

use std::path::Path;

include!("partition.rs");

fn main() {
    let Some(trig) = trig_from_env() else { return };
    println!("cargo::rerun-if-changed=partition.rs");
    // The folder, for a new model file.
    println!("cargo::rerun-if-changed=models");
    let files = match nmm_codegen::write::model_files(Path::new("models")) {
        Ok(files) => files,
        Err(e) => {
            println!("cargo::error={e}");
            return;
        }
    };
    // The tests check the registry's entries, which the lib compiles: with entries of their
    // own they compiled every generated function again (with nmm-robots' tests, 23.7 s to build
    // after a touch instead of 1.3 s; docs/guide/performance.md).
    let mut builder = nmm_codegen::Builder::new()
        .registry("crate::models")
        .derivative_tests_from_registry("nmm::models::REGISTRY")
        .trig(trig);
    // A file in two lists would be generated twice, and listed twice in the registry.
    let twice = APART
        .iter()
        .enumerate()
        .find_map(|(i, models)| models.iter().find(|name| APART[i + 1..].iter().any(|later| later.contains(name))));
    if let Some(name) = twice {
        println!("cargo::error=partition.rs: `{name}` is in two crates' lists");
        return;
    }
    for file in files {
        let apart =
            file.file_stem().and_then(|s| s.to_str()).is_some_and(|s| APART.iter().any(|models| models.contains(&s)));
        if !apart {
            builder = builder.model(file);
        }
    }
    builder.build();
}
