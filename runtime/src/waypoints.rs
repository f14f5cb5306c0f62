//! A trajectory through a list of task points (poses) at given times, C² everywhere.
//!
//! Each coordinate follows one cubic spline through the points (second derivatives continuous
//! at every knot, exact first and second derivatives). With `rest`, the trajectory starts and
//! ends at rest with zero acceleration too: one free knot is added in the first and in the
//! last segment so that y' = y'' = 0 at both ends, and before the first and after the last
//! time the point is held, so ṫ_d and ẗ_d are continuous across the ends as well. Without
//! `rest` the spline is natural (y'' = 0 at the ends) and may start and end moving.
//!
//! For a geometric pose task the three rotation rows are interpolated on SO(3), in the
//! exponential chart about the first point's orientation R_ref: R(t) = exp(\[s(t)\]×) R_ref,
//! where s is the spline through s_i = log(R_i R_refᵀ); ω_d and ω̇_d follow exactly from s
//! ([`crate::so3::chart_motion`]). The chart is smooth everywhere, so a path exists for any
//! points; it is the short way between points that lie within π of R_ref.
//!
//! ```
//! use nmm_runtime::nalgebra::Vector2;
//! use nmm_runtime::{Trajectory, Waypoints};
//! let points = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.5), Vector2::new(2.0, 0.0)];
//! let w = Waypoints::new(&[0.0, 2.0, 5.0], &points, true, None).unwrap();
//! assert!((w.at(2.0).t - points[1]).norm() < 1e-12);
//! assert_eq!(w.at(0.0).t_dot.norm(), 0.0);
//! assert!(w.at(5.0).t_ddot.norm() < 1e-12);
//! ```

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, Matrix3, OVector, RealField, Vector3, U1};

use crate::trajectory::{Desired, Trajectory};

/// The most points a [`Waypoints`] trajectory holds.
pub const MAX_WAYPOINTS: usize = 30;
/// Knots: the points and the two free knots of a trajectory at rest.
const KNOTS: usize = MAX_WAYPOINTS + 2;

/// Why a list of points makes no trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WaypointError {
    /// Fewer than two points, or more than [`MAX_WAYPOINTS`].
    Count,
    /// The times and points are of different lengths.
    Lengths,
    /// A time is not finite or not later than the one before.
    Times,
    /// A point is not finite.
    Points,
}

impl core::fmt::Display for WaypointError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            WaypointError::Count => "a waypoint trajectory needs 2 to 30 points",
            WaypointError::Lengths => "as many times as points are needed",
            WaypointError::Times => "waypoint times must be finite and strictly increasing",
            WaypointError::Points => "waypoints must be finite",
        })
    }
}

/// Cubic-spline waypoints (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Waypoints<T: RealField + Copy, NT: Dim>
where
    DefaultAllocator: Allocator<NT>,
{
    knots: usize,
    times: [T; KNOTS],
    /// Values at the knots (rotation rows: chart coordinates s).
    values: [OVector<T, NT>; KNOTS],
    /// Second derivatives at the knots.
    second: [OVector<T, NT>; KNOTS],
    /// The rotation rows and R_ref, for a geometric pose.
    rotation: Option<(usize, Matrix3<T>)>,
}

fn half<T: RealField + Copy>() -> T {
    nalgebra::convert(0.5)
}

impl<T: RealField + Copy, const NT: usize> Copy for Waypoints<T, nalgebra::Const<NT>> {}

