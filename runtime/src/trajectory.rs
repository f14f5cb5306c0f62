//! Desired task trajectories t_d(t) with their first two derivatives.

use nalgebra::{RealField, SVector};

/// Desired value, velocity and acceleration at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired<T: RealField + Copy, const NT: usize> {
    pub t: SVector<T, NT>,
    pub t_dot: SVector<T, NT>,
    pub t_ddot: SVector<T, NT>,
}

/// A desired task trajectory.
pub trait Trajectory<T: RealField + Copy, const NT: usize> {
    fn at(&self, time: T) -> Desired<T, NT>;
}

/// A fixed point: regulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fixed<T: RealField + Copy, const NT: usize> {
    pub point: SVector<T, NT>,
}

impl<T: RealField + Copy, const NT: usize> Trajectory<T, NT> for Fixed<T, NT> {
    fn at(&self, _time: T) -> Desired<T, NT> {
        Desired { t: self.point, t_dot: SVector::zeros(), t_ddot: SVector::zeros() }
    }
}

/// A straight segment travelled with a trapezoidal speed profile: constant acceleration for
/// `accel_time`, constant speed for `coast_time`, constant deceleration for `accel_time`, then
/// rest at `end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line<T: RealField + Copy, const NT: usize> {
    pub start: SVector<T, NT>,
    pub end: SVector<T, NT>,
    pub accel_time: T,
    pub coast_time: T,
}

impl<T: RealField + Copy, const NT: usize> Line<T, NT> {
    /// The segment travelled at `peak_speed` with `acceleration`; the coast time follows
    /// from the length (a triangular profile if the segment is too short to reach the peak).
    pub fn from_speed(start: SVector<T, NT>, end: SVector<T, NT>, peak_speed: T, acceleration: T) -> Self {
        let length = (end - start).norm();
        let accel_time = peak_speed / acceleration;
        let coast = length / peak_speed - accel_time;
        if coast >= T::zero() {
            Line { start, end, accel_time, coast_time: coast }
        } else {
            Line { start, end, accel_time: (length / acceleration).sqrt(), coast_time: T::zero() }
        }
    }

    /// Peak speed and acceleration of the profile.
    pub fn peak(&self) -> (T, T) {
        let length = (self.end - self.start).norm();
        let v = length / (self.accel_time + self.coast_time);
        (v, v / self.accel_time)
    }

    /// Distance along the segment, speed and acceleration at `time`.
    fn profile(&self, time: T) -> (T, T, T) {
        let (v, a) = self.peak();
        let half: T = nalgebra::convert(0.5);
        let (ta, tc) = (self.accel_time, self.coast_time);
        let total = ta + tc + ta;
        let length = (self.end - self.start).norm();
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

impl<T: RealField + Copy, const NT: usize> Trajectory<T, NT> for Line<T, NT> {
    fn at(&self, time: T) -> Desired<T, NT> {
        let delta = self.end - self.start;
        let length = delta.norm();
        let dir = if length > T::zero() { delta / length } else { SVector::zeros() };
        let (s, v, a) = self.profile(time);
        Desired { t: self.start + dir * s, t_dot: dir * v, t_ddot: dir * a }
    }
}

/// A circle in the first two task coordinates (the others stay at `center`), at constant
/// angular rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle<T: RealField + Copy, const NT: usize> {
    pub center: SVector<T, NT>,
    pub radius: T,
    /// Angular rate, rad/s.
    pub rate: T,
    /// Angle at time 0, rad.
    pub phase: T,
}

impl<T: RealField + Copy, const NT: usize> Trajectory<T, NT> for Circle<T, NT> {
    fn at(&self, time: T) -> Desired<T, NT> {
        let (s, c) = (self.phase + self.rate * time).sin_cos();
        let (r, w) = (self.radius, self.rate);
        let mut d = Desired { t: self.center, t_dot: SVector::zeros(), t_ddot: SVector::zeros() };
        if NT >= 2 {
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
