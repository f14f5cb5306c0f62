//! The paper's control laws (5), (8) and (10)+(11), generic over models and scalars.
//!
//! Each law is a value with a `step` that takes the model, the configuration and the desired
//! values, and returns the inputs u = (u_m, u_p, u_φ) to hold until the next step. A step never
//! allocates (on a fixed-size model) and never panics; a non-finite input or intermediate
//! result gives an error and the caller should command zero velocities ([`Command::stop`]).
//!
//! The laws are generic over nalgebra dimensions (see [`crate::dims`]): the same code runs a
//! generated model on fixed-size matrices and an interpreted one on dynamically sized ones.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, DimName, OMatrix, OVector, RealField, U1};

use crate::dims::{ModelStorage, Shape, TaskStorage};
use crate::kinematics::Kinematics;
use crate::limits::{saturate, Inputs, Limits, Saturation, TaskMap};
use crate::pinv::{GramInverse, InversionReport, Regularization};
use crate::trajectory::Desired;

mod terms;
use terms::{Terms, BASELINE_IN_PLACE};

/// Why a step produced no command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlError {
    /// The configuration, a desired value or a gain is NaN or infinite.
    NonFiniteInput,
    /// The model or the inversion produced a NaN or infinite value.
    NonFiniteCommand,
}

/// Inputs to apply, and what the step saw.
#[derive(Clone, Debug, PartialEq)]
pub struct Command<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
    /// Arm joint velocities u_m.
    pub u_m: OVector<T, NM>,
    /// Driving velocities u_p.
    pub u_p: OVector<T, MP>,
    /// Steering velocities u_φ.
    pub u_phi: OVector<T, NPHI>,
    /// Task t = f(q) and error e = t_d ⊖ t (`Kinematics::task_error`) at this step.
    pub task: OVector<T, NT>,
    /// e = t_d ⊖ t: t_d − t, with the orientation error log(R_d Rᵀ) for a geometric pose.
    pub error: OVector<T, NT>,
    /// The inversion of J̄ (laws (5), (8)) or A (law (10)): σ_min, sqrt(det), filtering.
    pub inversion: InversionReport<T>,
    /// What the limits did (`step_limited`): the task scale and the inputs held at a bound.
    /// The paper's laws (`step`) report scale 1 and nothing held.
    pub saturation: Saturation<T>,
    /// α, the step size of law (8)'s null-space term (chosen by the line search if it has
    /// one); 0 for laws (5) and (10).
    pub step_size: T,
}

impl<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize, const NPHI: usize> Copy
    for Command<T, Const<NT>, Const<NM>, Const<MP>, Const<NPHI>>
{
}

impl<T: RealField + Copy, NT: DimName, NM: DimName, MP: DimName, NPHI: DimName> Command<T, NT, NM, MP, NPHI>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
    /// Zero velocities: what to send when a step fails.
    pub fn stop() -> Self {
        Self::stop_of(NT::name(), NM::name(), MP::name(), NPHI::name())
    }
}

impl<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim> Command<T, NT, NM, MP, NPHI>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
    /// [`Command::stop`] of the given sizes (σ_t, μ_m, μ_p, μ_φ).
    pub fn stop_of(nt: NT, nm: NM, mp: MP, nphi: NPHI) -> Self {
        Command {
            u_m: OVector::zeros_generic(nm, U1),
            u_p: OVector::zeros_generic(mp, U1),
            u_phi: OVector::zeros_generic(nphi, U1),
            task: OVector::zeros_generic(nt, U1),
            error: OVector::zeros_generic(nt, U1),
            inversion: InversionReport::none(),
            saturation: Saturation::none(),
            step_size: T::zero(),
        }
    }

    fn finite(&self) -> bool {
        all_finite(&self.u_m) & all_finite(&self.u_p) & all_finite(&self.u_phi)
    }

    /// Whether the inputs, the task and the error are all finite: the output-side check of
    /// laws whose every input reaches one of them through arithmetic alone.
    fn reported_finite(&self) -> bool {
        self.finite() & all_finite(&self.task) & all_finite(&self.error)
    }

    /// The command, or `NonFiniteCommand` if any input is NaN or infinite.
    fn checked(self) -> Result<Self, ControlError> {
        if self.finite() {
            Ok(self)
        } else {
            Err(ControlError::NonFiniteCommand)
        }
    }
}

