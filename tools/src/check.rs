//! The derivative checks: every generated function of a model against central finite
//! differences at many random configurations, and every wheel against its rolling constraint.
//!
//! One copy of the checks serves everyone: nmm's own test suite, a user's crate (through
//! [`derivative_tests!`](crate::derivative_tests), which the builder's tests file invokes with
//! every model of the crate) and `nmm check FILE.json` (through the interpreter). Each check
//! works on any [`Model`], and a failure names the model, the object, the entry, the
//! configuration and both values.
//!
//! ```
//! use nmm_tools::check::{run, Check, Config};
//! // A model file through the interpreter; nmm's built-in models are `nmm::registry::find("car_2r")`.
//! let model = nmm_tools::interpret::Interpreted::load("../models/car_2r.json".as_ref()).unwrap();
//! let report = run(&model, Check::TaskJacobians, &Config { points: 20, ..Config::default() }).unwrap();
//! assert!(report.worst.iter().all(|w| w.error < 1e-6));
//! ```

use crate::registry::{Entry, Model, Objects, Point, Scalar, WheelInputs};

/// One family of checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Check {
    /// J_m and J_p against differences of f along each coordinate.
    TaskJacobians,
    /// J̄ against differences of the task along the motion (1)–(2) under each input.
    Jbar,
    /// ∂G_p/∂φ against differences of G_p.
    DgpDphi,
    /// A and b against second differences of the task along the motion; A's first columns
    /// equal J̄.
    AccelerationMap,
    /// ∇H against differences of H, and H against sqrt(det J̄ J̄ᵀ).
    Manipulability,
    /// The fused `*_terms` functions against the individual ones.
    Fused,
    /// f32 against f64 to single precision (generated code only).
    SinglePrecision,
    /// Every wheel rolls without slipping along each column of G_p, at its generated speed.
    Rolling,
    /// Every wheel's steering rate against differences of its angle, every castor's contact
    /// point rolling without side slip at its generated speed, Campion's equations per wheel.
    Wheels,
}

impl Check {
    /// Every check, in the order `nmm check` runs them.
    pub const ALL: [Check; 9] = [
        Check::TaskJacobians,
        Check::Jbar,
        Check::DgpDphi,
        Check::AccelerationMap,
        Check::Manipulability,
        Check::Fused,
        Check::SinglePrecision,
        Check::Rolling,
        Check::Wheels,
    ];

    /// A short name, as `nmm check` prints it.
    pub fn name(self) -> &'static str {
        match self {
            Check::TaskJacobians => "J_m, J_p",
            Check::Jbar => "J̄",
            Check::DgpDphi => "∂G_p/∂φ",
            Check::AccelerationMap => "A, b",
            Check::Manipulability => "H, ∇H",
            Check::Fused => "fused terms",
            Check::SinglePrecision => "f32 vs f64",
            Check::Rolling => "rolling, wheel speeds",
            Check::Wheels => "steering rates, castors",
        }
    }

    /// The seed of its random configurations: each check draws its own points.
    fn seed(self) -> u64 {
        Check::ALL.iter().position(|c| *c == self).unwrap_or(0) as u64 + 1
    }
}

/// How many points, and how strict.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Random configurations per check.
    pub points: usize,
    /// Added to every check's seed (0 gives the suite's points).
    pub seed: u64,
    /// Relative error bound in f64 (see [`rel_err`]). The stencils are fourth order; with the
    /// steps [`H1`] and [`H2`] their truncation and rounding errors are about 1e-10 away from
    /// the poles of G_p (see [`random_point`]), so 1e-6 leaves a wide margin without letting a
    /// wrong derivative (errors of order 1) through.
    pub tol: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config { points: 500, seed: 0, tol: 1e-6 }
    }
}

/// Steps of the first- and second-difference stencils.
pub const H1: f64 = 2.5e-4;
/// Step of the second-difference stencil.
pub const H2: f64 = 5e-4;

/// The largest error a check saw for one object, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct Worst {
    /// The object, like `J̄` or `∇H`.
    pub object: &'static str,
    /// Relative error (see [`rel_err`]).
    pub error: f64,
    /// The configuration.
    pub q: Vec<f64>,
}

/// What a passing check saw.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The check.
    pub check: Check,
    /// Worst error per object.
    pub worst: Vec<Worst>,
    /// Why the check did not apply, if it did not (then `worst` is empty).
    pub skipped: Option<String>,
}

/// Runs one check on a model; the error message locates the first disagreement.
pub fn run(model: &dyn Model, check: Check, config: &Config) -> Result<Report, String> {
    let mut ctx = Ctx { model, config, worst: Vec::new() };
    let skipped = ctx.run(check)?;
    Ok(Report { check, worst: ctx.worst, skipped })
}

/// Runs `check` at the given points instead of random ones (`config.points` and
/// `config.seed` are not used): for configurations a user wants checked, such as those near
/// a representation singularity.
pub fn run_at(model: &dyn Model, check: Check, points: &[Point], config: &Config) -> Result<Report, String> {
    let mut ctx = Ctx { model, config, worst: Vec::new() };
    let skipped = ctx.run_points(check, points.to_vec())?;
    Ok(Report { check, worst: ctx.worst, skipped })
}

/// Runs every check on a model.
pub fn run_all(model: &dyn Model, config: &Config) -> Result<Vec<Report>, String> {
    Check::ALL.iter().map(|&c| run(model, c, config)).collect()
}

