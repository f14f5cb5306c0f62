//! Orientation on SO(3): rotation vectors, the pose error of geometric tasks, and the
//! derivatives of a rotation moving in the exponential chart.
//!
//! A geometric `spatial_pose` task's value is t = (x, y, z, r_x, r_y, r_z): the end
//! effector's position and its rotation vector r = θ a (R = exp(\[r\]×), θ ∈ [0, π], the form
//! UR controllers use for poses); its velocity is (ṗ, ω) with ω the angular velocity in world
//! axes. The orientation error is the rotation vector of R_d Rᵀ, e_o = log(R_d Rᵀ), in world
//! axes: its norm is the angle between the two orientations, it is defined for every error
//! below π, and it does not depend on which of q, −q represents either rotation (the
//! quaternions are compared with the shorter arc).
//!
//! ```
//! use nmm_runtime::nalgebra::Vector3;
//! use nmm_runtime::so3::{error, exp, log};
//! let r = Vector3::new(0.3, -1.2, 2.0);
//! assert!((log(&exp(&r)) - r).norm() < 1e-14);
//! // Two rotation vectors of the same rotation (θ a and (θ − 2π) a) have no error.
//! let a = r.normalize();
//! let e = error(&r, &(a * (r.norm() - core::f64::consts::TAU)));
//! assert!(e.norm() < 1e-14);
//! ```

use nalgebra::{Matrix3, RealField, SVector, Vector3};

use crate::sqrt::sqrt;
use crate::trig::sin_cos;

/// A quaternion (w, v): a unit one, or a multiple of one where so documented.
type Quaternion<T> = (T, Vector3<T>);

fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// The unit quaternion of a rotation vector, exp(r/2).
fn quaternion<T: RealField + Copy>(r: &Vector3<T>) -> Quaternion<T> {
    let theta2 = r.norm_squared();
    let theta = sqrt(theta2);
    let [(s, co)] = sin_cos([theta * c(0.5)]);
    // sin(θ/2)/θ, by its series where the quotient loses digits.
    let k = if theta < c(1e-3) { c::<T>(0.5) - theta2 / c(48.0) + theta2 * theta2 / c(3840.0) } else { s / theta };
    (co, r * k)
}

/// The rotation vector of a unit quaternion, or of any nonzero multiple of one (it depends on
/// the direction alone), on the shorter arc (q and −q give the same).
fn rotation_vector<T: RealField + Copy>((w, v): Quaternion<T>) -> Vector3<T> {
    let (w, v) = if w < T::zero() { (-w, -v) } else { (w, v) };
    let n2 = v.norm_squared();
    let n = sqrt(n2);
    // θ/n = 2 atan2(n, w)/n; where n/w < 1e-3 by its series in (n/w)².
    let k = if n < c::<T>(1e-3) * w {
        let x = n2 / (w * w);
        c::<T>(2.0) / w * (T::one() - x / c(3.0) + x * x / c(5.0))
    } else {
        c::<T>(2.0) * half_angle(n, w) / n
    };
    v * k
}

// fdlibm's arctangent coefficients (Sun Microsystems 1993, freely distributable): atan(u) =
// u - u (z (A0 + A2 z² + …) + z² (A1 + A3 z² + …)), z = u², for |u| < 7/16.
const ATAN: [f64; 11] = [
    3.333_333_333_333_293e-1,
    -1.999_999_999_987_648_3e-1,
    1.428_571_427_250_346_6e-1,
    -1.111_111_040_546_235_6e-1,
    9.090_887_133_436_507e-2,
    -7.691_876_205_044_83e-2,
    6.661_073_137_387_531e-2,
    -5.833_570_133_790_573_5e-2,
    4.976_877_994_615_932_4e-2,
    -3.653_157_274_421_691_5e-2,
    1.628_582_011_536_578_2e-2,
];
/// atan(0.5), π/4, atan(2) and π/2 as a double and the rounded rest.
const ATAN_HALF: (f64, f64) = (4.636_476_090_008_061e-1, 2.269_877_745_296_168_7e-17);
const QUARTER_PI: (f64, f64) = (core::f64::consts::FRAC_PI_4, 3.061_616_997_868_383e-17);
const ATAN_TWO: (f64, f64) = (1.107_148_717_794_090_4, 9.404_471_373_566_38e-17);
const HALF_PI: (f64, f64) = (core::f64::consts::FRAC_PI_2, 6.123_233_995_736_766e-17);

