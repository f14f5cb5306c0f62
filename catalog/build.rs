//! Generates the models `CATALOG_MODELS` names (`../partition.rs`) from the workspace's
//! `models/` into OUT_DIR, with their registry entries and one derivative-check test per
//! model and check.

include!("../partition.rs");

fn main() {
    generate_apart(CATALOG_MODELS);
}
