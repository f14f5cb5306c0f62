//! sin and cos in f64: Cody–Waite reduction by π/2 in three exact pieces, then minimax
//! polynomials on [-π/4, π/4] that take the reduced argument's tail into account.
//!
//! Straight-line code for |x| ≤ [`LIMIT`] (no table, no branch but the caller's range test),
//! so a batch of angles vectorises; outside it the platform routine answers.

/// Largest |x| the kernel reduces: |n| = |round(2x/π)| < 2^20 keeps n · P1 exact.
pub const LIMIT: f64 = 1.6e6;

/// Adding and subtracting 1.5 · 2^52 rounds a double below 2^51 to the nearest integer.
const TO_INT: f64 = 6_755_399_441_055_744.0;
const TWO_OVER_PI: f64 = core::f64::consts::FRAC_2_PI;
/// π/2 = P1 + P2 + P3 + P3T: three pieces of 33 significant bits (so n · Pk is exact for
/// |n| < 2^20) and the rounded rest. `runtime/src/trig/constants.py` derives them.
const P1: f64 = 1.570_796_326_734_125_6;
const P2: f64 = 6.077_100_506_303_966e-11;
const P3: f64 = 2.022_266_248_711_166_5e-21;
const P3T: f64 = 8.478_427_660_368_9e-32;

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

/// a - b as a rounded difference and its exact error (Knuth's two-sum: any magnitudes).
#[inline(always)]
fn two_diff(a: f64, b: f64) -> (f64, f64) {
    let s = a - b;
    let bb = a - s;
    (s, (a - (s + bb)) - (b - bb))
}

/// (sin x, cos x) for |x| ≤ [`LIMIT`]; within an ulp of the correctly rounded values.
#[inline(always)]
pub fn kernel(x: f64) -> (f64, f64) {
    // x = n π/2 + (y + tail), |y| ≤ π/4 (a little more where rounding of 2x/π ties).
    let n = (x * TWO_OVER_PI + TO_INT) - TO_INT;
    let high = x - n * P1; // exact: n · P1 has 53 bits and lies within a factor 2 of x
    let (r, e1) = two_diff(high, n * P2);
    let (r, e2) = two_diff(r, n * P3);
    // Written as a negated difference so that x = -0 keeps its sign through y = r + rest.
    let rest = -(n * P3T - (e1 + e2));
    let y = r + rest;
    let tail = (r - y) + rest;

    let z = y * y;
    let w = z * z;
    // sin(y + tail) = y + y³ S(y²) + tail cos y, with cos y ≈ 1 - y²/2 inside the correction.
    let v = z * y;
    let rs = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let sin = y - ((z * (0.5 * tail - v * rs) - tail) - v * S1);
    // cos(y + tail) = 1 - y²/2 + y⁴ C(y²) - y tail, with 1 - y²/2 split to keep its rounding.
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let half = 0.5 * z;
    let one_minus = 1.0 - half;
    let cos = one_minus + (((1.0 - one_minus) - half) + (z * rc - y * tail));

    // Quadrant n mod 4: swap for odd n, negate both from the second half-turn on. The
    // conversion is exact (|n| < 2^20); two's complement makes n & 3 the residue for n < 0.
    let quadrant = n as i64;
    let (sin, cos) = if quadrant & 1 == 0 { (sin, cos) } else { (cos, -sin) };
    let flip = ((quadrant as u64 >> 1) & 1) << 63;
    (f64::from_bits(sin.to_bits() ^ flip), f64::from_bits(cos.to_bits() ^ flip))
}
