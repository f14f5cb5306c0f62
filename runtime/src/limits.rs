//! Actuator limits and their enforcement by Saturation in the Null Space (SNS; Flacco, De Luca,
//! Khatib, IEEE T-RO 31(3), 2015).
//!
//! A robot's joints have ranges, and its motors top speeds and accelerations. [`Limits`] holds
//! them per input; at each control step they become a box `lo ≤ w ≤ hi` on the law's command
//! w (velocities for laws (5) and (8); (u̇_m, u̇_p, u_φ) for law (10)), shrunk near the ends of
//! each range so the next configuration stays inside ([`Limits::velocity_box`],
//! [`Limits::acceleration_box`]). [`saturate`] then finds the command: it solves the law's
//! inversion w = M†(s y) + (I − M†M) z with the inputs that exceed their bounds taken out one
//! at a time (held at the bound, the task redistributed over the others), and when the task
//! cannot be met within the box at all it scales the task velocity (acceleration) y down by
//! the largest s ∈ [0, 1] it finds. No iteration count depends on the data beyond the number
//! of inputs, nothing allocates, and the result never leaves the box.

use crate::sqrt::sqrt;
use nalgebra::{RealField, SMatrix, SVector};

use crate::pinv::{GramInverse, InversionReport, Regularization};

/// Ranges and bounds of a model's inputs; an absent limit is ±∞ ([`Limits::unlimited`]).
/// Angles in rad, lengths in m, per second and per second squared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits<T: RealField + Copy, const NM: usize, const MP: usize, const NPHI: usize> {
    /// Lower end of each arm joint's range.
    pub arm_min: SVector<T, NM>,
    /// Upper end of each arm joint's range.
    pub arm_max: SVector<T, NM>,
    /// |u_m| bound: the arm joints' top speeds.
    pub arm_velocity: SVector<T, NM>,
    /// |u̇_m| bound (law (10), which commands arm accelerations).
    pub arm_acceleration: SVector<T, NM>,
    /// |u_p| bound: the driving speeds.
    pub drive_velocity: SVector<T, MP>,
    /// |u̇_p| bound (law (10)).
    pub drive_acceleration: SVector<T, MP>,
    /// Lower end of each steering angle's range.
    pub steering_min: SVector<T, NPHI>,
    /// Upper end of each steering angle's range.
    pub steering_max: SVector<T, NPHI>,
    /// |u_φ| bound: the steering rates.
    pub steering_rate: SVector<T, NPHI>,
}

/// A vector over a model's inputs in three blocks: arm, drive, steering.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs<T: RealField + Copy, const NM: usize, const MP: usize, const NPHI: usize> {
    /// The arm block (u_m or u̇_m).
    pub m: SVector<T, NM>,
    /// The drive block (u_p or u̇_p).
    pub p: SVector<T, MP>,
    /// The steering block (u_φ).
    pub phi: SVector<T, NPHI>,
}

/// What [`saturate`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saturation<T> {
    /// The task scale s: 1 when the task is met, below 1 when its velocity (acceleration) had
    /// to be scaled down to stay within the bounds.
    pub scale: T,
    /// Inputs held at a bound, one bit per input in the order (u_m, u_p, u_φ).
    pub saturated: u64,
}

impl<T: RealField + Copy> Saturation<T> {
    /// No saturation: scale 1, nothing held.
    pub fn none() -> Self {
        Saturation { scale: T::one(), saturated: 0 }
    }

    /// How many inputs were held at a bound.
    pub fn count(&self) -> u32 {
        self.saturated.count_ones()
    }
}

/// max(`absolute`, `relative` × the scalar's machine epsilon).
fn precision<T: RealField + Copy>(absolute: f64, relative: f64) -> T {
    let e: T = nalgebra::convert(relative);
    (T::default_epsilon() * e).max(nalgebra::convert(absolute))
}

fn inf<T: RealField + Copy>() -> T {
    nalgebra::convert(f64::INFINITY)
}

