//! nmm-catalog: nmm's built-in models of the other base types and of the longer and spatial
//! arms, one generated module per model file of `models/` that `partition.rs` names (CyCab
//! with a 3R arm, the differential drive, the Justin-like base with one steered wheel, the
//! car with a 12R arm and with a spatial 3R arm).
//!
//! nmm instantiates every function of every built-in model in f64 and f32 for its simulator
//! and checks, so a model edit takes as long as the crate that compiles it: here these five
//! are rebuilt only when one of their files changes. Use them as `nmm::models::cycab_3r`, … (nmm re-exports every
//! module and lists them in `nmm::models::REGISTRY`).
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod models {
    //! The generated modules, and with `std` their registry entries.
    include!(concat!(env!("OUT_DIR"), "/nmm_models.rs"));

    #[cfg(feature = "std")]
    include!(concat!(env!("OUT_DIR"), "/nmm_registry.rs"));
}
