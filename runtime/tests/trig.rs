//! The trig kernels against the build machine's std (glibc's sin and cos, themselves within
//! an ulp of the exact values): f64 within 1 ulp over |x| ≤ 1e5 and at the hard cases next to
//! multiples of π/2; f32 (both the default path and the chip's pure-f32 kernel) within 1 ulp
//! of the f64 result rounded to f32, for every exponent.
//!
//! `cargo test --release -p nmm-runtime --test trig -- --ignored` checks all 2^32 floats.

use nmm_runtime::trig::{
    double, libm_sin_cos, platform_sin_cos, sin_cos, sin_cos_f32, sin_cos_f64, single, single_sin_cos, widened,
    F32_IN_F64,
};

/// Position of a float on the number line in ulps (±0 both at 0).
fn order64(x: f64) -> i128 {
    let b = x.to_bits() as i64;
    i128::from(if b < 0 { i64::MIN - b } else { b })
}

fn order32(x: f32) -> i64 {
    let b = x.to_bits() as i32;
    i64::from(if b < 0 { i32::MIN - b } else { b })
}

fn ulps64(a: f64, b: f64) -> i128 {
    if a.is_nan() && b.is_nan() {
        return 0;
    }
    (order64(a) - order64(b)).abs()
}

fn ulps32(a: f32, b: f32) -> i64 {
    if a.is_nan() && b.is_nan() {
        return 0;
    }
    (order32(a) - order32(b)).abs()
}

/// xorshift64*: the same samples on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Worst ulp distance of the f64 kernel over the given arguments, with the worst argument.
fn worst64(xs: impl Iterator<Item = f64>) -> (i128, f64) {
    let mut worst = (0, 0.0);
    for x in xs {
        let [(s, c)] = sin_cos_f64([x]);
        let d = ulps64(s, x.sin()).max(ulps64(c, x.cos()));
        assert!(s.to_bits() == x.sin().to_bits() || x.sin() != 0.0, "sign of sin({x:e})");
        if d > worst.0 {
            worst = (d, x);
        }
    }
    worst
}

/// Worst ulp distance of the f32 paths (the default, the pure-f32 kernel a Cortex-M4F runs and
/// the double-precision one a PC runs) from the f64 std values rounded to f32.
fn worst32(xs: impl Iterator<Item = f32>) -> (i64, f32) {
    let mut worst = (0, 0.0);
    for x in xs {
        let (rs, rc) = (f64::from(x).sin() as f32, f64::from(x).cos() as f32);
        // The widened kernel is sin_cos_f32 where F32_IN_F64.
        let widened = if F32_IN_F64 { None } else { Some([widened::sin_cos(x)]) };
        for [(s, c)] in [sin_cos_f32([x]), single_sin_cos([x])].into_iter().chain(widened) {
            let d = ulps32(s, rs).max(ulps32(c, rc));
            if d > worst.0 {
                worst = (d, x);
            }
        }
    }
    worst
}

#[test]
fn f64_kernel_is_within_an_ulp_of_std_over_a_dense_sample_to_1e5() {
    let mut rng = Rng(0x7269_6731);
    // Uniform in [-1e5, 1e5], and log-uniform magnitudes from 1e-12 to 1e5 (small angles are
    // where a robot's joints live).
    let uniform: Vec<f64> = (0..4_000_000).map(|_| (2.0 * rng.uniform() - 1.0) * 1e5).collect();
    let logs: Vec<f64> = (0..4_000_000)
        .map(|i| {
            let m = 10f64.powf(-12.0 + 17.0 * rng.uniform());
            if i % 2 == 0 {
                m
            } else {
                -m
            }
        })
        .collect();
    // Every double in a few ulp-dense windows.
    let windows: Vec<f64> = [0.1, std::f64::consts::FRAC_PI_4, 1.0, 3.0, 1e3, 12345.678]
        .iter()
        .flat_map(|&c: &f64| (0..100_000u64).map(move |k| f64::from_bits(c.to_bits() - 50_000 + k)))
        .collect();
    for (name, xs) in [("uniform", &uniform), ("log-uniform", &logs), ("windows", &windows)] {
        let (d, x) = worst64(xs.iter().copied());
        assert!(d <= 1, "{name}: {d} ulp at {x:e}");
    }
}

