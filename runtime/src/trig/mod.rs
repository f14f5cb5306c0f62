//! sin and cos for generated code: all angles of a function in one call.
//!
//! [`sin_cos`] is what generated modules call by default: for f64 and f32 it runs nmm's own
//! kernels (Cody–Waite reduction and minimax polynomials, inlined and branch-free over the
//! batch, so the angles of a function are reduced side by side in vector registers), for any
//! other scalar the scalar's own `sin_cos`. The f64 kernel is within an ulp of glibc's `sin`
//! and `cos` for |x| ≤ 1e5; in f32 the [`widened`] kernel (double precision, within 0.57 ulp)
//! runs where the processor has double-precision vector registers, else the pure-f32
//! [`single`] kernel, within an ulp of the f64 value rounded (tests/trig.rs). [`platform_sin_cos`] (the scalar's `sin_cos`:
//! std, or libm without std) and [`libm_sin_cos`] are the builder's other choices.
//!
//! ```
//! use nmm_runtime::trig::sin_cos;
//! let [(s0, c0), (s1, c1)] = sin_cos([0.5_f64, -2.0]);
//! assert!((s0 - 0.5_f64.sin()).abs() <= f64::EPSILON && (c1 - (-2.0_f64).cos()).abs() <= f64::EPSILON);
//! assert_eq!((s1, c0), ((-2.0_f64).sin(), 0.5_f64.cos()));
//! ```

use core::any::Any;

use nalgebra::RealField;

pub mod double;
#[cfg(target_arch = "x86_64")]
mod fused;
mod lanes;
pub mod single;
pub mod widened;

use lanes::Lanes;

/// `a` as a `B` when `A` and `B` are the same type; a compile-time decision after inlining.
#[inline(always)]
fn same<A: Any + Copy, B: Any + Copy>(a: A) -> Option<B> {
    (&a as &dyn Any).downcast_ref::<B>().copied()
}

/// (sin xᵢ, cos xᵢ) of every angle: nmm's kernels for f64 and f32, the scalar's own
/// `sin_cos` for any other type.
#[inline(always)]
pub fn sin_cos<T: RealField + Copy, const N: usize>(x: [T; N]) -> [(T, T); N] {
    if let Some(v) = same::<_, [f64; N]>(x) {
        if let Some(r) = same(sin_cos_f64(v)) {
            return r;
        }
    }
    if let Some(v) = same::<_, [f32; N]>(x) {
        if let Some(r) = same(sin_cos_f32(v)) {
            return r;
        }
    }
    x.map(|v| v.sin_cos())
}

/// A kernel over `L` lanes: a trait rather than a closure so that it is always inlined.
trait Kernel<F, const L: usize> {
    fn lanes(x: Lanes<F, L>) -> (Lanes<F, L>, Lanes<F, L>);
}

/// The f64 kernel out of line; with `OWN` each result loaded on its own ([`OwnRegister`]).
struct Double<const OWN: bool>;
struct Single;

/// A kernel's result, held by the compiler in a register of its own. Results come back through
/// memory, written by the kernel's vector stores; where the caller read two of them with one
/// 16-byte load the load could not be forwarded from those stores and waited for them (car_2r's
/// law (8) step took 91 ns instead of 75, or 80 with loads that matched the stores' halves).
/// An empty `asm` per value makes the compiler load each by itself. Only for a batch of at most
/// four angles (one call, its results used at once): in larger functions the registers it
/// forces cost spills (tiago_diffdrive's f64 ∇H took 576 ns instead of 505).
trait OwnRegister: Copy {
    fn own_register(self) -> Self;
}

macro_rules! own_register {
    ($t:ty) => {
        impl OwnRegister for $t {
            #[inline(always)]
            fn own_register(self) -> Self {
                #[cfg(target_arch = "x86_64")]
                {
                    let mut v = self;
                    // SAFETY: the assembly is empty (a comment naming the register): it reads
                    // and writes nothing but makes the compiler hold `v` in an SSE register.
                    #[allow(unsafe_code)]
                    unsafe {
                        core::arch::asm!("/* {0} */", inout(xmm_reg) v, options(pure, nomem, nostack, preserves_flags));
                    }
                    v
                }
                #[cfg(not(target_arch = "x86_64"))]
                self
            }
        }
    };
}
own_register!(f64);
own_register!(f32);

