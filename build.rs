//! Generates one module per model file in `models/` into OUT_DIR, through the same builder
//! a user's crate calls (see nmm-codegen's `Builder`), plus the registry behind the command
//! line and one derivative-check test per model for `tests/derivatives.rs`.

fn main() {
    // NMM_TRIG=inline|std|libm picks the trigonometry of nmm's own generated modules (a
    // user's crate picks with `Builder::trig`); the firmware example compares them.
    println!("cargo::rerun-if-env-changed=NMM_TRIG");
    let trig = match std::env::var("NMM_TRIG").as_deref() {
        Err(_) | Ok("inline") => nmm_codegen::Trig::Inline,
        Ok("std") => nmm_codegen::Trig::Std,
        Ok("libm") => nmm_codegen::Trig::Libm,
        Ok(other) => {
            println!("cargo::error=NMM_TRIG={other}: expected inline, std or libm");
            return;
        }
    };
    let builder = nmm_codegen::Builder::new()
        .model("models")
        .registry("crate::models")
        .derivative_tests("nmm::models")
        .trig(trig);
    builder.build();
}