impl<T: RealField + Copy, const NM: usize, const MP: usize, const NPHI: usize> Limits<T, NM, MP, NPHI> {
    /// No limits at all: every range and bound infinite.
    pub fn unlimited() -> Self {
        let (lo, hi) = (-inf::<T>(), inf::<T>());
        Limits {
            arm_min: SVector::repeat(lo),
            arm_max: SVector::repeat(hi),
            arm_velocity: SVector::repeat(hi),
            arm_acceleration: SVector::repeat(hi),
            drive_velocity: SVector::repeat(hi),
            drive_acceleration: SVector::repeat(hi),
            steering_min: SVector::repeat(lo),
            steering_max: SVector::repeat(hi),
            steering_rate: SVector::repeat(hi),
        }
    }

    /// The box on velocity commands (u_m, u_p, u_φ) for the next `period` at (q_m, φ): each
    /// speed bound, shrunk so that holding the command for one period keeps every joint and
    /// steering angle in its range. A configuration already outside its range gets a box that
    /// moves it back (as fast as allowed).
    pub fn velocity_box(
        &self,
        q_m: &SVector<T, NM>,
        phi: &SVector<T, NPHI>,
        period: T,
    ) -> (Inputs<T, NM, MP, NPHI>, Inputs<T, NM, MP, NPHI>) {
        let range = |x: T, lo: T, hi: T, v: T| {
            let (a, b) = ((lo - x) / period, (hi - x) / period);
            ordered((-v).max(a), v.min(b), v)
        };
        let mut lo = Inputs::zeros();
        let mut hi = Inputs::zeros();
        for i in 0..NM {
            (lo.m[i], hi.m[i]) = range(q_m[i], self.arm_min[i], self.arm_max[i], self.arm_velocity[i]);
        }
        for i in 0..MP {
            (lo.p[i], hi.p[i]) = (-self.drive_velocity[i], self.drive_velocity[i]);
        }
        for i in 0..NPHI {
            (lo.phi[i], hi.phi[i]) = range(phi[i], self.steering_min[i], self.steering_max[i], self.steering_rate[i]);
        }
        (lo, hi)
    }

    /// The box on law (10)'s command (u̇_m, u̇_p, u_φ) at (q_m, φ) with the controller's state
    /// (u_m, u_p), for a step `dt`: the state after the step, u + u̇ dt, must respect the speed
    /// bounds, and a speed that can still brake before the end of its range at full
    /// deceleration, |u| ≤ sqrt(2 a (distance left after this step)); u̇ the acceleration
    /// bounds; u_φ its rate bound and its range after one step. Where the acceleration bound
    /// cannot bring the state back in one step, it wins: the box is then full braking.
    pub fn acceleration_box(
        &self,
        q_m: &SVector<T, NM>,
        phi: &SVector<T, NPHI>,
        u_m: &SVector<T, NM>,
        u_p: &SVector<T, MP>,
        dt: T,
    ) -> (Inputs<T, NM, MP, NPHI>, Inputs<T, NM, MP, NPHI>) {
        let two: T = nalgebra::convert(2.0);
        let mut lo = Inputs::zeros();
        let mut hi = Inputs::zeros();
        let accel = |u: T, v_lo: T, v_hi: T, a: T| {
            let (l, h) = ((v_lo - u) / dt, (v_hi - u) / dt);
            ordered((-a).max(l), a.min(h), a)
        };
        for i in 0..NM {
            let (v, a) = (self.arm_velocity[i], self.arm_acceleration[i]);
            // Where the joint is after this step (it moves with the current state u).
            let next = q_m[i] + u_m[i] * dt;
            let room_up = (self.arm_max[i] - next).max(T::zero());
            let room_down = (next - self.arm_min[i]).max(T::zero());
            // Speeds from which one can still stop in the room left, and that do not cross the
            // end of the range within the next step.
            let v_hi = v.min(sqrt(two * a * room_up)).min(room_up / dt);
            let v_lo = -(v.min(sqrt(two * a * room_down)).min(room_down / dt));
            (lo.m[i], hi.m[i]) = accel(u_m[i], v_lo, v_hi, a);
        }
        for i in 0..MP {
            let v = self.drive_velocity[i];
            (lo.p[i], hi.p[i]) = accel(u_p[i], -v, v, self.drive_acceleration[i]);
        }
        for i in 0..NPHI {
            let (a, b) = ((self.steering_min[i] - phi[i]) / dt, (self.steering_max[i] - phi[i]) / dt);
            let w = self.steering_rate[i];
            (lo.phi[i], hi.phi[i]) = ordered((-w).max(a), w.min(b), w);
        }
        (lo, hi)
    }