#[test]
fn f64_kernel_is_within_an_ulp_next_to_every_multiple_of_half_pi_to_1e5() {
    // n π/2 rounded and 6 doubles either side: the reduced argument loses most of its bits to
    // cancellation here, the test of the three-piece reduction.
    let half_pi = std::f64::consts::FRAC_PI_2;
    let xs = (1..=63_662i64).flat_map(|n| {
        let c = n as f64 * half_pi;
        (-6i64..=6).flat_map(move |k| {
            let x = f64::from_bits((c.to_bits() as i64 + k) as u64);
            [x, -x]
        })
    });
    let (d, x) = worst64(xs);
    assert!(d <= 1, "{d} ulp at {x:e}");
}

#[test]
fn f64_kernel_handles_the_edges() {
    for x in [0.0, -0.0, 1e-320, -5e-324, f64::MIN_POSITIVE, 1e-8, double::LIMIT, -double::LIMIT] {
        let [(s, c)] = sin_cos_f64([x]);
        assert_eq!((s.to_bits(), c), (x.sin().to_bits(), x.cos()), "{x:e}");
    }
    // Beyond the kernel's range the platform routine answers, bit for bit.
    for x in [1.7e6, -3.3e9, 1e22, 1e300, f64::MAX, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
        let [(s, c), (s2, c2)] = sin_cos_f64([x, 0.5]);
        assert_eq!(s.to_bits(), x.sin().to_bits(), "{x:e}");
        assert_eq!(c.to_bits(), x.cos().to_bits(), "{x:e}");
        // The other angle of the batch still gets the kernel.
        assert_eq!((s2, c2), sin_cos_f64([0.5])[0]);
    }
}

#[test]
fn an_f64_angle_gets_the_same_bits_in_any_batch() {
    // A batch whose lane lies next to a multiple of π/2 takes the three-piece reduction for
    // that lane; the others must keep the one step they get alone, or the grouping of a
    // function's angles (four lanes on a PC, two on a chip, one in the interpreter) would
    // change their last bits.
    // The other lanes lie just outside that neighbourhood (|y| from 1.5 to 4 times the
    // margin |n| 2^-25), where the one step and the three pieces differ most (by up to 2^-60
    // of y), so that a batch-wide choice shows in their last bits.
    let half_pi = core::f64::consts::FRAC_PI_2;
    let mut rng = Rng(0x005e_ed0f_a11b_a7c4);
    for _ in 0..20_000 {
        let mut x: [f64; 7] = core::array::from_fn(|_| {
            let n = 1.0 + (rng.next() % 60_000) as f64;
            let sign = if rng.next() % 2 == 0 { 1.0 } else { -1.0 };
            n * half_pi + sign * n * 2.980_232_238_769_531_2e-8 * (1.5 + 2.5 * rng.uniform())
        });
        // k π/2 rounded: a few ulps from the multiple, where one step is not enough.
        x[(rng.next() % 7) as usize] = (1 + rng.next() % 60_000) as f64 * half_pi;
        let together = sin_cos_f64(x);
        for (v, (s, c)) in x.iter().zip(together) {
            let [(s1, c1)] = sin_cos_f64([*v]);
            assert_eq!((s.to_bits(), c.to_bits()), (s1.to_bits(), c1.to_bits()), "{v:e} in {x:?}");
        }
    }
}

#[test]
fn an_f32_angle_gets_the_same_bits_in_any_batch() {
    // Batches of 1 to 9 angles run as fours and pairs; one lane past the kernel's limit sends
    // the batch angle by angle. Each angle must get what it gets alone.
    let mut rng = Rng(0xf32b_a7c4);
    for _ in 0..20_000 {
        let x: [f32; 9] = core::array::from_fn(|_| ((rng.uniform() * 2.0 - 1.0) * 1.2e5) as f32);
        let alone = x.map(|v| sin_cos_f32([v])[0]);
        let bits = |r: &[(f32, f32)]| r.iter().map(|(s, c)| (s.to_bits(), c.to_bits())).collect::<Vec<_>>();
        assert_eq!(bits(&sin_cos_f32(x)), bits(&alone), "{x:?}");
        let [a, b, c, d, e, ..] = x;
        assert_eq!(bits(&sin_cos_f32([a, b, c, d, e])), bits(&alone[..5]), "{x:?}");
        assert_eq!(bits(&sin_cos_f32([a, b, c])), bits(&alone[..3]), "{x:?}");
        assert_eq!(bits(&single_sin_cos(x)), bits(&x.map(|v| single_sin_cos([v])[0])), "{x:?}");
    }
}

