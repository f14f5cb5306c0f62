//! The generated models, one module per file in `models/`, and with `std` their [`REGISTRY`]
//! for the command line and the checks. The files that `partition.rs` names (every built-in
//! model) are compiled in nmm-paper, nmm-catalog and nmm-robots and re-exported here; this
//! crate's `build.rs` generates the others (a new file, until it is listed).

include!(concat!(env!("OUT_DIR"), "/nmm_models.rs"));

pub use nmm_catalog::models::*;
pub use nmm_paper::models::*;
pub use nmm_robots::models::*;

#[cfg(feature = "std")]
mod own {
    //! The registry entries of the modules generated in this crate.
    include!(concat!(env!("OUT_DIR"), "/nmm_registry.rs"));
}

/// Every built-in model, in file-name order, behind nmm's dynamic interface: this crate's,
/// nmm-paper's, nmm-catalog's and nmm-robots'.
#[cfg(feature = "std")]
pub static REGISTRY: std::sync::LazyLock<Vec<crate::registry::Entry>> = std::sync::LazyLock::new(|| {
    let mut all: Vec<crate::registry::Entry> = own::REGISTRY
        .iter()
        .chain(nmm_paper::models::REGISTRY)
        .chain(nmm_catalog::models::REGISTRY)
        .chain(nmm_robots::models::REGISTRY)
        .copied()
        .collect();
    all.sort_by_key(|e| e.file);
    all
});
