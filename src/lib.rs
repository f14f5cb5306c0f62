//! nmm: generated kinematic controllers for nonholonomic mobile manipulators.
//!
//! [`models`] holds one generated module per file in `models/`. Without the default `std`
//! feature the library is `no_std` (the models and `nmm-runtime` only), for microcontrollers.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub use nmm_runtime as runtime;

pub mod models;
#[cfg(feature = "std")]
pub mod plot;
#[cfg(feature = "std")]
pub mod registry;
#[cfg(feature = "std")]
pub mod scenario;
#[cfg(feature = "std")]
pub mod sim;
#[cfg(feature = "std")]
pub mod summary;
