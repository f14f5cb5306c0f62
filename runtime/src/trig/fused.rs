//! The [`widened`](super::widened) f32 kernel with fused multiply–adds, for x86-64 processors
//! with AVX and FMA ([`crate::isa::fma`]): its batch of four angles, and one angle out of line
//! (which the unfused kernel computes inline), with the same f32 bits as without them.
//!
//! A kernel's results are chains of dependent operations that the calling function waits for;
//! fused, each of the two polynomials takes three dependent steps after y² instead of five,
//! the reduction two after n instead of three, and `roundpd` gives n = round(2x/π) one addition
//! sooner (the same n). The doubles, fused and unfused, differ in about one lane in 800, by at
//! most 2 of their ulps (16 million sampled), and never across a boundary between two f32
//! values: the test `every_f32_angle_gets_the_same_bits_fused_and_unfused` (ignored, under a
//! minute in release) compares the kernels' f32 results for every float to ±1e5, the kernel's
//! whole range (the lanes are independent, and a batch with a lane beyond goes to the unfused
//! kernel). A change of the kernel or its coefficients must pass it again.

use core::arch::x86_64::{
    __m256d, _mm256_add_pd, _mm256_andnot_pd, _mm256_castsi256_pd, _mm256_cmp_pd, _mm256_cvtps_pd, _mm256_fmadd_pd,
    _mm256_fnmadd_pd, _mm256_mul_pd, _mm256_round_pd, _mm256_set1_epi64x, _mm256_set1_pd, _mm256_testc_pd,
    _mm_cvtsd_f64, _mm_fmadd_sd, _mm_round_sd, _mm_set_sd, _mm_setr_ps, _CMP_LE_OQ, _CMP_LT_OQ, _MM_FROUND_NO_EXC,
    _MM_FROUND_TO_NEAREST_INT,
};

use super::double::{in_quadrant_by_floats, NO_REDUCTION, P1, P1T, TO_INT, TWO_OVER_PI};
use super::lanes::Lanes;
use super::widened::{C1, C2, C3, LIMIT, QUADRANT, S1, S2, S3};

/// The kernel's body, expanded in both entries below: as a function of its own (which cannot
/// be `inline(always)` with its target features) it was called from them, its results passed
/// through memory.
macro_rules! kernel {
    ($a:expr, $b:expr, $c:expr, $d:expr, $skip_small:expr) => {{
        let (a, b, c, d) = ($a, $b, $c, $d);
        let splat = _mm256_set1_pd;
        let x = _mm256_cvtps_pd(_mm_setr_ps(a, b, c, d));
        // Every lane inside ±LIMIT (false for NaN), else the unfused kernel, which sends such
        // lanes to the platform's routine.
        let magnitude = _mm256_andnot_pd(splat(-0.0), x);
        if !all(_mm256_cmp_pd::<_CMP_LE_OQ>(magnitude, splat(f64::from(LIMIT)))) {
            unfused(a, b, c, d)
        } else {
            // With `skip_small`, all four inside ±0.78 (round(2x/π) = 0): y = x, n = 0, the
            // same bits without the reduction's latency. In a control loop, whose angles move
            // little from one call to the next, the branch goes the same way call after call.
            let small = $skip_small && all(_mm256_cmp_pd::<_CMP_LT_OQ>(magnitude, splat(NO_REDUCTION)));
            let (y, shifted) = if small {
                (x, splat(TO_INT))
            } else {
                // 2x/π, as a product would round it; + 0 so that x = -0 gives n = +0, as the
                // unfused kernel's n = (2x/π + 1.5 · 2^52) - 1.5 · 2^52 (with n = -0, x - n P1
                // would be +0).
                let p = _mm256_fmadd_pd(x, splat(TWO_OVER_PI), splat(0.0));
                // n in the low bits of 1.5 · 2^52 + n, for the quadrant (off the critical path);
                // n itself rounded directly, the same integer (ties to even either way, |2x/π| <
                // 2^51).
                let shifted = _mm256_add_pd(p, splat(TO_INT));
                let n = _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(p);
                // x - n P1 is exact, fused or not; n P1T and the difference round once here,
                // twice in the unfused kernel (y a bit apart at most, which no f32 result shows).
                let high = _mm256_fnmadd_pd(n, splat(P1), x);
                let y = _mm256_fnmadd_pd(n, splat(P1T), high);
                (y, shifted)
            };
            let z = _mm256_mul_pd(y, y);
            let z2 = _mm256_mul_pd(z, z);
            let sin = _mm256_mul_pd(
                y,
                _mm256_fmadd_pd(
                    z2,
                    _mm256_fmadd_pd(z, splat(S3), splat(S2)),
                    _mm256_fmadd_pd(z, splat(S1), splat(1.0)),
                ),
            );
            let cos = _mm256_fmadd_pd(
                z2,
                _mm256_fmadd_pd(z2, splat(C3), _mm256_fmadd_pd(z, splat(C2), splat(C1))),
                _mm256_fnmadd_pd(z, splat(0.5), splat(1.0)),
            );
            let (s, k) = in_quadrant_by_floats(Lanes(lanes(sin)), Lanes(lanes(cos)), Lanes(lanes(shifted)));
            [s.0[0], s.0[1], s.0[2], s.0[3], k.0[0], k.0[1], k.0[2], k.0[3]]
        }
    }};
}