    /// The velocities a limited actuator delivers for the commanded ones: each speed clamped
    /// to its bound, and a joint or steering angle at the end of its range not driven past it
    /// during `period`. This is the simulator's model of the robot, not a control law.
    pub fn actuate(
        &self,
        q_m: &SVector<T, NM>,
        phi: &SVector<T, NPHI>,
        command: &Inputs<T, NM, MP, NPHI>,
        period: T,
    ) -> Inputs<T, NM, MP, NPHI> {
        let (lo, hi) = self.velocity_box(q_m, phi, period);
        command.clamp(&lo, &hi)
    }
}

/// (lo, hi) if lo ≤ hi; otherwise the bound that cannot be met gives way to the hard one:
/// the range asks for more than the actuator bound `v` allows, so command the bound.
fn ordered<T: RealField + Copy>(lo: T, hi: T, v: T) -> (T, T) {
    if lo <= hi {
        (lo, hi)
    } else if lo > T::zero() {
        // Below the range: move up as fast as allowed.
        (lo.min(v), lo.min(v))
    } else {
        (hi.max(-v), hi.max(-v))
    }
}

impl<T: RealField + Copy, const NM: usize, const MP: usize, const NPHI: usize> Inputs<T, NM, MP, NPHI> {
    /// Every entry zero.
    pub fn zeros() -> Self {
        Inputs { m: SVector::zeros(), p: SVector::zeros(), phi: SVector::zeros() }
    }

    /// The number of inputs, μ_u = μ_m + μ_p + μ_φ.
    pub const LEN: usize = NM + MP + NPHI;

    /// Entry `i` in the order (u_m, u_p, u_φ).
    pub fn get(&self, i: usize) -> T {
        if i < NM {
            self.m[i]
        } else if i < NM + MP {
            self.p[i - NM]
        } else {
            self.phi[i - NM - MP]
        }
    }

    /// Sets entry `i` in the order (u_m, u_p, u_φ).
    pub fn set(&mut self, i: usize, x: T) {
        if i < NM {
            self.m[i] = x;
        } else if i < NM + MP {
            self.p[i - NM] = x;
        } else {
            self.phi[i - NM - MP] = x;
        }
    }

    fn map2(&self, o: &Self, f: impl Fn(T, T) -> T) -> Self {
        Inputs { m: self.m.zip_map(&o.m, &f), p: self.p.zip_map(&o.p, &f), phi: self.phi.zip_map(&o.phi, &f) }
    }

    fn add(&self, o: &Self) -> Self {
        self.map2(o, |a, b| a + b)
    }

    fn sub(&self, o: &Self) -> Self {
        self.map2(o, |a, b| a - b)
    }

    fn scale(&self, s: T) -> Self {
        Inputs { m: self.m * s, p: self.p * s, phi: self.phi * s }
    }

    /// Entries whose bit is set in `mask` set to zero.
    fn without(&self, mask: u64) -> Self {
        let mut out = *self;
        for i in 0..Self::LEN {
            if mask >> i & 1 == 1 {
                out.set(i, T::zero());
            }
        }
        out
    }

    /// Each entry clamped into [lo, hi].
    pub fn clamp(&self, lo: &Self, hi: &Self) -> Self {
        self.map2(lo, |x, l| x.max(l)).map2(hi, |x, h| x.min(h))
    }

    /// Whether every entry is within [lo − tol, hi + tol].
    pub fn within(&self, lo: &Self, hi: &Self, tol: T) -> bool {
        (0..Self::LEN).all(|i| {
            let x = self.get(i);
            x >= lo.get(i) - tol && x <= hi.get(i) + tol
        })
    }

    /// Whether every entry is finite.
    pub fn finite(&self) -> bool {
        (0..Self::LEN).all(|i| self.get(i).is_finite())
    }
}