/// Runs one check and panics with its message if it fails: the body of each test that
/// [`derivative_tests!`](crate::derivative_tests) writes.
pub fn assert_check(model: &dyn Model, check: Check) {
    match run(model, check, &Config::default()) {
        Ok(report) => {
            for w in &report.worst {
                println!(
                    "{:<16} {:<12} worst relative error {:.2e} at q = {:.3?}",
                    model.name(),
                    w.object,
                    w.error,
                    w.q
                );
            }
        }
        Err(message) => panic!("{message}"),
    }
}

/// One `#[test]` per model and [`Check`]: `derivative_tests!(models: car_2r = "models/car_2r.json")`
/// with `models` a module path in scope holding the generated modules, or
/// `derivative_tests!(registry: my_robot::models::REGISTRY; car_2r = "models/car_2r.json")`
/// to check the entries of a registry the crate compiles (each found by name and file; the
/// generated functions are then not compiled again into the test). The builder's tests
/// file ([`nmm_codegen::write::TESTS_FILE`]) invokes it with every model of a crate, so an
/// integration test of one line covers every model file, including one added later:
///
/// ```text
/// // tests/derivatives.rs
/// include!(concat!(env!("OUT_DIR"), "/nmm_tests.rs"));
/// ```
#[macro_export]
macro_rules! derivative_tests {
    (registry: $registry:path; $($m:ident = $file:literal),* $(,)?) => {
        $(
            mod $m {
                fn entry() -> &'static $crate::registry::Entry {
                    $crate::check::registry_entry(&$registry, stringify!($m), $file)
                }
                $crate::derivative_tests!(@checks);
            }
        )*
    };
    ($models:ident: $($m:ident = $file:literal),* $(,)?) => {
        $(
            mod $m {
                use super::$models::$m as model;
                static ENTRY: $crate::registry::Entry = $crate::registry_entry!(model, $file, None);
                fn entry() -> &'static $crate::registry::Entry {
                    &ENTRY
                }
                $crate::derivative_tests!(@checks);
            }
        )*
    };
    (@checks) => {
        #[test]
        fn task_jacobians() {
            $crate::check::assert_check(entry(), $crate::check::Check::TaskJacobians);
        }
        #[test]
        fn jbar() {
            $crate::check::assert_check(entry(), $crate::check::Check::Jbar);
        }
        #[test]
        fn dgp_dphi() {
            $crate::check::assert_check(entry(), $crate::check::Check::DgpDphi);
        }
        #[test]
        fn acceleration_map() {
            $crate::check::assert_check(entry(), $crate::check::Check::AccelerationMap);
        }
        #[test]
        fn manipulability() {
            $crate::check::assert_check(entry(), $crate::check::Check::Manipulability);
        }
        #[test]
        fn fused() {
            $crate::check::assert_check(entry(), $crate::check::Check::Fused);
        }
        #[test]
        fn single_precision() {
            $crate::check::assert_check(entry(), $crate::check::Check::SinglePrecision);
        }
        #[test]
        fn rolling() {
            $crate::check::assert_check(entry(), $crate::check::Check::Rolling);
        }
        #[test]
        fn wheels() {
            $crate::check::assert_check(entry(), $crate::check::Check::Wheels);
        }
    };
}

/// The entry of `registry` for the model `name` generated from `file`, for
/// [`derivative_tests!`](crate::derivative_tests)' registry form; panics, as a failed test,
/// if the registry has none.
pub fn registry_entry<'a>(registry: &'a [Entry], name: &str, file: &str) -> &'a Entry {
    match registry.iter().find(|e| e.name == name && e.file == file) {
        Some(entry) => entry,
        None => panic!("{file}: the registry has no entry for the model `{name}`"),
    }
}

/// SplitMix64: small, seeded, good enough to spread test configurations.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    /// The next 64 random bits.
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

    /// `n` draws uniform in [lo, hi).
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

/// Steering angles are drawn from [-STEER, STEER]: real steering is limited, and a
/// rear-drive car's G_p has a pole (tan φ) at ±π/2 where no difference stencil is accurate.
pub const STEER: f64 = 1.2;
/// Draws per configuration before [`random_point`] gives up on its filter.
pub const TRIES: usize = 1000;
/// Largest entry of G_p and ∂G_p/∂φ of a test configuration.
pub const GP_BOUND: f64 = 5.0;
/// Smallest H of a test configuration.
pub const H_MIN: f64 = 0.02;
/// Largest entry of J̄ of a test configuration.
pub const JBAR_BOUND: f64 = 50.0;

/// Every object of `model` at `p` in f64.
pub fn eval(model: &dyn Model, p: &Point) -> Result<Objects, String> {
    model.eval(p, Scalar::F64).map_err(|e| format!("{}: {e}", model.name()))
}

