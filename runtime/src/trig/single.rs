//! sin and cos in f32 without a single double operation, so a Cortex-M4F image links no
//! soft-double routine: Cody–Waite reduction by π/2 in 12-bit pieces for |x| ≤ [`LIMIT`],
//! Payne–Hanek reduction in integer arithmetic beyond, minimax polynomials on [-π/4, π/4].

use super::lanes::{two_diff, Lanes};

/// Largest |x| the Cody–Waite path reduces: |n| = |round(2x/π)| < 2^12 keeps n · Pk exact.
pub const LIMIT: f32 = 6000.0;

/// Adding and subtracting 1.5 · 2^23 rounds a float below 2^22 to the nearest integer.
const TO_INT: f32 = 12_582_912.0;
const TWO_OVER_PI: f32 = core::f32::consts::FRAC_2_PI;
/// π/2 = P1 + P2 + P3 + P3T: three pieces of 12 significant bits and the rounded rest
/// (`runtime/src/trig/constants.py`).
const P1: f32 = 1.570_312_5;
const P2: f32 = 4.837_513e-4;
const P3: f32 = 7.549_533_6e-8;
const P3T: f32 = 2.563_344e-12;

/// sin y = y + y³ S(y²) and cos y = 1 - y²/2 + y⁴ C(y²) on [-π/4, π/4]: Remez fits of the
/// relative error in `constants.py` (3.8e-9 and 1.2e-10, far below f32's 6e-8).
const S1: f32 = -1.666_665_5e-1;
const S2: f32 = 8.332_161e-3;
const S3: f32 = -1.951_528_3e-4;
const C1: f32 = 4.166_664_6e-2;
const C2: f32 = -1.388_731_6e-3;
const C3: f32 = 2.443_315_7e-5;

/// The bits of 2/π, most significant first (`constants.py`): enough for every finite f32.
const TWO_OVER_PI_BITS: [u32; 8] =
    [0xa2f9_836e, 0x4e44_1529, 0xfc27_57d1, 0xf534_ddc0, 0xdb62_9599, 0x3c43_9041, 0xfe51_63ab, 0xdebb_c561];
/// π/2 · 2^62.
const PIO2_FIXED: u64 = 0x6487_ed51_10b4_611a;

/// (sin x, cos x) for |x| ≤ [`LIMIT`].
#[inline(always)]
pub fn kernel(x: f32) -> (f32, f32) {
    let (s, c) = kernel_lanes(Lanes([x]));
    (s.0[0], c.0[0])
}

/// [`kernel`] of `L` angles side by side.
#[inline(always)]
pub fn kernel_lanes<const L: usize>(x: Lanes<f32, L>) -> (Lanes<f32, L>, Lanes<f32, L>) {
    let shifted = x * TWO_OVER_PI + TO_INT;
    let n = shifted - TO_INT;
    let high = x - n * P1; // exact, as in the f64 kernel
    let (r, e1) = two_diff(high, n * P2);
    let (r, e2) = two_diff(r, n * P3);
    // Written as a negated difference so that x = -0 keeps its sign through y = r + rest.
    let rest = -(n * P3T - (e1 + e2));
    let y = r + rest;
    let tail = (r - y) + rest;
    let mut quadrant = [0; L];
    for (q, s) in quadrant.iter_mut().zip(&shifted.0) {
        *q = s.to_bits();
    }
    polynomials(y, tail, quadrant)
}

/// sin and cos of n π/2 + y + tail, |y| ≤ π/4 and |tail| ≤ ulp(y); `quadrant` holds n in its
/// low bits.
#[inline(always)]
fn polynomials<const L: usize>(
    y: Lanes<f32, L>,
    tail: Lanes<f32, L>,
    quadrant: [u32; L],
) -> (Lanes<f32, L>, Lanes<f32, L>) {
    let z = y * y;
    let v = z * y;
    let half = z * 0.5;
    // y + y³ S + tail (1 - y²/2), written as fdlibm does so that sin(-0) = -0.
    let sin = y - ((half * tail - tail) - v * ((z * (z * S3 + S2)) + S1));
    let one = Lanes::splat(1.0);
    let one_minus = one - half;
    let cos = one_minus + (((one - one_minus) - half) + (z * z * (z * (z * C3 + C2) + C1) - y * tail));
    in_quadrant(sin, cos, quadrant)
}

