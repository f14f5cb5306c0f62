//! Shared helpers of the integration tests: the public check helpers of `nmm::check`, with
//! failures turned into panics.
#![allow(dead_code, unused_imports)]

pub use nmm::check::{column, d1, d2, rel_err, unit, Rng, STEER};
use nmm::registry::{Model, Objects, Point};

/// A random regular point of a model (see `nmm::check::random_point`).
pub fn random_point(e: &dyn Model, rng: &mut Rng) -> Point {
    nmm::check::random_point(e, rng).unwrap_or_else(|err| panic!("{err}"))
}

/// Every object of a model at a point, in f64.
pub fn eval(e: &dyn Model, p: &Point) -> Objects {
    nmm::check::eval(e, p).unwrap_or_else(|err| panic!("{err}"))
}

/// q(s) under constant inputs.
pub fn flow(e: &dyn Model, q0: &[f64], u_m: &[f64], u_p: &[f64], u_phi: &[f64], s: f64) -> Vec<f64> {
    nmm::check::flow(e, q0, u_m, u_p, u_phi, s).unwrap_or_else(|err| panic!("{err}"))
}

/// The task t at q.
pub fn task(e: &dyn Model, q: &[f64]) -> Vec<f64> {
    nmm::check::task(e, q).unwrap_or_else(|err| panic!("{err}"))
}