impl<T: RealField + Copy, NT: Dim> Waypoints<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    /// Through `points` at `times` (s, strictly increasing), at rest at both ends if `rest`;
    /// `rotation` names the first of three rows holding a rotation vector (geometric pose).
    pub fn new(
        times: &[T],
        points: &[OVector<T, NT>],
        rest: bool,
        rotation: Option<usize>,
    ) -> Result<Self, WaypointError> {
        if points.len() < 2 || points.len() > MAX_WAYPOINTS {
            return Err(WaypointError::Count);
        }
        if times.len() != points.len() {
            return Err(WaypointError::Lengths);
        }
        if !times.iter().all(|t| t.is_finite()) || times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(WaypointError::Times);
        }
        if !points.iter().all(|p| p.iter().all(|x| x.is_finite())) {
            return Err(WaypointError::Points);
        }
        let nt = points[0].shape_generic().0;
        let zero = || OVector::<T, NT>::zeros_generic(nt, U1);
        let rotation = rotation.filter(|&k| k + 3 <= nt.value()).map(|k| {
            let at = |v: &OVector<T, NT>| Vector3::new(v[k], v[k + 1], v[k + 2]);
            (k, crate::so3::exp(&at(&points[0])))
        });
        let chart = |p: &OVector<T, NT>| {
            let mut v = p.clone();
            if let Some((k, reference)) = &rotation {
                let k = *k;
                let r = crate::so3::exp(&Vector3::new(p[k], p[k + 1], p[k + 2]));
                let s = crate::so3::log(&(r * reference.transpose()));
                for i in 0..3 {
                    v[k + i] = s[i];
                }
            }
            v
        };
        let mut w = Waypoints {
            knots: 0,
            times: [T::zero(); KNOTS],
            values: core::array::from_fn(|_| zero()),
            second: core::array::from_fn(|_| zero()),
            rotation,
        };
        // Knots: the points, and with `rest` a free knot inside the first and the last segment.
        let n = points.len();
        let push = |w: &mut Self, t: T, v: OVector<T, NT>| {
            w.times[w.knots] = t;
            w.values[w.knots] = v;
            w.knots += 1;
        };
        for i in 0..n {
            if rest && i == n - 1 {
                let (a, b) = (times[n - 2], times[n - 1]);
                let f: T = if n == 2 { nalgebra::convert(2.0 / 3.0) } else { half() };
                push(&mut w, a + (b - a) * f, zero());
            }
            push(&mut w, times[i], chart(&points[i]));
            if rest && i == 0 {
                let (a, b) = (times[0], times[1]);
                let f: T = if n == 2 { nalgebra::convert(1.0 / 3.0) } else { half() };
                push(&mut w, a + (b - a) * f, zero());
            }
        }
        w.solve(rest);
        Ok(w)
    }

    /// The second derivatives (and with `rest` the free knots' values) from continuity of y'
    /// at the inner knots and the end conditions, by Gaussian elimination.
    fn solve(&mut self, rest: bool) {
        let m = self.knots - 1; // knots 0..=m
        let h = |i: usize| self.times[i + 1] - self.times[i];
        let six: T = nalgebra::convert(6.0);
        let three: T = nalgebra::convert(3.0);
        // Unknowns: M_1 … M_(m−1), then with `rest` y_1 and y_(m−1).
        let unknowns = if rest { m + 1 } else { m - 1 };
        let mut a = [[T::zero(); KNOTS]; KNOTS];
        let nt = self.values[0].shape_generic().0;
        let zero = || OVector::<T, NT>::zeros_generic(nt, U1);
        let mut rhs: [OVector<T, NT>; KNOTS] = core::array::from_fn(|_| zero());
        let (y1, ym) = (m - 1, m);
        for i in 1..m {
            let row = i - 1;
            let (hl, hr) = (h(i - 1), h(i));
            if i > 1 {
                a[row][i - 2] = hl / six;
            }
            a[row][i - 1] = (hl + hr) / three;
            if i + 1 < m {
                a[row][i] = hr / six;
            }
            // (y_(i+1) − y_i)/h_r − (y_i − y_(i−1))/h_l, with the free values moved left.
            let mut r = zero();
            for (k, coef) in [(i + 1, T::one() / hr), (i, -T::one() / hr - T::one() / hl), (i - 1, T::one() / hl)] {
                if rest && k == 1 {
                    a[row][y1] -= coef;
                } else if rest && k == m - 1 {
                    a[row][ym] -= coef;
                } else {
                    r += &self.values[k] * coef;
                }
            }
            rhs[row] = r;
        }
        if rest {
            // y'(t_0) = 0: −M_1 h_0/6 + (y_1 − y_0)/h_0 = 0.
            let h0 = h(0);
            a[m - 1][0] = -h0 / six;
            a[m - 1][y1] = T::one() / h0;
            rhs[m - 1] = &self.values[0] / h0;
            // y'(t_m) = 0: M_(m−1) h/6 + (y_m − y_(m−1))/h = 0.
            let hm = h(m - 1);
            a[m][m - 2] = hm / six;
            a[m][ym] = -T::one() / hm;
            rhs[m] = -&self.values[m] / hm;
        }
        // Gaussian elimination with partial pivoting.
        for col in 0..unknowns {
            let pivot =
                (col..unknowns).fold(col, |best, r| if a[r][col].abs() > a[best][col].abs() { r } else { best });
            a.swap(col, pivot);
            rhs.swap(col, pivot);
            let pivot_row = a[col];
            for r in col + 1..unknowns {
                let f = a[r][col] / pivot_row[col];
                for (x, &v) in a[r][col..unknowns].iter_mut().zip(&pivot_row[col..unknowns]) {
                    *x -= f * v;
                }
                let v = &rhs[col] * f;
                rhs[r] -= v;
            }
        }
        let mut x: [OVector<T, NT>; KNOTS] = core::array::from_fn(|_| zero());
        for r in (0..unknowns).rev() {
            let mut v = rhs[r].clone();
            for c in r + 1..unknowns {
                v -= &x[c] * a[r][c];
            }
            x[r] = v / a[r][r];
        }
        self.second[1..m].clone_from_slice(&x[..m - 1]);
        if rest {
            self.values[1] = x[y1].clone();
            self.values[m - 1] = x[ym].clone();
        }
    }

    /// Value, first and second derivative of the splines at `time`.
    fn spline(&self, time: T) -> (OVector<T, NT>, OVector<T, NT>, OVector<T, NT>) {
        let last = self.knots - 1;
        let still = |v: &OVector<T, NT>| (v.clone(), v.map(|_| T::zero()), v.map(|_| T::zero()));
        if time <= self.times[0] {
            return still(&self.values[0]);
        }
        if time >= self.times[last] {
            return still(&self.values[last]);
        }
        let i = (0..last).rfind(|&i| self.times[i] <= time).unwrap_or(0);
        let h = self.times[i + 1] - self.times[i];
        let (l, r) = (self.times[i + 1] - time, time - self.times[i]);
        let (mi, mj, yi, yj) = (&self.second[i], &self.second[i + 1], &self.values[i], &self.values[i + 1]);
        let six: T = nalgebra::convert(6.0);
        let (ci, cj) = (yi / h - mi * (h / six), yj / h - mj * (h / six));
        let value = mi * (l * l * l / (six * h)) + mj * (r * r * r / (six * h)) + &ci * l + &cj * r;
        let rate = mj * (r * r * half() / h) - mi * (l * l * half() / h) + cj - ci;
        let accel = mi * (l / h) + mj * (r / h);
        (value, rate, accel)
    }
}

