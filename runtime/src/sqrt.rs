//! √x: the FPU's instruction where the target has one and nalgebra would call software.
//!
//! Without std, nalgebra's `f32::sqrt` is libm's `sqrtf`, a bit-by-bit software routine,
//! even on a Cortex-M4F whose FPU has `vsqrt.f32` (14 cycles); `core` has no stable `sqrt`.
//! On hard-float ARM targets [`sqrt`] issues that one instruction for f32; everywhere else,
//! and for every other scalar, it is the scalar's own `sqrt` (std's is already the
//! instruction on x86 and aarch64). Both are correctly rounded (IEEE 754), so the result is
//! the same bits either way.

#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
use core::any::Any;

use nalgebra::RealField;

/// √x, correctly rounded; NaN for x < 0, as `f32::sqrt` and `f64::sqrt`.
///
/// ```
/// assert_eq!(nmm_runtime::sqrt::sqrt(2.0_f32), 2.0_f32.sqrt());
/// assert_eq!(nmm_runtime::sqrt::sqrt(9.0_f64), 3.0);
/// ```
#[inline(always)]
pub fn sqrt<T: RealField + Copy>(x: T) -> T {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    if let Some(v) = (&x as &dyn Any).downcast_ref::<f32>() {
        if let Some(r) = (&fpu::sqrt(*v) as &dyn Any).downcast_ref::<T>() {
            return *r;
        }
    }
    x.sqrt()
}

#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[allow(unsafe_code)]
mod fpu {
    /// `vsqrt.f32`: every hard-float ARM FPU (VFPv2 and later) has it.
    #[inline(always)]
    pub fn sqrt(x: f32) -> f32 {
        let bits: u32;
        // SAFETY: one register-to-register FPU instruction; it reads and writes no memory,
        // uses no stack and leaves the flags (FPSCR's condition bits) alone.
        unsafe {
            core::arch::asm!(
                "vmov s0, {0}", "vsqrt.f32 s0, s0", "vmov {0}, s0",
                inout(reg) x.to_bits() => bits, out("s0") _,
                options(pure, nomem, nostack, preserves_flags)
            );
        }
        // A deliberately wrong root, one ulp high, for the emulated firmware's check that a
        // broken square root makes the chip differ from the host (`qemu.sh`); never set in
        // a normal build.
        #[cfg(nmm_mutate_sqrt)]
        let bits = bits + 1;
        f32::from_bits(bits)
    }
}
