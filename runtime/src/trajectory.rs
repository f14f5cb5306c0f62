//! Desired task trajectories t_d(t) with their first two derivatives.

use crate::sqrt::sqrt;
use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, OVector, RealField};

/// Desired value, velocity and acceleration at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Desired<T: RealField + Copy, NT: Dim>
where
    DefaultAllocator: Allocator<NT>,
{
    /// t_d.
    pub t: OVector<T, NT>,
    /// ṫ_d.
    pub t_dot: OVector<T, NT>,
    /// ẗ_d.
    pub t_ddot: OVector<T, NT>,
}

impl<T: RealField + Copy, const NT: usize> Copy for Desired<T, Const<NT>> {}

/// A desired task trajectory.
pub trait Trajectory<T: RealField + Copy, NT: Dim>
where
    DefaultAllocator: Allocator<NT>,
{
    /// t_d, ṫ_d and ẗ_d at `time` (s).
    fn at(&self, time: T) -> Desired<T, NT>;
}

/// A fixed point: regulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Fixed<T: RealField + Copy, NT: Dim>
where
    DefaultAllocator: Allocator<NT>,
{
    /// The point held.
    pub point: OVector<T, NT>,
}

impl<T: RealField + Copy, NT: Dim> Trajectory<T, NT> for Fixed<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    fn at(&self, _time: T) -> Desired<T, NT> {
        Desired { t: self.point.clone(), t_dot: self.point.map(|_| T::zero()), t_ddot: self.point.map(|_| T::zero()) }
    }
}

impl<T: RealField + Copy, const NT: usize> Copy for Fixed<T, Const<NT>> {}

/// Acceleration and coast times of a trapezoidal profile over `length` with the given peak
/// speed and acceleration; a triangular profile (no coast) if the peak cannot be reached.
pub fn trapezoid_phases<T: RealField + Copy>(length: T, peak_speed: T, acceleration: T) -> (T, T) {
    let accel_time = peak_speed / acceleration;
    let coast = length / peak_speed - accel_time;
    if coast >= T::zero() {
        (accel_time, coast)
    } else {
        (sqrt(length / acceleration), T::zero())
    }
}

/// A straight segment travelled with a trapezoidal speed profile: constant acceleration for
/// `accel_time`, constant speed for `coast_time`, constant deceleration for `accel_time`, then
/// rest at `end`.
#[derive(Clone, Debug, PartialEq)]
pub struct Line<T: RealField + Copy, NT: Dim>
where
    DefaultAllocator: Allocator<NT>,
{
    /// Where the line starts (t = 0).
    pub start: OVector<T, NT>,
    /// Where it ends, at rest.
    pub end: OVector<T, NT>,
    /// Duration of the acceleration (and of the deceleration) phase, s.
    pub accel_time: T,
    /// Duration of the coast phase, s.
    pub coast_time: T,
}

impl<T: RealField + Copy, NT: Dim> Line<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    /// The segment travelled at `peak_speed` with `acceleration`; the coast time follows
    /// from the length (a triangular profile if the segment is too short to reach the peak).
    pub fn from_speed(start: OVector<T, NT>, end: OVector<T, NT>, peak_speed: T, acceleration: T) -> Self {
        let (accel_time, coast_time) = trapezoid_phases(sqrt((&end - &start).norm_squared()), peak_speed, acceleration);
        Line { start, end, accel_time, coast_time }
    }

    /// Peak speed and acceleration of the profile.
    pub fn peak(&self) -> (T, T) {
        let length = sqrt((&self.end - &self.start).norm_squared());
        let v = length / (self.accel_time + self.coast_time);
        (v, v / self.accel_time)
    }

    /// Distance along the segment, speed and acceleration at `time`.
    fn profile(&self, time: T) -> (T, T, T) {
        let (v, a) = self.peak();
        let half: T = nalgebra::convert(0.5);
        let (ta, tc) = (self.accel_time, self.coast_time);
        let total = ta + tc + ta;
        let length = sqrt((&self.end - &self.start).norm_squared());
        if time <= T::zero() {
            (T::zero(), T::zero(), T::zero())
        } else if time < ta {
            (half * a * time * time, a * time, a)
        } else if time < ta + tc {
            (half * a * ta * ta + v * (time - ta), v, T::zero())
        } else if time < total {
            let r = total - time;
            (length - half * a * r * r, a * r, -a)
        } else {
            (length, T::zero(), T::zero())
        }
    }
}