/// Whether every entry is finite. Checks every entry without an early exit, so that the
/// check is a few branch-free vector operations (it runs on every input of every step).
fn all_finite<T: RealField + Copy, R: Dim, C: Dim>(m: &OMatrix<T, R, C>) -> bool
where
    DefaultAllocator: Allocator<R, C>,
{
    m.iter().fold(true, |ok, x| ok & x.is_finite())
}

fn desired_finite<T: RealField + Copy, NT: Dim>(d: &Desired<T, NT>) -> bool
where
    DefaultAllocator: Allocator<NT>,
{
    all_finite(&d.t) & all_finite(&d.t_dot) & all_finite(&d.t_ddot)
}

/// J̄ J̄ᵀ from its blocks.
fn gram2<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim>(
    jm: &OMatrix<T, NT, NM>,
    jpgp: &OMatrix<T, NT, MP>,
) -> OMatrix<T, NT, NT>
where
    DefaultAllocator: Allocator<NT, NT> + Allocator<NT, NM> + Allocator<NT, MP>,
{
    let nt = jm.shape_generic().0;
    let mut g = OMatrix::zeros_generic(nt, nt);
    add_gram(&mut g, jm);
    add_gram(&mut g, jpgp);
    mirror(g)
}

/// Adds M Mᵀ to the upper triangle of `g`: a Gram matrix is symmetric, so half its
/// products are never computed.
fn add_gram<T: RealField + Copy, R: Dim, C: Dim>(g: &mut OMatrix<T, R, R>, m: &OMatrix<T, R, C>)
where
    DefaultAllocator: Allocator<R, R> + Allocator<R, C>,
{
    let (rows, cols) = m.shape();
    for i in 0..rows {
        for j in i..rows {
            let mut sum = g[(i, j)];
            for k in 0..cols {
                sum += m[(i, k)] * m[(j, k)];
            }
            g[(i, j)] = sum;
        }
    }
}

/// `g` with its lower triangle copied from the upper one.
fn mirror<T: RealField + Copy, R: Dim>(mut g: OMatrix<T, R, R>) -> OMatrix<T, R, R>
where
    DefaultAllocator: Allocator<R, R>,
{
    for i in 0..g.nrows() {
        for j in 0..i {
            g[(i, j)] = g[(j, i)];
        }
    }
    g
}

/// The velocity-level part shared by laws (5) and (8): e = t_d ⊖ t (given) and
/// ū = J̄†(ṫ_d + F e), returned with the inverse for reuse.
struct TaskVelocity<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim>
where
    DefaultAllocator: Allocator<NT> + Allocator<NT, NT> + Allocator<NM> + Allocator<MP>,
{
    error: OVector<T, NT>,
    inverse: GramInverse<T, NT>,
    u_m: OVector<T, NM>,
    u_p: OVector<T, MP>,
}

#[inline(always)]
fn task_velocity<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim>(
    error: OVector<T, NT>,
    jm: &OMatrix<T, NT, NM>,
    jpgp: &OMatrix<T, NT, MP>,
    desired: &Desired<T, NT>,
    gain: &OVector<T, NT>,
    regularization: Regularization<T>,
) -> TaskVelocity<T, NT, NM, MP>
where
    DefaultAllocator: Allocator<NT>
        + Allocator<NT, NT>
        + Allocator<NT, NM>
        + Allocator<NT, MP>
        + Allocator<NM, NT>
        + Allocator<MP, NT>
        + Allocator<NM>
        + Allocator<MP>,
{
    let inverse = GramInverse::new(&gram2(jm, jpgp), regularization);
    let s = inverse.solve(&(&desired.t_dot + gain.component_mul(&error)));
    TaskVelocity { error, u_m: jm.transpose() * &s, u_p: jpgp.transpose() * &s, inverse }
}