/// A σ × μ_u map over the inputs in blocks: M = (M_m  M_p  M_φ) (J̄ with M_φ = 0 for laws (5)
/// and (8), A for law (10)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskMap<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize, const NPHI: usize> {
    /// Columns of the arm inputs.
    pub m: SMatrix<T, NT, NM>,
    /// Columns of the driving inputs.
    pub p: SMatrix<T, NT, MP>,
    /// Columns of the steering inputs.
    pub phi: SMatrix<T, NT, NPHI>,
}

impl<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize, const NPHI: usize>
    TaskMap<T, NT, NM, MP, NPHI>
{
    fn apply(&self, u: &Inputs<T, NM, MP, NPHI>) -> SVector<T, NT> {
        self.m * u.m + self.p * u.p + self.phi * u.phi
    }

    fn transpose_apply(&self, s: &SVector<T, NT>) -> Inputs<T, NM, MP, NPHI> {
        Inputs { m: self.m.transpose() * s, p: self.p.transpose() * s, phi: self.phi.transpose() * s }
    }

    /// The map with the columns in `mask` zeroed (those inputs taken out).
    fn without(&self, mask: u64) -> Self {
        let mut out = *self;
        for i in 0..NM + MP + NPHI {
            if mask >> i & 1 == 1 {
                if i < NM {
                    out.m.column_mut(i).fill(T::zero());
                } else if i < NM + MP {
                    out.p.column_mut(i - NM).fill(T::zero());
                } else {
                    out.phi.column_mut(i - NM - MP).fill(T::zero());
                }
            }
        }
        out
    }

    fn gram(&self) -> SMatrix<T, NT, NT> {
        let g = self.m * self.m.transpose() + self.p * self.p.transpose() + self.phi * self.phi.transpose();
        // Exactly symmetric, whatever the rounding of the products.
        (g + g.transpose()) * nalgebra::convert::<f64, T>(0.5)
    }
}

/// The result of [`saturate`]: the command, what was saturated, and the last inversion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saturated<T: RealField + Copy, const NM: usize, const MP: usize, const NPHI: usize> {
    /// The command, within the box.
    pub command: Inputs<T, NM, MP, NPHI>,
    /// Task scale and saturated inputs.
    pub saturation: Saturation<T>,
    /// The inversion of the map restricted to the free inputs, for the step's report.
    pub inversion: InversionReport<T>,
}

/// The command w = M†(s y) + (I − M†M) z of a law, within lo ≤ w ≤ hi (SNS).
///
/// Starting with every input free and s = 1: solve for w over the free inputs, with the
/// saturated ones held at their bounds (their effect on the task moved to the right-hand side,
/// y − M w_sat); if some free input leaves the box, find the largest task scale the free set
/// allows and the input that limits it most, hold that input at its bound, and repeat. When
/// the free inputs can no longer span the task (fewer than σ, or rank lost), the best scale
/// seen is used. At most μ_u + 1 inversions; the final command is clamped to the box, so no
/// bound is ever exceeded even where regularisation or the null-space term would.
#[allow(clippy::too_many_arguments)]
pub fn saturate<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize, const NPHI: usize>(
    map: &TaskMap<T, NT, NM, MP, NPHI>,
    y: &SVector<T, NT>,
    z: &Inputs<T, NM, MP, NPHI>,
    lo: &Inputs<T, NM, MP, NPHI>,
    hi: &Inputs<T, NM, MP, NPHI>,
    regularization: Regularization<T>,
) -> Saturated<T, NM, MP, NPHI> {
    match sns(map, y, z, lo, hi, regularization) {
        Ok(met) => met,
        Err(mut short) => {
            // The greedy choice of held inputs may stop short of the largest feasible scale:
            // that one is found exactly by a linear program, and the command is the SNS
            // solution of the task scaled to it when SNS realises it whole, else the
            // program's own command.
            if let Some((s_lp, w_lp)) = largest_scale(map, y, lo, hi) {
                if s_lp > short.scale + nalgebra::convert(1e-9) {
                    let again = sns(map, &(y * s_lp), z, lo, hi, regularization).unwrap_or_else(|s| s.finish(lo, hi));
                    let whole = again.saturation.scale >= T::one();
                    (short.scale, short.command) = (s_lp, if whole { again.command } else { w_lp });
                }
            }
            short.finish(lo, hi)
        }
    }
}