impl<T: RealField + Copy, NT: Dim> Trajectory<T, NT> for Line<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    fn at(&self, time: T) -> Desired<T, NT> {
        let delta = &self.end - &self.start;
        let length = sqrt(delta.norm_squared());
        let dir = if length > T::zero() { delta / length } else { delta.map(|_| T::zero()) };
        let (s, v, a) = self.profile(time);
        Desired { t: &self.start + &dir * s, t_dot: &dir * v, t_ddot: dir * a }
    }
}

impl<T: RealField + Copy, const NT: usize> Copy for Line<T, Const<NT>> {}

/// A circle in the first two task coordinates (the others stay at `center`), at constant
/// angular rate.
#[derive(Clone, Debug, PartialEq)]
pub struct Circle<T: RealField + Copy, NT: Dim>
where
    DefaultAllocator: Allocator<NT>,
{
    /// Centre of the circle (and the value of the other coordinates).
    pub center: OVector<T, NT>,
    /// Radius.
    pub radius: T,
    /// Angular rate, rad/s.
    pub rate: T,
    /// Angle at time 0, rad.
    pub phase: T,
}

impl<T: RealField + Copy, NT: Dim> Trajectory<T, NT> for Circle<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    fn at(&self, time: T) -> Desired<T, NT> {
        let (s, c) = (self.phase + self.rate * time).sin_cos();
        let (r, w) = (self.radius, self.rate);
        let zero = self.center.map(|_| T::zero());
        let mut d = Desired { t: self.center.clone(), t_dot: zero.clone(), t_ddot: zero };
        if self.center.len() >= 2 {
            d.t[0] += r * c;
            d.t[1] += r * s;
            d.t_dot[0] = -r * w * s;
            d.t_dot[1] = r * w * c;
            d.t_ddot[0] = -r * w * w * c;
            d.t_ddot[1] = -r * w * w * s;
        }
        d
    }
}

impl<T: RealField + Copy, const NT: usize> Copy for Circle<T, Const<NT>> {}

/// A straight pose segment for a geometric pose task (t = (p, r), r a rotation vector at
/// `rotation`): the position on a line and the orientation turning about one fixed world axis,
/// R(σ) = exp(σ ψ) R_0 with ψ = log(R_1 R_0ᵀ) (slerp), both with the trapezoidal profile of
/// one [`Line`] over (Δp, ψ): ω = ψ σ̇ and ω̇ = ψ σ̈ exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseLine<T: RealField + Copy, NT: Dim>
where
    DefaultAllocator: Allocator<NT>,
{
    /// The profile: from (p_0, 0) to (p_1, ψ) in the rotation rows.
    pub line: Line<T, NT>,
    /// The first of the three rows holding the rotation vector.
    pub rotation: usize,
    /// R_0.
    pub start_rotation: nalgebra::Matrix3<T>,
}

impl<T: RealField + Copy, const NT: usize> Copy for PoseLine<T, Const<NT>> {}

impl<T: RealField + Copy, NT: Dim> PoseLine<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    /// From `start` to `end` (rotation vectors in rows `rotation`..`rotation + 3`) with the
    /// given acceleration and coast times.
    pub fn new(start: OVector<T, NT>, end: OVector<T, NT>, rotation: usize, accel_time: T, coast_time: T) -> Self {
        let k = rotation.min(start.len().saturating_sub(3));
        let at = |v: &OVector<T, NT>| nalgebra::Vector3::new(v[k], v[k + 1], v[k + 2]);
        let start_rotation = crate::so3::exp(&at(&start));
        let turn = crate::so3::error(&at(&end), &at(&start));
        let (mut from, mut to) = (start.clone(), end.clone());
        for i in 0..3 {
            from[k + i] = T::zero();
            to[k + i] = turn[i];
        }
        PoseLine { line: Line { start: from, end: to, accel_time, coast_time }, rotation: k, start_rotation }
    }

    /// [`PoseLine::new`] travelled at `peak_speed` with `acceleration` (m and rad weighted
    /// alike, over the length of (Δp, ψ)).
    pub fn from_speed(
        start: OVector<T, NT>,
        end: OVector<T, NT>,
        rotation: usize,
        peak_speed: T,
        acceleration: T,
    ) -> Self {
        let line = Self::new(start.clone(), end.clone(), rotation, T::one(), T::zero()).line;
        let (accel_time, coast_time) =
            trapezoid_phases(sqrt((&line.end - &line.start).norm_squared()), peak_speed, acceleration);
        Self::new(start, end, rotation, accel_time, coast_time)
    }
}