/// A law's `step` and the two copies of its body (`step_here`) it chooses between: on x86-64
/// built without AVX, `step_avx`, compiled for AVX with the model's terms computed in place,
/// for f64 where [`crate::isa::avx`] says so, and `step_portable` otherwise; elsewhere the
/// body itself.
macro_rules! step_with_avx_copy {
    (
        $(#[$doc:meta])*
        [$($receiver:tt)+] <$($generic:ident $(: $bound:ident)?),+> ($model:ident, $($arg:ident: $ty:ty),+)
    ) => {
        $(#[$doc])*
        pub fn step<M, $($generic $(: $bound)?),+>(
            $($receiver)+ self,
            $model: &M,
            $($arg: $ty),+
        ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
        where
            M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
            DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
        {
            // f64 only: an f32 copy cost a second of nmm's rebuild for steps a PC runs mostly to
            // reproduce a chip's.
            #[cfg(all(target_arch = "x86_64", not(target_feature = "avx")))]
            if const { core::mem::size_of::<T>() == 8 } && crate::isa::avx() {
                // SAFETY: `isa::avx` found AVX supported by the processor and the OS, all that
                // `target_feature(enable = "avx")` requires.
                #[allow(unsafe_code)]
                return unsafe { self.step_avx($model, $($arg),+) };
            }
            self.step_portable($model, $($arg),+)
        }

        /// `step` compiled for AVX (see [`crate::isa`]).
        #[cfg(all(target_arch = "x86_64", not(target_feature = "avx")))]
        #[allow(unsafe_code)]
        #[target_feature(enable = "avx")]
        unsafe fn step_avx<M, $($generic $(: $bound)?),+>(
            $($receiver)+ self,
            $model: &M,
            $($arg: $ty),+
        ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
        where
            M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
            DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
        {
            self.step_here(Terms::<M, true>($model), $($arg),+)
        }

        /// `step` in the target's baseline instructions: beside an AVX copy out of line, so that
        /// the dispatch sets up no frame of its own.
        #[cfg_attr(all(target_arch = "x86_64", not(target_feature = "avx")), inline(never))]
        #[cfg_attr(not(all(target_arch = "x86_64", not(target_feature = "avx"))), inline(always))]
        fn step_portable<M, $($generic $(: $bound)?),+>(
            $($receiver)+ self,
            $model: &M,
            $($arg: $ty),+
        ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
        where
            M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
            DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
        {
            self.step_here(Terms::<M, BASELINE_IN_PLACE>($model), $($arg),+)
        }
    };
}

/// Law (5): u = J†(ṫ_d + F e), so u_φ ≡ 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Pseudoinverse<T: RealField + Copy, NT: Dim>
where
    DefaultAllocator: Allocator<NT>,
{
    /// Diagonal of the positive definite gain F.
    pub gain: OVector<T, NT>,
    /// How J̄† is regularised near singularities.
    pub regularization: Regularization<T>,
}

impl<T: RealField + Copy, const NT: usize> Copy for Pseudoinverse<T, Const<NT>> {}

impl<T: RealField + Copy, NT: Dim> Pseudoinverse<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    step_with_avx_copy! {
        /// One step at q toward `desired`: u = J̄†(ṫ_d + F e), u_φ = 0. Allocates nothing, never panics.
        [&] <NQ: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim> (model, q: &OVector<T, NQ>, desired: &Desired<T, NT>)
    }

    #[inline(always)]
    fn step_here<M, NQ: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim, const IN_PLACE: bool>(
        &self,
        terms: Terms<'_, M, IN_PLACE>,
        q: &OVector<T, NQ>,
        desired: &Desired<T, NT>,
    ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        let model = terms.0;
        if !all_finite(q) || !desired_finite(desired) || !all_finite(&self.gain) {
            return Err(ControlError::NonFiniteInput);
        }
        let v = terms.velocity(q);
        let tv =
            task_velocity(model.task_error(&desired.t, &v.f), &v.jm, &v.jpgp, desired, &self.gain, self.regularization);
        let cmd = Command {
            u_m: tv.u_m,
            u_p: tv.u_p,
            u_phi: OVector::zeros_generic(model.shape().nphi, U1),
            task: v.f,
            error: tv.error,
            inversion: tv.inverse.report,
            saturation: Saturation::none(),
            step_size: T::zero(),
        };
        cmd.checked()
    }
}

impl<T: RealField + Copy, NT: Dim> Pseudoinverse<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    /// Law (5) within `limits` for a control period `period` (SNS, see [`crate::limits`]):
    /// an input that would exceed its bound is held there and the task redistributed over the
    /// others; when the task velocity cannot be met the step scales it down, reporting the
    /// scale. No input of the result leaves its box; u_φ stays 0 unless a steering angle is
    /// outside its range.
    pub fn step_limited<M, NQ: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
        &self,
        model: &M,
        q: &OVector<T, NQ>,
        desired: &Desired<T, NT>,
        limits: &Limits<T, NM, MP, NPHI>,
        period: T,
    ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        if !all_finite(q) || !desired_finite(desired) || !all_finite(&self.gain) || !period.is_finite() {
            return Err(ControlError::NonFiniteInput);
        }
        let v = Terms::<M, BASELINE_IN_PLACE>(model).velocity(q);
        let shape = model.shape();
        let error = model.task_error(&desired.t, &v.f);
        let y = &desired.t_dot + self.gain.component_mul(&error);
        let map = TaskMap { m: v.jm, p: v.jpgp, phi: OMatrix::zeros_generic(shape.nt, shape.nphi) };
        let (q_m, phi) = arm_and_steering(q, &model.shape());
        let (lo, hi) = limits.velocity_box(&q_m, &phi, period);
        let s = saturate(&map, &y, &lo.zeros_like(), &lo, &hi, self.regularization);
        let cmd = Command {
            u_m: s.command.m,
            u_p: s.command.p,
            u_phi: s.command.phi,
            task: v.f,
            error,
            inversion: s.inversion,
            saturation: s.saturation,
            step_size: T::zero(),
        };
        cmd.checked()
    }
}

/// Step size of the null-space gradient term of law (8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepSize<T> {
    /// A constant α (the paper's runs use α = 1 and α = 0.25).
    Constant(T),
    /// Backtracking line search with an Armijo condition on the measure, as the paper asks
    /// ("α to be determined via line search techniques"). With u(α) the command for α and
    /// q(α) = q + τ q̇(u(α)) the configuration it reaches over the horizon τ: α = max,
    /// max·shrink, max·shrink², … (`tries` values) until
    /// H(q(α)) − H(q(0)) ≥ c τ w·(u(α) − u(0)) with w·(u(α) − u(0)) > 0, where w =
    /// (∇_m H, G_pᵀ ∇_p H, ∇_φ H) is H's gradient in the inputs, so the right-hand side is
    /// c times the increase H's first-order model predicts. If no α passes, the smallest is
    /// taken. Each try costs one evaluation of the measure (the `h` function, or the bounded
    /// one's gradient terms), plus one for u(0).
    LineSearch {
        /// The largest α tried.
        max: T,
        /// Factor α is multiplied by at each try, in (0, 1).
        shrink: T,
        /// How many α are tried.
        tries: u8,
        /// The horizon τ over which H is predicted, s (at least the control period).
        horizon: T,
        /// Armijo's constant c in (0, 1): the share of the predicted increase required.
        sufficient: T,
    },
}

/// The measure law (8) ascends in the null space.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Measure {
    /// The paper's manipulability H = sqrt(det J̄ J̄ᵀ); unbounded where G_p has a pole.
    #[default]
    Manipulability,
    /// H̃, the manipulability with G_p's columns scaled to unit length: bounded on every base
    /// of the class (docs/limits.md).
    Bounded,
}

