//! Stage 1: model files (JSON) → validated robots.

pub mod json;
pub mod load;
pub mod robot;

pub use load::load;
pub use robot::{Dims, Output, Param, Robot, Sketch, Var};
