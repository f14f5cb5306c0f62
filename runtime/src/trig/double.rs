//! sin and cos in f64: Cody–Waite reduction by π/2 in three exact pieces, then minimax
//! polynomials on [-π/4, π/4] that take the reduced argument's tail into account.
//!
//! Straight-line code for |x| ≤ [`LIMIT`] (no table, no branch but one test for the batch), so
//! a batch of angles vectorises; outside it the platform routine answers.

use super::lanes::{two_diff, Lanes};

/// Largest |x| the kernel reduces: |n| = |round(2x/π)| < 2^20 keeps n · P1 exact.
pub const LIMIT: f64 = 1.6e6;

/// Below this |x|, round(2x/π) = 0 and the reduction leaves x as it is.
pub(super) const NO_REDUCTION: f64 = 0.78;
/// Whether one or two small angles skip the reduction: on out-of-order processors.
const SKIP_SMALL: bool = cfg!(any(target_arch = "x86_64", target_arch = "x86", target_arch = "aarch64"));

/// Adding and subtracting 1.5 · 2^52 rounds a double below 2^51 to the nearest integer.
pub(super) const TO_INT: f64 = 6_755_399_441_055_744.0;
pub(super) const TWO_OVER_PI: f64 = core::f64::consts::FRAC_2_PI;
/// π/2 = P1 + P2 + P3 + P3T: three pieces of 33 significant bits (so n · Pk is exact for
/// |n| < 2^20) and the rounded rest. `runtime/src/trig/constants.py` derives them.
pub(super) const P1: f64 = 1.570_796_326_734_125_6;
const P2: f64 = 6.077_100_506_303_966e-11;
const P3: f64 = 2.022_266_248_711_166_5e-21;
const P3T: f64 = 8.478_427_660_368_9e-32;
/// π/2 - P1 rounded: the one-step reduction's second piece.
pub(super) const P1T: f64 = 6.077_100_506_506_192e-11;
/// The one-step reduction's error is below |n| · 2^-85; where |y| ≥ |n| · 2^-25 that is under
/// 2^-60 of y, far inside half an ulp, and elsewhere the three-piece reduction is used.
const ONE_STEP_MARGIN: f64 = 2.980_232_238_769_531_2e-8;

// fdlibm's minimax coefficients (Sun Microsystems 1993, freely distributable): sin on
// [-π/4, π/4] to 2^-58 relative, cos to 2^-58 absolute.
const S1: f64 = -1.666_666_666_666_663_2e-1;
const S2: f64 = 8.333_333_333_322_49e-3;
const S3: f64 = -1.984_126_982_985_795e-4;
const S4: f64 = 2.755_731_370_707_006_8e-6;
const S5: f64 = -2.505_076_025_340_686_3e-8;
const S6: f64 = 1.589_690_995_211_55e-10;
const C1: f64 = 4.166_666_666_666_66e-2;
const C2: f64 = -1.388_888_888_887_411e-3;
const C3: f64 = 2.480_158_728_947_673e-5;
const C4: f64 = -2.755_731_435_139_066_3e-7;
const C5: f64 = 2.087_572_321_298_175e-9;
const C6: f64 = -1.135_964_755_778_819_5e-11;

/// (sin x, cos x): within an ulp of the correctly rounded values for |x| ≤ [`LIMIT`], the
/// platform routine's beyond.
#[inline(always)]
pub fn kernel(x: f64) -> (f64, f64) {
    let (s, c) = kernel_lanes(Lanes([x]));
    (s.0[0], c.0[0])
}

/// [`kernel`] of `L` angles side by side. Each lane's result depends on its own angle alone,
/// not on the others in the batch, so that any grouping of a function's angles (four lanes on
/// a PC, two on a chip, one in the interpreter) gives the same bits.
#[inline(always)]
pub fn kernel_lanes<const L: usize>(x: Lanes<f64, L>) -> (Lanes<f64, L>, Lanes<f64, L>) {
    kernel_lanes_choosing::<L, false>(x)
}

