//! Which instruction set the hot paths run in on an x86-64 PC.
//!
//! A program built for the baseline x86-64 target (Rust's default) has only SSE2, whose
//! arithmetic overwrites one of its operands: a value used twice costs a register copy (a fifth
//! of car_2r's law (8) step). Where the processor and the operating system support AVX
//! (detected once, without std), the four-angle trigonometric kernels and the laws' f64 `step`
//! functions run copies compiled for it, with three-operand instructions and wider registers
//! (the limited steps and f32 steps keep the baseline code). AVX does not
//! include fused multiply–adds, so every operation rounds as in SSE2: both copies give the same
//! bits, as the tests check, and as the firmware's emulated chips do. Where the processor also
//! has FMA (a feature of its own, detected with AVX), only the f32 sine–cosine kernel uses it
//! (for four angles and for one, [`fma`]), with the same f32 bits as without it, tested for
//! every input.
//!
//! A program built with AVX enabled (`-C target-cpu=native` on such a machine) has no second
//! copy, and on other targets there is nothing to choose.

#[cfg(target_arch = "x86_64")]
use core::sync::atomic::{AtomicU8, Ordering};

/// 0 not yet detected, 1 without AVX (or turned off), 2 with AVX, 3 with AVX and FMA.
#[cfg(target_arch = "x86_64")]
static STATE: AtomicU8 = AtomicU8::new(0);
/// Whether [`set_fma`] turned the FMA kernel off.
#[cfg(target_arch = "x86_64")]
static NO_FMA: core::sync::atomic::AtomicBool = core::sync::atomic::AtomicBool::new(false);

/// Whether the AVX copies are in use (detecting AVX on the first call).
///
/// ```
/// let on_this_machine = nmm_runtime::isa::avx();
/// nmm_runtime::isa::set_avx(false);
/// assert!(!nmm_runtime::isa::avx());
/// nmm_runtime::isa::set_avx(true);
/// assert_eq!(nmm_runtime::isa::avx(), on_this_machine);
/// ```
#[inline(always)]
pub fn avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    return detected().unwrap_or_else(detect);
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Turns the AVX copies off (`false`: from now on every thread runs the baseline code) or back
/// on where the processor has AVX (`true`). The results are the same either way; this is for
/// measuring the difference and for the tests that compare the two.
pub fn set_avx(allowed: bool) {
    #[cfg(target_arch = "x86_64")]
    STATE.store(if allowed { 0 } else { 1 }, Ordering::Relaxed);
    #[cfg(not(target_arch = "x86_64"))]
    let _ = allowed;
}

/// Whether the f32 sine–cosine kernel's four-angle and one-angle calls use fused multiply–adds
/// (detecting AVX and FMA on the first call): results sooner, with the same bits as without
/// them (the test
/// `every_f32_angle_gets_the_same_bits_fused_and_unfused` compares every f32 angle the kernel
/// takes, to ±1e5).
///
/// ```
/// let on_this_machine = nmm_runtime::isa::fma();
/// nmm_runtime::isa::set_fma(false);
/// assert!(!nmm_runtime::isa::fma());
/// nmm_runtime::isa::set_fma(true);
/// assert_eq!(nmm_runtime::isa::fma(), on_this_machine);
/// ```
#[inline]
pub fn fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    return avx() && STATE.load(Ordering::Relaxed) == 3;
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Turns the fused f32 kernel off (`false`) or back on where the processor has FMA (`true`), leaving
/// the AVX copies as [`set_avx`] left them: for measuring and for the tests that compare.
pub fn set_fma(allowed: bool) {
    #[cfg(target_arch = "x86_64")]
    {
        NO_FMA.store(!allowed, Ordering::Relaxed);
        // Detected again on the next call, unless AVX is turned off.
        let _ = STATE.compare_exchange(2, 0, Ordering::Relaxed, Ordering::Relaxed);
        let _ = STATE.compare_exchange(3, 0, Ordering::Relaxed, Ordering::Relaxed);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = allowed;
}

/// What was detected, for callers that take the portable path until then: one load and
/// compare.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Detected {
    /// Not yet, or neither AVX nor FMA.
    Baseline,
    Avx,
    AvxFma,
}

/// [`Detected`], once [`avx`] has detected it.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn detected_level() -> Detected {
    match STATE.load(Ordering::Relaxed) {
        3 => Detected::AvxFma,
        2 => Detected::Avx,
        _ => Detected::Baseline,
    }
}

/// Whether there is AVX, once [`avx`] has detected it: one load and compare, for callers that
/// take the portable path until then.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn detected() -> Option<bool> {
    match STATE.load(Ordering::Relaxed) {
        0 => None,
        state => Some(state >= 2),
    }
}

#[cfg(target_arch = "x86_64")]
#[cold]
#[inline(never)]
fn detect() -> bool {
    let (avx, fma) = supported();
    let avx = cfg!(target_feature = "avx") || avx;
    let fma = avx && (cfg!(target_feature = "fma") || fma) && !NO_FMA.load(Ordering::Relaxed);
    STATE.store(
        if fma {
            3
        } else if avx {
            2
        } else {
            1
        },
        Ordering::Relaxed,
    );
    avx
}

/// (AVX, FMA): CPUID says AVX (or FMA) and OSXSAVE, and XCR0 says the OS saves the SSE and AVX
/// registers.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
fn supported() -> (bool, bool) {
    use core::arch::x86_64::{__cpuid, CpuidResult};
    // SAFETY: CPUID exists on every x86-64 processor (the intrinsic is safe from Rust 1.87).
    #[allow(unused_unsafe)]
    let CpuidResult { ecx, .. } = unsafe { __cpuid(1) };
    // SAFETY: XGETBV exists where CPUID reports OSXSAVE, tested first.
    let avx = ecx & (1 << 27) != 0 && unsafe { xcr0() } & 0b110 == 0b110 && ecx & (1 << 28) != 0;
    (avx, avx && ecx & (1 << 12) != 0)
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "xsave")]
unsafe fn xcr0() -> u64 {
    #[allow(unused_unsafe)]
    unsafe {
        core::arch::x86_64::_xgetbv(0)
    }
}
