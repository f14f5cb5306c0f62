//! A robot crate: the modules nmm generates from `models/`, nothing else.
#![no_std]

/// One module per model file in `models/` (see build.rs).
pub mod models {
    include!(concat!(env!("OUT_DIR"), "/nmm_models.rs"));
}