impl<T: RealField + Copy, NT: Dim> Trajectory<T, NT> for Waypoints<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    fn at(&self, time: T) -> Desired<T, NT> {
        let (mut t, mut t_dot, mut t_ddot) = self.spline(time);
        if let Some((k, reference)) = &self.rotation {
            let k = *k;
            let at = |v: &OVector<T, NT>| Vector3::new(v[k], v[k + 1], v[k + 2]);
            let (r, omega, omega_dot) = crate::so3::chart_motion(reference, &at(&t), &at(&t_dot), &at(&t_ddot));
            for i in 0..3 {
                t[k + i] = r[i];
                t_dot[k + i] = omega[i];
                t_ddot[k + i] = omega_dot[i];
            }
        }
        Desired { t, t_dot, t_ddot }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector6;

    fn poses() -> ([f64; 6], [Vector6<f64>; 6]) {
        let times = [0.0, 2.0, 3.5, 6.0, 7.0, 10.0];
        let p = |x: f64, y: f64, z: f64, r: [f64; 3]| Vector6::new(x, y, z, r[0], r[1], r[2]);
        (
            times,
            [
                p(0.5, 0.0, 0.8, [0.0, 0.0, 0.0]),
                p(0.9, 0.2, 0.5, [0.0, core::f64::consts::FRAC_PI_2, 0.0]),
                p(1.1, 0.3, 0.3, [3.1, 0.0, 0.0]),
                p(1.0, -0.2, 0.6, [0.0, -2.0, 1.0]),
                p(0.7, 0.0, 0.9, [1.0, 1.0, 1.0]),
                p(0.5, 0.0, 0.8, [0.1, 0.0, 0.2]),
            ],
        )
    }