/// atan2(n, w) for n > 0, w ≥ 0 (half the rotation angle of a unit quaternion), within an ulp
/// of glibc's (1.43 ulp of the exact value by `so3_arctangent.py`, glibc 0.51):
/// t = min/max of the two, fdlibm's reduction of t ∈ [0, 1] to |u| < 7/16 around 0, atan(1/2)
/// or π/4 (subtractions that are exact), its polynomial, and π/2 − … where n > w. libm's
/// `atan2`, with its special cases and a reduction for any ratio, took 94 instructions here.
fn half_angle<T: RealField + Copy>(n: T, w: T) -> T {
    let (one, two) = (T::one(), c::<T>(2.0));
    let steep = n > w;
    let t = if steep { w / n } else { n / w };
    // atan(t) = base + atan(u); for a steep angle π/2 − atan(t) = (π/2 − base) + atan(−u).
    let (u, base) = if t < c(0.4375) {
        (t, if steep { HALF_PI } else { (0.0, 0.0) })
    } else if t < c(0.6875) {
        ((two * t - one) / (two + t), if steep { ATAN_TWO } else { ATAN_HALF })
    } else {
        ((t - one) / (t + one), QUARTER_PI)
    };
    let u = if steep { -u } else { u };
    let z = u * u;
    let z2 = z * z;
    let a = |k: usize| c::<T>(ATAN[k]);
    let odd = z * (a(0) + z2 * (a(2) + z2 * (a(4) + z2 * (a(6) + z2 * (a(8) + z2 * a(10))))));
    let even = z2 * (a(1) + z2 * (a(3) + z2 * (a(5) + z2 * (a(7) + z2 * a(9)))));
    // base + atan(u), the base's rest added before u so that it is not lost.
    let (hi, lo): (T, T) = (c(base.0), c(base.1));
    hi - ((u * (odd + even) - lo) - u)
}