impl<T: RealField + Copy, NT: Dim> Trajectory<T, NT> for PoseLine<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    fn at(&self, time: T) -> Desired<T, NT> {
        let mut d = self.line.at(time);
        let k = self.rotation;
        let turned = nalgebra::Vector3::new(d.t[k], d.t[k + 1], d.t[k + 2]);
        let r = crate::so3::log(&(crate::so3::exp(&turned) * self.start_rotation));
        for i in 0..3 {
            d.t[k + i] = r[i];
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    fn paper_line() -> Line<f64, nalgebra::U2> {
        Line { start: Vector2::new(1.0, -1.0), end: Vector2::new(-2.0, 4.2), accel_time: 11.0, coast_time: 4.0 }
    }

    #[test]
    fn the_paper_profile_has_the_printed_peak_speed_and_acceleration() {
        // 6.0 m in 11 + 4 + 11 s: 0.400 m/s and 0.0364 m/s², the numbers of Sect. V-A.
        let (v, a) = paper_line().peak();
        assert!((v - 0.4002).abs() < 1e-4 && (a - 0.03638).abs() < 1e-5, "{v} {a}");
        let from_speed = Line::from_speed(paper_line().start, paper_line().end, v, a);
        assert!((from_speed.accel_time - 11.0).abs() < 1e-12 && (from_speed.coast_time - 4.0).abs() < 1e-12);
    }

    #[test]
    fn line_velocity_and_acceleration_are_derivatives_of_the_position() {
        let line = paper_line();
        let h = 1e-4;
        for k in 1..300 {
            let t = k as f64 * 0.1 + 0.0123;
            let d = line.at(t);
            let v = (line.at(t + h).t - line.at(t - h).t) / (2.0 * h);
            let a = (line.at(t + h).t_dot - line.at(t - h).t_dot) / (2.0 * h);
            assert!((v - d.t_dot).norm() < 1e-8 && (a - d.t_ddot).norm() < 1e-6, "t = {t}");
        }
        assert!((line.at(0.0).t - line.start).norm() == 0.0);
        assert!((line.at(26.0).t - line.end).norm() < 1e-12 && line.at(40.0).t_dot.norm() == 0.0);
    }

    #[test]
    fn pose_line_turns_about_one_axis_with_the_line_profile() {
        use nalgebra::{Vector3, Vector6};
        let (start, end) = (Vector6::new(0.5, 0.2, 0.8, 0.0, 0.0, 0.0), Vector6::new(1.5, -0.4, 0.3, 0.0, 3.0, 0.5));
        let line = PoseLine::from_speed(start, end, 3, 0.2, 0.1);
        let rot = |d: &Desired<f64, nalgebra::U6>| crate::so3::exp(&Vector3::new(d.t[3], d.t[4], d.t[5]));
        let total = 2.0 * line.line.accel_time + line.line.coast_time;
        let h = 1e-5;
        for k in 0..100 {
            let t = total * (k as f64 + 0.5) / 100.0;
            let d = line.at(t);
            let dr = (rot(&line.at(t + h)) - rot(&line.at(t - h))) / (2.0 * h) * rot(&d).transpose();
            let omega = Vector3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
            assert!((omega - d.t_dot.fixed_rows::<3>(3)).norm() < 1e-8, "ω at {t}");
            let a = (line.at(t + h).t_dot - line.at(t - h).t_dot) / (2.0 * h);
            assert!((a - d.t_ddot).norm() < 1e-6, "ẗ at {t}");
        }
        let e = crate::so3::exp(&Vector3::new(end[3], end[4], end[5]));
        assert!((rot(&line.at(total + 1.0)) - e).norm() < 1e-12);
        assert!((line.at(total + 1.0).t.xyz() - end.xyz()).norm() < 1e-12);
    }

    #[test]
    fn circle_derivatives_are_consistent() {
        let c = Circle { center: Vector2::new(1.0, 2.0), radius: 0.5, rate: 0.3, phase: 0.2 };
        let h = 1e-5;
        for k in 0..50 {
            let t = k as f64 * 0.7;
            let d = c.at(t);
            assert!(((d.t - c.center).norm() - 0.5).abs() < 1e-15);
            let v = (c.at(t + h).t - c.at(t - h).t) / (2.0 * h);
            let a = (c.at(t + h).t_dot - c.at(t - h).t_dot) / (2.0 * h);
            assert!((v - d.t_dot).norm() < 1e-9 && (a - d.t_ddot).norm() < 1e-9);
        }
    }
}
