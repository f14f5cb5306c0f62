//! A robot under one of the paper's laws, one period at a time: the step the simulator, the
//! firmware and its host-side twin all run, so that what is tested on a PC is what runs on
//! the chip.
//!
//! Each period has two halves: [`ClosedLoop::control`] (the law's step and, where the robot is
//! limited, what its actuators deliver: the part that runs on the robot) and
//! [`ClosedLoop::advance`] (the kinematic model integrated over the period with the command
//! held: the plant, in place of reading encoders).
//!
//! ```
//! use nmm_runtime::closed_loop::{ClosedLoop, Law, LimitMode};
//! use nmm_runtime::nalgebra::SVector;
//! use nmm_runtime::{Fixed, Pseudoinverse, Regularization, Trajectory};
//! # use nmm_runtime::{AccelerationTerms, GradientTerms, Kinematics, Shape, VelocityTerms};
//! # use nmm_runtime::nalgebra::{SMatrix, U0, U2};
//! # /// A point robot: t = q, u_m = q̇.
//! # struct Point;
//! # impl Kinematics<f64, U2, U2, U2, U0, U0, U0> for Point {
//! #     const NAME: &'static str = "point";
//! #     const CONFIGURATION: &'static [&'static str] = &["x", "y"];
//! #     const TASK: &'static [&'static str] = &["x", "y"];
//! #     fn shape(&self) -> Shape<U2, U2, U2, U0, U0, U0> { Shape::FIXED }
//! #     fn task(&self, q: &SVector<f64, 2>) -> SVector<f64, 2> { *q }
//! #     fn gp(&self, _: &SVector<f64, 2>) -> SMatrix<f64, 0, 0> { SMatrix::zeros() }
//! #     fn h(&self, _: &SVector<f64, 2>) -> f64 { 1.0 }
//! #     fn velocity_terms(&self, q: &SVector<f64, 2>) -> VelocityTerms<f64, U2, U2, U0> {
//! #         VelocityTerms { f: *q, jm: SMatrix::identity(), jpgp: SMatrix::zeros() }
//! #     }
//! #     fn gradient_terms(&self, _: &SVector<f64, 2>) -> GradientTerms<f64, U2, U2, U0, U0, U0> { unimplemented!() }
//! #     fn bounded_gradient_terms(&self, _: &SVector<f64, 2>) -> GradientTerms<f64, U2, U2, U0, U0, U0> {
//! #         unimplemented!()
//! #     }
//! #     fn acceleration_terms(&self, _: &SVector<f64, 2>, _: &SVector<f64, 2>, _: &SVector<f64, 0>)
//! #         -> AccelerationTerms<f64, U2, U2, U0, U0> { unimplemented!() }
//! # }
//! let law = Law::Pseudoinverse(Pseudoinverse {
//!     gain: SVector::repeat(5.0),
//!     regularization: Regularization::Damped { lambda: 0.0 },
//! });
//! let mut robot = ClosedLoop::new(law, LimitMode::None, &Point, 1e-3, SVector::zeros());
//! let goal = Fixed { point: SVector::from([1.0, 2.0]) };
//! robot.initialize(&Point, &goal.at(0.0).t_dot).unwrap();
//! for k in 0..2_000 {
//!     let applied = robot.control(&Point, &goal.at(k as f64 * 1e-3));
//!     assert!(!applied.failed);
//!     robot.advance(&Point, &applied);
//! }
//! assert!((robot.q - goal.point).norm() < 1e-3);
//! ```

use nalgebra::{convert, Const, DefaultAllocator, Dim, OVector, RealField, U1};

use crate::dims::{ModelStorage, TaskStorage};
use crate::kinematics::Kinematics;
use crate::laws::{Command, ControlError, Dynamic, Gradient, Pseudoinverse};
use crate::limits::{Inputs, Limits};
use crate::trajectory::Desired;

