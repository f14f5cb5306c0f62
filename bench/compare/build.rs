//! Compiles CasADi's generated C (from casadi_model.py) with the system C compiler at -O3.

fn main() {
    let dir = std::env::var("CASADI_OUT").unwrap_or_else(|_| "out".to_string());
    let file = format!("{dir}/casadi_car_2r.c");
    println!("cargo::rerun-if-changed={file}");
    println!("cargo::rerun-if-env-changed=CASADI_OUT");
    // nmm's op counts under CasADi's rule: sin_cos is two calls there.
    let model = "../../models/car_2r.json";
    println!("cargo::rerun-if-changed={model}");
    let text = std::fs::read_to_string(model).expect("the model file");
    let generated = nmm_codegen::generate(model, &text).expect("car_2r generates");
    let entries: Vec<String> = generated
        .ops
        .iter()
        .map(|(name, ops)| format!("({name:?}, {})", ops.total() + ops.calls.get("sin_cos").copied().unwrap_or(0)))
        .collect();
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    std::fs::write(format!("{out}/nmm_ops.rs"), format!("[{}]", entries.join(", "))).expect("OUT_DIR is writable");
    cc::Build::new().file(&file).opt_level(3).flag("-fno-math-errno").warnings(false).compile("casadi_car_2r");
}
