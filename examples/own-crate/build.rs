//! One module per file in models/, and one derivative-check test per model and check.

fn main() {
    nmm_codegen::Builder::new().model("models").derivative_tests("own_crate::models").build();
}