/// A law as the loop steps it: one command per period from the configuration and the desired
/// values, within `limits` where they are given (the law's `step_limited`), else the paper's
/// law (`step`). Each of [`Pseudoinverse`], [`Gradient`] and [`Dynamic`] is one, and so is
/// [`Law`], which picks one of them at run time; a fixed law keeps the others' code out of a
/// firmware image.
pub trait Controller<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim> {
    /// Sets the law's state for the start at `q` with task velocity `t_dot`; laws without
    /// state (5) and (8) have nothing to set.
    fn initialize<M, NQ: Dim, NP: Dim, NPHI: Dim>(
        &mut self,
        model: &M,
        q: &OVector<T, NQ>,
        t_dot: &OVector<T, NT>,
    ) -> Result<(), ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        let _ = (model, q, t_dot);
        Ok(())
    }

    /// One step: the command at `q` for `desired`, over a period `dt`.
    fn command<M, NQ: Dim, NP: Dim, NPHI: Dim>(
        &mut self,
        model: &M,
        q: &OVector<T, NQ>,
        desired: &Desired<T, NT>,
        dt: T,
        limits: Option<&Limits<T, NM, MP, NPHI>>,
    ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>;
}

/// Laws (5) and (8): no state, the same `step` and `step_limited` signatures.
macro_rules! velocity_level_controller {
    ($($law:ident),*) => {$(
        impl<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim> Controller<T, NT, NM, MP> for $law<T, NT>
        where
            DefaultAllocator: nalgebra::allocator::Allocator<NT>,
        {
            #[inline(always)]
            fn command<M, NQ: Dim, NP: Dim, NPHI: Dim>(
                &mut self,
                model: &M,
                q: &OVector<T, NQ>,
                desired: &Desired<T, NT>,
                dt: T,
                limits: Option<&Limits<T, NM, MP, NPHI>>,
            ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
            where
                M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
                DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
            {
                match limits {
                    Some(limits) => self.step_limited(model, q, desired, limits, dt),
                    None => self.step(model, q, desired),
                }
            }
        }
    )*};
}

velocity_level_controller!(Pseudoinverse, Gradient);

impl<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim> Controller<T, NT, NM, MP> for Dynamic<T, NT, NM, MP>
where
    DefaultAllocator:
        nalgebra::allocator::Allocator<NT> + nalgebra::allocator::Allocator<NM> + nalgebra::allocator::Allocator<MP>,
{
    fn initialize<M, NQ: Dim, NP: Dim, NPHI: Dim>(
        &mut self,
        model: &M,
        q: &OVector<T, NQ>,
        t_dot: &OVector<T, NT>,
    ) -> Result<(), ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        Dynamic::initialize(self, model, q, t_dot)
    }

    #[inline(always)]
    fn command<M, NQ: Dim, NP: Dim, NPHI: Dim>(
        &mut self,
        model: &M,
        q: &OVector<T, NQ>,
        desired: &Desired<T, NT>,
        dt: T,
        limits: Option<&Limits<T, NM, MP, NPHI>>,
    ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        match limits {
            Some(limits) => self.step_limited(model, q, desired, dt, limits),
            None => self.step(model, q, desired, dt),
        }
    }
}

/// One of the paper's laws, chosen at run time.
#[derive(Clone, Debug, PartialEq)]
pub enum Law<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim>
where
    DefaultAllocator:
        nalgebra::allocator::Allocator<NT> + nalgebra::allocator::Allocator<NM> + nalgebra::allocator::Allocator<MP>,
{
    /// Law (5), the velocity-level pseudoinverse.
    Pseudoinverse(Pseudoinverse<T, NT>),
    /// Law (8), the pseudoinverse with the manipulability gradient in the null space.
    Gradient(Gradient<T, NT>),
    /// Law (10)+(11), the dynamic extension.
    Dynamic(Dynamic<T, NT, NM, MP>),
}

impl<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize> Copy
    for Law<T, Const<NT>, Const<NM>, Const<MP>>
{
}