/// A random point of a model: joint angles and pose in [-π, π], steering angles in
/// [-STEER, STEER], inputs in [-1, 1], away from the poles of G_p (a steered wheel whose axle
/// is parallel to the other's), from singularities of an orientation representation (a spatial
/// pose's pitch at ±π/2), where J̄ is unbounded, and from H = 0, where ∇H = ∇det / 2H: there
/// every derivative is unbounded and finite differences lose their accuracy.
pub fn random_point(model: &dyn Model, rng: &mut Rng) -> Result<Point, String> {
    let pi = std::f64::consts::PI;
    let d = model.dims();
    // A model whose H vanishes identically (σ_t > μ_m + μ_p) never passes the H test: after
    // TRIES draws, the first draw that passed the other tests is taken.
    let mut without_h = None;
    for _ in 0..TRIES {
        let mut q = rng.vec(d.nq, -pi, pi);
        for phi in &mut q[d.nm + d.np..] {
            *phi = rng.uniform(-STEER, STEER);
        }
        let p = Point { q, u_m: rng.vec(d.nm, -1.0, 1.0), u_p: rng.vec(d.mp, -1.0, 1.0) };
        let o = eval(model, &p)?;
        let bounded = |m: &[Vec<f64>], bound: f64| m.iter().flatten().all(|g| g.abs() <= bound);
        let regular =
            bounded(&o.gp, GP_BOUND) && o.dgp_dphi.iter().all(|d| bounded(d, GP_BOUND)) && bounded(&o.jbar, JBAR_BOUND);
        if regular && o.h >= H_MIN {
            return Ok(p);
        }
        if regular && without_h.is_none() {
            without_h = Some(p);
        }
    }
    without_h.ok_or_else(|| {
        format!(
            "{}: no configuration with finite, bounded G_p and J̄ (|entries| ≤ {GP_BOUND}, ≤ {JBAR_BOUND}) in {TRIES} draws",
            model.name()
        )
    })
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

/// Richardson extrapolation of two fourth-order differences at steps h (`coarse`) and h/2
/// (`fine`): their O(h⁴) error terms cancel.
pub fn richardson(coarse: &[f64], fine: &[f64]) -> Vec<f64> {
    fine.iter().zip(coarse).map(|(f, c)| f + (f - c) / 15.0).collect()
}

/// Error of `got` against `want`, relative to the size of `want` but never below an
/// absolute scale of 1 (entries that are exactly zero do not make it blow up); NaN anywhere
/// is an infinite error.
pub fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    worst_entry(got, want).0
}

/// [`rel_err`] and the index of the entry where it is reached.
pub fn worst_entry(got: &[f64], want: &[f64]) -> (f64, usize) {
    if got.len() != want.len() {
        return (f64::INFINITY, 0);
    }
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let mut worst = (0.0, 0);
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        let e = (a - b).abs() / scale;
        if e.is_nan() || e > worst.0 {
            worst = (if e.is_nan() { f64::INFINITY } else { e }, i);
        }
    }
    worst
}

/// Rate of change q̇ = (u_m, G_p(q) u_p, u_φ) of the kinematic model (1)–(2).
pub fn rate(model: &dyn Model, q: &[f64], u_m: &[f64], u_p: &[f64], u_phi: &[f64]) -> Result<Vec<f64>, String> {
    let gp = model.gp_at(q).map_err(|e| format!("{}: {e}", model.name()))?;
    let pose: Vec<f64> = gp.iter().map(|row| row.iter().zip(u_p).map(|(g, u)| g * u).sum()).collect();
    Ok([u_m, &pose[..], u_phi].concat())
}

/// q(s) under constant inputs, from q(0) = q0, by RK4 with steps of at most 1e-3.
pub fn flow(
    model: &dyn Model,
    q0: &[f64],
    u_m: &[f64],
    u_p: &[f64],
    u_phi: &[f64],
    s: f64,
) -> Result<Vec<f64>, String> {
    let steps = ((s.abs() / 1e-3).ceil() as usize).max(1);
    let h = s / steps as f64;
    let mut q = q0.to_vec();
    let axpy = |q: &[f64], k: &[f64], a: f64| q.iter().zip(k).map(|(x, y)| x + a * y).collect::<Vec<_>>();
    for _ in 0..steps {
        let k1 = rate(model, &q, u_m, u_p, u_phi)?;
        let k2 = rate(model, &axpy(&q, &k1, h / 2.0), u_m, u_p, u_phi)?;
        let k3 = rate(model, &axpy(&q, &k2, h / 2.0), u_m, u_p, u_phi)?;
        let k4 = rate(model, &axpy(&q, &k3, h), u_m, u_p, u_phi)?;
        q = (0..q.len()).map(|i| q[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])).collect();
    }
    Ok(q)
}

/// The task t at q.
pub fn task(model: &dyn Model, q: &[f64]) -> Result<Vec<f64>, String> {
    model.task_at(q).map_err(|e| format!("{}: {e}", model.name()))
}

/// Column `j` of a matrix given by rows.
pub fn column(m: &[Vec<f64>], j: usize) -> Vec<f64> {
    m.iter().map(|row| row[j]).collect()
}

/// The unit vector e_k of length n.
pub fn unit(n: usize, k: usize) -> Vec<f64> {
    (0..n).map(|i| if i == k { 1.0 } else { 0.0 }).collect()
}

/// What a running check carries: the model, the bounds and the worst errors so far.
struct Ctx<'a> {
    model: &'a dyn Model,
    config: &'a Config,
    worst: Vec<Worst>,
}