/// [`OwnRegister::own_register`] of each result.
#[inline(always)]
fn scalar_loads<F: OwnRegister, const OWN: bool, const N: usize>(r: [F; N]) -> [F; N] {
    if OWN {
        r.map(F::own_register)
    } else {
        r
    }
}

// Each kernel is one out-of-line function taking its lanes as scalars, and the `lanes` that
// calls it is inlined. Scalars travel in registers: a `Lanes` argument went through memory,
// where two scalar stores read back as one vector stall store forwarding (car_2r's `f` took
// 65 ns instead of 22); forced inline into every function instead, the kernel made nmm's
// release build 80 % slower and a 13-angle batch slower than out of line (a loop of whole
// inlined kernels is not unrolled: 1,300 instructions instead of 960).
impl<const OWN: bool> Kernel<f64, 2> for Double<OWN> {
    #[inline(always)]
    fn lanes(x: Lanes<f64, 2>) -> (Lanes<f64, 2>, Lanes<f64, 2>) {
        let [s0, s1, c0, c1] = scalar_loads::<_, OWN, 4>(double_pair(x.0[0], x.0[1]));
        (Lanes([s0, s1]), Lanes([c0, c1]))
    }
}

// Only to satisfy `in_fours_and_twos`'s bound: without `ONES` a last angle goes in a padded pair.
impl<const OWN: bool> Kernel<f64, 1> for Double<OWN> {
    #[inline(always)]
    fn lanes(x: Lanes<f64, 1>) -> (Lanes<f64, 1>, Lanes<f64, 1>) {
        let [s, _, c, _] = scalar_loads::<_, OWN, 4>(double_pair(x.0[0], 0.0));
        (Lanes([s]), Lanes([c]))
    }
}

/// (sin a, sin b, cos a, cos b) by the f64 kernel.
#[inline(never)]
fn double_pair(a: f64, b: f64) -> [f64; 4] {
    let (s, c) = double::kernel_lanes(Lanes([a, b]));
    [s.0[0], s.0[1], c.0[0], c.0[1]]
}

// Four angles in one call where three or four remain and there are vector registers: one call
// and one spill of the caller's live values instead of two, and two independent vector chains
// that overlap. Without them (a Cortex-M7 computes lanes one after another in its 16 double
// registers) four lanes spill and two stay: justin_7dof's limited law (10) step on the
// emulated M7 took 31,160 instructions with four lanes, 25,800 with two.
const DOUBLE_QUADS: bool = cfg!(any(target_arch = "x86_64", target_arch = "x86", target_arch = "aarch64"));

impl<const OWN: bool> Kernel<f64, 4> for Double<OWN> {
    #[inline(always)]
    fn lanes(x: Lanes<f64, 4>) -> (Lanes<f64, 4>, Lanes<f64, 4>) {
        #[cfg(target_arch = "x86_64")]
        return four_lanes::<_, OWN>(x, double_quad, avx::double_quad);
        #[cfg(not(target_arch = "x86_64"))]
        four_lanes::<_, OWN>(x, double_quad)
    }
}

/// Four lanes by `kernel`, or where AVX has been detected by its AVX version `avx`, which the
/// caller then calls itself (one test instead of a call through `kernel`), reading the
/// results in that branch.
#[inline(always)]
fn four_lanes<F: OwnRegister, const OWN: bool>(
    x: Lanes<F, 4>,
    kernel: impl Fn(F, F, F, F) -> [F; 8],
    #[cfg(target_arch = "x86_64")] avx: impl Fn(F, F, F, F) -> [F; 8],
) -> (Lanes<F, 4>, Lanes<F, 4>) {
    let [a, b, c, d] = x.0;
    let split = |[s0, s1, s2, s3, c0, c1, c2, c3]: [F; 8]| (Lanes([s0, s1, s2, s3]), Lanes([c0, c1, c2, c3]));
    #[cfg(target_arch = "x86_64")]
    if avx::detected() == Some(true) {
        return split(scalar_loads::<_, OWN, 8>(avx(a, b, c, d)));
    }
    split(scalar_loads::<_, OWN, 8>(kernel(a, b, c, d)))
}

