//! nmm: generated kinematic controllers for nonholonomic mobile manipulators.
//!
//! [`models`] holds one generated module per file in `models/`. Without the default `std`
//! feature the library is `no_std` (the models and `nmm-runtime` only), for microcontrollers.
//! With it: the simulator, scenario files, figures, the derivative checks ([`check`]) and the
//! interpreter for model files loaded at run time ([`interpret`]), from nmm-tools.
//!
//! A control loop: the paper's car_2r under law (10)+(11), following its line for 30 s.
//!
//! ```
//! use nmm::models::car_2r;
//! use nmm::runtime::nalgebra::SVector;
//! use nmm::runtime::{Dynamic, Kinematics, Line, Regularization, Trajectory};
//!
//! let robot = car_2r::Model::<f64>::default();
//! let line = Line { start: SVector::from([1.0, -1.0]), end: SVector::from([-2.0, 4.2]), accel_time: 11.0, coast_time: 4.0 };
//! let mut law = Dynamic {
//!     kp: SVector::repeat(1.0), kd: SVector::repeat(2.0), dm: SVector::repeat(1.0), dp: SVector::repeat(1.0),
//!     regularization: Regularization::Filtering { epsilon: 0.2, lambda_max: 0.2 },
//!     u_m: SVector::zeros(), u_p: SVector::zeros(),
//! };
//! let (dt, mut q) = (1e-3, SVector::<f64, { car_2r::NQ }>::zeros());
//! law.initialize(&robot, &q, &line.at(0.0).t_dot).unwrap();
//! for k in 0..30_000 {
//!     // A failed step (non-finite input or command) means: command zero velocities.
//!     let cmd = law.step(&robot, &q, &line.at(k as f64 * dt), dt).unwrap();
//!     q += robot.configuration_rate(&q, &cmd.u_m, &cmd.u_p, &cmd.u_phi) * dt;
//! }
//! let e = line.at(30.0).t - robot.task(&q);
//! assert!(e.norm() < 1e-3, "error {e}");
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

// Generated registry and test files name this crate `::nmm`, as in a user's crate.
extern crate self as nmm;

pub use nmm_runtime as runtime;

pub mod models;

// The host-side tools live in nmm-tools, which does not depend on the model files, so that
// editing one recompiles only this crate; they are re-exported here under their own names.
#[cfg(feature = "std")]
pub use nmm_tools::{
    check, cli, derivative_tests, interpret, output, plot, registry_entry, report, sim, summary, thin,
};

#[cfg(feature = "std")]
pub mod load {
    //! Finding what a command names: nmm-tools' [`load`](nmm_tools::load) on nmm's built-in
    //! models ([`crate::models::REGISTRY`]).
    use std::path::Path;

    pub use nmm_tools::load::{info, summary_json, Loaded, ScenarioRun, Target, MAX_SCENARIO_BYTES};

    use crate::registry::Entry;

    /// The built-in model called `name`, or a message listing the known ones.
    pub fn builtin(name: &str) -> Result<&'static Entry, String> {
        nmm_tools::load::builtin(&crate::models::REGISTRY, name)
    }

    /// A built-in model by name, or a model file loaded into the interpreter.
    pub fn model(target: &Target) -> Result<Loaded, String> {
        nmm_tools::load::model(&crate::models::REGISTRY, target)
    }

    /// The scenario in `text`, read from `shown` (used in messages); a `model` that is a file
    /// path is resolved relative to `base` (the scenario file's folder).
    pub fn scenario(shown: &str, text: &str, base: &Path) -> Result<ScenarioRun, String> {
        nmm_tools::load::scenario(&crate::models::REGISTRY, shown, text, base)
    }

    /// The scenario file at `file`.
    pub fn scenario_file(file: &Path) -> Result<ScenarioRun, String> {
        nmm_tools::load::scenario_file(&crate::models::REGISTRY, file)
    }
}

#[cfg(feature = "std")]
pub mod registry {
    //! Every model behind one dynamic interface: nmm-tools' [`registry`](nmm_tools::registry),
    //! and [`find`] over nmm's built-in models.
    pub use nmm_tools::registry::*;

    /// The built-in model called `name`.
    pub fn find(name: &str) -> Option<&'static Entry> {
        find_in(&crate::models::REGISTRY, name)
    }
}

#[cfg(feature = "std")]
pub mod scenario {
    //! Scenario files: nmm-tools' [`scenario`](nmm_tools::scenario), and [`parse`] on nmm's
    //! built-in models.
    pub use nmm_tools::scenario::*;

    /// Parses and validates the scenario in `text`, read from `file`, on a built-in model.
    pub fn parse(file: &str, text: &str) -> nmm_codegen::Result<Scenario> {
        parse_in(&crate::models::REGISTRY, file, text)
    }
}