/// Law (8): u = (J̄†(ṫ_d + F e) + α P̄ (∇_{q_m}H, G_pᵀ ∇_p H),  α ∇_φ H).
#[derive(Clone, Debug, PartialEq)]
pub struct Gradient<T: RealField + Copy, NT: Dim>
where
    DefaultAllocator: Allocator<NT>,
{
    /// Diagonal of the positive definite gain F.
    pub gain: OVector<T, NT>,
    /// The step size α of the null-space term.
    pub step: StepSize<T>,
    /// How J̄† is regularised near singularities.
    pub regularization: Regularization<T>,
    /// H (the paper) or the bounded H̃.
    pub measure: Measure,
}

impl<T: RealField + Copy, const NT: usize> Copy for Gradient<T, Const<NT>> {}

/// Law (8)'s command as a function of the step size α: the task part plus α times the
/// projected gradient P̄ w̄.
#[derive(Clone)]
struct ProjectedGradient<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim>
where
    DefaultAllocator: Allocator<NT> + Allocator<NM> + Allocator<MP> + Allocator<NPHI>,
{
    task_m: OVector<T, NM>,
    task_p: OVector<T, MP>,
    null_m: OVector<T, NM>,
    null_p: OVector<T, MP>,
    w_phi: OVector<T, NPHI>,
    task: OVector<T, NT>,
    error: OVector<T, NT>,
    inversion: InversionReport<T>,
}

impl<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim> ProjectedGradient<T, NT, NM, MP, NPHI>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
    #[inline(always)]
    fn at(&self, alpha: T) -> Command<T, NT, NM, MP, NPHI> {
        Command {
            u_m: &self.task_m + &self.null_m * alpha,
            u_p: &self.task_p + &self.null_p * alpha,
            u_phi: &self.w_phi * alpha,
            task: self.task.clone(),
            error: self.error.clone(),
            inversion: self.inversion,
            saturation: Saturation::none(),
            step_size: alpha,
        }
    }
}