/// (sin a, …, sin d, cos a, …, cos d) by the f64 kernel: on an x86-64 processor with AVX in
/// 256-bit registers (the same operations, so the same bits, in half the instructions), else
/// in SSE2's 128-bit ones. Once AVX is detected callers call the AVX kernel directly.
#[inline(never)]
fn double_quad(a: f64, b: f64, c: f64, d: f64) -> [f64; 8] {
    #[cfg(target_arch = "x86_64")]
    if avx::available() {
        return avx::double_quad(a, b, c, d);
    }
    quad_lanes(a, b, c, d)
}

#[inline(always)]
fn quad_lanes(a: f64, b: f64, c: f64, d: f64) -> [f64; 8] {
    quad_lanes_choosing::<false>(a, b, c, d)
}

/// [`quad_lanes`], with `FLOAT_CHOICE` for code compiled for AVX
/// ([`double::kernel_lanes_choosing`]).
#[inline(always)]
fn quad_lanes_choosing<const FLOAT_CHOICE: bool>(a: f64, b: f64, c: f64, d: f64) -> [f64; 8] {
    let (s, k) = double::kernel_lanes_choosing::<4, FLOAT_CHOICE>(Lanes([a, b, c, d]));
    [s.0[0], s.0[1], s.0[2], s.0[3], k.0[0], k.0[1], k.0[2], k.0[3]]
}

/// f32 angles by the [`widened`] kernel, in f64 lanes.
struct Widened<const OWN: bool>;

impl<const OWN: bool> Kernel<f32, 2> for Widened<OWN> {
    #[inline(always)]
    fn lanes(x: Lanes<f32, 2>) -> (Lanes<f32, 2>, Lanes<f32, 2>) {
        let [s0, s1, c0, c1] = widened_pair(x.0[0], x.0[1]);
        (Lanes([s0, s1]), Lanes([c0, c1]))
    }
}

impl<const OWN: bool> Kernel<f32, 4> for Widened<OWN> {
    #[inline(always)]
    fn lanes(x: Lanes<f32, 4>) -> (Lanes<f32, 4>, Lanes<f32, 4>) {
        #[cfg(target_arch = "x86_64")]
        if !OWN {
            return four_lanes_in_double(x);
        }
        #[cfg(target_arch = "x86_64")]
        {
            use crate::isa::Detected;
            let [a, b, c, d] = x.0;
            // One test of what was detected: the fused kernel, the AVX one, or the dispatching
            // one (which detects).
            let r = match crate::isa::detected_level() {
                // SAFETY: `isa` detected AVX and FMA, all the fused kernel needs.
                #[allow(unsafe_code)]
                Detected::AvxFma => unsafe { fused::quad(a, b, c, d) },
                Detected::Avx => avx::widened_quad(a, b, c, d),
                Detected::Baseline => widened_quad(a, b, c, d),
            };
            let [s0, s1, s2, s3, c0, c1, c2, c3] = scalar_loads::<_, OWN, 8>(r);
            (Lanes([s0, s1, s2, s3]), Lanes([c0, c1, c2, c3]))
        }
        #[cfg(not(target_arch = "x86_64"))]
        four_lanes::<_, OWN>(x, widened_quad)
    }
}

impl<const OWN: bool> Kernel<f32, 1> for Widened<OWN> {
    #[inline(always)]
    fn lanes(x: Lanes<f32, 1>) -> (Lanes<f32, 1>, Lanes<f32, 1>) {
        let (s, c) = widened_one(x.0[0]);
        (Lanes([s]), Lanes([c]))
    }
}

/// (sin a, cos a) by the widened f32 kernel, returned in two registers (as an array, in one
/// integer register, taken apart again by the caller).
#[inline(never)]
fn widened_one(a: f32) -> (f32, f32) {
    fused_or_inline_one(a)
}

/// One angle by the fused kernel, out of line, where AVX and FMA have been detected, else by
/// the widened kernel inline: the same bits.
#[inline(always)]
fn fused_or_inline_one(a: f32) -> (f32, f32) {
    #[cfg(target_arch = "x86_64")]
    if crate::isa::detected_level() == crate::isa::Detected::AvxFma {
        // SAFETY: `isa` detected AVX and FMA, all the fused kernel needs.
        #[allow(unsafe_code)]
        return unsafe { fused::one(a) };
    }
    widened::one(a)
}

/// (sin a, sin b, cos a, cos b) by the widened f32 kernel.
#[inline(never)]
fn widened_pair(a: f32, b: f32) -> [f32; 4] {
    let (s, c) = widened::kernel_lanes(Lanes([a, b]));
    [s.0[0], s.0[1], c.0[0], c.0[1]]
}

