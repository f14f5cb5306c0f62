//! Generates the models [`ROBOT_MODELS`] names from the workspace's `models/` into OUT_DIR,
//! with their registry entries and one derivative-check test per model and check.

use std::path::Path;

include!("partition.rs");

fn main() {
    let Some(trig) = trig_from_env() else { return };
    println!("cargo::rerun-if-changed=partition.rs");
    // The files are named from the workspace root, as nmm names its own: an entry's `file` is
    // where nmm's command line and tests open the model file.
    let Some(root) = Path::new(env!("CARGO_MANIFEST_DIR")).parent() else {
        println!("cargo::error=nmm-robots must be inside nmm's workspace, next to models/");
        return;
    };
    if let Err(e) = std::env::set_current_dir(root) {
        println!("cargo::error=cannot enter {}: {e}", root.display());
        return;
    }
    let mut builder = nmm_codegen::Builder::new()
        .registry("crate::models")
        .nmm_path("::nmm_tools")
        .derivative_tests_from_registry("nmm_robots::models::REGISTRY")
        .trig(trig);
    for name in ROBOT_MODELS {
        builder = builder.model(format!("models/{name}.json"));
    }
    match builder.generate() {
        Ok(out) => {
            // Printed from the package's folder, where cargo reads them.
            for path in &out.watched {
                println!("cargo::rerun-if-changed={}", root.join(path).display());
            }
            for w in &out.warnings {
                println!("cargo::warning={w}");
            }
            for (g, file) in &out.models {
                if !file.ends_with(&format!("/{}.json", g.name)) {
                    println!(
                        "cargo::error={file}: name: `{}` must be the file's name, as nmm's registry lists it",
                        g.name
                    );
                }
            }
        }
        Err(e) => println!("cargo::error={e}"),
    }
}