impl<T: RealField + Copy, NT: Dim> Gradient<T, NT>
where
    DefaultAllocator: Allocator<NT>,
{
    step_with_avx_copy! {
        /// One step of law (8) at q toward `desired`. Allocates nothing, never panics.
        [&] <NQ: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim> (model, q: &OVector<T, NQ>, desired: &Desired<T, NT>)
    }

    #[inline(always)]
    fn step_here<M, NQ: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim, const IN_PLACE: bool>(
        &self,
        terms: Terms<'_, M, IN_PLACE>,
        q: &OVector<T, NQ>,
        desired: &Desired<T, NT>,
    ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        let model = terms.0;
        // No check up front: q reaches the task, t_d the error, ṫ_d, F and α the inputs, all
        // by arithmetic, so a non-finite one shows in the outputs (checked at the end).
        let g = terms.gradient(q, self.measure);
        let TaskVelocity { error, inverse: inv, u_m: task_m, u_p: task_p } =
            task_velocity(model.task_error(&desired.t, &g.f), &g.jm, &g.jpgp, desired, &self.gain, self.regularization);
        // ∇H is unbounded where H = 0; there the null-space term is dropped.
        // Entry by entry: a choice between whole vectors became a choice of the slot to load
        // them from, read in wider loads than it was written in (a stall).
        let gradient_ok = all_finite(&g.grad_m) & all_finite(&g.grad_p) & all_finite(&g.grad_phi);
        let kept = |x: T| if gradient_ok { x } else { T::zero() };
        let (w_m, w_p, w_phi) = (g.grad_m.map(kept), (g.gp.transpose() * &g.grad_p).map(kept), g.grad_phi.map(kept));
        // P̄ w̄ = w̄ − J̄† J̄ w̄.
        let back = inv.solve(&(&g.jm * &w_m + &g.jpgp * &w_p));
        let (null_m, null_p) = (&w_m - g.jm.transpose() * &back, &w_p - g.jpgp.transpose() * &back);
        let projected = ProjectedGradient {
            task_m,
            task_p,
            null_m,
            null_p,
            w_phi: w_phi.clone(),
            task: g.f,
            error,
            inversion: inv.report,
        };
        let checked = |cmd: Command<T, NT, NM, MP, NPHI>| {
            if cmd.reported_finite() {
                Ok(cmd)
            } else {
                Err(self.failure(q, desired))
            }
        };
        match self.step {
            StepSize::Constant(alpha) => checked(projected.at(alpha)),
            StepSize::LineSearch { .. } => {
                // The out-of-line search gets copies: values whose address escapes stay in
                // memory, and the constant step would read them back from there, in wider
                // loads than they were written in (a stall).
                let (owned, w) = (projected.clone(), (w_m.clone(), w_p.clone(), w_phi.clone()));
                checked(self.line_search(model, q, (&w.0, &w.1, &w.2), move |alpha| owned.at(alpha)))
            }
        }
    }

    /// Why a step failed: a non-finite input (ẗ_d is not one of law (8)'s) or else the
    /// model or the inversion. Off the hot path.
    #[cold]
    #[inline(never)]
    fn failure<NQ: Dim>(&self, q: &OVector<T, NQ>, desired: &Desired<T, NT>) -> ControlError
    where
        DefaultAllocator: Allocator<NQ>,
    {
        let alpha_ok = match self.step {
            StepSize::Constant(alpha) => alpha.is_finite(),
            StepSize::LineSearch { max, shrink, horizon, sufficient, .. } => {
                max.is_finite() & shrink.is_finite() & horizon.is_finite() & sufficient.is_finite()
            }
        };
        let used = all_finite(q) & all_finite(&desired.t) & all_finite(&desired.t_dot) & all_finite(&self.gain);
        if used & alpha_ok {
            ControlError::NonFiniteCommand
        } else {
            ControlError::NonFiniteInput
        }
    }

    /// The command of [`StepSize::LineSearch`]'s rule; `command(α)` gives u(α), `w` is H's
    /// gradient in the inputs. The command's `step_size` is the α chosen.
    #[allow(clippy::type_complexity)]
    fn line_search<M, NQ: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
        &self,
        model: &M,
        q: &OVector<T, NQ>,
        w: (&OVector<T, NM>, &OVector<T, MP>, &OVector<T, NPHI>),
        command: impl Fn(T) -> Command<T, NT, NM, MP, NPHI>,
    ) -> Command<T, NT, NM, MP, NPHI>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        let StepSize::LineSearch { max, shrink, tries, horizon, sufficient } = self.step else {
            return command(T::zero());
        };
        let ahead = |c: &Command<T, NT, NM, MP, NPHI>| {
            self.measure_at(model, &(q + model.configuration_rate(q, &c.u_m, &c.u_p, &c.u_phi) * horizon))
        };
        let still = command(T::zero());
        let base = ahead(&still);
        let mut alpha = max;
        let mut last = None;
        for _ in 0..tries.max(1) {
            let c = command(alpha);
            let predicted = (w.0.dot(&(&c.u_m - &still.u_m))
                + w.1.dot(&(&c.u_p - &still.u_p))
                + w.2.dot(&(&c.u_phi - &still.u_phi)))
                * horizon;
            let h = ahead(&c);
            if predicted > T::zero() && h.is_finite() && h - base >= sufficient * predicted {
                return c;
            }
            last = Some(c);
            alpha *= shrink;
        }
        last.unwrap_or(still)
    }

    fn measure_at<M, NQ: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(&self, model: &M, q: &OVector<T, NQ>) -> T
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        match self.measure {
            Measure::Manipulability => model.h(q),
            Measure::Bounded => Terms::<M, BASELINE_IN_PLACE>(model).gradient(q, Measure::Bounded).h,
        }
    }

    /// Law (8) within `limits` for a control period `period` (SNS, see [`crate::limits`]):
    /// the gradient term is kept in the null space of the free inputs, an input that would
    /// exceed its bound is held there, and when the task velocity cannot be met the step
    /// scales it down, reporting the scale. With a line search each α is tried with the
    /// limits applied. No input of the result leaves its box.
    pub fn step_limited<M, NQ: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
        &self,
        model: &M,
        q: &OVector<T, NQ>,
        desired: &Desired<T, NT>,
        limits: &Limits<T, NM, MP, NPHI>,
        period: T,
    ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        if !all_finite(q) || !desired_finite(desired) || !all_finite(&self.gain) || !period.is_finite() {
            return Err(ControlError::NonFiniteInput);
        }
        let g = Terms::<M, BASELINE_IN_PLACE>(model).gradient(q, self.measure);
        let shape = model.shape();
        let error = model.task_error(&desired.t, &g.f);
        let y = &desired.t_dot + self.gain.component_mul(&error);
        let gradient_ok = all_finite(&g.grad_m) && all_finite(&g.grad_p) && all_finite(&g.grad_phi);
        let w = if gradient_ok {
            Inputs { m: g.grad_m.clone(), p: g.gp.transpose() * &g.grad_p, phi: g.grad_phi.clone() }
        } else {
            Inputs::zeros_of(shape.nm, shape.mp, shape.nphi)
        };
        let map = TaskMap { m: g.jm, p: g.jpgp, phi: OMatrix::zeros_generic(shape.nt, shape.nphi) };
        let (q_m, phi) = arm_and_steering(q, &model.shape());
        let (lo, hi) = limits.velocity_box(&q_m, &phi, period);
        let command = |alpha: T| {
            let s = saturate(
                &map,
                &y,
                &Inputs { m: &w.m * alpha, p: &w.p * alpha, phi: &w.phi * alpha },
                &lo,
                &hi,
                self.regularization,
            );
            Command {
                u_m: s.command.m,
                u_p: s.command.p,
                u_phi: s.command.phi,
                task: g.f.clone(),
                error: error.clone(),
                inversion: s.inversion,
                saturation: s.saturation,
                step_size: alpha,
            }
        };
        let cmd = match self.step {
            StepSize::Constant(alpha) => command(alpha),
            StepSize::LineSearch { .. } => self.line_search(model, q, (&w.m, &w.p, &w.phi), command),
        };
        cmd.checked()
    }
}