/// Four f32 lanes of a batch of more than four, their results taken in double and each rounded
/// where it is read ([`widened::kernel_lanes_in_double`]): tiago_diffdrive's f32 b 229 → 181 ns,
/// A 105 → 94 ns, car_3r_spatial's A 38.1 → 34.4 ns (`bench/trig`). Not for batches of at most
/// four, whose results are each loaded on their own already (car_2r_custom's f took 1.46 of
/// `sincosf`'s time with it).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn four_lanes_in_double(x: Lanes<f32, 4>) -> (Lanes<f32, 4>, Lanes<f32, 4>) {
    use crate::isa::Detected;
    let [a, b, c, d] = x.0;
    let r = match crate::isa::detected_level() {
        // SAFETY: `isa` detected AVX and FMA, all the fused kernel needs.
        #[allow(unsafe_code)]
        Detected::AvxFma => unsafe { fused::quad_in_double(a, b, c, d) },
        Detected::Avx => avx::widened_quad_in_double(a, b, c, d),
        Detected::Baseline => widened_quad_in_double(a, b, c, d),
    };
    let [s0, s1, s2, s3, c0, c1, c2, c3] = r.map(|v| v as f32);
    (Lanes([s0, s1, s2, s3]), Lanes([c0, c1, c2, c3]))
}

/// [`widened_quad`] with the results in double, before their rounding to f32.
#[cfg(target_arch = "x86_64")]
#[inline(never)]
fn widened_quad_in_double(a: f32, b: f32, c: f32, d: f32) -> [f64; 8] {
    if avx::available() {
        return avx::widened_quad_in_double(a, b, c, d);
    }
    widened_quad_in_double_choosing::<false>(a, b, c, d)
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn widened_quad_in_double_choosing<const FLOAT_CHOICE: bool>(a: f32, b: f32, c: f32, d: f32) -> [f64; 8] {
    let (s, k) = widened::kernel_lanes_in_double::<4, FLOAT_CHOICE>(Lanes([a, b, c, d]));
    [s.0[0], s.0[1], s.0[2], s.0[3], k.0[0], k.0[1], k.0[2], k.0[3]]
}

/// (sin a, …, sin d, cos a, …, cos d) by the widened f32 kernel, in AVX registers where the
/// processor has them.
#[inline(never)]
fn widened_quad(a: f32, b: f32, c: f32, d: f32) -> [f32; 8] {
    #[cfg(target_arch = "x86_64")]
    if avx::available() {
        return avx::widened_quad(a, b, c, d);
    }
    widened_quad_lanes(a, b, c, d)
}

#[inline(always)]
fn widened_quad_lanes(a: f32, b: f32, c: f32, d: f32) -> [f32; 8] {
    widened_quad_lanes_choosing::<false>(a, b, c, d)
}

/// [`widened_quad_lanes`], with `FLOAT_CHOICE` for code compiled for AVX
/// ([`widened::kernel_lanes_choosing`]).
#[inline(always)]
fn widened_quad_lanes_choosing<const FLOAT_CHOICE: bool>(a: f32, b: f32, c: f32, d: f32) -> [f32; 8] {
    let (s, k) = widened::kernel_lanes_choosing::<4, FLOAT_CHOICE>(Lanes([a, b, c, d]));
    [s.0[0], s.0[1], s.0[2], s.0[3], k.0[0], k.0[1], k.0[2], k.0[3]]
}

/// The four-lane kernels compiled for AVX, called where [`crate::isa::avx`] says so. AVX adds
/// wider registers, not fused multiply–adds, so every operation rounds as in SSE2 and the
/// results are the same bits as on any other target.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod avx {
    pub(super) use crate::isa::{avx as available, detected};

    /// [`super::quad_lanes`] in AVX registers (the quadrant chosen in floating-point
    /// registers, which AVX makes the shorter); the caller has checked [`available`].
    #[inline(always)]
    pub(super) fn double_quad(a: f64, b: f64, c: f64, d: f64) -> [f64; 8] {
        // SAFETY: `available()` found AVX supported by the processor and the OS, which is all
        // `target_feature(enable = "avx")` requires; the function only computes on its
        // arguments.
        unsafe { quad(a, b, c, d) }
    }

    #[target_feature(enable = "avx")]
    unsafe fn quad(a: f64, b: f64, c: f64, d: f64) -> [f64; 8] {
        super::quad_lanes_choosing::<true>(a, b, c, d)
    }

    /// [`super::widened_quad_lanes`] in AVX registers; the caller has checked [`available`].
    #[inline(always)]
    pub(super) fn widened_quad(a: f32, b: f32, c: f32, d: f32) -> [f32; 8] {
        // SAFETY: as in `double_quad`.
        unsafe { widened(a, b, c, d) }
    }

    /// [`super::widened_quad_in_double_choosing`] in AVX registers; the caller has checked
    /// [`available`].
    #[inline(always)]
    pub(super) fn widened_quad_in_double(a: f32, b: f32, c: f32, d: f32) -> [f64; 8] {
        // SAFETY: as in `double_quad`.
        unsafe { widened_in_double(a, b, c, d) }
    }

    #[target_feature(enable = "avx")]
    unsafe fn widened_in_double(a: f32, b: f32, c: f32, d: f32) -> [f64; 8] {
        super::widened_quad_in_double_choosing::<true>(a, b, c, d)
    }

    #[target_feature(enable = "avx")]
    unsafe fn widened(a: f32, b: f32, c: f32, d: f32) -> [f32; 8] {
        super::widened_quad_lanes_choosing::<true>(a, b, c, d)
    }
}