/// [`kernel_lanes`], the quadrant's choice made in floating-point registers with
/// `FLOAT_CHOICE` (code compiled for AVX: the same bits, fewer instructions).
#[inline(always)]
pub(super) fn kernel_lanes_choosing<const L: usize, const FLOAT_CHOICE: bool>(
    x: Lanes<f64, L>,
) -> (Lanes<f64, L>, Lanes<f64, L>) {
    // One or two angles inside ±π/4 skip the reduction, which would give n = 0, y = x and no
    // tail: the same bits sooner. Not for four, which are seldom all inside (a mispredicted
    // branch costs more than the reduction saves), nor on a Cortex-M7, where it saved no
    // instructions per step and cost 1.4 KB of code.
    if SKIP_SMALL && L <= 2 && x.0.iter().fold(true, |inside, v| inside & (v.abs() < NO_REDUCTION)) {
        return polynomials::<L, FLOAT_CHOICE>(x, Lanes::splat(0.0), Lanes::splat(TO_INT));
    }
    let (y, tail, shifted, close) = one_step(x);
    // One test for the batch (no early exit, which would split the lanes' code apart), in the
    // kernel's vector registers rather than angle by angle in every caller.
    if close.iter().fold(false, |any, &c| any | c) {
        // black_box keeps the copy of x that the cold call takes in the cold path: without it
        // the compiler stored x at the kernel's entry (7 instructions per call).
        return mixed(core::hint::black_box(x));
    }
    polynomials::<L, FLOAT_CHOICE>(y, tail, shifted)
}

/// x = n π/2 + (y + tail), |y| ≤ π/4 (a little more where rounding of 2x/π ties), by one
/// step of the reduction, with `shifted` (n in its low bits) and, per lane, whether the step
/// is too close to a multiple of π/2 to be exact enough or x is beyond ±[`LIMIT`] or NaN.
#[inline(always)]
// `!(a >= b)` rather than `a < b`: true for NaN too.
#[allow(clippy::type_complexity, clippy::neg_cmp_op_on_partial_ord)]
fn one_step<const L: usize>(x: Lanes<f64, L>) -> (Lanes<f64, L>, Lanes<f64, L>, Lanes<f64, L>, [bool; L]) {
    // The shifted value's low bits hold n in two's complement, so n mod 4 needs no conversion.
    let shifted = x * TWO_OVER_PI + TO_INT;
    let n = shifted - TO_INT;
    let high = x - n * P1; // exact: n · P1 has 53 bits and lies within a factor 2 of x
    let w = n * P1T;
    let y = high - w;
    let tail = (high - y) - w;
    // Near a multiple of π/2 the one step cancels too many bits. The range is tested in the
    // same comparison, so that one test finds every lane that is not the kernel's.
    let close = core::array::from_fn(|i| {
        let (margin, inside) = (y.0[i].abs() - n.0[i].abs() * ONE_STEP_MARGIN, LIMIT - x.0[i].abs());
        // The smaller of the two, or `inside` where either is NaN (one instruction, minpd):
        // NaN for x = NaN, -∞ for x = ±∞, so that such lanes fail the test too.
        let least = if margin < inside { margin } else { inside };
        !(least >= 0.0)
    });
    (y, tail, shifted, close)
}

/// A batch with a lane next to a multiple of π/2 or outside ±[`LIMIT`]: the first by the
/// three-piece reduction, the second by the platform routine, the others by the one step, as
/// each would be alone. The whole kernel again rather than a join before the polynomials,
/// which would take the lanes out of their vector registers.
#[cold]
#[inline(never)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN is not inside
fn mixed<const L: usize>(x: Lanes<f64, L>) -> (Lanes<f64, L>, Lanes<f64, L>) {
    let (y, tail, shifted, close) = one_step(x);
    let (mut s, mut c) = polynomials::<L, false>(y, tail, shifted);
    let (s3, c3) = three_pieces(x);
    for (i, &lane_close) in close.iter().enumerate() {
        if !(x.0[i].abs() <= LIMIT) {
            (s.0[i], c.0[i]) = nalgebra::ComplexField::sin_cos(x.0[i]);
        } else if lane_close {
            (s.0[i], c.0[i]) = (s3.0[i], c3.0[i]);
        }
    }
    (s, c)
}

/// The kernel from x - n π/2 = high - n (P2 + P3 + P3T), π/2 to 152 bits.
#[inline(always)]
fn three_pieces<const L: usize>(x: Lanes<f64, L>) -> (Lanes<f64, L>, Lanes<f64, L>) {
    let shifted = x * TWO_OVER_PI + TO_INT;
    let n = shifted - TO_INT;
    let high = x - n * P1;
    let (r, e1) = two_diff(high, n * P2);
    let (r, e2) = two_diff(r, n * P3);
    // Written as a negated difference so that x = -0 keeps its sign through y = r + rest.
    let rest = -(n * P3T - (e1 + e2));
    let y = r + rest;
    polynomials::<L, false>(y, (r - y) + rest, shifted)
}

