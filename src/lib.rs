//! nmm: generated kinematic controllers for nonholonomic mobile manipulators.
//!
//! [`models`] holds one generated module per file in `models/`. Without the default `std`
//! feature the library is `no_std` (the models and `nmm-runtime` only), for microcontrollers.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

// Generated registry and test files name this crate `::nmm`, as in a user's crate.
extern crate self as nmm;

pub use nmm_runtime as runtime;

#[cfg(feature = "std")]
pub mod check;
#[cfg(feature = "std")]
pub mod interpret;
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
