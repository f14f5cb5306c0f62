//! Generates the models `PAPER_MODELS` names (`../partition.rs`) from the workspace's
//! `models/` into OUT_DIR, with their registry entries and one derivative-check test per
//! model and check.

include!("../partition.rs");

fn main() {
    generate_apart(PAPER_MODELS);
}