#[test]
fn f32_path_is_within_an_ulp_of_the_rounded_f64_values() {
    // Every 97th float up to 1e5 (all 1.2 · 10^9 would take minutes unoptimised).
    let top = 1e5f32.to_bits();
    let xs = (0..top).step_by(97).map(f32::from_bits).flat_map(|x| [x, -x]);
    let (d, x) = worst32(xs);
    assert!(d <= 1, "{d} ulp at {x:e}");
    // Next to the multiples of π/2 below the Cody–Waite limit.
    let half_pi = std::f64::consts::FRAC_PI_2;
    let xs = (1..=3_819i64).flat_map(|n| {
        let c = (n as f64 * half_pi) as f32;
        (-40i32..=40).map(move |k| f32::from_bits((c.to_bits() as i32 + k) as u32))
    });
    let (d, x) = worst32(xs);
    assert!(d <= 1, "near n π/2: {d} ulp at {x:e}");
    // And up to 1e5, the double-precision kernel's limit.
    let xs = (3_820..=63_662i64).flat_map(|n| {
        let c = (n as f64 * half_pi) as f32;
        (-12i32..=12).map(move |k| f32::from_bits((c.to_bits() as i32 + k) as u32))
    });
    let (d, x) = worst32(xs);
    assert!(d <= 1, "near n π/2 to 1e5: {d} ulp at {x:e}");
}

/// Distance of `v` from the exact value `exact` (glibc's f64 result, within 2^-29 of an f32
/// ulp of it) in ulps of the f32 nearest to it, fractional.
fn frac_ulps32(v: f32, exact: f64) -> f64 {
    let r = (exact as f32).abs();
    let ulp = f64::from(f32::from_bits(r.to_bits() + 1)) - f64::from(r);
    (f64::from(v) - exact).abs() / ulp
}

#[test]
fn widened_kernel_is_within_0_57_ulp_of_the_exact_values() {
    // The fits' relative errors (3.8e-9 for sin, 1.2e-10 for cos) are at most 0.064 of an f32
    // ulp; with the final rounding, 0.564 at most, the double arithmetic's own roundings far
    // below. Every 97th float to 1e5 and the floats next to multiples of π/2.
    let top = 1e5f32.to_bits();
    let half_pi = std::f64::consts::FRAC_PI_2;
    let near = (1..=63_662i64).flat_map(|n| {
        let c = (n as f64 * half_pi) as f32;
        (-12i32..=12).map(move |k| f32::from_bits((c.to_bits() as i32 + k) as u32))
    });
    let mut worst = (0.0, 0.0f32);
    for x in (0..top).step_by(97).map(f32::from_bits).chain(near) {
        let (s, c) = widened::sin_cos(x);
        let (es, ec) = (f64::from(x).sin(), f64::from(x).cos());
        let d = frac_ulps32(s, es).max(frac_ulps32(c, ec));
        if d > worst.0 {
            worst = (d, x);
        }
    }
    assert!(worst.0 <= 0.57, "{} ulp at {:e}", worst.0, worst.1);
    eprintln!("widened kernel: largest error {:.4} ulp, at {:e}", worst.0, worst.1);
}

#[test]
fn f32_payne_hanek_reduction_is_right_for_every_exponent() {
    // Random bit patterns of every exponent from the Cody–Waite limit to f32::MAX, and the
    // floats nearest to multiples of π/2 (the rounded f64 multiple and its neighbours).
    let mut rng = Rng(0x5048);
    let limit = single::LIMIT.to_bits();
    let random = (0..400_000).map(|_| {
        let bits = limit + (rng.next() % u64::from(f32::MAX.to_bits() - limit)) as u32;
        f32::from_bits(bits)
    });
    let (d, x) = worst32(random.flat_map(|x| [x, -x]));
    assert!(d <= 1, "random large: {d} ulp at {x:e}");
    let mut rng = Rng(0x5049);
    let near = (0..20_000).flat_map(|_| {
        let n = (rng.uniform() * 1e7).floor() + 3_820.0;
        let c = (n * std::f64::consts::FRAC_PI_2) as f32;
        (-3i32..=3).map(move |k| f32::from_bits((c.to_bits() as i32 + k) as u32))
    });
    let (d, x) = worst32(near);
    assert!(d <= 1, "near n π/2: {d} ulp at {x:e}");
    for path in [sin_cos_f32::<1>, single_sin_cos::<1>, |[x]: [f32; 1]| [widened::sin_cos(x)]] {
        for x in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            let [(s, c)] = path([x]);
            assert!(s.is_nan() && c.is_nan());
        }
        let [(s, c)] = path([-0.0]);
        assert_eq!((s.to_bits(), c), ((-0.0f32).to_bits(), 1.0));
    }
}

