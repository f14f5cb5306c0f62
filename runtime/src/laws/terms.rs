//! Where a law step takes the model's fused terms from (`velocity_terms` and the others).
//!
//! Generated models inline their fused functions into every caller. A law step compiled for
//! AVX ([`crate::isa`]) computes them in place, so that they run in AVX too. Beside such a
//! copy, every other step (the baseline copy, the limited steps, the line search) calls one
//! shared out-of-line copy per model and scalar: otherwise each would compile the model's
//! terms again. Where there is no AVX copy, every step computes them in place.

use nalgebra::{DefaultAllocator, Dim, OVector, RealField};

use super::Measure;
use crate::dims::ModelStorage;
use crate::kinematics::{AccelerationTerms, GradientTerms, Kinematics, VelocityTerms};

/// Whether a step that is not the AVX copy computes the terms in place: where no AVX copy is
/// built beside it.
pub(super) const BASELINE_IN_PLACE: bool = !cfg!(all(target_arch = "x86_64", not(target_feature = "avx")));

/// The fused terms of the model it holds, in place (`IN_PLACE`) or by a shared out-of-line call.
pub(super) struct Terms<'a, M, const IN_PLACE: bool>(pub(super) &'a M);

impl<M, const IN_PLACE: bool> Terms<'_, M, IN_PLACE> {
    /// What law (5) needs at q.
    #[inline(always)]
    pub(super) fn velocity<T, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
        &self,
        q: &OVector<T, NQ>,
    ) -> VelocityTerms<T, NT, NM, MP>
    where
        T: RealField + Copy,
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        if IN_PLACE {
            self.0.velocity_terms(q)
        } else {
            shared_velocity(self.0, q)
        }
    }

    /// What law (8) needs at q with `measure`.
    #[inline(always)]
    pub(super) fn gradient<T, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
        &self,
        q: &OVector<T, NQ>,
        measure: Measure,
    ) -> GradientTerms<T, NT, NM, NP, NPHI, MP>
    where
        T: RealField + Copy,
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        match (measure, IN_PLACE) {
            (Measure::Manipulability, true) => self.0.gradient_terms(q),
            (Measure::Bounded, true) => self.0.bounded_gradient_terms(q),
            (Measure::Manipulability, false) => shared_gradient(self.0, q),
            (Measure::Bounded, false) => shared_bounded_gradient(self.0, q),
        }
    }

    /// What law (10) needs at (q, u_m, u_p).
    #[inline(always)]
    pub(super) fn acceleration<T, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
        &self,
        q: &OVector<T, NQ>,
        u_m: &OVector<T, NM>,
        u_p: &OVector<T, MP>,
    ) -> AccelerationTerms<T, NT, NM, NPHI, MP>
    where
        T: RealField + Copy,
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        if IN_PLACE {
            self.0.acceleration_terms(q, u_m, u_p)
        } else {
            shared_acceleration(self.0, q, u_m, u_p)
        }
    }
}

/// `$name(model, args…)`: `model.$method(args…)` out of line, one copy per model and scalar.
macro_rules! shared {
    ($name:ident, $method:ident, $ret:ty, ($($arg:ident: $ty:ty),*)) => {
        #[inline(never)]
        fn $name<T, M, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(model: &M, $($arg: $ty),*) -> $ret
        where
            T: RealField + Copy,
            M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
            DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
        {
            model.$method($($arg),*)
        }
    };
}

shared!(shared_velocity, velocity_terms, VelocityTerms<T, NT, NM, MP>, (q: &OVector<T, NQ>));
shared!(shared_gradient, gradient_terms, GradientTerms<T, NT, NM, NP, NPHI, MP>, (q: &OVector<T, NQ>));
shared!(shared_bounded_gradient, bounded_gradient_terms, GradientTerms<T, NT, NM, NP, NPHI, MP>, (q: &OVector<T, NQ>));
shared!(
    shared_acceleration,
    acceleration_terms,
    AccelerationTerms<T, NT, NM, NPHI, MP>,
    (q: &OVector<T, NQ>, u_m: &OVector<T, NM>, u_p: &OVector<T, MP>)
);