/// Where SNS cannot meet the task whole: the best scale its greedy choice of held inputs
/// found, those inputs, the (clamped) command and the inversion that gave it.
struct Shortfall<T: RealField + Copy, const NM: usize, const MP: usize, const NPHI: usize> {
    scale: T,
    held: u64,
    command: Inputs<T, NM, MP, NPHI>,
    inversion: InversionReport<T>,
}

impl<T: RealField + Copy, const NM: usize, const MP: usize, const NPHI: usize> Shortfall<T, NM, MP, NPHI> {
    /// The command, with the inputs at a bound that the solve did not hold (clamped)
    /// reported as saturated too.
    fn finish(self, lo: &Inputs<T, NM, MP, NPHI>, hi: &Inputs<T, NM, MP, NPHI>) -> Saturated<T, NM, MP, NPHI> {
        let (w, mut clamped) = (self.command, self.held);
        for i in 0..NM + MP + NPHI {
            let x = w.get(i);
            if x <= lo.get(i) || x >= hi.get(i) {
                clamped |= 1 << i;
            }
        }
        Saturated {
            command: w,
            saturation: Saturation { scale: self.scale, saturated: clamped },
            inversion: self.inversion,
        }
    }
}

fn sns<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize, const NPHI: usize>(
    map: &TaskMap<T, NT, NM, MP, NPHI>,
    y: &SVector<T, NT>,
    z: &Inputs<T, NM, MP, NPHI>,
    lo: &Inputs<T, NM, MP, NPHI>,
    hi: &Inputs<T, NM, MP, NPHI>,
    regularization: Regularization<T>,
) -> Result<Saturated<T, NM, MP, NPHI>, Shortfall<T, NM, MP, NPHI>> {
    let n = NM + MP + NPHI;
    // Thresholds relative to the scalar's precision: f64's, or f32's on a microcontroller.
    let eps: T = precision::<T>(1e-12, 10.0);
    let tol: T = precision::<T>(1e-9, 1e3);
    // The command for a set of held inputs (mask, values) and scale s, as b + s a.
    let solve = |mask: u64, held: &Inputs<T, NM, MP, NPHI>| {
        let free = map.without(mask);
        let inv = GramInverse::new(&free.gram(), regularization);
        let a = free.transpose_apply(&inv.solve(y));
        let zf = z.without(mask);
        // (I − M_W† M_W) z_W, and the held inputs' effect on the task removed: M_W† M w_sat.
        let null = zf.sub(&free.transpose_apply(&inv.solve(&free.apply(&zf))));
        let back = free.transpose_apply(&inv.solve(&map.apply(held)));
        let b = held.add(&null).sub(&back);
        (a, b, inv.report)
    };
    let mut mask = 0u64;
    let mut held = Inputs::zeros();
    let (mut a, mut b, mut report) = solve(mask, &held);
    let mut best: Option<(T, u64, Inputs<T, NM, MP, NPHI>)> = None;
    let mut scale = T::one();
    for _ in 0..=n {
        let w = b.add(&a.scale(scale));
        if w.within(lo, hi, tol) {
            return Ok(Saturated {
                command: w.clamp(lo, hi),
                saturation: Saturation { scale, saturated: mask },
                inversion: report,
            });
        }
        // The largest s ≤ 1 that keeps every free input in the box, and the violated input
        // that runs into its bound at the smallest scale: the one to hold next.
        let (mut s_max, mut s_min, mut critical) = (inf::<T>(), -inf::<T>(), None::<(usize, T)>);
        for i in 0..n {
            if mask >> i & 1 == 1 {
                continue;
            }
            let (ai, bi, l, h) = (a.get(i), b.get(i), lo.get(i), hi.get(i));
            let (smin, smax) = if ai > eps {
                ((l - bi) / ai, (h - bi) / ai)
            } else if ai < -eps {
                ((h - bi) / ai, (l - bi) / ai)
            } else if bi < l - tol || bi > h + tol {
                // Out of the box whatever the scale (the null-space term alone): must be held.
                (inf::<T>(), -inf::<T>())
            } else {
                (-inf::<T>(), inf::<T>())
            };
            s_min = s_min.max(smin);
            s_max = s_max.min(smax);
            let wi = w.get(i);
            let violated = wi < l - tol || wi > h + tol;
            if violated && critical.is_none_or(|(_, s)| smax < s) {
                critical = Some((i, smax));
            }
        }
        let feasible = if s_min > s_max || s_max < T::zero() { T::zero() } else { s_max.min(T::one()) };
        if best.is_none_or(|(s, _, _)| feasible > s) {
            best = Some((feasible, mask, held));
        }
        let Some((j, _)) = critical else { break };
        // Hold the critical input at the bound it runs into.
        let bound = if w.get(j) > hi.get(j) { hi.get(j) } else { lo.get(j) };
        mask |= 1 << j;
        held.set(j, bound);
        let free_count = n - mask.count_ones() as usize;
        if free_count < NT {
            break;
        }
        (a, b, report) = solve(mask, &held);
        if report.sigma_min_squared() <= eps {
            break;
        }
        scale = T::one();
    }
    // The task cannot be met within the box: the best scale seen.
    let (s, m, h) = best.unwrap_or((T::zero(), 0, Inputs::zeros()));
    let (a, b, report) = solve(m, &h);
    Err(Shortfall { scale: s, held: m, command: b.add(&a.scale(s)).clamp(lo, hi), inversion: report })
}

