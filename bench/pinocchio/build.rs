//! Generates models/panda_car.json, as any user's crate would.
fn main() {
    nmm_codegen::Builder::new().model("../../models/panda_car.json").build();
}