impl<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim> Controller<T, NT, NM, MP> for Law<T, NT, NM, MP>
where
    DefaultAllocator:
        nalgebra::allocator::Allocator<NT> + nalgebra::allocator::Allocator<NM> + nalgebra::allocator::Allocator<MP>,
{
    fn initialize<M, NQ: Dim, NP: Dim, NPHI: Dim>(
        &mut self,
        model: &M,
        q: &OVector<T, NQ>,
        t_dot: &OVector<T, NT>,
    ) -> Result<(), ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        match self {
            Law::Dynamic(d) => d.initialize(model, q, t_dot),
            _ => Ok(()),
        }
    }

    #[inline(always)]
    fn command<M, NQ: Dim, NP: Dim, NPHI: Dim>(
        &mut self,
        model: &M,
        q: &OVector<T, NQ>,
        desired: &Desired<T, NT>,
        dt: T,
        limits: Option<&Limits<T, NM, MP, NPHI>>,
    ) -> Result<Command<T, NT, NM, MP, NPHI>, ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        match self {
            Law::Pseudoinverse(l) => Controller::<T, NT, NM, MP>::command(l, model, q, desired, dt, limits),
            Law::Gradient(l) => Controller::<T, NT, NM, MP>::command(l, model, q, desired, dt, limits),
            Law::Dynamic(l) => Controller::<T, NT, NM, MP>::command(l, model, q, desired, dt, limits),
        }
    }
}

/// Who respects the robot's limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LimitMode {
    /// Nobody: the paper's law on an unlimited robot.
    #[default]
    None,
    /// The robot saturates at its bounds whatever the (paper's) law commands.
    Actuators,
    /// The law respects them (SNS, `step_limited`), and so does the robot.
    Law,
}

/// What one period's control did.
#[derive(Clone, Debug, PartialEq)]
pub struct Applied<T: RealField + Copy, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI>,
{
    /// The law's command with the inputs the actuators delivered. After a failed step: zero
    /// inputs, the true task and error, and no inversion report.
    pub command: Command<T, NT, NM, MP, NPHI>,
    /// Whether the law's step failed (a non-finite input or command) and the robot was stopped.
    pub failed: bool,
    /// How many inputs the actuators clamped to their bounds.
    pub clamped: u32,
}

impl<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize, const NPHI: usize> Copy
    for Applied<T, Const<NT>, Const<NM>, Const<MP>, Const<NPHI>>
{
}

/// A robot under a law: its configuration, its limits and the control period.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedLoop<L, T: RealField + Copy, NQ: Dim, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim>
where
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI> + nalgebra::allocator::Allocator<NQ>,
{
    /// The law and, for law (10), its state.
    pub law: L,
    /// The robot's limits (the model's unless changed).
    pub limits: Limits<T, NM, MP, NPHI>,
    /// Who respects the limits.
    pub mode: LimitMode,
    /// The control period (s).
    pub period: T,
    /// The configuration q = (q_m, p, φ).
    pub q: OVector<T, NQ>,
    /// The task size, which only the law's type names.
    task_dim: core::marker::PhantomData<NT>,
}

impl<
        L: Copy,
        T: RealField + Copy,
        const NQ: usize,
        const NT: usize,
        const NM: usize,
        const MP: usize,
        const NPHI: usize,
    > Copy for ClosedLoop<L, T, Const<NQ>, Const<NT>, Const<NM>, Const<MP>, Const<NPHI>>
{
}

