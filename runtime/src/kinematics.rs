//! The interface between generated models and the controllers.

use nalgebra::{RealField, SMatrix, SVector, Scalar};

/// A matrix from its rows, as generated code writes it.
#[inline(always)]
pub fn matrix<T: Scalar + Copy, const R: usize, const C: usize>(rows: [[T; C]; R]) -> SMatrix<T, R, C> {
    SMatrix::from_fn(|i, j| rows[i][j])
}

/// What law (5) needs at a configuration: t = f(q), J_m and J_p G_p (J̄ in two blocks).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityTerms<T: Scalar, const NT: usize, const NM: usize, const MP: usize> {
    /// t = f(q).
    pub f: SVector<T, NT>,
    /// J_m = ∂f/∂q_m.
    pub jm: SMatrix<T, NT, NM>,
    /// J_p G_p, the driving block of J̄.
    pub jpgp: SMatrix<T, NT, MP>,
}

/// What law (8) needs: the velocity terms, G_p, H and ∇_q H split into its q_m, p and φ parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradientTerms<
    T: Scalar,
    const NT: usize,
    const NM: usize,
    const NP: usize,
    const NPHI: usize,
    const MP: usize,
> {
    /// t = f(q).
    pub f: SVector<T, NT>,
    /// J_m = ∂f/∂q_m.
    pub jm: SMatrix<T, NT, NM>,
    /// J_p G_p, the driving block of J̄.
    pub jpgp: SMatrix<T, NT, MP>,
    /// G_p(q_b).
    pub gp: SMatrix<T, NP, MP>,
    /// H = sqrt(det J̄ J̄ᵀ).
    pub h: T,
    /// ∂H/∂q_m.
    pub grad_m: SVector<T, NM>,
    /// ∂H/∂p.
    pub grad_p: SVector<T, NP>,
    /// ∂H/∂φ.
    pub grad_phi: SVector<T, NPHI>,
}

/// What law (10) needs: the velocity terms, the steering block A_φ of A = (J̄  A_φ) and b.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerationTerms<T: Scalar, const NT: usize, const NM: usize, const NPHI: usize, const MP: usize> {
    /// t = f(q).
    pub f: SVector<T, NT>,
    /// J_m = ∂f/∂q_m.
    pub jm: SMatrix<T, NT, NM>,
    /// J_p G_p, the driving block of J̄.
    pub jpgp: SMatrix<T, NT, MP>,
    /// A_φ, the steering block of A: column j is J_p (∂G_p/∂φ_j) u_p.
    pub a_phi: SMatrix<T, NT, NPHI>,
    /// b(q, u_m, u_p), the drift of eq. (9).
    pub b: SVector<T, NT>,
}

/// A generated model: q = (q_m, p, φ) with ν_q = NQ, σ_t = NT task coordinates, μ_m = NM arm
/// joints, ν_p = NP pose variables, μ_φ = NPHI steering angles and μ_p = MP driving inputs.
pub trait Kinematics<
    T: RealField + Copy,
    const NQ: usize,
    const NT: usize,
    const NM: usize,
    const NP: usize,
    const NPHI: usize,
    const MP: usize,
>
{
    /// Model name.
    const NAME: &'static str;
    /// Names of the configuration variables, in order.
    const CONFIGURATION: [&'static str; NQ];
    /// Names of the task coordinates.
    const TASK: [&'static str; NT];
    /// For a geometric pose task, the first of the three rows of t that hold the rotation
    /// vector of the end effector's orientation (and of ṫ that hold ω); `None` for tasks
    /// whose coordinates are all differences of numbers (the Euler-angle pose included).
    const ROTATION: Option<usize> = None;
    /// t = f(q_m, p).
    fn task(&self, q: &SVector<T, NQ>) -> SVector<T, NT>;
    /// G_p(q_b), so that ṗ = G_p u_p.
    fn gp(&self, q: &SVector<T, NQ>) -> SMatrix<T, NP, MP>;
    /// Manipulability H = sqrt(det J̄ J̄ᵀ).
    fn h(&self, q: &SVector<T, NQ>) -> T;
    /// What law (5) needs at q, in one pass.
    fn velocity_terms(&self, q: &SVector<T, NQ>) -> VelocityTerms<T, NT, NM, MP>;
    /// What law (8) needs at q, in one pass.
    fn gradient_terms(&self, q: &SVector<T, NQ>) -> GradientTerms<T, NT, NM, NP, NPHI, MP>;
    /// What law (8) needs with the bounded manipulability H̃ in place of H (`h`, `grad_*`).
    fn bounded_gradient_terms(&self, q: &SVector<T, NQ>) -> GradientTerms<T, NT, NM, NP, NPHI, MP>;
    /// What law (10) needs at (q, u_m, u_p), in one pass.
    fn acceleration_terms(
        &self,
        q: &SVector<T, NQ>,
        u_m: &SVector<T, NM>,
        u_p: &SVector<T, MP>,
    ) -> AccelerationTerms<T, NT, NM, NPHI, MP>;

    /// The task error e = t_d ⊖ t the laws drive to zero: t_d − t, and for a geometric pose
    /// the orientation error log(R_d Rᵀ) in the rotation rows ([`crate::so3::task_error`]).
    #[inline(always)]
    fn task_error(&self, desired: &SVector<T, NT>, t: &SVector<T, NT>) -> SVector<T, NT> {
        crate::so3::task_error(desired, t, self.rotation())
    }

    /// [`Kinematics::ROTATION`], for models that know it only at run time (an interpreter).
    #[inline(always)]
    fn rotation(&self) -> Option<usize> {
        Self::ROTATION
    }

    /// The robot's ranges and speed and acceleration bounds; unlimited unless the model says.
    fn limits(&self) -> crate::limits::Limits<T, NM, MP, NPHI> {
        crate::limits::Limits::unlimited()
    }

    /// q̇ = (u_m, G_p u_p, u_φ): the kinematic model (1)–(2).
    fn configuration_rate(
        &self,
        q: &SVector<T, NQ>,
        u_m: &SVector<T, NM>,
        u_p: &SVector<T, MP>,
        u_phi: &SVector<T, NPHI>,
    ) -> SVector<T, NQ> {
        let pose_rate = self.gp(q) * u_p;
        SVector::from_fn(|i, _| {
            if i < NM {
                u_m[i]
            } else if i < NM + NP {
                pose_rate[i - NM]
            } else {
                u_phi[i - NM - NP]
            }
        })
    }
}