/// A positive multiple of the unit quaternion of a rotation matrix, by Shepperd's method: the
/// largest of w², x², y², z² is found from the diagonal, and 4 times that component is the
/// multiple, so that the components come without a square root or a division (what
/// [`rotation_vector`] makes of it does not depend on the multiple). For w: 4w q = (1 + tr R,
/// r21 − r12, r02 − r20, r10 − r01).
fn scaled_quaternion_of_matrix<T: RealField + Copy>(r: &Matrix3<T>) -> Quaternion<T> {
    let (r00, r11, r22) = (r[(0, 0)], r[(1, 1)], r[(2, 2)]);
    let trace = r00 + r11 + r22;
    let one = T::one();
    let (d0, d1, d2) = (r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    if trace >= r00 && trace >= r11 && trace >= r22 {
        (one + trace, Vector3::new(d0, d1, d2))
    } else if r00 >= r11 && r00 >= r22 {
        (d0, Vector3::new(one + r00 - r11 - r22, r[(0, 1)] + r[(1, 0)], r[(0, 2)] + r[(2, 0)]))
    } else if r11 >= r22 {
        (d1, Vector3::new(r[(0, 1)] + r[(1, 0)], one - r00 + r11 - r22, r[(1, 2)] + r[(2, 1)]))
    } else {
        (d2, Vector3::new(r[(0, 2)] + r[(2, 0)], r[(1, 2)] + r[(2, 1)], one - r00 - r11 + r22))
    }
}

/// exp(\[r\]×): the rotation matrix of a rotation vector.
pub fn exp<T: RealField + Copy>(r: &Vector3<T>) -> Matrix3<T> {
    let (w, v) = quaternion(r);
    let two = c::<T>(2.0);
    let (x, y, z) = (v[0], v[1], v[2]);
    Matrix3::new(
        T::one() - two * (y * y + z * z),
        two * (x * y - w * z),
        two * (x * z + w * y),
        two * (x * y + w * z),
        T::one() - two * (x * x + z * z),
        two * (y * z - w * x),
        two * (x * z - w * y),
        two * (y * z + w * x),
        T::one() - two * (x * x + y * y),
    )
}

/// log(R): the rotation vector θ a of a rotation matrix, θ ∈ [0, π]. At θ = π, where ±a
/// are the same rotation, one of them.
pub fn log<T: RealField + Copy>(r: &Matrix3<T>) -> Vector3<T> {
    rotation_vector(scaled_quaternion_of_matrix(r))
}

/// The orientation error log(R_d Rᵀ) of two rotation vectors, in world axes: the rotation
/// that takes R to R_d, on the shorter arc.
pub fn error<T: RealField + Copy>(desired: &Vector3<T>, actual: &Vector3<T>) -> Vector3<T> {
    let (wd, vd) = quaternion(desired);
    let (w, v) = quaternion(actual);
    // q_d ⊗ q̄ = (w_d w + v_d·v, w v_d − w_d v − v_d × v).
    rotation_vector((wd * w + vd.dot(&v), vd * w - v * wd - vd.cross(&v)))
}

/// The task value of a geometric pose: position `p` and the rotation vector of `r` (rows).
/// What a generated geometric model's `f` returns.
#[inline]
pub fn pose<T: RealField + Copy>(p: [T; 3], r: [[T; 3]; 3]) -> SVector<T, 6> {
    let m = Matrix3::from_fn(|i, j| r[i][j]);
    let v = log(&m);
    SVector::from([p[0], p[1], p[2], v[0], v[1], v[2]])
}

/// The task error e = t_d ⊖ t: the difference of every coordinate, except that the three
/// rows from `rotation` on (a geometric pose's rotation vector) are [`error`] of theirs.
#[inline]
pub fn task_error<T: RealField + Copy, NT: nalgebra::Dim>(
    desired: &nalgebra::OVector<T, NT>,
    t: &nalgebra::OVector<T, NT>,
    rotation: Option<usize>,
) -> nalgebra::OVector<T, NT>
where
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<NT>,
{
    let mut e = desired - t;
    if let Some(k) = rotation {
        if k + 3 <= e.len() {
            let at = |v: &nalgebra::OVector<T, NT>| Vector3::new(v[k], v[k + 1], v[k + 2]);
            let o = error(&at(desired), &at(t));
            e[k] = o[0];
            e[k + 1] = o[1];
            e[k + 2] = o[2];
        }
    }
    e
}

/// An angle difference the short way: x − 2π round(x / 2π), in [−π, π] (NaN stays NaN).
/// Exact for |x| ≤ π, where it returns x.
#[inline]
pub fn wrap_angle<T: RealField + Copy>(x: T) -> T {
    let pi = T::pi();
    if x.abs() <= pi {
        return x;
    }
    let tau = pi + pi;
    x - tau * (x / tau).round()
}

/// The world-frame rotation exp(\[s\]×) R_ref moving with s(t): its rotation vector, ω and ω̇
/// from s, ṡ and s̈. ω = J_l(s) ṡ with the left Jacobian J_l(s) = I + a(θ) \[s\]× + b(θ) \[s\]×²,
/// a = (1 − cos θ)/θ², b = (θ − sin θ)/θ³, and ω̇ = J_l s̈ + J̇_l ṡ.
pub fn chart_motion<T: RealField + Copy>(
    reference: &Matrix3<T>,
    s: &Vector3<T>,
    s_dot: &Vector3<T>,
    s_ddot: &Vector3<T>,
) -> (Vector3<T>, Vector3<T>, Vector3<T>) {
    let theta2 = s.norm_squared();
    let (a, b, a1, b1) = chart_coefficients(theta2);
    let cross = s.cross(s_dot);
    let omega = s_dot + cross * a + s.cross(&cross) * b;
    let j_l = |v: &Vector3<T>| {
        let sv = s.cross(v);
        v + sv * a + s.cross(&sv) * b
    };
    // ȧ = a'(θ) θ̇ = (a'(θ)/θ) sᵀṡ, and alike for b; J̇_l ṡ = ȧ s×ṡ + ḃ s×(s×ṡ) + b ṡ×(s×ṡ).
    let rate = s.dot(s_dot);
    let omega_dot = j_l(s_ddot) + cross * (a1 * rate) + s.cross(&cross) * (b1 * rate) + s_dot.cross(&cross) * b;
    (log(&(exp(s) * reference)), omega, omega_dot)
}

/// a(θ), b(θ) of the left Jacobian and a'(θ)/θ, b'(θ)/θ, from θ²: by their series below θ =
/// 0.5, where the closed forms cancel digits.
fn chart_coefficients<T: RealField + Copy>(theta2: T) -> (T, T, T, T) {
    if theta2 < c(0.25) {
        // a = Σ (−1)^k θ^2k/(2k+2)!, b = Σ (−1)^k θ^2k/(2k+3)!, and term by term a'/θ, b'/θ.
        let (mut a, mut b, mut a1, mut b1) = (T::zero(), T::zero(), T::zero(), T::zero());
        let mut power = T::one(); // θ^2k
        let mut previous = T::zero(); // θ^(2k−2)
        let mut fa = 2.0_f64; // (2k+2)!
        let mut fb = 6.0_f64; // (2k+3)!
        for k in 0..9 {
            let sign: T = if k % 2 == 0 { T::one() } else { -T::one() };
            a += sign * power / c(fa);
            b += sign * power / c(fb);
            if k > 0 {
                let kk: T = c(2.0 * k as f64);
                a1 += sign * kk * previous / c(fa);
                b1 += sign * kk * previous / c(fb);
            }
            previous = power;
            power *= theta2;
            let n = 2.0 * k as f64;
            fa *= (n + 3.0) * (n + 4.0);
            fb *= (n + 4.0) * (n + 5.0);
        }
        (a, b, a1, b1)
    } else {
        let theta = sqrt(theta2);
        let [(s, co)] = sin_cos([theta]);
        let a = (T::one() - co) / theta2;
        let b = (theta - s) / (theta2 * theta);
        // a' = (θ sin θ − 2(1 − cos θ))/θ³, b' = (1 − cos θ)/θ³ − 3(θ − sin θ)/θ⁴.
        let a1 = (theta * s - c::<T>(2.0) * (T::one() - co)) / (theta2 * theta2);
        let b1 = ((T::one() - co) * theta - c::<T>(3.0) * (theta - s)) / (theta2 * theta2 * theta);
        (a, b, a1, b1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_arctangent_constants_are_fdlibms() {
        let bits = [
            0x3FD5_5555_5555_550D,
            0xBFC9_9999_9998_EBC4,
            0x3FC2_4924_9200_83FF,
            0xBFBC_71C6_FE23_1671,
            0x3FB7_45CD_C54C_206E,
            0xBFB3_B0F2_AF74_9A6D,
            0x3FB1_0D66_A0D0_3D51,
            0xBFAD_DE2D_52DE_FD9A,
            0x3FA9_7B4B_2476_0DEB,
            0xBFA2_B444_2C6A_6C2F,
            0x3F90_AD3A_E322_DA11,
        ];
        assert_eq!(ATAN.map(f64::to_bits), bits);
        assert_eq!(QUARTER_PI.0.to_bits(), 0x3FE9_21FB_5444_2D18);
        assert_eq!(QUARTER_PI.1.to_bits(), 0x3C81_A626_3314_5C07);
        assert_eq!(HALF_PI.0.to_bits(), 0x3FF9_21FB_5444_2D18);
        assert_eq!(HALF_PI.1.to_bits(), 0x3C91_A626_3314_5C07);
        assert_eq!((ATAN_HALF.0.to_bits(), ATAN_HALF.1.to_bits()), (0x3FDD_AC67_0561_BB4F, 0x3C7A_2B7F_222F_65E2));
        // atan(2) = π/2 − atan(1/2), to 300 bits by mpmath.
        assert_eq!((ATAN_TWO.0.to_bits(), ATAN_TWO.1.to_bits()), (0x3FF1_B6E1_92EB_BE44, 0x3C9B_1B46_6A88_828E));
    }

    #[test]
    fn the_half_angle_is_within_an_ulp_of_atan2() {
        let mut state = 0x853c_49e6_748f_ea9bu64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).abs();
        let mut worst = 0;
        for k in 0..400_000 {
            // Unit quaternions' (|v|, w), and pairs off the circle; next to 0, π/8, π/4, 3π/8, π/2.
            let phi = match k % 3 {
                0 => next() * core::f64::consts::FRAC_PI_2,
                1 => (k % 15) as f64 * core::f64::consts::FRAC_PI_8 / 3.75 + (next() - 0.5) * 1e-6,
                _ => core::f64::consts::FRAC_PI_2 * (1.0 - next() * 1e-3),
            }
            .clamp(1e-6, core::f64::consts::FRAC_PI_2);
            let scale = if k % 2 == 0 { 1.0 } else { 0.5 + next() };
            let (n, w) = (phi.sin() * scale, phi.cos().max(0.0) * scale);
            let d = ulps(half_angle(n, w), n.atan2(w));
            worst = worst.max(d);
        }
        assert!(worst <= 1, "{worst} ulp");
        assert_eq!(half_angle(1.0, 0.0), core::f64::consts::FRAC_PI_2);
        assert_eq!(half_angle(1.0, 1.0), core::f64::consts::FRAC_PI_4);
    }

    fn vectors() -> impl Iterator<Item = Vector3<f64>> {
        let mut state = 7u64;
        let mut next = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        (0..400).map(move |i| {
            let v = Vector3::new(next(), next(), next());
            // Angles from 1e-9 to just below π, and exactly π.
            let angle = match i % 4 {
                0 => 1e-9 * (i as f64 + 1.0),
                1 => core::f64::consts::PI,
                2 => core::f64::consts::PI - 1e-7,
                _ => 3.1 * next().abs(),
            };
            v.normalize() * angle
        })
    }

    #[test]
    fn exp_is_orthonormal_and_log_inverts_it() {
        for r in vectors() {
            let m = exp(&r);
            assert!((m * m.transpose() - Matrix3::identity()).norm() < 1e-14, "{r}");
            assert!((m.determinant() - 1.0).abs() < 1e-14);
            let back = exp(&log(&m));
            assert!((back - m).norm() < 1e-14, "{r}: {back} vs {m}");
            if r.norm() < 3.0 {
                assert!((log(&m) - r).norm() < 1e-13 * r.norm().max(1e-3), "{r} vs {}", log(&m));
            }
        }
    }

    #[test]
    fn the_error_is_the_rotation_between_the_two() {
        let mut previous = Vector3::new(0.1, 0.2, 0.3);
        for r in vectors() {
            let e = error(&r, &previous);
            let want = exp(&r) * exp(&previous).transpose();
            assert!((exp(&e) - want).norm() < 1e-13, "{r}, {previous}");
            assert!(e.norm() <= core::f64::consts::PI + 1e-12);
            previous = r;
        }
    }

    #[test]
    fn chart_motion_has_the_angular_velocity_and_acceleration_of_the_rotation() {
        let reference = exp(&Vector3::new(0.4, -0.3, 1.1));
        // s(t) = s0 + s1 t + s2 t²: angles from 0.01 to 2.9 rad.
        for (k, s0) in vectors().filter(|v| v.norm() < 3.0).take(60).enumerate() {
            let s1 = Vector3::new(0.3, -0.7, 0.2 * k as f64 / 10.0);
            let s2 = Vector3::new(-0.5, 0.1, 0.4);
            let at = |t: f64| exp(&(s0 + s1 * t + s2 * t * t)) * reference;
            let omega_of = |t: f64, h: f64| {
                let d = (at(t + h) - at(t - h)) / (2.0 * h) * at(t).transpose();
                Vector3::new(d[(2, 1)], d[(0, 2)], d[(1, 0)])
            };
            let h = 1e-5;
            let (_, omega, omega_dot) = chart_motion(&reference, &s0, &s1, &(s2 * 2.0));
            assert!((omega - omega_of(0.0, h)).norm() < 1e-8, "{s0}: {omega} vs {}", omega_of(0.0, h));
            let fd = (omega_of(h, 1e-6) - omega_of(-h, 1e-6)) / (2.0 * h);
            assert!((omega_dot - fd).norm() < 1e-5 * (1.0 + fd.norm()), "{s0}: {omega_dot} vs {fd}");
        }
    }
}