impl<L, T, NQ: Dim, NT: Dim, NM: Dim, MP: Dim, NPHI: Dim> ClosedLoop<L, T, NQ, NT, NM, MP, NPHI>
where
    L: Controller<T, NT, NM, MP>,
    T: RealField + Copy,
    DefaultAllocator: TaskStorage<NT, NM, MP, NPHI> + nalgebra::allocator::Allocator<NQ>,
{
    /// A robot at `q` under `law`, with the model's limits.
    pub fn new<M, NP: Dim>(law: L, mode: LimitMode, model: &M, period: T, q: OVector<T, NQ>) -> Self
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        Self::with_limits(law, model.limits(), mode, period, q)
    }

    /// A robot at `q` under `law`, with the given limits.
    pub fn with_limits(law: L, limits: Limits<T, NM, MP, NPHI>, mode: LimitMode, period: T, q: OVector<T, NQ>) -> Self {
        ClosedLoop { law, limits, mode, period, q, task_dim: core::marker::PhantomData }
    }

    /// Law (10)'s initial inputs, the least-squares ones for `t_dot` (ū₀ = J̄† ṫ_d(0)); the
    /// other laws have no state and this does nothing.
    pub fn initialize<M, NP: Dim>(&mut self, model: &M, t_dot: &OVector<T, NT>) -> Result<(), ControlError>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        self.law.initialize(model, &self.q, t_dot)
    }

    /// One control step at the current configuration: the law's command, then what the
    /// actuators deliver of it where the robot is limited. A failed step stops the robot.
    ///
    /// Always inlined: where the caller sets `mode` just before (a firmware whose robot has
    /// one mode), the compiler keeps only that mode's code.
    #[inline(always)]
    pub fn control<M, NP: Dim>(&mut self, model: &M, desired: &Desired<T, NT>) -> Applied<T, NT, NM, MP, NPHI>
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        let (q, dt, limits) = (&self.q, self.period, &self.limits);
        let result = self.law.command(model, q, desired, dt, (self.mode == LimitMode::Law).then_some(limits));
        let failed = result.is_err();
        let mut command = result.unwrap_or_else(|_| {
            let s = model.shape();
            let task = model.task(q);
            let error = model.task_error(&desired.t, &task);
            Command { task, error, ..Command::stop_of(s.nt, s.nm, s.mp, s.nphi) }
        });
        let mut clamped = 0;
        if self.mode != LimitMode::None {
            let s = model.shape();
            let (nm, np) = (s.nm.value(), s.np.value());
            let q_m = OVector::<T, NM>::from_fn_generic(s.nm, U1, |i, _| q[i]);
            let phi = OVector::<T, NPHI>::from_fn_generic(s.nphi, U1, |i, _| q[nm + np + i]);
            let asked = Inputs { m: command.u_m, p: command.u_p, phi: command.u_phi };
            let got = limits.actuate(&q_m, &phi, &asked, dt);
            clamped = (0..asked.count()).filter(|&i| got.get(i) != asked.get(i)).count() as u32;
            (command.u_m, command.u_p, command.u_phi) = (got.m, got.p, got.phi);
        }
        Applied { command, failed, clamped }
    }

    /// The robot moved over one period with `applied`'s inputs held.
    pub fn advance<M, NP: Dim>(&mut self, model: &M, applied: &Applied<T, NT, NM, MP, NPHI>)
    where
        M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
        DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    {
        self.q = rk4(model, &self.q, &applied.command, self.period);
    }
}

/// One classical Runge–Kutta step of q̇ = (u_m, G_p(q) u_p, u_φ) over `dt` with the command
/// held (zero-order hold).
pub fn rk4<T, M, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
    model: &M,
    q: &OVector<T, NQ>,
    c: &Command<T, NT, NM, MP, NPHI>,
    dt: T,
) -> OVector<T, NQ>
where
    T: RealField + Copy,
    M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
    DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
{
    let half: T = convert(0.5);
    let sixth: T = convert(1.0 / 6.0);
    let two: T = convert(2.0);
    let f = |q: &OVector<T, NQ>| model.configuration_rate(q, &c.u_m, &c.u_p, &c.u_phi);
    let k1 = f(q);
    let k2 = f(&(q + &k1 * (dt * half)));
    let k3 = f(&(q + &k2 * (dt * half)));
    let k4 = f(&(q + &k3 * dt));
    q + (k1 + k2 * two + k3 * two + k4) * (dt * sixth)
}
