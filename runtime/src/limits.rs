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
use nalgebra::{Const, DefaultAllocator, Dim, DimName, OMatrix, OVector, RealField, U1};

use crate::dims::{InputStorage, TaskStorage};

use crate::pinv::{GramInverse, InversionReport, Regularization};

/// Ranges and bounds of a model's inputs; an absent limit is ±∞ ([`Limits::unlimited`]).
/// Angles in rad, lengths in m, per second and per second squared.
#[derive(Clone, Debug, PartialEq)]
pub struct Limits<T: RealField + Copy, NM: Dim, MP: Dim, NPHI: Dim>
where
    DefaultAllocator: InputStorage<NM, MP, NPHI>,
{
    /// Lower end of each arm joint's range.
    pub arm_min: OVector<T, NM>,
    /// Upper end of each arm joint's range.
    pub arm_max: OVector<T, NM>,
    /// |u_m| bound: the arm joints' top speeds.
    pub arm_velocity: OVector<T, NM>,
    /// |u̇_m| bound (law (10), which commands arm accelerations).
    pub arm_acceleration: OVector<T, NM>,
    /// |u_p| bound: the driving speeds.
    pub drive_velocity: OVector<T, MP>,
    /// |u̇_p| bound (law (10)).
    pub drive_acceleration: OVector<T, MP>,
    /// Lower end of each steering angle's range.
    pub steering_min: OVector<T, NPHI>,
    /// Upper end of each steering angle's range.
    pub steering_max: OVector<T, NPHI>,
    /// |u_φ| bound: the steering rates.
    pub steering_rate: OVector<T, NPHI>,
}

/// A vector over a model's inputs in three blocks: arm, drive, steering.
#[derive(Clone, Debug, PartialEq)]
pub struct Inputs<T: RealField + Copy, NM: Dim, MP: Dim, NPHI: Dim>
where
    DefaultAllocator: InputStorage<NM, MP, NPHI>,
{
    /// The arm block (u_m or u̇_m).
    pub m: OVector<T, NM>,
    /// The drive block (u_p or u̇_p).
    pub p: OVector<T, MP>,
    /// The steering block (u_φ).
    pub phi: OVector<T, NPHI>,
}

/// A box lo ≤ w ≤ hi on the inputs: (lo, hi).
pub type InputBox<T, NM, MP, NPHI> = (Inputs<T, NM, MP, NPHI>, Inputs<T, NM, MP, NPHI>);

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

impl<T: RealField + Copy, const NM: usize, const MP: usize, const NPHI: usize> Copy
    for Limits<T, Const<NM>, Const<MP>, Const<NPHI>>
{
}

impl<T: RealField + Copy, const NM: usize, const MP: usize, const NPHI: usize> Copy
    for Inputs<T, Const<NM>, Const<MP>, Const<NPHI>>
{
}

impl<T: RealField + Copy, NM: DimName, MP: DimName, NPHI: DimName> Limits<T, NM, MP, NPHI>
where
    DefaultAllocator: InputStorage<NM, MP, NPHI>,
{
    /// No limits at all: every range and bound infinite.
    pub fn unlimited() -> Self {
        Self::unlimited_of(NM::name(), MP::name(), NPHI::name())
    }
}

