//! Stage 1: model files (JSON) → validated robots.

mod arm;
mod base;
pub mod json;
pub mod limits;
pub mod load;
pub mod robot;
mod task;
pub mod urdf;
mod urdf_arm;
mod wheel_limits;
mod wheels;

pub use load::load;
pub use robot::{Castor, Dims, Output, Param, Robot, Sketch, Var, Wheel, WheelAngle, WheelKind};