#[test]
#[ignore = "every float to 1.1e5: minutes; run with --release -- --ignored"]
fn every_f32_angle_gets_the_same_bits_alone_in_a_pair_and_in_four_lanes() {
    // One angle alone, in a pair with a small and with a large partner (which choose the
    // pair's paths), and with two others in four lanes: the one-angle code, the pair's and the
    // four lanes' each choose the quadrant their own way; -0 keeps its sign in the pair.
    let bits = |(s, c): (f32, f32)| (s.to_bits(), c.to_bits());
    for x in (0..=u32::MAX).map(f32::from_bits).filter(|x| x.abs() <= 1.1e5) {
        let alone = bits(sin_cos_f32([x])[0]);
        assert_eq!(bits(sin_cos_f32([x, 0.5, 2.0])[0]), alone, "{x:e}");
        let [small, zero] = sin_cos_f32([x, -0.0]);
        assert_eq!((bits(small), zero.0.to_bits()), (alone, (-0.0f32).to_bits()), "{x:e}");
        assert_eq!(bits(sin_cos_f32([2.5, x])[1]), alone, "{x:e}");
    }
}

#[test]
#[ignore = "all 2^32 floats: minutes; run with --release -- --ignored"]
fn f32_path_is_within_an_ulp_for_every_float() {
    let (d, x) = worst32((0..=u32::MAX).map(f32::from_bits));
    assert!(d <= 1, "{d} ulp at {x:e}");
}

#[test]
fn the_generic_entry_dispatches_to_the_kernels_and_the_other_choices_agree() {
    let xs = [0.3, -1.2, 7.5, 2e6];
    assert_eq!(sin_cos(xs), sin_cos_f64(xs));
    let ys = xs.map(|x| x as f32);
    assert_eq!(sin_cos(ys), sin_cos_f32(ys));
    assert_eq!(sin_cos_f32(ys), if F32_IN_F64 { ys.map(widened::sin_cos) } else { single_sin_cos(ys) });
    assert_eq!(
        F32_IN_F64,
        cfg!(any(target_arch = "x86_64", target_arch = "x86", target_arch = "aarch64"))
            && !cfg!(feature = "single-kernel")
    );
    for (k, p, l) in itertools(sin_cos(xs), platform_sin_cos(xs), libm_sin_cos(xs)) {
        assert!(ulps64(k.0, p.0) <= 1 && ulps64(k.1, p.1) <= 1 && ulps64(l.0, p.0) <= 1 && ulps64(l.1, p.1) <= 1);
    }
    assert_eq!(platform_sin_cos(xs), xs.map(f64::sin_cos));
    assert_eq!(libm_sin_cos(ys), ys.map(libm::sincosf));
    // An empty batch (a function without angles) is fine.
    assert_eq!(sin_cos::<f64, 0>([]), []);
}

fn itertools<A, const N: usize>(a: [A; N], b: [A; N], c: [A; N]) -> impl Iterator<Item = (A, A, A)> {
    a.into_iter().zip(b).zip(c).map(|((a, b), c)| (a, b, c))
}

#[test]
fn the_kernels_limits_are_inside_their_exact_reduction_ranges() {
    // n · P1 must stay exact: |round(2x/π)| < 2^20 (f64) and 2^12 (f32) at the limits.
    assert!((double::LIMIT * std::f64::consts::FRAC_2_PI).round() < (1u64 << 20) as f64);
    assert!((f64::from(single::LIMIT) * std::f64::consts::FRAC_2_PI).round() < (1u64 << 12) as f64);
}