/// sin and cos of n π/2 + y from sin y and cos y, `quadrant` holding n in its low bits: swap
/// for odd n, negate both from the second half-turn on.
#[inline(always)]
pub(super) fn in_quadrant<const L: usize>(
    sin: Lanes<f32, L>,
    cos: Lanes<f32, L>,
    quadrant: [u32; L],
) -> (Lanes<f32, L>, Lanes<f32, L>) {
    let (mut s, mut c) = (sin.0, cos.0);
    for i in 0..L {
        let odd = 0u32.wrapping_sub(quadrant[i] & 1);
        let (sb, cb) = (s[i].to_bits(), c[i].to_bits());
        let flip = ((quadrant[i] >> 1) & 1) << 31;
        s[i] = f32::from_bits(((sb & !odd) | (cb & odd)) ^ flip);
        c[i] = f32::from_bits(((cb & !odd) | ((sb ^ (1 << 31)) & odd)) ^ flip);
    }
    (Lanes(s), Lanes(c))
}

/// (sin x, cos x) for any x: the kernel, Payne–Hanek for |x| > [`LIMIT`], NaN for ±∞ and NaN.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    if x.abs() <= LIMIT {
        kernel(x)
    } else if x.is_finite() {
        large(x)
    } else {
        (f32::NAN, f32::NAN)
    }
}

/// Payne–Hanek: x · 2/π modulo 4 from a 96-bit window of 2/π's bits, in integers.
#[cold]
#[inline(never)]
fn large(x: f32) -> (f32, f32) {
    let bits = x.abs().to_bits();
    // |x| = m · 2^e with m a 24-bit integer (|x| > LIMIT, so x is normal and e ≥ -11).
    let m = u128::from((bits & 0x007f_ffff) | 0x0080_0000);
    let e = ((bits >> 23) as i32) - 150;
    // Bits of 2/π from position s on (bit 1 is worth 1/2). Those before s contribute
    // m · 2^(e - i) with e - i ≥ 2, whole multiples of 4, so they drop out.
    let s = (e - 1).max(1) as usize;
    let word = (s - 1) / 32;
    let skip = (s - 1) % 32;
    let wide = |k: usize| u128::from(TWO_OVER_PI_BITS.get(word + k).copied().unwrap_or(0));
    let window = ((wide(0) << 96 | wide(1) << 64 | wide(2) << 32 | wide(3)) << skip) >> 32;
    // x · 2/π ≈ m · window · 2^(e - s - 95); the binary point sits `point` bits up.
    let product = m * window;
    let point = (95 - (e - s as i32)) as u32;
    let integer = (product >> point) as u32;
    let fraction = (product << (128 - point)) >> 64; // the top 64 bits after the point
                                                     // Round to the nearest quadrant: a fraction ≥ 1/2 becomes negative, n one up.
    let signed = fraction as u64 as i64;
    let quadrant = integer.wrapping_add((signed < 0) as u32);
    // y = signed · 2^-64 · π/2, multiplied in fixed point and split into two floats.
    let scaled = u128::from(signed.unsigned_abs()) * u128::from(PIO2_FIXED); // y · 2^126
    let high = scaled as f32;
    let low = (scaled as i128 - high as i128) as f32;
    let unit = f32::MIN_POSITIVE; // 2^-126
    let (mut y, mut tail) = (high * unit, low * unit);
    if signed < 0 {
        (y, tail) = (-y, -tail);
    }
    let (sin, cos) = polynomials(Lanes([y]), Lanes([tail]), [quadrant]);
    let (sin, cos) = (sin.0[0], cos.0[0]);
    if x < 0.0 {
        (-sin, cos)
    } else {
        (sin, cos)
    }
}
