//! sin and cos of f32 angles computed in double precision, for processors with double-precision
//! vector registers (a PC, ARM64): one step of Cody–Waite reduction, polynomials accurate to
//! f32 rather than f64, then rounded to f32 — the approach of glibc's `sincosf`, without its
//! table, so a batch of angles vectorises. A Cortex-M4F, with no double FPU, runs
//! the pure-f32 [`super::single`] kernel instead.

// The f64 kernel's reduction constants: π/2 = P1 + P1T, P1 of 33 bits (n · P1 exact for
// |n| < 2^20), and the rounding of 2x/π to an integer by adding and subtracting 1.5 · 2^52.
use super::double::{self, NO_REDUCTION, P1, P1T, TO_INT, TWO_OVER_PI};
use super::lanes::Lanes;
use super::single::in_quadrant;

/// Largest |x| the kernel reduces: |n| = |round(2x/π)| < 2^17 keeps the reduction's error
/// below 2^-70 in absolute terms, far inside an f32 ulp of y even next to a multiple of π/2.
pub const LIMIT: f32 = 1e5;

/// sin y = y (1 + y² S(y²)) and cos y = 1 - y²/2 + y⁴ C(y²) on [-π/4, π/4]: the f32 kernel's
/// Remez fits (`constants.py`) at full double precision, relative errors 3.8e-9 and 1.2e-10,
/// so that with the roundings of the double arithmetic each result is within 0.57 ulp of f32.
pub(super) const S1: f64 = -0.166_666_546_095_504_46;
pub(super) const S2: f64 = 0.008_332_160_761_960_819;
pub(super) const S3: f64 = -0.000_195_152_832_026_684_8;
pub(super) const C1: f64 = 0.041_666_645_682_976_26;
pub(super) const C2: f64 = -0.001_388_731_625_431_185_2;
pub(super) const C3: f64 = 2.443_315_704_820_951e-5;

/// (sin xᵢ, cos xᵢ) of `L` angles, each lane on its own (a batch with a lane beyond
/// ±[`LIMIT`] or not finite as [`sin_cos`] computes each).
#[inline(always)]
pub fn kernel_lanes<const L: usize>(angles: Lanes<f32, L>) -> (Lanes<f32, L>, Lanes<f32, L>) {
    kernel_lanes_choosing::<L, false>(angles)
}

/// [`kernel_lanes`], the quadrant's choice made in floating-point registers, before the
/// rounding to f32, with `FLOAT_CHOICE` (code compiled for AVX: the same bits, as rounding
/// commutes with negation, in fewer instructions).
#[inline(always)]
pub(super) fn kernel_lanes_choosing<const L: usize, const FLOAT_CHOICE: bool>(
    angles: Lanes<f32, L>,
) -> (Lanes<f32, L>, Lanes<f32, L>) {
    let x = Lanes(angles.0.map(f64::from));
    // One or two angles inside ±π/4 skip the reduction, which would give n = 0 and y = x: the
    // same bits sooner (a third of the kernel's latency). Not for four, which are seldom all
    // inside (a mispredicted branch costs more than the reduction saves).
    if L <= 2 && x.0.iter().fold(true, |inside, v| inside & (v.abs() < NO_REDUCTION)) {
        return polynomials(x, [0; L]);
    }
    if any_outside(x) {
        return outside(angles);
    }
    let (y, shifted) = reduce(x);
    if FLOAT_CHOICE {
        let (sin, cos) = double::in_quadrant_by_floats(sin_polynomial(y), cos_polynomial(y), shifted);
        return (Lanes(sin.0.map(|v| v as f32)), Lanes(cos.0.map(|v| v as f32)));
    }
    polynomials(y, shifted.0.map(|s| s.to_bits() as u32))
}

/// [`kernel_lanes`] of one angle (the same bits), for the functions of one angle: each path's
/// results are taken apart where it ends, so that the paths join as two floats (joined as a
/// pair of one-lane arrays they became one 64-bit integer, packed and unpacked again), and the
/// quadrant is chosen by [`QUADRANT`] in floating-point registers, not in the integer ones. diffdrive_2r's f32
/// G_p: 62 → 56 instructions per call (glibc's `sincosf` 51), car_2r's wheel speeds 78 → 69
/// (`bench/trig/instructions.sh`).
#[inline(always)]
pub(super) fn one(angle: f32) -> (f32, f32) {
    let x = Lanes([f64::from(angle)]);
    let first = |(s, c): (Lanes<f32, 1>, Lanes<f32, 1>)| (s.0[0], c.0[0]);
    if x.0[0].abs() < NO_REDUCTION {
        return first(polynomials(x, [0]));
    }
    if any_outside(x) {
        return first(outside(Lanes([angle])));
    }
    let (y, shifted) = reduce(x);
    let (sin, cos) = (sin_polynomial(y).0[0] as f32, cos_polynomial(y).0[0] as f32);
    let [a, b, c, d] = QUADRANT[(shifted.0[0].to_bits() & 3) as usize];
    (sin * a - cos * b, cos * c - sin * d)
}

