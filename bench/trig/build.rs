//! Generates every model of `models/` twice: with the default trigonometry (nmm-runtime's
//! batched kernel) into `OUT_DIR/batched` and with `Trig::Std` into `OUT_DIR/std`, and writes
//! `models.rs`, the list of model names for `main.rs`'s macro, and `angle_free.rs`, the functions
//! that compute no sine or cosine (the same code on both sides, whose ratio is layout noise).

use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let models = PathBuf::from("../../models");
    nmm_codegen::Builder::new().model(&models).out_dir(out.join("batched")).build();
    nmm_codegen::Builder::new().model(&models).trig(nmm_codegen::Trig::Std).out_dir(out.join("std")).build();
    // The generated modules' names (a model's `name`, which need not be its file's).
    let mut names: Vec<String> = std::fs::read_dir(out.join("batched").join(nmm_codegen::write::MODULE_DIR))
        .expect("the builder wrote its modules")
        .filter_map(|e| e.ok()?.path().file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    std::fs::write(out.join("models.rs"), format!("every_model!({});\n", names.join(", ")))
        .expect("OUT_DIR is writable");
    let mut angle_free = Vec::new();
    for name in &names {
        let path = out.join("std").join(nmm_codegen::write::MODULE_DIR).join(format!("{name}.rs"));
        let code = std::fs::read_to_string(&path).expect("the builder wrote its modules");
        // Each function from its `pub fn` to the next item's doc comment.
        for item in code.split("pub fn ").skip(1) {
            let function = item.split(|c: char| !c.is_alphanumeric() && c != '_').next().unwrap_or_default();
            let body = item.split("///").next().unwrap_or_default();
            if !body.contains("sin_cos") {
                angle_free.push(format!("(\"{name}\", \"{function}\")"));
            }
        }
    }
    std::fs::write(
        out.join("angle_free.rs"),
        format!("const ANGLE_FREE: &[(&str, &str)] = &[{}];\n", angle_free.join(", ")),
    )
    .expect("OUT_DIR is writable");
}