/// q_m and φ: the first μ_m entries of q and the μ_φ after the pose.
#[allow(clippy::type_complexity)]
fn arm_and_steering<T: RealField + Copy, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
    q: &OVector<T, NQ>,
    s: &Shape<NQ, NT, NM, NP, NPHI, MP>,
) -> (OVector<T, NM>, OVector<T, NPHI>)
where
    DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
{
    let start = s.nm.value() + s.np.value();
    (OVector::from_fn_generic(s.nm, U1, |i, _| q[i]), OVector::from_fn_generic(s.nphi, U1, |i, _| q[start + i]))
}

/// Law (10)+(11): dynamic feedback linearisation with controller state (u_m, u_p).
///
/// (u̇_m, u̇_p, u_φ) = A†(ẗ_d + F_D ė + F_P e − b) + (I − A†A) z, z = (−D_m u_m, −D_p u_p, 0);
/// the state is integrated with the control period.
#[derive(Clone, Debug, PartialEq)]
pub struct Dynamic<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim>
where
    DefaultAllocator: Allocator<NT> + Allocator<NM> + Allocator<MP>,
{
    /// Diagonal of F_P, the gain on e.
    pub kp: OVector<T, NT>,
    /// Diagonal of F_D, the gain on ė.
    pub kd: OVector<T, NT>,
    /// Diagonal of D_m, the arm damping of eq. (11).
    pub dm: OVector<T, NM>,
    /// Diagonal of D_p, the base damping of eq. (11).
    pub dp: OVector<T, MP>,
    /// How A† is regularised near singularities.
    pub regularization: Regularization<T>,
    /// Controller state: the arm velocities u_m currently applied.
    pub u_m: OVector<T, NM>,
    /// Controller state: the driving velocities u_p currently applied.
    pub u_p: OVector<T, MP>,
}