impl<T: RealField + Copy, NM: Dim, MP: Dim, NPHI: Dim> Limits<T, NM, MP, NPHI>
where
    DefaultAllocator: InputStorage<NM, MP, NPHI>,
{
    /// [`Limits::unlimited`] of the given sizes (μ_m, μ_p, μ_φ).
    pub fn unlimited_of(nm: NM, mp: MP, nphi: NPHI) -> Self {
        let (lo, hi) = (-inf::<T>(), inf::<T>());
        Limits {
            arm_min: OVector::repeat_generic(nm, U1, lo),
            arm_max: OVector::repeat_generic(nm, U1, hi),
            arm_velocity: OVector::repeat_generic(nm, U1, hi),
            arm_acceleration: OVector::repeat_generic(nm, U1, hi),
            drive_velocity: OVector::repeat_generic(mp, U1, hi),
            drive_acceleration: OVector::repeat_generic(mp, U1, hi),
            steering_min: OVector::repeat_generic(nphi, U1, lo),
            steering_max: OVector::repeat_generic(nphi, U1, hi),
            steering_rate: OVector::repeat_generic(nphi, U1, hi),
        }
    }

    /// Every input zero, in these limits' sizes.
    fn zero_inputs(&self) -> Inputs<T, NM, MP, NPHI> {
        Inputs::zeros_of(
            self.arm_min.shape_generic().0,
            self.drive_velocity.shape_generic().0,
            self.steering_min.shape_generic().0,
        )
    }

    /// The box on velocity commands (u_m, u_p, u_φ) for the next `period` at (q_m, φ): each
    /// speed bound, shrunk so that holding the command for one period keeps every joint and
    /// steering angle in its range. A configuration already outside its range gets a box that
    /// moves it back (as fast as allowed).
    pub fn velocity_box(&self, q_m: &OVector<T, NM>, phi: &OVector<T, NPHI>, period: T) -> InputBox<T, NM, MP, NPHI> {
        let range = |x: T, lo: T, hi: T, v: T| {
            let (a, b) = ((lo - x) / period, (hi - x) / period);
            ordered((-v).max(a), v.min(b), v)
        };
        let mut lo = self.zero_inputs();
        let mut hi = self.zero_inputs();
        for i in 0..self.arm_min.len() {
            (lo.m[i], hi.m[i]) = range(q_m[i], self.arm_min[i], self.arm_max[i], self.arm_velocity[i]);
        }
        for i in 0..self.drive_velocity.len() {
            (lo.p[i], hi.p[i]) = (-self.drive_velocity[i], self.drive_velocity[i]);
        }
        for i in 0..self.steering_min.len() {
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
        q_m: &OVector<T, NM>,
        phi: &OVector<T, NPHI>,
        u_m: &OVector<T, NM>,
        u_p: &OVector<T, MP>,
        dt: T,
    ) -> InputBox<T, NM, MP, NPHI> {
        let two: T = nalgebra::convert(2.0);
        let mut lo = self.zero_inputs();
        let mut hi = self.zero_inputs();
        let accel = |u: T, v_lo: T, v_hi: T, a: T| {
            let (l, h) = ((v_lo - u) / dt, (v_hi - u) / dt);
            ordered((-a).max(l), a.min(h), a)
        };
        for i in 0..self.arm_min.len() {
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
        for i in 0..self.drive_velocity.len() {
            let v = self.drive_velocity[i];
            (lo.p[i], hi.p[i]) = accel(u_p[i], -v, v, self.drive_acceleration[i]);
        }
        for i in 0..self.steering_min.len() {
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
        q_m: &OVector<T, NM>,
        phi: &OVector<T, NPHI>,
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

impl<T: RealField + Copy, NM: DimName, MP: DimName, NPHI: DimName> Inputs<T, NM, MP, NPHI>
where
    DefaultAllocator: InputStorage<NM, MP, NPHI>,
{
    /// Every entry zero.
    pub fn zeros() -> Self {
        Self::zeros_of(NM::name(), MP::name(), NPHI::name())
    }
}

impl<T: RealField + Copy, NM: Dim, MP: Dim, NPHI: Dim> Inputs<T, NM, MP, NPHI>
where
    DefaultAllocator: InputStorage<NM, MP, NPHI>,
{
    /// Every entry zero, of the given sizes (μ_m, μ_p, μ_φ).
    pub fn zeros_of(nm: NM, mp: MP, nphi: NPHI) -> Self {
        Inputs {
            m: OVector::zeros_generic(nm, U1),
            p: OVector::zeros_generic(mp, U1),
            phi: OVector::zeros_generic(nphi, U1),
        }
    }

    /// Every entry zero, of this one's sizes.
    pub fn zeros_like(&self) -> Self {
        Self::zeros_of(self.m.shape_generic().0, self.p.shape_generic().0, self.phi.shape_generic().0)
    }

    /// The number of inputs, μ_u = μ_m + μ_p + μ_φ.
    pub fn count(&self) -> usize {
        self.m.len() + self.p.len() + self.phi.len()
    }

    /// Entry `i` in the order (u_m, u_p, u_φ).
    pub fn get(&self, i: usize) -> T {
        let (nm, mp) = (self.m.len(), self.p.len());
        if i < nm {
            self.m[i]
        } else if i < nm + mp {
            self.p[i - nm]
        } else {
            self.phi[i - nm - mp]
        }
    }

    /// Sets entry `i` in the order (u_m, u_p, u_φ).
    pub fn set(&mut self, i: usize, x: T) {
        let (nm, mp) = (self.m.len(), self.p.len());
        if i < nm {
            self.m[i] = x;
        } else if i < nm + mp {
            self.p[i - nm] = x;
        } else {
            self.phi[i - nm - mp] = x;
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
        Inputs { m: &self.m * s, p: &self.p * s, phi: &self.phi * s }
    }

    /// Entries whose bit is set in `mask` set to zero.
    fn without(&self, mask: u64) -> Self {
        let mut out = self.clone();
        for i in 0..self.count() {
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
        (0..self.count()).all(|i| {
            let x = self.get(i);
            x >= lo.get(i) - tol && x <= hi.get(i) + tol
        })
    }

    /// Whether every entry is finite.
    pub fn finite(&self) -> bool {
        (0..self.count()).all(|i| self.get(i).is_finite())
    }
}

/// A σ × μ_u map over the inputs in blocks: M = (M_m  M_p  M_φ) (J̄ with M_φ = 0 for laws (5)
/// and (8), A for law (10)).
#[derive(Clone, Debug, PartialEq)]
pub struct TaskMap<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
    /// Columns of the arm inputs.
    pub m: OMatrix<T, NT, NM>,
    /// Columns of the driving inputs.
    pub p: OMatrix<T, NT, MP>,
    /// Columns of the steering inputs.
    pub phi: OMatrix<T, NT, NPHI>,
}

impl<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize, const NPHI: usize> Copy
    for TaskMap<T, Const<NT>, Const<NM>, Const<MP>, Const<NPHI>>
{
}

impl<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim> TaskMap<T, NT, NM, MP, NPHI>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
    fn apply(&self, u: &Inputs<T, NM, MP, NPHI>) -> OVector<T, NT> {
        &self.m * &u.m + &self.p * &u.p + &self.phi * &u.phi
    }

    fn transpose_apply(&self, s: &OVector<T, NT>) -> Inputs<T, NM, MP, NPHI> {
        Inputs { m: self.m.transpose() * s, p: self.p.transpose() * s, phi: self.phi.transpose() * s }
    }

    /// The map with the columns in `mask` zeroed (those inputs taken out).
    fn without(&self, mask: u64) -> Self {
        let mut out = self.clone();
        let (nm, mp, nphi) = (self.m.ncols(), self.p.ncols(), self.phi.ncols());
        for i in 0..nm + mp + nphi {
            if mask >> i & 1 == 1 {
                if i < nm {
                    out.m.column_mut(i).fill(T::zero());
                } else if i < nm + mp {
                    out.p.column_mut(i - nm).fill(T::zero());
                } else {
                    out.phi.column_mut(i - nm - mp).fill(T::zero());
                }
            }
        }
        out
    }

    fn gram(&self) -> OMatrix<T, NT, NT> {
        let g = &self.m * self.m.transpose() + &self.p * self.p.transpose() + &self.phi * self.phi.transpose();
        // Exactly symmetric, whatever the rounding of the products.
        (&g + g.transpose()) * nalgebra::convert::<f64, T>(0.5)
    }
}

/// The result of [`saturate`]: the command, what was saturated, and the last inversion.
#[derive(Clone, Debug, PartialEq)]
pub struct Saturated<T: RealField + Copy, NM: Dim, MP: Dim, NPHI: Dim>
where
    DefaultAllocator: InputStorage<NM, MP, NPHI>,
{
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
pub fn saturate<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim>(
    map: &TaskMap<T, NT, NM, MP, NPHI>,
    y: &OVector<T, NT>,
    z: &Inputs<T, NM, MP, NPHI>,
    lo: &Inputs<T, NM, MP, NPHI>,
    hi: &Inputs<T, NM, MP, NPHI>,
    regularization: Regularization<T>,
) -> Saturated<T, NM, MP, NPHI>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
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
struct Shortfall<T: RealField + Copy, NM: Dim, MP: Dim, NPHI: Dim>
where
    DefaultAllocator: InputStorage<NM, MP, NPHI>,
{
    scale: T,
    held: u64,
    command: Inputs<T, NM, MP, NPHI>,
    inversion: InversionReport<T>,
}

impl<T: RealField + Copy, NM: Dim, MP: Dim, NPHI: Dim> Shortfall<T, NM, MP, NPHI>
where
    DefaultAllocator: InputStorage<NM, MP, NPHI>,
{
    /// The command, with the inputs at a bound that the solve did not hold (clamped)
    /// reported as saturated too.
    fn finish(self, lo: &Inputs<T, NM, MP, NPHI>, hi: &Inputs<T, NM, MP, NPHI>) -> Saturated<T, NM, MP, NPHI> {
        let (w, mut clamped) = (self.command, self.held);
        for i in 0..w.count() {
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

#[allow(clippy::type_complexity)]
fn sns<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim>(
    map: &TaskMap<T, NT, NM, MP, NPHI>,
    y: &OVector<T, NT>,
    z: &Inputs<T, NM, MP, NPHI>,
    lo: &Inputs<T, NM, MP, NPHI>,
    hi: &Inputs<T, NM, MP, NPHI>,
    regularization: Regularization<T>,
) -> Result<Saturated<T, NM, MP, NPHI>, Shortfall<T, NM, MP, NPHI>>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
    let n = lo.count();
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
    let mut held = lo.zeros_like();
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
        if best.as_ref().is_none_or(|(s, _, _)| feasible > *s) {
            best = Some((feasible, mask, held.clone()));
        }
        let Some((j, _)) = critical else { break };
        // Hold the critical input at the bound it runs into.
        let bound = if w.get(j) > hi.get(j) { hi.get(j) } else { lo.get(j) };
        mask |= 1 << j;
        held.set(j, bound);
        let free_count = n - mask.count_ones() as usize;
        if free_count < y.len() {
            break;
        }
        (a, b, report) = solve(mask, &held);
        if report.sigma_min_squared() <= eps {
            break;
        }
        scale = T::one();
    }
    // The task cannot be met within the box: the best scale seen.
    let (s, m, h) = best.unwrap_or_else(|| (T::zero(), 0, lo.zeros_like()));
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
pub fn largest_scale<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim>(
    map: &TaskMap<T, NT, NM, MP, NPHI>,
    y: &OVector<T, NT>,
    lo: &Inputs<T, NM, MP, NPHI>,
    hi: &Inputs<T, NM, MP, NPHI>,
) -> Option<(T, Inputs<T, NM, MP, NPHI>)>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
    let n = lo.count();
    let nt = y.len();
    if nt > LP_MAX_ROWS || n > LP_MAX_INPUTS {
        return None;
    }
    let eps: T = precision::<T>(1e-11, 100.0);
    let cols = n + 1 + nt;
    let (nm, mp) = (lo.m.len(), lo.p.len());
    let column = |j: usize, i: usize| -> T {
        if j < nm {
            map.m[(i, j)]
        } else if j < nm + mp {
            map.p[(i, j - nm)]
        } else {
            map.phi[(i, j - nm - mp)]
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
    for i in 0..nt {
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
    for &b in &basis[..nt] {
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
        for _ in 0..50 * (cols + nt) {
            // Entering: the first nonbasic variable whose move along its free direction lowers
            // the cost (Bland's rule).
            let mut entering = None;
            for j in 0..cols {
                if is_basic[j] || upper[j] <= lower[j] {
                    continue;
                }
                let mut d = cost[j];
                for i in 0..nt {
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
            for i in 0..nt {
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
            for i in 0..nt {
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
                for i in 0..nt {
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
    let mut w = lo.zeros_like();
    for j in 0..n {
        w.set(j, x[j].max(lower[j]).min(upper[j]));
    }
    Some((x[n].max(T::zero()).min(T::one()), w))
}