/// Where a vector register holds four floats, the f32 kernel runs four angles per call.
#[cfg(any(target_arch = "x86_64", target_arch = "x86", target_arch = "aarch64"))]
const SINGLE_LANES: usize = 4;

#[cfg(any(target_arch = "x86_64", target_arch = "x86", target_arch = "aarch64"))]
impl Kernel<f32, 4> for Single {
    #[inline(always)]
    fn lanes(x: Lanes<f32, 4>) -> (Lanes<f32, 4>, Lanes<f32, 4>) {
        let [s0, s1, s2, s3, c0, c1, c2, c3] = single_quad(x.0[0], x.0[1], x.0[2], x.0[3]);
        (Lanes([s0, s1, s2, s3]), Lanes([c0, c1, c2, c3]))
    }
}

/// (sin a, …, sin d, cos a, …, cos d) by the f32 kernel.
#[cfg(any(target_arch = "x86_64", target_arch = "x86", target_arch = "aarch64"))]
#[inline(never)]
fn single_quad(a: f32, b: f32, c: f32, d: f32) -> [f32; 8] {
    let (s, k) = single::kernel_lanes(Lanes([a, b, c, d]));
    [s.0[0], s.0[1], s.0[2], s.0[3], k.0[0], k.0[1], k.0[2], k.0[3]]
}

/// Without vector registers (a Cortex-M4F computes lanes one after another) one angle per
/// call: four lanes would only make the kernel four times larger.
#[cfg(not(any(target_arch = "x86_64", target_arch = "x86", target_arch = "aarch64")))]
const SINGLE_LANES: usize = 1;

#[cfg(not(any(target_arch = "x86_64", target_arch = "x86", target_arch = "aarch64")))]
impl Kernel<f32, 1> for Single {
    #[inline(always)]
    fn lanes(x: Lanes<f32, 1>) -> (Lanes<f32, 1>, Lanes<f32, 1>) {
        let [s, c] = single_one(x.0[0]);
        (Lanes([s]), Lanes([c]))
    }
}

/// (sin a, cos a) by the f32 kernel.
#[cfg(not(any(target_arch = "x86_64", target_arch = "x86", target_arch = "aarch64")))]
#[inline(never)]
fn single_one(a: f32) -> [f32; 2] {
    let (s, c) = single::kernel_lanes(Lanes([a]));
    [s.0[0], c.0[0]]
}

/// The kernel over `N` angles in groups of `L` lanes (the last group padded with zeros).
#[inline(always)]
fn in_groups<F: Copy + Default, K: Kernel<F, L>, const N: usize, const L: usize>(x: [F; N]) -> [(F, F); N] {
    let mut out = [(F::default(), F::default()); N];
    let mut start = 0;
    while start < N {
        start = group::<F, K, N, L>(&x, &mut out, start);
    }
    out
}

