//! The generated models, one module per file in `models/` (see `build.rs`), and with `std`
//! their [`REGISTRY`] for the command line and the checks.

include!(concat!(env!("OUT_DIR"), "/nmm_models.rs"));

#[cfg(feature = "std")]
include!(concat!(env!("OUT_DIR"), "/nmm_registry.rs"));
