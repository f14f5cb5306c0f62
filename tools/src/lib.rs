//! nmm-tools: what runs on a PC around nmm's generated models. The simulator ([`sim`]),
//! scenario files ([`scenario`]), logs and summaries, figures ([`plot`]) and run reports
//! ([`report`]), the derivative checks ([`check`]), the interpreter for model files loaded
//! at run time ([`interpret`]) and the `nmm` command line ([`cli`]), all on the dynamic
//! interface of [`registry`].
//!
//! None of it depends on a particular model file: the crate holding the generated models
//! (nmm, or a user's crate) is compiled on top of it, so editing a model recompiles only
//! that crate. nmm re-exports every module; use them as `nmm::sim`, `nmm::check`, ….
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub use nmm_runtime as runtime;

pub mod check;
pub mod cli;
pub mod interpret;
pub mod load;
pub mod output;
pub mod plot;
pub mod registry;
pub mod report;
pub mod scenario;
pub mod sim;
pub mod summary;
pub mod thin;