impl Ctx<'_> {
    /// Records the error of `got` against `want`; an error above `tol` is the failure message.
    fn compare(&mut self, object: &'static str, got: &[f64], want: &[f64], p: &Point, tol: f64) -> Result<(), String> {
        let (err, entry) = worst_entry(got, want);
        if err.is_nan() || err > tol {
            let (g, w) = (got.get(entry).copied().unwrap_or(f64::NAN), want.get(entry).copied().unwrap_or(f64::NAN));
            return Err(format!(
                "{} ({}): {object} entry {entry} disagrees with its reference at q = {:?}, u_m = {:?}, u_p = {:?}: got {g:e}, want {w:e} (relative error {err:.2e}, bound {tol:e}); whole object: got {got:?}, want {want:?}",
                self.model.name(),
                self.model.file(),
                p.q,
                p.u_m,
                p.u_p
            ));
        }
        match self.worst.iter_mut().find(|w| w.object == object) {
            Some(w) if w.error < err => {
                w.error = err;
                w.q = p.q.clone();
            }
            Some(_) => {}
            None => self.worst.push(Worst { object, error: err, q: p.q.clone() }),
        }
        Ok(())
    }

    fn check(&mut self, object: &'static str, got: &[f64], want: &[f64], p: &Point) -> Result<(), String> {
        let tol = self.config.tol;
        self.compare(object, got, want, p, tol)
    }

    /// `got` against a finite difference, `difference(h)` at step `h` (fourth order). Where
    /// that misses the bound, the difference may be what is inaccurate (large higher
    /// derivatives: near a pole of G_p, or near pitch ±π/2 for an Euler-angle task), so it is
    /// refined by Richardson extrapolation, D(h/2) + (D(h/2) − D(h))/15, an O(h⁶) estimate,
    /// and `got` is held to that: the check fails on a wrong derivative, not on a step too
    /// coarse for the point.
    fn check_difference(
        &mut self,
        object: &'static str,
        got: &[f64],
        difference: impl Fn(f64) -> Vec<f64>,
        h: f64,
        p: &Point,
    ) -> Result<(), String> {
        let tol = self.config.tol;
        let coarse = difference(h);
        if worst_entry(got, &coarse).0 <= tol {
            return self.compare(object, got, &coarse, p, tol);
        }
        let fine = difference(h / 2.0);
        let refined = richardson(&coarse, &fine);
        self.compare(object, got, &refined, p, tol)
    }

    fn points(&self, check: Check) -> Result<Vec<Point>, String> {
        let mut rng = Rng::new(check.seed().wrapping_add(self.config.seed));
        (0..self.config.points).map(|_| random_point(self.model, &mut rng)).collect()
    }

    fn run(&mut self, check: Check) -> Result<Option<String>, String> {
        let points = if check == Check::SinglePrecision { Vec::new() } else { self.points(check)? };
        self.run_points(check, points)
    }

    fn run_points(&mut self, check: Check, points: Vec<Point>) -> Result<Option<String>, String> {
        let m = self.model;
        let d = m.dims();
        if check == Check::SinglePrecision {
            return self.single_precision();
        }
        if check == Check::Manipulability && d.nt > d.nm + d.mp {
            // σ_t > μ_m + μ_p: J̄ has more rows than columns, H and H̃ vanish identically and
            // ∇H is not defined (∇H = ∇det / 2H). What is defined is checked: both vanish, to
            // the rounding of det J̄ J̄ᵀ.
            for p in points {
                let o = eval(m, &p)?;
                let scale = 1.0 + o.jbar.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
                let bound = 1e-6 * scale.powi(d.nt as i32);
                for (object, v) in [("H", o.h), ("H̃", o.h_bounded)] {
                    if v.is_nan() || v.abs() > bound {
                        return Err(format!(
                            "{}: {object} = {v:e} where σ_t = {} > μ_m + μ_p = {} makes it vanish (bound {bound:e}) at q = {:?}",
                            m.name(),
                            d.nt,
                            d.nm + d.mp,
                            p.q
                        ));
                    }
                }
                self.compare("H, H̃ (vanishing)", &[o.h, o.h_bounded], &[0.0, 0.0], &p, bound)?;
            }
            return Ok(Some(format!(
                "σ_t = {} > μ_m + μ_p = {}: H and H̃ vanish (checked), ∇H and ∇H̃ are not defined",
                d.nt,
                d.nm + d.mp
            )));
        }
        for p in points {
            let o = eval(m, &p)?;
            match check {
                Check::TaskJacobians => {
                    let here = task(m, &p.q)?;
                    let shifted = |k: usize| {
                        let (p, here) = (&p, &here);
                        move |s: f64| {
                            let mut q = p.q.clone();
                            q[k] += s;
                            local(m, task(m, &q).unwrap_or_else(|_| vec![f64::NAN; d.nt]), here)
                        }
                    };
                    for k in 0..d.nm {
                        self.check_difference("J_m", &column(&o.jm, k), |h| d1(shifted(k), h), H1, &p)?;
                    }
                    for k in 0..d.np {
                        self.check_difference("J_p", &column(&o.jp, k), |h| d1(shifted(d.nm + k), h), H1, &p)?;
                    }
                }
                Check::Jbar => {
                    let zero_phi = vec![0.0; d.nphi];
                    let here = task(m, &p.q)?;
                    for k in 0..d.nm + d.mp {
                        let (u_m, u_p) = if k < d.nm {
                            (unit(d.nm, k), vec![0.0; d.mp])
                        } else {
                            (vec![0.0; d.nm], unit(d.mp, k - d.nm))
                        };
                        let fd = |h| d1(|s| moved_task(m, &p.q, &u_m, &u_p, &zero_phi, s, &here), h);
                        self.check_difference("J̄", &column(&o.jbar, k), fd, H1, &p)?;
                    }
                }
                Check::DgpDphi => {
                    for j in 0..d.nphi {
                        let fd = |h| {
                            d1(
                                |s| {
                                    let mut q = p.q.clone();
                                    q[d.nm + d.np + j] += s;
                                    m.gp_at(&q).map_or_else(|_| vec![f64::NAN; d.np * d.mp], |g| g.concat())
                                },
                                h,
                            )
                        };
                        self.check_difference("∂G_p/∂φ", &o.dgp_dphi[j].concat(), fd, H1, &p)?;
                    }
                }
                Check::AccelerationMap => {
                    // With constant inputs, ẗ = A (0, 0, u_φ) + b: u_φ = 0 isolates b, u_φ = e_j
                    // adds column j of A.
                    let here = task(m, &p.q)?;
                    let accel = |u_phi: &[f64], h: f64| d2(|s| moved_task(m, &p.q, &p.u_m, &p.u_p, u_phi, s, &here), h);
                    let still = vec![0.0; d.nphi];
                    self.check_difference("b", &o.b, |h| accel(&still, h), H2, &p)?;
                    for j in 0..d.nphi {
                        let a_fd = |h| {
                            let (with, without) = (accel(&unit(d.nphi, j), h), accel(&still, h));
                            with.iter().zip(&without).map(|(x, y)| x - y).collect::<Vec<f64>>()
                        };
                        self.check_difference("A (u_φ)", &column(&o.a, d.nm + d.mp + j), a_fd, H2, &p)?;
                    }
                    // The first μ_m + μ_p columns of A are J̄ (eq. (9)): the same expressions,
                    // rounded alike up to a shared reciprocal (x · (1/ℓ) in one function, x / ℓ
                    // in the other).
                    for k in 0..d.nm + d.mp {
                        self.compare("A (J̄ columns)", &column(&o.a, k), &column(&o.jbar, k), &p, 1e-14)?;
                    }
                }
                Check::Manipulability => {
                    // ∂/∂q of H (or H̃) by differences at step h.
                    let gradient = |bounded: bool, h: f64| -> Vec<f64> {
                        (0..d.nq)
                            .map(|k| {
                                d1(
                                    |s| {
                                        let mut q = p.q.clone();
                                        q[k] += s;
                                        vec![m.h_at(&q, bounded).unwrap_or(f64::NAN)]
                                    },
                                    h,
                                )[0]
                            })
                            .collect()
                    };
                    // Near H = 0 the gradient is unbounded and differences are meaningless;
                    // `random_point` avoids it unless H vanishes everywhere (σ_t > μ_m + μ_p),
                    // where ∇H is not defined.
                    if o.h >= H_MIN {
                        self.check_difference("∇H", &o.grad_h, |h| gradient(false, h), H1, &p)?;
                    }
                    let gram = |a: usize, b: usize| o.jbar[a].iter().zip(&o.jbar[b]).map(|(x, y)| x * y).sum::<f64>();
                    let det = match d.nt {
                        1 => gram(0, 0),
                        2 => gram(0, 0) * gram(1, 1) - gram(0, 1) * gram(1, 0),
                        3 => {
                            let g = |i, j| gram(i, j);
                            g(0, 0) * (g(1, 1) * g(2, 2) - g(1, 2) * g(2, 1))
                                - g(0, 1) * (g(1, 0) * g(2, 2) - g(1, 2) * g(2, 0))
                                + g(0, 2) * (g(1, 0) * g(2, 1) - g(1, 1) * g(2, 0))
                        }
                        _ => o.h * o.h,
                    };
                    self.check("H", &[o.h], &[det.abs().sqrt()], &p)?;
                    // H̃ against differences of itself; it is finite wherever G_p is.
                    if o.h_bounded >= H_MIN {
                        self.check_difference("∇H̃", &o.grad_h_bounded, |h| gradient(true, h), H1, &p)?;
                    }
                    if !(o.h_bounded.is_finite() && o.h_bounded <= bounded_bound(&o)) {
                        return Err(format!(
                            "{}: H̃ = {} exceeds the product of J̃'s column norms at q = {:?}",
                            m.name(),
                            o.h_bounded,
                            p.q
                        ));
                    }
                }
                Check::Fused => {
                    let a_phi: Vec<f64> = o.a.iter().flat_map(|row| row[d.nm + d.mp..].to_vec()).collect();
                    let jpgp: Vec<f64> = o.jbar.iter().flat_map(|row| row[d.nm..].to_vec()).collect();
                    for (function, field, got) in &o.fused {
                        // With σ_t > μ_m + μ_p, H and H̃ are rounding noise around 0 and their
                        // gradients undefined (the manipulability check says so): nothing to
                        // compare between two roundings of them.
                        let h_family = matches!(*field, "h" | "grad_h" | "h_bounded" | "grad_h_bounded");
                        if h_family && d.nt > d.nm + d.mp {
                            continue;
                        }
                        let want = match *field {
                            "f" => o.f.clone(),
                            "jm" => o.jm.concat(),
                            "jpgp" => jpgp.clone(),
                            "gp" => o.gp.concat(),
                            "h" => vec![o.h],
                            "grad_h" => o.grad_h.clone(),
                            "h_bounded" => vec![o.h_bounded],
                            "grad_h_bounded" => o.grad_h_bounded.clone(),
                            "a_phi" => a_phi.clone(),
                            "b" => o.b.clone(),
                            other => return Err(format!("{}: unknown fused field {function}.{other}", m.name())),
                        };
                        let object: &'static str = match *function {
                            "velocity_terms" => "velocity_terms",
                            "gradient_terms" => "gradient_terms",
                            "bounded_gradient_terms" => "bounded_gradient_terms",
                            _ => "acceleration_terms",
                        };
                        // Where both are undefined (∇H of a task larger than the inputs, H ≡ 0)
                        // they agree: NaN in both places.
                        let (got, want): (Vec<f64>, Vec<f64>) = got
                            .iter()
                            .zip(&want)
                            .map(|(&g, &w)| if g.is_nan() && w.is_nan() { (0.0, 0.0) } else { (g, w) })
                            .unzip();
                        let (got, want) = (&got, want);
                        // H and ∇H may be built at the pose in the fused function and at p = 0
                        // in the standalone one (the same values, rounded differently).
                        let tol = if matches!(*field, "h" | "grad_h" | "h_bounded" | "grad_h_bounded") {
                            1e-9
                        } else {
                            1e-12
                        };
                        self.compare(object, got, &want, &p, tol)?;
                    }
                }
                Check::Rolling => self.rolling(&p)?,
                Check::Wheels => self.wheels(&p)?,
                Check::SinglePrecision => {}
            }
        }
        Ok(None)
    }

    /// For each driving input i, move along q̇ = (0, g_(p,i), 0): every wheel centre's velocity
    /// must lie in the wheel's plane, -ẋ sin ψ + ẏ cos ψ = 0 (the rolling constraint), for
    /// steering wheels at their current orientation. Built-in bases give every wheel's
    /// orientation and rolling speed (`wheel_angles`, `wheel_speeds`): the centre's velocity
    /// must be that speed along that orientation. Custom bases give headings in the sketch.
    fn rolling(&mut self, p: &Point) -> Result<(), String> {
        let m = self.model;
        let d = m.dims();
        let here = m.sketch(&p.q)?;
        for i in 0..d.mp {
            let (u_m, u_p, u_phi) = (vec![0.0; d.nm], unit(d.mp, i), vec![0.0; d.nphi]);
            let wheels = 3 * here.wheels.len();
            let rates = d1(
                |s| {
                    flow(m, &p.q, &u_m, &u_p, &u_phi, s)
                        .and_then(|q| m.sketch(&q))
                        .map_or_else(|_| vec![f64::NAN; wheels], |k| k.wheels.concat())
                },
                H1,
            );
            let commands = eval(m, &Point { u_p: u_p.clone(), ..p.clone() })?;
            let built_in = !commands.wheel_angles.is_empty();
            if built_in && commands.wheel_angles.len() != here.wheels.len() {
                return Err(format!(
                    "{}: {} wheel angles but {} wheels drawn",
                    m.name(),
                    commands.wheel_angles.len(),
                    here.wheels.len()
                ));
            }
            let heading = here.body.map_or(0.0, |b| b[2]);
            let info = m.wheel_info();
            let mut slip = Vec::new();
            let mut speed_error = Vec::new();
            for (w, [_, _, drawn]) in here.wheels.iter().enumerate() {
                let psi = if built_in { heading + commands.wheel_angles[w] } else { *drawn };
                let (vx, vy) = (rates[3 * w], rates[3 * w + 1]);
                let gamma = info.gamma.get(w).copied().unwrap_or(0.0);
                if info.kinds.get(w).is_some_and(|k| k == "swedish") {
                    // A Swedish wheel's centre may move along its axle: its rollers take it.
                    // Along the rollers' direction β + γ it moves at cos γ of the rim speed.
                    let u = psi + gamma;
                    speed_error.push(vx * u.cos() + vy * u.sin() - gamma.cos() * commands.wheel_speeds[w]);
                    continue;
                }
                slip.push(-vx * psi.sin() + vy * psi.cos());
                if built_in {
                    speed_error.push(vx * psi.cos() + vy * psi.sin() - commands.wheel_speeds[w]);
                }
            }
            let speed: f64 = rates.iter().fold(1.0, |m: f64, x| m.max(x.abs()));
            let scaled = |v: &[f64]| v.iter().map(|x| x / speed).collect::<Vec<_>>();
            self.check("rolling", &scaled(&slip), &vec![0.0; slip.len()], p)?;
            self.check("wheel speed", &scaled(&speed_error), &vec![0.0; speed_error.len()], p)?;
        }
        Ok(())
    }

    /// The wheel commands at random u_p, u_φ, u̇_p and castor angles ψ:
    /// - each wheel's steering rate against the difference of its angle along φ̇ = u_φ (and
    ///   u_p along u̇_p, which a wheel that follows the motion reads);
    /// - each castor's contact point B = P + R(θ)(A − d (cos ψ, sin ψ)), moved along q̇ = (0,
    ///   G_p u_p, u_φ) and ψ̇ = the generated swivel rate: no velocity across its rolling
    ///   direction, and its generated rim speed along it;
    /// - Campion's equations verbatim for every built wheel (his β_C = β − α + π/2 and his
    ///   rolling row −j), on the body twist t = Σ u_p σ read off G_p.
    ///
    /// A failure names the wheel: "wheel `front_left` slips: …".
    fn wheels(&mut self, p: &Point) -> Result<(), String> {
        let m = self.model;
        let d = m.dims();
        let info = m.wheel_info();
        if info.wheels.is_empty() && info.castors.is_empty() {
            return Ok(());
        }
        // Inputs from the point's own numbers, so that each point has its own.
        let mut rng = Rng::new(p.q.iter().fold(7u64, |h, x| h.rotate_left(13) ^ x.to_bits()));
        let u_phi = rng.vec(d.nphi, -1.0, 1.0);
        let u_p_dot = rng.vec(d.mp, -1.0, 1.0);
        let psi = rng.vec(info.castors.len(), -std::f64::consts::PI, std::f64::consts::PI);
        let inputs = WheelInputs { u_phi: u_phi.clone(), u_p_dot: u_p_dot.clone(), psi: psi.clone() };
        let here = m.wheel_commands(&p.q, &p.u_p, &inputs)?;
        let name = |w: usize| info.wheels.get(w).map_or("?", |s| s.as_str());
        let located = |what: &str, e: String| format!("{}: {what}: {e}", m.name());
        // Steering rates: d/ds β(φ + s u_φ, u_p + s u̇_p).
        let angles = |s: f64| {
            let mut q = p.q.clone();
            for (j, u) in u_phi.iter().enumerate() {
                q[d.nm + d.np + j] += s * u;
            }
            let u_p: Vec<f64> = p.u_p.iter().zip(&u_p_dot).map(|(u, a)| u + s * a).collect();
            m.wheel_commands(&q, &u_p, &inputs).map_or_else(|_| vec![f64::NAN; info.wheels.len()], |c| c.angles)
        };
        let fd = d1(angles, H1);
        for (w, (&got, &want)) in here.steering_rates.iter().zip(&fd).enumerate() {
            let err = rel_err(&[got], &[want]);
            if err.is_nan() || err > self.config.tol {
                return Err(located(&format!("wheel `{}`", name(w)), format!("steering rate {got:e} against the difference of its angle {want:e} (relative error {err:.2e}) at q = {:?}, u_p = {:?}, u_phi = {u_phi:?}", p.q, p.u_p)));
            }
        }
        self.compare("steering rates", &here.steering_rates, &fd, p, self.config.tol)?;
        // The body twist t = Σ u_p σ, from G_p at the pose: σ = R(θ)ᵀ g.
        let gp = m.gp_at(&p.q)?;
        let theta = if d.np >= 3 { p.q[d.nm + 2] } else { 0.0 };
        let (c, s) = (theta.cos(), theta.sin());
        let world: Vec<f64> = (0..d.np.min(3)).map(|i| gp[i].iter().zip(&p.u_p).map(|(g, u)| g * u).sum()).collect();
        if world.len() == 3 {
            let t = [c * world[0] + s * world[1], -s * world[0] + c * world[1], world[2]];
            // Campion: φ̇ r of a conventional wheel at (l, α), β_C = β − α + π/2:
            // (−sin(α+β_C), cos(α+β_C), l cos β_C)·t = −s (his J1 row, our −j) and
            // (cos(α+β_C), sin(α+β_C), l sin β_C)·t = 0 (no slip).
            let sketch = m.sketch(&p.q)?;
            for (w, kind) in info.kinds.iter().enumerate() {
                if kind == "swedish" {
                    continue;
                }
                let Some(&[wx, wy, _]) = sketch.wheels.get(w) else { continue };
                let body = sketch.body.map_or([0.0; 4], |b| b);
                // The wheel's centre in the body frame.
                let (dx, dy) = (wx - body[0], wy - body[1]);
                let (x, y) = (c * dx + s * dy, -s * dx + c * dy);
                let (l, alpha) = (x.hypot(y), y.atan2(x));
                let beta_c = here.angles[w] - alpha + std::f64::consts::FRAC_PI_2;
                let a = alpha + beta_c;
                let rolling = -a.sin() * t[0] + a.cos() * t[1] + l * beta_c.cos() * t[2];
                let no_slip = a.cos() * t[0] + a.sin() * t[1] + l * beta_c.sin() * t[2];
                let scale = 1.0 + t.iter().map(|v| v.abs()).sum::<f64>();
                let (e1, e2) = ((rolling + here.speeds[w]).abs() / scale, no_slip.abs() / scale);
                if e1.is_nan() || e2.is_nan() || e1.max(e2) > self.config.tol {
                    return Err(located(&format!("wheel `{}` slips", name(w)), format!("Campion's rolling equation misses by {e1:.2e} and his no-slip equation by {e2:.2e} (relative) at q = {:?}, u_p = {:?}", p.q, p.u_p)));
                }
                self.compare("Campion's equations", &[e1, e2], &[0.0, 0.0], p, self.config.tol)?;
            }
        }
        // Castors: the contact point in the world.
        let contact = |q: &[f64], psi: &[f64]| -> Vec<f64> {
            let (x, y, th) = (q[d.nm], q[d.nm + 1], q[d.nm + 2]);
            let (c, s) = (th.cos(), th.sin());
            info.castor_geometry
                .iter()
                .zip(psi)
                .flat_map(|(&[ax, ay, off], &ps)| {
                    let (bx, by) = (ax - off * ps.cos(), ay - off * ps.sin());
                    [x + c * bx - s * by, y + s * bx + c * by]
                })
                .collect()
        };
        if !info.castors.is_empty() && d.np >= 3 {
            let moved = |h: f64| {
                let q = flow(m, &p.q, &vec![0.0; d.nm], &p.u_p, &u_phi, h).unwrap_or_else(|_| vec![f64::NAN; d.nq]);
                let psi: Vec<f64> = psi.iter().zip(&here.castor_rates).map(|(a, r)| a + h * r).collect();
                contact(&q, &psi)
            };
            // ψ moves at its rate at the point: the difference's first order is exact, its
            // error O(h²) from ψ̈; a second-order stencil at a small step.
            let h = 1e-6;
            let (plus, minus) = (moved(h), moved(-h));
            let v: Vec<f64> = plus.iter().zip(&minus).map(|(a, b)| (a - b) / (2.0 * h)).collect();
            for (k, castor) in info.castors.iter().enumerate() {
                let heading = p.q[d.nm + 2] + psi[k];
                let (vx, vy) = (v[2 * k], v[2 * k + 1]);
                let side = -vx * heading.sin() + vy * heading.cos();
                let along = vx * heading.cos() + vy * heading.sin();
                let scale = 1.0 + vx.abs() + vy.abs();
                let (e1, e2) = (side.abs() / scale, (along - here.castor_speeds[k]).abs() / scale);
                // The difference is second order at h = 1e-6: its rounding is about 1e-10.
                if e1.is_nan() || e2.is_nan() || e1.max(e2) > 1e-6 {
                    return Err(located(&format!("castor `{castor}` slips"), format!("its contact point moves at {side:e} across its rolling direction and {along:e} along it, where its rim speed is {:e} (relative errors {e1:.2e}, {e2:.2e}) at q = {:?}, psi = {psi:?}, u_p = {:?}", here.castor_speeds[k], p.q, p.u_p)));
                }
                self.compare("castors", &[e1, e2], &[0.0, 0.0], p, 1e-6)?;
            }
        }
        Ok(())
    }

    /// Inputs are rounded to f32 first. The bound for the maps themselves, 4e-5 of the
    /// object's size (about 340 ε_f32), allows the rounding of the largest models' functions:
    /// panda_car's b has some 2,000 operations and its sines within an ulp (nmm's f32 kernel;
    /// 2e-5 sufficed with libm's correctly rounded sinf, and failed there by 3 % with the kernel). H and ∇H go through det(J̄ J̄ᵀ), whose
    /// cancellation amplifies rounding by κ = tr(J̄ J̄ᵀ)² / det(J̄ J̄ᵀ): their bound is scaled by κ.
    fn single_precision(&mut self) -> Result<Option<String>, String> {
        const F32_TOL: f64 = 4e-5;
        const EPS32: f64 = f32::EPSILON as f64;
        let m = self.model;
        if m.generated().is_none() && m.eval(&Point::default(), Scalar::F32).is_err_and(|e| e.contains("f32")) {
            return Ok(Some("the interpreter evaluates in f64 only".to_string()));
        }
        for p in self.points(Check::SinglePrecision)? {
            let round = |v: &[f64]| v.iter().map(|&x| x as f32 as f64).collect::<Vec<_>>();
            let p = Point { q: round(&p.q), u_m: round(&p.u_m), u_p: round(&p.u_p) };
            let a = m.eval(&p, Scalar::F64)?;
            let b = match m.eval(&p, Scalar::F32) {
                Ok(b) => b,
                Err(e) => return Ok(Some(e)),
            };
            if a.h < 1e-2 {
                continue;
            }
            let trace: f64 = a.jbar.iter().flatten().map(|x| x * x).sum();
            let kappa = trace * trace / (a.h * a.h);
            let pairs: [(&'static str, Vec<f64>, Vec<f64>); 9] = [
                ("f (f32)", a.f.clone(), b.f.clone()),
                ("J̄ (f32)", a.jbar.concat(), b.jbar.concat()),
                ("J_p (f32)", a.jp.concat(), b.jp.concat()),
                ("G_p (f32)", a.gp.concat(), b.gp.concat()),
                ("∂G_p/∂φ (f32)", a.dgp_dphi.concat().concat(), b.dgp_dphi.concat().concat()),
                ("A (f32)", a.a.concat(), b.a.concat()),
                ("b (f32)", a.b.clone(), b.b.clone()),
                ("H (f32)", vec![a.h], vec![b.h]),
                ("∇H (f32)", a.grad_h.clone(), b.grad_h.clone()),
            ];
            for (object, want, got) in pairs {
                let tol = if object.contains('H') { 64.0 * EPS32 * kappa } else { F32_TOL };
                self.compare(object, &got, &want, &p, tol)?;
            }
        }
        Ok(None)
    }
}

