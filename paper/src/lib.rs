//! nmm-paper: nmm's built-in models of the paper's case study and its variants, one
//! generated module per model file of `models/` that `partition.rs` names (the
//! front-wheel-drive car with the planar 2R arm; the same written with expressions, with a
//! rear drive and with a pose task).
//!
//! nmm instantiates every function of every built-in model in f64 and f32 for its simulator
//! and checks, so a model edit takes as long as the crate that compiles it: here these four
//! are rebuilt only when one of their files changes. Use them as `nmm::models::car_2r`, …
//! (nmm re-exports every module and lists them in `nmm::models::REGISTRY`).
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod models {
    //! The generated modules, and with `std` their registry entries.
    include!(concat!(env!("OUT_DIR"), "/nmm_models.rs"));

    #[cfg(feature = "std")]
    include!(concat!(env!("OUT_DIR"), "/nmm_registry.rs"));
}