/// Largest task size and number of inputs [`largest_scale`] solves for; beyond them it gives
/// up (returns `None`) and [`saturate`] keeps the scale it found itself.
pub const LP_MAX_ROWS: usize = 8;
/// See [`LP_MAX_ROWS`].
pub const LP_MAX_INPUTS: usize = 31;
const LP_COLS: usize = LP_MAX_INPUTS + 1 + LP_MAX_ROWS;

/// The largest s ∈ [0, 1] with M w = s y for some w in [lo, hi], and that w: a linear program
/// solved exactly by the bounded-variable simplex method (Phase I from w = clamp(0), s = 0
/// with one artificial variable per row, then Phase II maximising s), Bland's rule against
/// cycling and a bounded number of pivots. `None` if the sizes exceed the fixed capacity, the
/// box admits no w with M w = 0, or the iteration limit is reached.
// A dense simplex tableau reads best with explicit row and column indices.
#[allow(clippy::needless_range_loop)]
pub fn largest_scale<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize, const NPHI: usize>(
    map: &TaskMap<T, NT, NM, MP, NPHI>,
    y: &SVector<T, NT>,
    lo: &Inputs<T, NM, MP, NPHI>,
    hi: &Inputs<T, NM, MP, NPHI>,
) -> Option<(T, Inputs<T, NM, MP, NPHI>)> {
    let n = NM + MP + NPHI;
    if NT > LP_MAX_ROWS || n > LP_MAX_INPUTS {
        return None;
    }
    let eps: T = precision::<T>(1e-11, 100.0);
    let cols = n + 1 + NT;
    let column = |j: usize, i: usize| -> T {
        if j < NM {
            map.m[(i, j)]
        } else if j < NM + MP {
            map.p[(i, j - NM)]
        } else {
            map.phi[(i, j - NM - MP)]
        }
    };
    // Bounds and the starting point of every variable: w, then s, then the artificials.
    let mut lower = [T::zero(); LP_COLS];
    let mut upper = [T::zero(); LP_COLS];
    let mut x = [T::zero(); LP_COLS];
    for j in 0..n {
        (lower[j], upper[j]) = (lo.get(j), hi.get(j));
        if !lower[j].is_finite() || !upper[j].is_finite() || lower[j] > upper[j] {
            return None;
        }
        x[j] = T::zero().max(lower[j]).min(upper[j]);
    }
    (lower[n], upper[n], x[n]) = (T::zero(), T::one(), T::zero());
    // Tableau B⁻¹ [M | −y | σ]: with the artificials basic, B = diag(σ).
    let mut tab = [[T::zero(); LP_COLS]; LP_MAX_ROWS];
    let mut basis = [0usize; LP_MAX_ROWS];
    for i in 0..NT {
        let mut r = T::zero();
        for j in 0..n {
            r -= column(j, i) * x[j];
        }
        let sigma = if r < T::zero() { -T::one() } else { T::one() };
        for j in 0..n {
            tab[i][j] = sigma * column(j, i);
        }
        tab[i][n] = -sigma * y[i];
        tab[i][n + 1 + i] = T::one();
        basis[i] = n + 1 + i;
        (lower[n + 1 + i], upper[n + 1 + i], x[n + 1 + i]) = (T::zero(), nalgebra::convert(f64::INFINITY), r.abs());
    }
    let mut is_basic = [false; LP_COLS];
    for &b in &basis[..NT] {
        is_basic[b] = true;
    }
    for phase in 0..2 {
        let mut cost = [T::zero(); LP_COLS];
        if phase == 0 {
            for c in cost.iter_mut().take(cols).skip(n + 1) {
                *c = T::one();
            }
        } else {
            cost[n] = -T::one();
        }
        let mut optimal = false;
        for _ in 0..50 * (cols + NT) {
            // Entering: the first nonbasic variable whose move along its free direction lowers
            // the cost (Bland's rule).
            let mut entering = None;
            for j in 0..cols {
                if is_basic[j] || upper[j] <= lower[j] {
                    continue;
                }
                let mut d = cost[j];
                for i in 0..NT {
                    d -= cost[basis[i]] * tab[i][j];
                }
                if d < -eps && x[j] < upper[j] {
                    entering = Some((j, T::one()));
                    break;
                }
                if d > eps && x[j] > lower[j] {
                    entering = Some((j, -T::one()));
                    break;
                }
            }
            let Some((j, dir)) = entering else {
                optimal = true;
                break;
            };
            // Ratio test: how far x_j can move before it or a basic variable hits a bound.
            // Nonbasic variables start inside their box (w = clamp(0)), so the room is measured
            // from where x_j is, not from its other bound.
            let mut theta = if dir > T::zero() { upper[j] - x[j] } else { x[j] - lower[j] };
            let mut leaving = None;
            for i in 0..NT {
                let delta = dir * tab[i][j];
                let b = basis[i];
                let limit = if delta > eps {
                    (x[b] - lower[b]) / delta
                } else if delta < -eps {
                    (upper[b] - x[b]) / -delta
                } else {
                    continue;
                };
                if limit < theta || (limit <= theta && leaving.is_some_and(|(_, lb): (usize, usize)| b < lb)) {
                    theta = limit.max(T::zero());
                    leaving = Some((i, b));
                }
            }
            if !theta.is_finite() {
                return None;
            }
            for i in 0..NT {
                let b = basis[i];
                x[b] -= dir * theta * tab[i][j];
            }
            x[j] += dir * theta;
            if let Some((r, b)) = leaving {
                // Pivot: x_j enters the basis in row r, x_b leaves at the bound it reached.
                x[b] = if dir * tab[r][j] > T::zero() { lower[b] } else { upper[b] };
                let p = tab[r][j];
                for c in 0..cols {
                    tab[r][c] /= p;
                }
                for i in 0..NT {
                    if i != r {
                        let f = tab[i][j];
                        if f != T::zero() {
                            for c in 0..cols {
                                let v = tab[r][c];
                                tab[i][c] -= f * v;
                            }
                        }
                    }
                }
                (is_basic[b], is_basic[j]) = (false, true);
                basis[r] = j;
            }
        }
        if !optimal {
            return None;
        }
        if phase == 0 {
            let infeasibility = (n + 1..cols).fold(T::zero(), |acc, j| acc + x[j]);
            if infeasibility > nalgebra::convert(1e-9) {
                return None;
            }
            // The artificials stay at zero from now on.
            for j in n + 1..cols {
                upper[j] = T::zero();
                x[j] = x[j].max(T::zero()).min(T::zero());
            }
        }
    }
    let mut w = Inputs::zeros();
    for j in 0..n {
        w.set(j, x[j].max(lower[j]).min(upper[j]));
    }
    Some((x[n].max(T::zero()).min(T::one()), w))
}
