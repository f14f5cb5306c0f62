//! A model's sizes as nalgebra dimensions: `Const<N>` for generated models (fixed-size
//! matrices on the stack, no allocation), `Dyn` for models known only at run time (an
//! interpreter). The laws are written once over both.
//!
//! nalgebra needs an allocator bound for every matrix shape a generic function builds; the
//! traits here gather the shapes the laws use, so that one bound,
//! `DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>`, says them all. Every
//! combination of `Const` dimensions satisfies it, and every combination of `Dyn` ones where
//! nalgebra's `alloc` feature is on.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim};

/// A trait gathering allocator bounds, and its one implementation: `DefaultAllocator`
/// wherever it has them all (a bound on it then implies each, which a `where` clause on a
/// trait would not).
macro_rules! storage {
    ($(#[$doc:meta])* $name:ident<$($d:ident),*>: $($bound:path),+) => {
        $(#[$doc])*
        pub trait $name<$($d: Dim),*>: $($bound +)+ {}

        impl<$($d: Dim),*> $name<$($d),*> for DefaultAllocator where DefaultAllocator: $($bound +)+ {}
    };
}

storage!(
    /// Vectors over the three input blocks: μ_m = NM arm, μ_p = MP driving and μ_φ = NPHI
    /// steering inputs.
    InputStorage<NM, MP, NPHI>: Allocator<NM>, Allocator<MP>, Allocator<NPHI>
);

storage!(
    /// The shapes of one task's blocks: σ_t = NT task rows over the inputs (vectors of each
    /// size, the blocks of J̄ and A, their transposes and the σ_t × σ_t Gram matrix).
    TaskStorage<NT, NM, MP, NPHI>:
        InputStorage<NM, MP, NPHI>,
        Allocator<NT>,
        Allocator<NT, NT>,
        Allocator<NT, NM>,
        Allocator<NT, MP>,
        Allocator<NT, NPHI>,
        Allocator<NM, NT>,
        Allocator<MP, NT>,
        Allocator<NPHI, NT>
);

storage!(
    /// [`TaskStorage`] and the model's own shapes: q (ν_q = NQ), the pose p (ν_p = NP) and
    /// G_p (ν_p × μ_p) with its transpose.
    ModelStorage<NQ, NT, NM, NP, NPHI, MP>:
        TaskStorage<NT, NM, MP, NPHI>,
        Allocator<NQ>,
        Allocator<NP>,
        Allocator<NP, MP>,
        Allocator<MP, NP>
);

/// The sizes of a model, q = (q_m, p, φ): ν_q, σ_t, μ_m, ν_p, μ_φ, μ_p, each a nalgebra
/// dimension (a `Const` carries its size in its type, a `Dyn` holds it).
///
/// ```
/// use nmm_runtime::nalgebra::{Dyn, U1, U2, U3, U6};
/// use nmm_runtime::Shape;
/// // car_2r: two joints, a planar position task, one steered wheel, one driving input.
/// let car_2r: Shape<U6, U2, U2, U3, U1, U1> = Shape::FIXED;
/// assert_eq!(car_2r.inputs(), 4);
/// // A 13-joint arm with a spatial pose task on the same base, sized at run time.
/// let arm = Shape { nq: Dyn(17), nt: Dyn(6), nm: Dyn(13), np: Dyn(3), nphi: Dyn(1), mp: Dyn(1) };
/// assert_eq!(arm.inputs(), 15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape<NQ, NT, NM, NP, NPHI, MP> {
    /// ν_q, the configuration's length.
    pub nq: NQ,
    /// σ_t, the task's length.
    pub nt: NT,
    /// μ_m, the arm joints.
    pub nm: NM,
    /// ν_p, the pose variables of the base.
    pub np: NP,
    /// μ_φ, the steering angles.
    pub nphi: NPHI,
    /// μ_p, the driving inputs.
    pub mp: MP,
}

impl<const NQ: usize, const NT: usize, const NM: usize, const NP: usize, const NPHI: usize, const MP: usize>
    Shape<Const<NQ>, Const<NT>, Const<NM>, Const<NP>, Const<NPHI>, Const<MP>>
{
    /// The shape of a fixed-size model: every size in the types.
    pub const FIXED: Self = Shape { nq: Const, nt: Const, nm: Const, np: Const, nphi: Const, mp: Const };
}

impl<NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim> Shape<NQ, NT, NM, NP, NPHI, MP> {
    /// μ_u = μ_m + μ_p + μ_φ, the number of inputs.
    pub fn inputs(&self) -> usize {
        self.nm.value() + self.mp.value() + self.nphi.value()
    }
}
