//! The interface between generated models and the controllers.

use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector, RealField, SMatrix, Scalar, U1};

use crate::dims::{ModelStorage, Shape};

/// A matrix from its rows, as generated code writes it.
#[inline(always)]
pub fn matrix<T: Scalar + Copy, const R: usize, const C: usize>(rows: [[T; C]; R]) -> SMatrix<T, R, C> {
    SMatrix::from_fn(|i, j| rows[i][j])
}

/// What law (5) needs at a configuration: t = f(q), J_m and J_p G_p (J̄ in two blocks).
#[derive(Clone, Debug, PartialEq)]
pub struct VelocityTerms<T: Scalar, NT: Dim, NM: Dim, MP: Dim>
where
    DefaultAllocator: nalgebra::allocator::Allocator<NT>
        + nalgebra::allocator::Allocator<NT, NM>
        + nalgebra::allocator::Allocator<NT, MP>,
{
    /// t = f(q).
    pub f: OVector<T, NT>,
    /// J_m = ∂f/∂q_m.
    pub jm: OMatrix<T, NT, NM>,
    /// J_p G_p, the driving block of J̄.
    pub jpgp: OMatrix<T, NT, MP>,
}

impl<T: Scalar + Copy, const NT: usize, const NM: usize, const MP: usize> Copy
    for VelocityTerms<T, nalgebra::Const<NT>, nalgebra::Const<NM>, nalgebra::Const<MP>>
{
}

/// What law (8) needs: the velocity terms, G_p, H and ∇_q H split into its q_m, p and φ parts.
#[derive(Clone, Debug, PartialEq)]
pub struct GradientTerms<T: Scalar, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>
where
    DefaultAllocator: nalgebra::allocator::Allocator<NT>
        + nalgebra::allocator::Allocator<NT, NM>
        + nalgebra::allocator::Allocator<NT, MP>
        + nalgebra::allocator::Allocator<NP, MP>
        + nalgebra::allocator::Allocator<NM>
        + nalgebra::allocator::Allocator<NP>
        + nalgebra::allocator::Allocator<NPHI>,
{
    /// t = f(q).
    pub f: OVector<T, NT>,
    /// J_m = ∂f/∂q_m.
    pub jm: OMatrix<T, NT, NM>,
    /// J_p G_p, the driving block of J̄.
    pub jpgp: OMatrix<T, NT, MP>,
    /// G_p(q_b).
    pub gp: OMatrix<T, NP, MP>,
    /// H = sqrt(det J̄ J̄ᵀ).
    pub h: T,
    /// ∂H/∂q_m.
    pub grad_m: OVector<T, NM>,
    /// ∂H/∂p.
    pub grad_p: OVector<T, NP>,
    /// ∂H/∂φ.
    pub grad_phi: OVector<T, NPHI>,
}

impl<T: Scalar + Copy, const NT: usize, const NM: usize, const NP: usize, const NPHI: usize, const MP: usize> Copy
    for GradientTerms<
        T,
        nalgebra::Const<NT>,
        nalgebra::Const<NM>,
        nalgebra::Const<NP>,
        nalgebra::Const<NPHI>,
        nalgebra::Const<MP>,
    >
{
}

/// What law (10) needs: the velocity terms, the steering block A_φ of A = (J̄  A_φ) and b.
#[derive(Clone, Debug, PartialEq)]
pub struct AccelerationTerms<T: Scalar, NT: Dim, NM: Dim, NPHI: Dim, MP: Dim>
where
    DefaultAllocator: nalgebra::allocator::Allocator<NT>
        + nalgebra::allocator::Allocator<NT, NM>
        + nalgebra::allocator::Allocator<NT, MP>
        + nalgebra::allocator::Allocator<NT, NPHI>,
{
    /// t = f(q).
    pub f: OVector<T, NT>,
    /// J_m = ∂f/∂q_m.
    pub jm: OMatrix<T, NT, NM>,
    /// J_p G_p, the driving block of J̄.
    pub jpgp: OMatrix<T, NT, MP>,
    /// A_φ, the steering block of A: column j is J_p (∂G_p/∂φ_j) u_p.
    pub a_phi: OMatrix<T, NT, NPHI>,
    /// b(q, u_m, u_p), the drift of eq. (9).
    pub b: OVector<T, NT>,
}

impl<T: Scalar + Copy, const NT: usize, const NM: usize, const NPHI: usize, const MP: usize> Copy
    for AccelerationTerms<T, nalgebra::Const<NT>, nalgebra::Const<NM>, nalgebra::Const<NPHI>, nalgebra::Const<MP>>
{
}

