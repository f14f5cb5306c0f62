//! Shared helpers of the integration tests: a seeded generator, finite differences and
//! the error measure the derivative checks use.
#![allow(dead_code)]

use nmm::registry::{Entry, Objects, Point};

/// SplitMix64: small, seeded, good enough to spread test configurations.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

/// Steering angles are drawn from [-STEER, STEER]: real steering is limited, and a
/// rear-drive car's G_p has a pole (tan φ) at ±π/2 where no difference stencil is accurate.
pub const STEER: f64 = 1.2;

/// A random point of a model: joint angles and pose in [-π, π], steering angles in
/// [-STEER, STEER], inputs in [-1, 1].
pub fn random_point(e: &Entry, rng: &mut Rng) -> Point {
    let pi = std::f64::consts::PI;
    // A model whose H vanishes identically (σ_t > μ_m + μ_p) never passes the H test below:
    // after TRIES draws, the first draw that passed the other tests is taken.
    let mut without_h = None;
    for _ in 0..TRIES {
        let mut q = rng.vec(e.dims.nq, -pi, pi);
        for phi in &mut q[e.dims.nm + e.dims.np..] {
            *phi = rng.uniform(-STEER, STEER);
        }
        let p = Point { q, u_m: rng.vec(e.dims.nm, -1.0, 1.0), u_p: rng.vec(e.dims.mp, -1.0, 1.0) };
        // Stay away from the poles of G_p (a steered wheel whose axle is parallel to the
        // other's, the ICR at infinity off the axle), from singularities of an orientation
        // representation (a spatial pose's pitch at ±π/2), where J̄ is unbounded, and from
        // H = 0, where ∇H = ∇det / 2H: there every derivative is unbounded and finite
        // differences lose their accuracy.
        let o = eval(e, &p);
        let bounded = |m: &[Vec<f64>], bound: f64| m.iter().flatten().all(|g| g.abs() <= bound);
        let regular =
            bounded(&o.gp, GP_BOUND) && o.dgp_dphi.iter().all(|d| bounded(d, GP_BOUND)) && bounded(&o.jbar, JBAR_BOUND);
        if regular && o.h >= H_MIN {
            return p;
        }
        if regular && without_h.is_none() {
            without_h = Some(p);
        }
    }
    without_h.unwrap_or_else(|| panic!("{}: no configuration with bounded G_p and J̄ in {TRIES} draws", e.name))
}

/// Draws per configuration before the filter of `random_point` gives up.
const TRIES: usize = 1000;

/// Largest entry of G_p and ∂G_p/∂φ, and smallest H, of a test configuration.
pub const GP_BOUND: f64 = 5.0;
pub const H_MIN: f64 = 0.02;
/// Largest entry of J̄ of a test configuration.
pub const JBAR_BOUND: f64 = 50.0;

pub fn eval(e: &Entry, p: &Point) -> Objects {
    (e.eval_f64)(p).unwrap_or_else(|err| panic!("{}: {err}", e.name))
}

/// Angle outputs (atan2) jump by 2π across their branch cut; a jump larger than π between
/// stencil points a few h apart can only be that, so it is undone relative to `reference`.
fn unwrap(mut v: Vec<f64>, reference: &[f64]) -> Vec<f64> {
    let tau = std::f64::consts::TAU;
    for (x, r) in v.iter_mut().zip(reference) {
        if (*x - r).abs() > std::f64::consts::PI {
            *x -= tau * ((*x - r) / tau).round();
        }
    }
    v
}

/// Fourth-order central difference of `f` at 0: error O(h⁴).
pub fn d1(f: impl Fn(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let p1 = f(h);
    let (m2, m1, p2) = (unwrap(f(-2.0 * h), &p1), unwrap(f(-h), &p1), unwrap(f(2.0 * h), &p1));
    (0..p1.len()).map(|i| (m2[i] - 8.0 * m1[i] + 8.0 * p1[i] - p2[i]) / (12.0 * h)).collect()
}

/// Fourth-order central second difference of `f` at 0: error O(h⁴).
pub fn d2(f: impl Fn(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let z = f(0.0);
    let (m2, m1, p1, p2) = (unwrap(f(-2.0 * h), &z), unwrap(f(-h), &z), unwrap(f(h), &z), unwrap(f(2.0 * h), &z));
    (0..z.len()).map(|i| (-m2[i] + 16.0 * m1[i] - 30.0 * z[i] + 16.0 * p1[i] - p2[i]) / (12.0 * h * h)).collect()
}

/// Error of `got` against `want`, relative to the size of `want` but never below an
/// absolute scale of 1 (entries that are exactly zero do not make it blow up).
pub fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "lengths differ");
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    got.iter().zip(want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / scale
}

/// Rate of change q̇ = (u_m, G_p(q) u_p, u_φ) of the kinematic model (1)–(2).
pub fn rate(e: &Entry, q: &[f64], u_m: &[f64], u_p: &[f64], u_phi: &[f64]) -> Vec<f64> {
    let o = eval(e, &Point { q: q.to_vec(), u_m: u_m.to_vec(), u_p: u_p.to_vec() });
    let pose: Vec<f64> = o.gp.iter().map(|row| row.iter().zip(u_p).map(|(g, u)| g * u).sum()).collect();
    [u_m, &pose[..], u_phi].concat()
}

/// q(s) under constant inputs, from q(0) = q0, by RK4 with steps of at most 1e-3.
pub fn flow(e: &Entry, q0: &[f64], u_m: &[f64], u_p: &[f64], u_phi: &[f64], s: f64) -> Vec<f64> {
    let steps = ((s.abs() / 1e-3).ceil() as usize).max(1);
    let h = s / steps as f64;
    let mut q = q0.to_vec();
    let axpy = |q: &[f64], k: &[f64], a: f64| q.iter().zip(k).map(|(x, y)| x + a * y).collect::<Vec<_>>();
    for _ in 0..steps {
        let k1 = rate(e, &q, u_m, u_p, u_phi);
        let k2 = rate(e, &axpy(&q, &k1, h / 2.0), u_m, u_p, u_phi);
        let k3 = rate(e, &axpy(&q, &k2, h / 2.0), u_m, u_p, u_phi);
        let k4 = rate(e, &axpy(&q, &k3, h), u_m, u_p, u_phi);
        q = (0..q.len()).map(|i| q[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])).collect();
    }
    q
}

/// The task t at q.
pub fn task(e: &Entry, q: &[f64]) -> Vec<f64> {
    eval(e, &Point { q: q.to_vec(), u_m: vec![0.0; e.dims.nm], u_p: vec![0.0; e.dims.mp] }).f
}

pub fn column(m: &[Vec<f64>], j: usize) -> Vec<f64> {
    m.iter().map(|row| row[j]).collect()
}

pub fn unit(n: usize, k: usize) -> Vec<f64> {
    (0..n).map(|i| if i == k { 1.0 } else { 0.0 }).collect()
}
