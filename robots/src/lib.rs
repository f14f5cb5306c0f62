//! nmm-robots: nmm's built-in models of real robot arms, one generated module per model file
//! of `models/` that `partition.rs` names (a UR arm by DH on a car, Justin's 7-DOF arm, the
//! Panda, TIAGo and the UR5 from their URDFs).
//!
//! They are the largest models the generator makes, and nmm instantiates every function of
//! every built-in model in f64 and f32 for its simulator and checks: compiled in nmm itself
//! they were two thirds of its release build. Here they are rebuilt only when one of their
//! files changes. Use them as `nmm::models::panda_car`, … (nmm re-exports every module and
//! lists them in `nmm::models::REGISTRY`).
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod models {
    //! The generated modules, and with `std` their registry entries.
    include!(concat!(env!("OUT_DIR"), "/nmm_models.rs"));

    #[cfg(feature = "std")]
    include!(concat!(env!("OUT_DIR"), "/nmm_registry.rs"));
}