/// One group of `L` lanes from `start` (padded with zeros past `N`); where the next starts.
#[inline(always)]
fn group<F: Copy + Default, K: Kernel<F, L>, const N: usize, const L: usize>(
    x: &[F; N],
    out: &mut [(F, F); N],
    start: usize,
) -> usize {
    let lanes = Lanes(core::array::from_fn(|k| if start + k < N { x[start + k] } else { F::default() }));
    let (s, c) = K::lanes(lanes);
    for k in 0..L {
        if start + k < N {
            out[start + k] = (s.0[k], c.0[k]);
        }
    }
    start + L
}

// An f64 function of one or two angles (G_p, the wheel speeds) gets the kernel inline on a PC:
// an integrator chains such calls (each RK4 stage's G_p needs the last stage's state), so their
// latency counts, and the call (the caller's live registers saved around it, the results
// returned through memory) made the paper's 30 s law (10) scenario 5 % slower than with glibc's
// `sincos` (6.4 ms out of line, 5.8 inline, 6.1 with glibc). It costs 3.7 s of nmm's 16.4 s
// release rebuild (f32 too: 2-4 s more). Larger batches stay out of line
// (inline there, the build was 80 % slower), and so does everything on a Cortex-M7, whose
// flash the code size matters to.
const INLINE_FEW: bool = DOUBLE_QUADS;

/// The f64 kernel inline, for one or two angles.
struct InlineDouble;

impl Kernel<f64, 2> for InlineDouble {
    #[inline(always)]
    fn lanes(x: Lanes<f64, 2>) -> (Lanes<f64, 2>, Lanes<f64, 2>) {
        double::kernel_lanes(x)
    }
}

/// The widened f32 kernel inline, for one or two angles (f32 functions of few angles on a PC,
/// as [`InlineDouble`] for f64: out of line, the call made them slower than with glibc's
/// `sincosf`).
struct InlineWidened;

impl<const L: usize> Kernel<f32, L> for InlineWidened {
    #[inline(always)]
    fn lanes(x: Lanes<f32, L>) -> (Lanes<f32, L>, Lanes<f32, L>) {
        if L == 1 {
            let (s, c) = fused_or_inline_one(x.0[0]);
            return (Lanes([s; L]), Lanes([c; L]));
        }
        widened::kernel_lanes(x)
    }
}

/// A kernel over `N` angles: where there are vector registers four lanes per call while three
/// or more remain, then two per call, and with `ONES` one for an odd last angle (the widened
/// f32 kernel on a PC, whose one-lane function is 107 instructions against the pair's 133).
/// Each lane's result depends on its own angle alone ([`double::kernel_lanes`],
/// [`widened::kernel_lanes`]), so every grouping gives the same bits.
#[inline(always)]
fn in_fours_and_twos<F, K, const N: usize, const ONES: bool>(x: [F; N]) -> [(F, F); N]
where
    F: Copy + Default,
    K: Kernel<F, 4> + Kernel<F, 2> + Kernel<F, 1>,
{
    let mut out = [(F::default(), F::default()); N];
    let mut start = 0;
    while start < N {
        start = if DOUBLE_QUADS && N - start >= 3 {
            group::<F, K, N, 4>(&x, &mut out, start)
        } else if !ONES || N - start >= 2 {
            group::<F, K, N, 2>(&x, &mut out, start)
        } else {
            group::<F, K, N, 1>(&x, &mut out, start)
        };
    }
    out
}

/// (sin xᵢ, cos xᵢ) in f64: the kernel, in groups of four and two angles; the platform
/// routine for the angles beyond ±[`double::LIMIT`] and the non-finite ones (which the kernel
/// tests for, a batch at a time).
#[inline(always)]
pub fn sin_cos_f64<const N: usize>(x: [f64; N]) -> [(f64, f64); N] {
    if INLINE_FEW && N <= 2 {
        in_groups::<f64, InlineDouble, N, 2>(x)
    } else if N <= 4 {
        // One call for the whole batch, whose results are used at once: each loaded on its own.
        in_fours_and_twos::<f64, Double<true>, N, false>(x)
    } else {
        in_fours_and_twos::<f64, Double<false>, N, false>(x)
    }
}

/// Whether [`sin_cos_f32`] runs the [`widened`] kernel, in double precision (x86 and ARM64
/// without the `single-kernel` feature), rather than [`single_sin_cos`].
// glibc's `sincosf` reduces and evaluates in double too; the pure f32 kernel's extra-precision
// reduction in f32 is what a Cortex-M4F (no double FPU) needs and a PC does not.
pub const F32_IN_F64: bool = DOUBLE_QUADS && !cfg!(feature = "single-kernel");

