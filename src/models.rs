//! The generated models, one module per file in `models/` (see `build.rs`).

include!(concat!(env!("OUT_DIR"), "/models.rs"));
