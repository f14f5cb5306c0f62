//! Generates models/panda_car.json and this folder's ur5_car.json, as any user's crate would.
fn main() {
    nmm_codegen::Builder::new().model("../../models/panda_car.json").model("models/ur5_car.json").build();
}