/// An upper bound of H̃ = sqrt(det J̃ J̃ᵀ) that does not depend on G_p: by Cauchy–Binet and
/// Hadamard, det J̃ J̃ᵀ ≤ e_σ(‖c_1‖², …), the elementary symmetric polynomial of degree σ_t of
/// the squared column norms; each driving column is J_p times a unit vector, so its norm is at
/// most ‖J_p‖_F.
fn bounded_bound(o: &Objects) -> f64 {
    let cols = o.jm.first().map_or(0, Vec::len);
    let norm2 = |j: usize| o.jm.iter().map(|r| r[j] * r[j]).sum::<f64>();
    let jp2 = o.jp.iter().flatten().map(|x| x * x).sum::<f64>();
    let mut squares: Vec<f64> = (0..cols).map(norm2).collect();
    squares.extend(std::iter::repeat_n(jp2, o.gp.first().map_or(0, Vec::len)));
    let nt = o.f.len();
    // e_k by the recurrence e_k ← e_k + x e_{k−1}, over every column.
    let mut e = vec![0.0; nt + 1];
    e[0] = 1.0;
    for x in squares {
        for k in (1..=nt).rev() {
            e[k] += x * e[k - 1];
        }
    }
    e[nt].sqrt() * (1.0 + 1e-9) + 1e-12
}