    fn rotation_of(d: &Desired<f64, nalgebra::U6>) -> Matrix3<f64> {
        crate::so3::exp(&Vector3::new(d.t[3], d.t[4], d.t[5]))
    }

    #[test]
    fn passes_through_every_pose_and_rests_at_the_ends() {
        let (times, points) = poses();
        for rest in [true, false] {
            let w = Waypoints::new(&times, &points, rest, Some(3)).unwrap();
            for (t, p) in times.iter().zip(&points) {
                let d = w.at(*t);
                assert!((d.t.xyz() - p.xyz()).norm() < 1e-12, "{t}");
                let want = crate::so3::exp(&Vector3::new(p[3], p[4], p[5]));
                assert!((rotation_of(&d) - want).norm() < 1e-12, "{t}");
            }
            if rest {
                for t in [0.0, 10.0, -1.0, 11.0] {
                    let d = w.at(t);
                    assert!(d.t_dot.norm() < 1e-12 && d.t_ddot.norm() < 1e-12, "{t}: {d:?}");
                }
            }
        }
    }

    #[test]
    fn velocity_and_acceleration_are_derivatives_of_the_pose() {
        let (times, points) = poses();
        let w = Waypoints::new(&times, &points, true, Some(3)).unwrap();
        let h = 1e-5;
        let omega = |t: f64| {
            let d =
                (rotation_of(&w.at(t + h)) - rotation_of(&w.at(t - h))) / (2.0 * h) * rotation_of(&w.at(t)).transpose();
            Vector3::new(d[(2, 1)], d[(0, 2)], d[(1, 0)])
        };
        for k in 0..200 {
            let t = k as f64 * 0.05 + 0.0123;
            let d = w.at(t);
            let v = (w.at(t + h).t.xyz() - w.at(t - h).t.xyz()) / (2.0 * h);
            assert!((v - d.t_dot.xyz()).norm() < 1e-7, "ṗ at {t}");
            let a = (w.at(t + h).t_dot - w.at(t - h).t_dot) / (2.0 * h);
            assert!((a - d.t_ddot).norm() < 1e-5 * (1.0 + a.norm()), "ẗ at {t}: {a} vs {}", d.t_ddot);
            let o = Vector3::new(d.t_dot[3], d.t_dot[4], d.t_dot[5]);
            assert!((omega(t) - o).norm() < 1e-7, "ω at {t}: {} vs {o}", omega(t));
        }
        // C² at the knots: the acceleration is continuous.
        for t in times.iter().chain(&[1.0, 9.0]) {
            let (a, b) = (w.at(t - 1e-9).t_ddot, w.at(t + 1e-9).t_ddot);
            assert!((a - b).norm() < 1e-6, "{t}: {a} vs {b}");
        }
    }

    #[test]
    fn bad_lists_are_refused() {
        let p = [Vector3::new(0.0, 0.0, 0.0); 3];
        assert_eq!(Waypoints::new(&[0.0], &p[..1], true, None).unwrap_err(), WaypointError::Count);
        assert_eq!(Waypoints::new(&[0.0, 1.0], &p, true, None).unwrap_err(), WaypointError::Lengths);
        assert_eq!(Waypoints::new(&[0.0, 1.0, 1.0], &p, true, None).unwrap_err(), WaypointError::Times);
        let bad = [Vector3::new(f64::NAN, 0.0, 0.0), p[1]];
        assert_eq!(Waypoints::new(&[0.0, 1.0], &bad, true, None).unwrap_err(), WaypointError::Points);
    }
}