/// sin and cos of n π/2 + y + tail, |y| ≤ π/4 and |tail| ≤ ulp(y); `shifted` holds n in
/// its low bits.
#[inline(always)]
fn polynomials<const L: usize, const FLOAT_CHOICE: bool>(
    y: Lanes<f64, L>,
    tail: Lanes<f64, L>,
    shifted: Lanes<f64, L>,
) -> (Lanes<f64, L>, Lanes<f64, L>) {
    // Estrin's scheme and the terms without the polynomials summed first, so that the chain
    // from y to the result is short: control loops integrate through these calls (RK4 feeds
    // each stage's sines to the next), where latency counts, not throughput.
    let z = y * y;
    let w = z * z;
    // sin(y + tail) = y + y³ S(y²) + tail cos y, with cos y ≈ 1 - y²/2 inside the correction:
    // y - (((y² tail/2 - tail) - y³ S1) - y⁵ (S2 + … + S6 y⁸)).
    let v = z * y;
    let rs = (z * S3 + S2) + w * ((z * S5 + S4) + w * S6);
    let early = (z * (tail * 0.5) - tail) - v * S1;
    let sin = y - (early - (z * v) * rs);
    // cos(y + tail) = 1 - y²/2 + y⁴ C(y²) - y tail, with 1 - y²/2 split to keep its rounding.
    let rc = ((z * C2 + C1) + w * (z * C4 + C3)) + (w * w) * (z * C6 + C5);
    let half = z * 0.5;
    let one = Lanes::splat(1.0);
    let one_minus = one - half;
    let cos = one_minus + ((((one - one_minus) - half) - y * tail) + w * rc);

    in_quadrant::<L, FLOAT_CHOICE>(sin, cos, shifted)
}

/// sin and cos of n π/2 + y from sin y and cos y, `shifted` holding n in its low bits: with
/// `FLOAT_CHOICE` by [`in_quadrant_by_floats`], else in integer operations on the bits.
#[inline(always)]
pub(super) fn in_quadrant<const L: usize, const FLOAT_CHOICE: bool>(
    sin: Lanes<f64, L>,
    cos: Lanes<f64, L>,
    shifted: Lanes<f64, L>,
) -> (Lanes<f64, L>, Lanes<f64, L>) {
    if FLOAT_CHOICE {
        return in_quadrant_by_floats(sin, cos, shifted);
    }
    // Quadrant n mod 4: swap for odd n, negate both from the second half-turn on.
    let (mut s, mut c) = (sin.0, cos.0);
    for i in 0..L {
        let quadrant = shifted.0[i].to_bits();
        let odd = 0u64.wrapping_sub(quadrant & 1);
        let (sb, cb) = (s[i].to_bits(), c[i].to_bits());
        let flip = ((quadrant >> 1) & 1) << 63;
        s[i] = f64::from_bits(((sb & !odd) | (cb & odd)) ^ flip);
        c[i] = f64::from_bits(((cb & !odd) | ((sb ^ (1 << 63)) & odd)) ^ flip);
    }
    (Lanes(s), Lanes(c))
}

/// sin and cos of n π/2 + y from sin y and cos y, `shifted` holding n in its low bits, with
/// each bit of n tested as a double: `shifted`'s exponent with that one mantissa bit, 2^52 or
/// not. So tests and choices stay in floating-point registers, which is the shorter way in
/// AVX, with no 256-bit integer operations (14 instructions per four lanes, in integers 27);
/// in SSE2's registers the integer operations are the shorter (by 9 per four lanes, 16 per
/// pair).
#[inline(always)]
pub(super) fn in_quadrant_by_floats<const L: usize>(
    sin: Lanes<f64, L>,
    cos: Lanes<f64, L>,
    shifted: Lanes<f64, L>,
) -> (Lanes<f64, L>, Lanes<f64, L>) {
    let (mut s, mut c) = (sin.0, cos.0);
    for i in 0..L {
        let quadrant = shifted.0[i].to_bits();
        let bit = |k: u64| f64::from_bits(quadrant & (EXPONENT | k)) != TWO_52;
        let (odd, flip) = (bit(1), bit(2));
        let (swapped_s, swapped_c) = if odd { (c[i], -s[i]) } else { (s[i], c[i]) };
        (s[i], c[i]) = if flip { (-swapped_s, -swapped_c) } else { (swapped_s, swapped_c) };
    }
    (Lanes(s), Lanes(c))
}

/// The exponent bits of a double, and 2^52: `shifted`'s exponent (|n| < 2^20, in both kernels
/// that call this, keeps 1.5 · 2^52 + n inside [2^52, 2^53)) with a zero mantissa.
const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
const TWO_52: f64 = 4_503_599_627_370_496.0;