/// Per quadrant n mod 4, (A, B, C, D) of sin(nπ/2 + y) = A sin y − B cos y and
/// cos(nπ/2 + y) = C cos y − D sin y, the zeros +0: products that are exact, so the same bits
/// as swapping and negating (cos y > 0.7 and sin y ≠ 0 for every reduced f32 angle).
pub(super) const QUADRANT: [[f32; 4]; 4] =
    [[1.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 1.0], [-1.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, -1.0]];

/// [`kernel_lanes_choosing`] with the results left in double, for the caller to round to f32
/// (the same bits: the quadrant's choice only swaps and negates, which commutes with
/// rounding; the lanes beyond ±[`LIMIT`] come as f32 values, which round to themselves). For
/// batches of four in functions of more than four angles, whose bodies the compiler packs
/// into four-float vector operations where the results arrive as adjacent floats in memory,
/// and on x86 packed them worse than the same body with `sincosf`'s results (tiago_diffdrive's
/// f32 b took 1.24 of its time).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn kernel_lanes_in_double<const L: usize, const FLOAT_CHOICE: bool>(
    angles: Lanes<f32, L>,
) -> (Lanes<f64, L>, Lanes<f64, L>) {
    let x = Lanes(angles.0.map(f64::from));
    if any_outside(x) {
        let (sin, cos) = outside(angles);
        return (Lanes(sin.0.map(f64::from)), Lanes(cos.0.map(f64::from)));
    }
    let (y, shifted) = reduce(x);
    double::in_quadrant::<L, FLOAT_CHOICE>(sin_polynomial(y), cos_polynomial(y), shifted)
}

/// Whether a lane is beyond ±[`LIMIT`] or not finite: one test for the batch, in the kernel's
/// vector registers rather than in every caller.
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN is not inside
fn any_outside<const L: usize>(x: Lanes<f64, L>) -> bool {
    x.0.iter().fold(false, |any, v| any | !(v.abs() <= f64::from(LIMIT)))
}

/// x = n π/2 + y, |y| ≤ π/4, by one step of Cody–Waite reduction, with `shifted` holding n in
/// its low bits.
#[inline(always)]
fn reduce<const L: usize>(x: Lanes<f64, L>) -> (Lanes<f64, L>, Lanes<f64, L>) {
    let shifted = x * TWO_OVER_PI + TO_INT;
    let n = shifted - TO_INT;
    // x - n P1 is exact (n P1 has 53 bits and lies within a factor 2 of x); the second step
    // rounds once, 2^-53 of y.
    ((x - n * P1) - n * P1T, shifted)
}

/// sin and cos of n π/2 + y, |y| ≤ π/4, `quadrant` holding n in its low bits.
#[inline(always)]
fn polynomials<const L: usize>(y: Lanes<f64, L>, quadrant: [u32; L]) -> (Lanes<f32, L>, Lanes<f32, L>) {
    let (sin, cos) = (sin_polynomial(y), cos_polynomial(y));
    in_quadrant(Lanes(sin.0.map(|v| v as f32)), Lanes(cos.0.map(|v| v as f32)), quadrant)
}

// Estrin's scheme, in pairs of terms: half the dependent steps of Horner's.

/// sin y, |y| ≤ π/4, in double precision.
#[inline(always)]
fn sin_polynomial<const L: usize>(y: Lanes<f64, L>) -> Lanes<f64, L> {
    let z = y * y;
    // A product rather than y + y³ S, so that sin(-0) = -0.
    y * ((z * S1 + Lanes::splat(1.0)) + (z * z) * (z * S3 + S2))
}

/// cos y, |y| ≤ π/4, in double precision.
#[inline(always)]
fn cos_polynomial<const L: usize>(y: Lanes<f64, L>) -> Lanes<f64, L> {
    let z = y * y;
    let z2 = z * z;
    (Lanes::splat(1.0) - z * 0.5) + z2 * ((z * C2 + C1) + z2 * C3)
}

/// A batch with a lane beyond ±[`LIMIT`] or not finite: each lane as [`sin_cos`] computes it.
#[cold]
#[inline(never)]
fn outside<const L: usize>(x: Lanes<f32, L>) -> (Lanes<f32, L>, Lanes<f32, L>) {
    let r = x.0.map(sin_cos);
    (Lanes(r.map(|(s, _)| s)), Lanes(r.map(|(_, c)| c)))
}

/// (sin x, cos x) for any x: the kernel, the f64 path rounded for |x| > [`LIMIT`], NaN for
/// ±∞ and NaN.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    if x.abs() <= LIMIT {
        one(x)
    } else {
        let [(s, c)] = super::sin_cos_f64([f64::from(x)]);
        (s as f32, c as f32)
    }
}
