//! nmm-runtime: the controllers of the paper on nalgebra types.
//!
//! `#![no_std]`, no heap, no panics in a control step. Generated models implement
//! [`Kinematics`]; the laws are generic over it, over the scalar (f32 or f64) and over the
//! dimensions ([`dims`]): fixed-size (`Const`, no allocation) for generated models, `Dyn` for
//! models known only at run time.
//!
//! Features: `std` (nalgebra's std support), and `single-kernel`, which makes f32 sines and
//! cosines use the pure single-precision kernel on every target ([`trig::single_sin_cos`], what
//! a Cortex-M4F runs), so that a PC reproduces such a chip's f32 results bit for bit; without
//! it a PC computes them in double precision ([`trig::widened`]), faster.
#![no_std]
// Audited exceptions allow it locally: `sqrt::fpu` (the FPU's square root by inline assembly
// on hard-float ARM), `isa` (detecting AVX), and the copies compiled for AVX, called after
// detecting it (`trig::avx`, the laws' `step_avx`).
#![deny(unsafe_code)]
#![deny(missing_docs)]

#[cfg(any(feature = "std", test))]
extern crate std;

pub use nalgebra;

pub mod closed_loop;
pub mod dims;
pub mod isa;
mod kinematics;
pub mod laws;
pub mod limits;
pub mod pinv;
pub mod so3;
pub mod sqrt;
pub mod trajectory;
pub mod trig;
pub mod waypoints;
pub mod wheels;

pub use dims::{InputStorage, ModelStorage, Shape, TaskStorage};
pub use kinematics::{matrix, AccelerationTerms, GradientTerms, Kinematics, VelocityTerms};
pub use laws::{Command, ControlError, Dynamic, Gradient, Measure, Pseudoinverse, StepSize};
pub use limits::{saturate, InputBox, Inputs, Limits, Saturated, Saturation, TaskMap};
pub use pinv::{InversionReport, Regularization};
pub use trajectory::{trapezoid_phases, Circle, Desired, Fixed, Line, PoseLine, Trajectory};
pub use waypoints::{WaypointError, Waypoints, MAX_WAYPOINTS};
pub use wheels::WheelCommands;