/// The task after moving for time `s` under constant inputs, [`local`] to `here`; NaN where
/// evaluation fails.
fn moved_task(m: &dyn Model, q: &[f64], u_m: &[f64], u_p: &[f64], u_phi: &[f64], s: f64, here: &[f64]) -> Vec<f64> {
    let t = flow(m, q, u_m, u_p, u_phi, s).and_then(|q| task(m, &q)).unwrap_or_else(|_| vec![f64::NAN; m.dims().nt]);
    local(m, t, here)
}

/// The task value `t` in coordinates whose derivatives at `here` are the task velocity and
/// acceleration: `t` itself, except that a geometric pose's rotation rows become the rotation
/// vector of R Rₕᵀ (R, Rₕ the rotations of `t` and `here`). Along a motion R(s) with R(0) =
/// Rₕ, φ(s) = log(R(s) Rₕᵀ) has φ'(0) = vee(Ṙ Rₕᵀ) = ω and φ''(0) = ω̇ (the left Jacobian is
/// I + \[φ\]×/2 + O(φ²) and φ × φ' = 0 at s = 0), so differences of it check the angular rows of
/// J_m, J_p, J̄, A and b against the rotation itself.
pub fn local(m: &dyn Model, mut t: Vec<f64>, here: &[f64]) -> Vec<f64> {
    if let Some(k) = m.rotation().filter(|k| k + 3 <= t.len() && k + 3 <= here.len()) {
        let v = |x: &[f64]| nmm_runtime::nalgebra::Vector3::new(x[k], x[k + 1], x[k + 2]);
        let e = nmm_runtime::so3::error(&v(&t), &v(here));
        t[k..k + 3].copy_from_slice(e.as_slice());
    }
    t
}