/// (sin xᵢ, cos xᵢ) in f32: where the processor has double-precision vector registers (x86,
/// ARM64) the [`widened`] kernel, each lane within 0.57 ulp; elsewhere, and on every target
/// with the `single-kernel` feature, [`single_sin_cos`], which a Cortex-M4F runs (so the
/// feature makes a PC reproduce the chip's f32 bits).
#[inline(always)]
pub fn sin_cos_f32<const N: usize>(x: [f32; N]) -> [(f32, f32); N] {
    if F32_IN_F64 && INLINE_FEW && N == 1 {
        in_groups::<f32, InlineWidened, N, 1>(x)
    } else if F32_IN_F64 && INLINE_FEW && N == 2 {
        in_groups::<f32, InlineWidened, N, 2>(x)
    } else if F32_IN_F64 && N <= 4 {
        in_fours_and_twos::<f32, Widened<true>, N, true>(x)
    } else if F32_IN_F64 {
        in_fours_and_twos::<f32, Widened<false>, N, true>(x)
    } else {
        single_sin_cos(x)
    }
}

/// (sin xᵢ, cos xᵢ) in f32 with no double arithmetic at all: the inline kernel, four angles
/// per vector register where there are vector registers, when every |xᵢ| ≤
/// [`single::LIMIT`], else angle by angle with a Payne–Hanek reduction for the large.
#[inline(always)]
pub fn single_sin_cos<const N: usize>(x: [f32; N]) -> [(f32, f32); N] {
    if x.iter().fold(true, |inside, v| inside & (v.abs() <= single::LIMIT)) {
        in_groups::<f32, Single, N, SINGLE_LANES>(x)
    } else {
        x.map(single::sin_cos)
    }
}

/// (sin xᵢ, cos xᵢ) from the scalar's own `sin_cos` (std's, or libm's in a no_std build).
#[inline(always)]
pub fn platform_sin_cos<T: RealField + Copy, const N: usize>(x: [T; N]) -> [(T, T); N] {
    x.map(|v| v.sin_cos())
}

