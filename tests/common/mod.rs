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

/// A folder for one test's files in the system's temporary folder, `nmm-<tag>-<pid>`: a
/// leftover of an earlier run is removed first, and the folder when the test passes (kept
/// when it fails, for inspection). Created by the test or by what it runs.
pub struct Scratch(std::path::PathBuf);

impl Scratch {
    /// The folder for `tag`, empty.
    pub fn new(tag: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("nmm-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Scratch(dir)
    }
}

impl std::ops::Deref for Scratch {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::path::Path> for Scratch {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}