/// A model: q = (q_m, p, φ) with ν_q = NQ, σ_t = NT task coordinates, μ_m = NM arm joints,
/// ν_p = NP pose variables, μ_φ = NPHI steering angles and μ_p = MP driving inputs, each a
/// nalgebra dimension: `Const<N>` for a generated model (`SVector<T, N>` is
/// `OVector<T, Const<N>>`), `Dyn` for one known only at run time.
pub trait Kinematics<T: RealField + Copy, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>
where
    DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
{
    /// Model name.
    const NAME: &'static str;
    /// Names of the configuration variables, in order (ν_q of them).
    const CONFIGURATION: &'static [&'static str];
    /// Names of the task coordinates (σ_t of them).
    const TASK: &'static [&'static str];
    /// For a geometric pose task, the first of the three rows of t that hold the rotation
    /// vector of the end effector's orientation (and of ṫ that hold ω); `None` for tasks
    /// whose coordinates are all differences of numbers (the Euler-angle pose included).
    const ROTATION: Option<usize> = None;
    /// The task coordinates that are angles read off atan2 (a planar pose's heading, Euler
    /// yaw, pitch and roll), one bit each (bit i for coordinate i): their errors are taken
    /// the short way, in (−π, π]. 0 (the default) for tasks of lengths only.
    const ANGLES: u64 = 0;
    /// The model's sizes ([`Shape::FIXED`] for a generated model).
    fn shape(&self) -> Shape<NQ, NT, NM, NP, NPHI, MP>;
    /// t = f(q_m, p).
    fn task(&self, q: &OVector<T, NQ>) -> OVector<T, NT>;
    /// G_p(q_b), so that ṗ = G_p u_p.
    fn gp(&self, q: &OVector<T, NQ>) -> OMatrix<T, NP, MP>;
    /// Manipulability H = sqrt(det J̄ J̄ᵀ).
    fn h(&self, q: &OVector<T, NQ>) -> T;
    /// What law (5) needs at q, in one pass.
    fn velocity_terms(&self, q: &OVector<T, NQ>) -> VelocityTerms<T, NT, NM, MP>;
    /// What law (8) needs at q, in one pass.
    fn gradient_terms(&self, q: &OVector<T, NQ>) -> GradientTerms<T, NT, NM, NP, NPHI, MP>;
    /// What law (8) needs with the bounded manipulability H̃ in place of H (`h`, `grad_*`).
    fn bounded_gradient_terms(&self, q: &OVector<T, NQ>) -> GradientTerms<T, NT, NM, NP, NPHI, MP>;
    /// What law (10) needs at (q, u_m, u_p), in one pass.
    fn acceleration_terms(
        &self,
        q: &OVector<T, NQ>,
        u_m: &OVector<T, NM>,
        u_p: &OVector<T, MP>,
    ) -> AccelerationTerms<T, NT, NM, NPHI, MP>;

    /// The task error e = t_d ⊖ t the laws drive to zero: t_d − t, for a geometric pose
    /// the orientation error log(R_d Rᵀ) in the rotation rows ([`crate::so3::task_error`]),
    /// and for an angle coordinate ([`Kinematics::ANGLES`]) t_d − t the short way, in (−π, π]:
    /// a goal 0.2 rad away across ±π is 0.2 rad away, not 2π − 0.2.
    #[inline(always)]
    fn task_error(&self, desired: &OVector<T, NT>, t: &OVector<T, NT>) -> OVector<T, NT> {
        let mut e = crate::so3::task_error(desired, t, self.rotation());
        let angles = self.angles();
        if angles != 0 {
            for (i, x) in e.iter_mut().enumerate().take(64) {
                if angles >> i & 1 == 1 {
                    *x = crate::so3::wrap_angle(*x);
                }
            }
        }
        e
    }

    /// [`Kinematics::ANGLES`], for models that know it only at run time (an interpreter).
    #[inline(always)]
    fn angles(&self) -> u64 {
        Self::ANGLES
    }

    /// [`Kinematics::ROTATION`], for models that know it only at run time (an interpreter).
    #[inline(always)]
    fn rotation(&self) -> Option<usize> {
        Self::ROTATION
    }

    /// The robot's ranges and speed and acceleration bounds; unlimited unless the model says.
    fn limits(&self) -> crate::limits::Limits<T, NM, MP, NPHI> {
        let s = self.shape();
        crate::limits::Limits::unlimited_of(s.nm, s.mp, s.nphi)
    }

    /// q̇ = (u_m, G_p u_p, u_φ): the kinematic model (1)–(2).
    fn configuration_rate(
        &self,
        q: &OVector<T, NQ>,
        u_m: &OVector<T, NM>,
        u_p: &OVector<T, MP>,
        u_phi: &OVector<T, NPHI>,
    ) -> OVector<T, NQ> {
        let pose_rate = self.gp(q) * u_p;
        let s = self.shape();
        let (nm, np) = (s.nm.value(), s.np.value());
        OVector::from_fn_generic(s.nq, U1, |i, _| {
            if i < nm {
                u_m[i]
            } else if i < nm + np {
                pose_rate[i - nm]
            } else {
                u_phi[i - nm - np]
            }
        })
    }
}