impl<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize> Copy
    for Dynamic<T, Const<NT>, Const<NM>, Const<MP>>
{
}

impl<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim> Dynamic<T, NT, NM, MP>
where
    DefaultAllocator: Allocator<NT> + Allocator<NM> + Allocator<MP>,
{
    /// Sets the state to match the desired task velocity: (u_m, u_p) = J̄† ṫ_d (the paper's
    /// suggestion).
    pub fn initialize<M, NQ: Dim, NP: Dim, NPHI: Dim>(
        &mut self,
        model: &M,
        q: &OVector<T, NQ>,
        t_dot: &OVector<T, NT>,
    ) -> Result<(), ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        if !all_finite(q) || !all_finite(t_dot) {
            return Err(ControlError::NonFiniteInput);
        }
        let v = Terms::<M, BASELINE_IN_PLACE>(model).velocity(q);
        let s = GramInverse::new(&gram2(&v.jm, &v.jpgp), self.regularization).solve(t_dot);
        let (u_m, u_p) = (v.jm.transpose() * &s, v.jpgp.transpose() * &s);
        if !all_finite(&u_m) || !all_finite(&u_p) {
            return Err(ControlError::NonFiniteCommand);
        }
        (self.u_m, self.u_p) = (u_m, u_p);
        Ok(())
    }

    step_with_avx_copy! {
        /// One step: the command to hold for `dt` (the current state and the new u_φ), then the
        /// state advanced by `dt`. On error the state is left unchanged.
        [&mut] <NQ: Dim, NP: Dim, NPHI: Dim> (model, q: &OVector<T, NQ>, desired: &Desired<T, NT>, dt: T)
    }

    #[inline(always)]
    fn step_here<M, NQ: Dim, NP: Dim, NPHI: Dim, const IN_PLACE: bool>(
        &mut self,
        terms: Terms<'_, M, IN_PLACE>,
        q: &OVector<T, NQ>,
        desired: &Desired<T, NT>,
        dt: T,
    ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        let model = terms.0;
        // No check up front: every input reaches the task, the error, u_φ or the next state
        // by arithmetic alone (0 · NaN is NaN), so the outputs are checked at the end.
        let k = terms.acceleration(q, &self.u_m, &self.u_p);
        let error = model.task_error(&desired.t, &k.f);
        let error_dot = &desired.t_dot - (&k.jm * &self.u_m + &k.jpgp * &self.u_p);
        let r = &desired.t_ddot + self.kd.component_mul(&error_dot) + self.kp.component_mul(&error) - &k.b;
        let nt = k.f.shape_generic().0;
        let mut gram = OMatrix::zeros_generic(nt, nt);
        add_gram(&mut gram, &k.jm);
        add_gram(&mut gram, &k.jpgp);
        add_gram(&mut gram, &k.a_phi);
        let gram = mirror(gram);
        let inv = GramInverse::new(&gram, self.regularization);
        let (z_m, z_p) = (-self.dm.component_mul(&self.u_m), -self.dp.component_mul(&self.u_p));
        // A† r + z − A† A z, with A z = J_m z_m + J_p G_p z_p (z_φ = 0).
        let s = inv.solve(&(r - (&k.jm * &z_m + &k.jpgp * &z_p)));
        let (du_m, du_p) = (k.jm.transpose() * &s + z_m, k.jpgp.transpose() * &s + z_p);
        let u_phi = k.a_phi.transpose() * &s;
        let (next_m, next_p) = (&self.u_m + du_m * dt, &self.u_p + du_p * dt);
        let cmd = Command {
            u_m: self.u_m.clone(),
            u_p: self.u_p.clone(),
            u_phi,
            task: k.f,
            error,
            inversion: inv.report,
            saturation: Saturation::none(),
            step_size: T::zero(),
        };
        if !(cmd.reported_finite() & all_finite(&next_m) & all_finite(&next_p)) {
            return Err(self.failure(q, desired, dt));
        }
        (self.u_m, self.u_p) = (next_m, next_p);
        Ok(cmd)
    }

    /// Why a step failed: a non-finite input (q, a desired value, a gain, dt or the state)
    /// or else the model or the inversion. Off the hot path.
    #[cold]
    #[inline(never)]
    fn failure<NQ: Dim>(&self, q: &OVector<T, NQ>, desired: &Desired<T, NT>, dt: T) -> ControlError
    where
        DefaultAllocator: Allocator<NQ>,
    {
        let gains = all_finite(&self.kp) & all_finite(&self.kd) & all_finite(&self.dm) & all_finite(&self.dp);
        let state = all_finite(&self.u_m) & all_finite(&self.u_p);
        if all_finite(q) & desired_finite(desired) & gains & state & dt.is_finite() {
            ControlError::NonFiniteCommand
        } else {
            ControlError::NonFiniteInput
        }
    }

    /// Law (10)+(11) within `limits` (SNS at acceleration level, see [`crate::limits`]): the
    /// accelerations u̇_m, u̇_p within their bounds and such that the state u + u̇ dt respects
    /// the speed bounds and can still brake before each joint's range ends; u_φ within its
    /// rate bound and range. An input that would exceed its box is held at the bound and the
    /// task redistributed; when the task acceleration cannot be met it is scaled down, and
    /// the step reports the scale. The command applied now (the current state) was within
    /// bounds when it was chosen. On error the state is left unchanged.
    pub fn step_limited<M, NQ: Dim, NP: Dim, NPHI: Dim>(
        &mut self,
        model: &M,
        q: &OVector<T, NQ>,
        desired: &Desired<T, NT>,
        dt: T,
        limits: &Limits<T, NM, MP, NPHI>,
    ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        let gains_ok = all_finite(&self.kp) & all_finite(&self.kd) & all_finite(&self.dm) & all_finite(&self.dp);
        if !(all_finite(q) & desired_finite(desired) & gains_ok & dt.is_finite()) {
            return Err(ControlError::NonFiniteInput);
        }
        // A state from `initialize` (or set by hand) may exceed the speed bounds: it is applied
        // clamped to them.
        self.u_m = self.u_m.zip_zip_map(&limits.arm_velocity, &limits.arm_velocity, |u, v, _| u.max(-v).min(v));
        self.u_p = self.u_p.zip_zip_map(&limits.drive_velocity, &limits.drive_velocity, |u, v, _| u.max(-v).min(v));
        let k = Terms::<M, BASELINE_IN_PLACE>(model).acceleration(q, &self.u_m, &self.u_p);
        let error = model.task_error(&desired.t, &k.f);
        let error_dot = &desired.t_dot - (&k.jm * &self.u_m + &k.jpgp * &self.u_p);
        let r = &desired.t_ddot + self.kd.component_mul(&error_dot) + self.kp.component_mul(&error) - &k.b;
        let z = Inputs {
            m: -self.dm.component_mul(&self.u_m),
            p: -self.dp.component_mul(&self.u_p),
            phi: OVector::zeros_generic(model.shape().nphi, U1),
        };
        let map = TaskMap { m: k.jm, p: k.jpgp, phi: k.a_phi };
        let (q_m, phi) = arm_and_steering(q, &model.shape());
        let (lo, hi) = limits.acceleration_box(&q_m, &phi, &self.u_m, &self.u_p, dt);
        let s = saturate(&map, &r, &z, &lo, &hi, self.regularization);
        let (next_m, next_p) = (&self.u_m + &s.command.m * dt, &self.u_p + &s.command.p * dt);
        let cmd = Command {
            u_m: self.u_m.clone(),
            u_p: self.u_p.clone(),
            u_phi: s.command.phi,
            task: k.f,
            error,
            inversion: s.inversion,
            saturation: s.saturation,
            step_size: T::zero(),
        };
        if !(cmd.finite() & all_finite(&next_m) & all_finite(&next_p)) {
            return Err(ControlError::NonFiniteCommand);
        }
        (self.u_m, self.u_p) = (next_m, next_p);
        Ok(cmd)
    }
}