/// (sin a, …, sin d, cos a, …, cos d) before their rounding to f32: doubles that round to the
/// f32 values of [`super::widened_quad_in_double`]'s. For the batches of four in functions of
/// more angles, which seldom have all four small: it always reduces (with the test for small
/// angles, justin_7dof's bounded_gradient_terms took 1.13 of `sincosf`'s time instead of 1.08).
///
/// # Safety
/// The processor must have AVX and FMA, as [`crate::isa::fma`] detects.
#[target_feature(enable = "avx,fma")]
#[inline(never)]
#[allow(unsafe_code)]
pub(super) unsafe fn quad_in_double(a: f32, b: f32, c: f32, d: f32) -> [f64; 8] {
    kernel!(a, b, c, d, false)
}

/// [`quad_in_double`] rounded to f32: (sin a, …, sin d, cos a, …, cos d), the bits of
/// [`super::widened_quad`], for functions of three or four angles, skipping the reduction
/// where all four are small.
///
/// # Safety
/// As for [`quad_in_double`].
#[target_feature(enable = "avx,fma")]
#[inline(never)]
#[allow(unsafe_code)]
pub(super) unsafe fn quad(a: f32, b: f32, c: f32, d: f32) -> [f32; 8] {
    let r: [f64; 8] = kernel!(a, b, c, d, true);
    r.map(|v| v as f32)
}

/// Whether every lane of a comparison's result is true: one `vtestpd` of the sign bits (a
/// test of `movemask` against 0b1111 compiled to six instructions).
///
/// # Safety
/// As for [`quad_in_double`].
#[target_feature(enable = "avx")]
#[inline]
#[allow(unsafe_code)]
unsafe fn all(comparison: __m256d) -> bool {
    _mm256_testc_pd(comparison, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) != 0
}

/// The four lanes of a register.
///
/// # Safety
/// As for [`quad_in_double`] (a function with the features that takes a 256-bit register).
#[target_feature(enable = "avx")]
#[inline]
#[allow(unsafe_code)]
unsafe fn lanes(v: __m256d) -> [f64; 4] {
    // __m256d is four f64 in lane order, and every bit pattern is a valid f64.
    core::mem::transmute::<__m256d, [f64; 4]>(v)
}

/// The unfused kernel in AVX registers, for a batch the fused one sends on.
///
/// # Safety
/// As for [`quad_in_double`].
#[cold]
#[inline(never)]
#[target_feature(enable = "avx")]
#[allow(unsafe_code)]
unsafe fn unfused(a: f32, b: f32, c: f32, d: f32) -> [f64; 8] {
    super::widened_quad_in_double_choosing::<true>(a, b, c, d)
}

/// (sin a, cos a) with fused multiply–adds, out of line: the bits of [`super::widened::one`]
/// (the quadrant chosen the same way, by products with a row of ±1 and +0).
///
/// # Safety
/// As for [`quad_in_double`].
#[target_feature(enable = "avx,fma")]
#[inline(never)]
#[allow(unsafe_code)]
pub(super) unsafe fn one(a: f32) -> (f32, f32) {
    let x = f64::from(a);
    if x.abs() < NO_REDUCTION {
        return (sin_polynomial(x) as f32, cos_polynomial(x) as f32);
    }
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN is not inside
    if !(x.abs() <= f64::from(LIMIT)) {
        return super::widened::one(a);
    }
    let p = fma(x, TWO_OVER_PI, 0.0);
    let shifted = p + TO_INT;
    let n =
        _mm_cvtsd_f64(_mm_round_sd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(_mm_set_sd(p), _mm_set_sd(p)));
    let y = fma(-n, P1T, fma(-n, P1, x));
    let (sin, cos) = (sin_polynomial(y) as f32, cos_polynomial(y) as f32);
    let [a, b, c, d] = QUADRANT[(shifted.to_bits() & 3) as usize];
    (sin * a - cos * b, cos * c - sin * d)
}

/// a b + c, rounded once.
#[target_feature(enable = "avx,fma")]
#[inline]
#[allow(unsafe_code)]
unsafe fn fma(a: f64, b: f64, c: f64) -> f64 {
    _mm_cvtsd_f64(_mm_fmadd_sd(_mm_set_sd(a), _mm_set_sd(b), _mm_set_sd(c)))
}

/// sin y, |y| ≤ π/4, fused.
#[target_feature(enable = "avx,fma")]
#[inline]
#[allow(unsafe_code)]
unsafe fn sin_polynomial(y: f64) -> f64 {
    let z = y * y;
    y * fma(z * z, fma(z, S3, S2), fma(z, S1, 1.0))
}

/// cos y, |y| ≤ π/4, fused.
#[target_feature(enable = "avx,fma")]
#[inline]
#[allow(unsafe_code)]
unsafe fn cos_polynomial(y: f64) -> f64 {
    let z = y * y;
    let z2 = z * z;
    fma(z2, fma(z2, C3, fma(z, C2, C1)), fma(-z, 0.5, 1.0))
}