/// (sin xᵢ, cos xᵢ) from the libm crate for f64 and f32 (the scalar's own `sin_cos`
/// otherwise), whether or not std is linked.
#[inline(always)]
pub fn libm_sin_cos<T: RealField + Copy, const N: usize>(x: [T; N]) -> [(T, T); N] {
    if let Some(r) = same::<_, [f64; N]>(x).and_then(|v| same(v.map(libm::sincos))) {
        return r;
    }
    if let Some(r) = same::<_, [f32; N]>(x).and_then(|v| same(v.map(libm::sincosf))) {
        return r;
    }
    x.map(|v| v.sin_cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The f32 kernel one lane at a time, as targets without vector registers run it.
    struct OneLane;

    impl Kernel<f32, 1> for OneLane {
        fn lanes(x: Lanes<f32, 1>) -> (Lanes<f32, 1>, Lanes<f32, 1>) {
            single::kernel_lanes(x)
        }
    }

    /// Uniform angles in [-1e5, 1e5) from a xorshift stream.
    #[cfg(target_arch = "x86_64")]
    fn uniform_to_1e5(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2e5 - 1e5
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_four_lane_f64_kernel_gives_the_same_bits_in_avx_and_sse2_registers() {
        if !avx::available() {
            std::eprintln!("SKIPPED: no AVX on this processor; only SSE2's kernel runs here");
            return;
        }
        let mut next = uniform_to_1e5(0x9e37_79b9_7f4a_7c15);
        for _ in 0..200_000 {
            let [a, b, c, d] = [next(), next(), next(), next() * 1e-6];
            let bits = |r: [f64; 8]| r.map(f64::to_bits);
            assert_eq!(bits(avx::double_quad(a, b, c, d)), bits(quad_lanes(a, b, c, d)), "{a} {b} {c} {d}");
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_widened_f32_kernel_gives_the_same_bits_in_avx_and_sse2_registers() {
        if !avx::available() {
            std::eprintln!("SKIPPED: no AVX on this processor; only SSE2's kernel runs here");
            return;
        }
        let mut uniform = uniform_to_1e5(0x2545_f491_4f6c_dd1d);
        let mut next = || uniform() as f32;
        for _ in 0..200_000 {
            let [a, b, c, d] = [next(), next(), next() * 1e-5, next() * 1e-5];
            let bits = |r: [f32; 8]| r.map(f32::to_bits);
            let want = bits(widened_quad_lanes(a, b, c, d));
            assert_eq!(bits(avx::widened_quad(a, b, c, d)), want, "{a} {b} {c} {d}");
            // The results left in double round to the same f32 values, in both registers' code.
            for wide in [avx::widened_quad_in_double(a, b, c, d), widened_quad_in_double_choosing::<false>(a, b, c, d)]
            {
                assert_eq!(bits(wide.map(|v| v as f32)), want, "{a} {b} {c} {d}");
            }
        }
    }

    /// The fused kernel's four lanes against the unfused kernel's (portable code), in f32 and
    /// in double rounded, and each angle alone against `widened::one`: the same bits for the
    /// batches given.
    #[cfg(target_arch = "x86_64")]
    fn fused_and_unfused_agree(batches: impl Iterator<Item = [f32; 4]>) -> usize {
        let bits = |r: [f32; 8]| r.map(f32::to_bits);
        let mut compared = 0;
        for [a, b, c, d] in batches {
            let want = bits(widened_quad_lanes(a, b, c, d));
            // SAFETY: the callers checked that the processor has AVX and FMA.
            #[allow(unsafe_code)]
            let (fused, in_double) = unsafe { (fused::quad(a, b, c, d), fused::quad_in_double(a, b, c, d)) };
            assert_eq!(bits(fused), want, "{a:e} {b:e} {c:e} {d:e}");
            assert_eq!(bits(in_double.map(|v| v as f32)), want, "{a:e} {b:e} {c:e} {d:e}");
            for x in [a, b, c, d] {
                // SAFETY: as above.
                #[allow(unsafe_code)]
                let (sin, cos) = unsafe { fused::one(x) };
                let (want_sin, want_cos) = widened::one(x);
                assert_eq!((sin.to_bits(), cos.to_bits()), (want_sin.to_bits(), want_cos.to_bits()), "{x:e} alone");
            }
            compared += 4;
        }
        compared
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_fused_f32_kernel_gives_the_bits_of_the_unfused_one() {
        if !crate::isa::fma() {
            std::eprintln!("SKIPPED: no AVX and FMA on this processor; only the unfused kernel runs here");
            return;
        }
        let mut uniform = uniform_to_1e5(0x5851_f42d_4c95_7f2d);
        let mut next = || uniform() as f32;
        // Uniform in ±1e5, small angles, NaN and beyond the range (the unfused kernel's lanes).
        let random = (0..200_000).map(|_| [next(), next() * 1e-4, next() * 1e-9, next()]);
        let special = [[f32::NAN, 1.0, -0.0, 0.0], [2e5, -1e9, f32::INFINITY, 3.0], [1e5, -1e5, 0.785, -0.786]];
        assert_eq!(fused_and_unfused_agree(random.chain(special)), 800_012);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    #[ignore = "every float to ±1e5 (2.4e9): a minute in release; run with --release -- --ignored"]
    fn every_f32_angle_gets_the_same_bits_fused_and_unfused() {
        if !crate::isa::fma() {
            std::eprintln!("SKIPPED: no AVX and FMA on this processor");
            return;
        }
        // Four consecutive floats per batch, both signs, from 0 to 1e5.
        let last = widened::LIMIT.to_bits();
        let batches = (0..=last / 4).flat_map(|k| {
            let quad = core::array::from_fn(|i| f32::from_bits((4 * k + i as u32).min(last)));
            [quad, quad.map(|v| -v)]
        });
        assert_eq!(fused_and_unfused_agree(batches), 8 * (last as usize / 4 + 1));
    }

    #[test]
    fn one_lane_and_four_lanes_give_the_same_bits() {
        let mut x = [0.0f32; 5];
        for k in 0..20_000 {
            for (i, v) in x.iter_mut().enumerate() {
                *v = (k as f32 * 0.731 + i as f32 * 17.3) % 6000.0 - 3000.0;
            }
            let one = in_groups::<f32, OneLane, 5, 1>(x);
            let four = in_groups::<f32, Single, 5, SINGLE_LANES>(x);
            let bits = |r: [(f32, f32); 5]| r.map(|(s, c)| (s.to_bits(), c.to_bits()));
            assert_eq!(bits(one), bits(four), "at {x:?}");
        }
    }
}
