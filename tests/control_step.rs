//! A control step allocates nothing, and a NaN or infinite input gives an error value (and
//! the simulator then commands zero velocities), never NaN commands.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nmm::models::car_2r::Model;
use nmm::runtime::nalgebra::{Const, SVector, Vector2, U1, U2, U3, U6};
use nmm::runtime::{ControlError, Desired, Dynamic, Gradient, Pseudoinverse, Regularization, StepSize};

/// Counts the allocations of the current thread only: the test harness runs other tests on
/// other threads at the same time.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const REG: Regularization<f64> = Regularization::Filtering { epsilon: 0.2, lambda_max: 0.2 };

fn desired() -> Desired<f64, U2> {
    Desired { t: Vector2::new(1.0, -1.0), t_dot: Vector2::new(0.1, 0.2), t_ddot: Vector2::new(0.0, 0.01) }
}

fn dynamic() -> Dynamic<f64, U2, U2, U1> {
    Dynamic {
        kp: Vector2::repeat(1.0),
        kd: Vector2::repeat(2.0),
        dm: Vector2::repeat(1.0),
        dp: SVector::repeat(1.0),
        regularization: REG,
        u_m: Vector2::new(0.1, -0.2),
        u_p: SVector::repeat(0.3),
    }
}

#[test]
fn a_step_of_each_law_allocates_nothing() {
    let model = Model::<f64>::default();
    let q = SVector::<f64, 6>::from([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    let d = desired();
    let law5 = Pseudoinverse { gain: Vector2::repeat(0.5), regularization: REG };
    let law8 = Gradient {
        gain: Vector2::repeat(0.5),
        step: StepSize::Constant(1.0),
        regularization: REG,
        measure: Default::default(),
    };
    let law8ls = Gradient {
        gain: Vector2::repeat(0.5),
        step: StepSize::LineSearch { max: 1.0, shrink: 0.5, tries: 4, horizon: 1e-3, sufficient: 0.5 },
        regularization: REG,
        measure: Default::default(),
    };
    let mut law10 = dynamic();
    let before = ALLOCATIONS.with(Cell::get);
    let mut sink = 0.0f64;
    for _ in 0..1000 {
        sink += law5.step(&model, &q, &d).unwrap().u_m[0];
        sink += law8.step(&model, &q, &d).unwrap().u_phi[0];
        sink += law8ls.step(&model, &q, &d).unwrap().u_phi[0];
        sink += law10.step(&model, &q, &d, 1e-3).unwrap().u_phi[0];
    }
    let after = ALLOCATIONS.with(Cell::get);
    assert!(sink.is_finite());
    // The counter does see allocations on this thread.
    drop(std::hint::black_box(vec![1u8]));
    assert_eq!(ALLOCATIONS.with(Cell::get), after + 1);
    assert_eq!(after - before, 0, "allocations in 4000 control steps");
}

#[test]
fn non_finite_inputs_give_an_error_not_nan_commands() {
    let model = Model::<f64>::default();
    let q = SVector::<f64, 6>::from([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    let law5 = Pseudoinverse { gain: Vector2::repeat(0.5), regularization: REG };
    let law8 = Gradient {
        gain: Vector2::repeat(0.5),
        step: StepSize::Constant(1.0),
        regularization: REG,
        measure: Default::default(),
    };
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut bad_q = q;
        bad_q[4] = bad;
        let mut bad_d = desired();
        bad_d.t_dot[1] = bad;
        for (qq, dd) in [(bad_q, desired()), (q, bad_d)] {
            assert_eq!(law5.step(&model, &qq, &dd), Err(ControlError::NonFiniteInput));
            assert_eq!(law8.step(&model, &qq, &dd), Err(ControlError::NonFiniteInput));
            let mut law10 = dynamic();
            let state = (law10.u_m, law10.u_p);
            assert_eq!(law10.step(&model, &qq, &dd, 1e-3), Err(ControlError::NonFiniteInput));
            assert_eq!((law10.u_m, law10.u_p), state, "a failed step leaves the state alone");
        }
        let bad_gain = Pseudoinverse { gain: Vector2::new(0.5, bad), regularization: REG };
        assert_eq!(bad_gain.step(&model, &q, &desired()), Err(ControlError::NonFiniteInput));
    }
}

#[test]
fn every_input_of_laws_8_and_10_is_checked_on_the_output_side() {
    // The steps check their outputs, not their inputs: each input, made non-finite alone,
    // must still reach an output and be reported as the input's fault.
    let model = Model::<f64>::default();
    let q = SVector::<f64, 6>::from([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    let law8 = Gradient {
        gain: Vector2::repeat(0.5),
        step: StepSize::Constant(1.0),
        regularization: REG,
        measure: Default::default(),
    };
    assert!(law8.step(&model, &q, &desired()).is_ok());
    assert!(dynamic().step(&model, &q, &desired(), 1e-3).is_ok());
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        // 6 configuration entries, then t, ṫ and ẗ (2 each).
        for i in 0..12 {
            let (mut qq, mut dd) = (q, desired());
            match i {
                0..=5 => qq[i] = bad,
                6..=7 => dd.t[i - 6] = bad,
                8..=9 => dd.t_dot[i - 8] = bad,
                _ => dd.t_ddot[i - 10] = bad,
            }
            if i < 10 {
                assert_eq!(law8.step(&model, &qq, &dd), Err(ControlError::NonFiniteInput), "law 8, input {i}");
            } else {
                assert!(law8.step(&model, &qq, &dd).is_ok(), "law (8) does not use ẗ_d");
            }
            let mut law10 = dynamic();
            assert_eq!(law10.step(&model, &qq, &dd, 1e-3), Err(ControlError::NonFiniteInput), "law 10, input {i}");
            assert_eq!((law10.u_m, law10.u_p), (dynamic().u_m, dynamic().u_p));
        }
        for i in 0..10 {
            let mut law10 = dynamic();
            let mut dt = 1e-3;
            match i {
                0..=1 => law10.kp[i] = bad,
                2..=3 => law10.kd[i - 2] = bad,
                4..=5 => law10.dm[i - 4] = bad,
                6 => law10.dp[0] = bad,
                7..=8 => law10.u_m[i - 7] = bad,
                _ => dt = bad,
            }
            // Bit patterns, so that a NaN in the state compares equal to itself.
            let bits = |l: &Dynamic<f64, U2, U2, U1>| (l.u_m.map(f64::to_bits), l.u_p.map(f64::to_bits));
            let state = bits(&law10);
            assert_eq!(law10.step(&model, &q, &desired(), dt), Err(ControlError::NonFiniteInput), "law 10, gain {i}");
            assert_eq!(bits(&law10), state, "a failed step leaves the state alone");
        }
        let bad_alpha = Gradient { step: StepSize::Constant(bad), ..law8 };
        assert_eq!(bad_alpha.step(&model, &q, &desired()), Err(ControlError::NonFiniteInput));
    }
}

#[test]
fn law10_with_the_base_at_rest_uses_j_and_never_turns_the_wheels() {
    // With u_p = 0 the steering block of A vanishes and A collapses to J (Sect. IV).
    let model = Model::<f64>::default();
    let q = SVector::<f64, 6>::from([0.1, 0.7, 0.3, 0.4, 0.5, 0.6]);
    let mut law10 = dynamic();
    law10.u_p = SVector::zeros();
    let c = law10.step(&model, &q, &desired(), 1e-3).unwrap();
    assert_eq!(c.u_phi[0], 0.0);
    assert!(c.inversion.sqrt_det() > 0.1, "J has full rank here, so A does too");
}

/// Runs every law on `model` at `q` 250 times and returns the allocations counted.
fn allocations_of_every_law<
    M,
    const NQ: usize,
    const NT: usize,
    const NM: usize,
    const NP: usize,
    const NPHI: usize,
    const MP: usize,
>(
    model: &M,
    q: SVector<f64, NQ>,
) -> usize
where
    M: nmm::runtime::Kinematics<f64, Const<NQ>, Const<NT>, Const<NM>, Const<NP>, Const<NPHI>, Const<MP>>,
{
    let t = model.task(&q);
    let d = Desired { t: t.add_scalar(0.05), t_dot: SVector::repeat(0.1), t_ddot: SVector::repeat(0.01) };
    let law5 = Pseudoinverse { gain: SVector::<f64, NT>::repeat(0.5), regularization: REG };
    let law8 = Gradient {
        gain: SVector::<f64, NT>::repeat(0.5),
        step: StepSize::Constant(1.0),
        regularization: REG,
        measure: Default::default(),
    };
    let law8ls = Gradient {
        gain: SVector::<f64, NT>::repeat(0.5),
        step: StepSize::LineSearch { max: 1.0, shrink: 0.5, tries: 4, horizon: 1e-3, sufficient: 0.5 },
        regularization: nmm::runtime::Regularization::Damped { lambda: 0.05 },
        measure: Default::default(),
    };
    let mut law10 = Dynamic {
        kp: SVector::<f64, NT>::repeat(1.0),
        kd: SVector::repeat(2.0),
        dm: SVector::<f64, NM>::repeat(1.0),
        dp: SVector::<f64, MP>::repeat(1.0),
        regularization: REG,
        u_m: SVector::repeat(0.1),
        u_p: SVector::repeat(0.3),
    };
    let before = ALLOCATIONS.with(Cell::get);
    let mut sink = 0.0f64;
    for _ in 0..250 {
        sink += law5.step(model, &q, &d).map_or(f64::NAN, |c| c.u_m[0]);
        sink += law8.step(model, &q, &d).map_or(f64::NAN, |c| c.u_m[0]);
        sink += law8ls.step(model, &q, &d).map_or(f64::NAN, |c| c.u_m[0]);
        sink += law10.step(model, &q, &d, 1e-3).map_or(f64::NAN, |c| c.u_m[0]);
    }
    let limits = model.limits();
    let law8b = Gradient { measure: nmm::runtime::Measure::Bounded, ..law8 };
    for _ in 0..250 {
        sink += law5.step_limited(model, &q, &d, &limits, 1e-3).map_or(f64::NAN, |c| c.u_m[0]);
        sink += law8b.step_limited(model, &q, &d, &limits, 1e-3).map_or(f64::NAN, |c| c.u_m[0]);
        sink += law8ls.step_limited(model, &q, &d, &limits, 1e-3).map_or(f64::NAN, |c| c.u_m[0]);
        sink += law10.step_limited(model, &q, &d, 1e-3, &limits).map_or(f64::NAN, |c| c.u_m[0]);
    }
    // Tight limits, so that inputs saturate and the task is scaled: the linear program runs.
    let mut tight = limits;
    tight.arm_velocity = SVector::repeat(1e-3);
    tight.drive_velocity = SVector::repeat(1e-3);
    tight.arm_acceleration = SVector::repeat(1e-3);
    tight.drive_acceleration = SVector::repeat(1e-3);
    let mut scaled = 0;
    for _ in 0..100 {
        let c = law5.step_limited(model, &q, &d, &tight, 1e-3).unwrap();
        scaled += usize::from(c.saturation.scale < 1.0);
        sink += c.u_m[0] + law10.step_limited(model, &q, &d, 1e-3, &tight).map_or(f64::NAN, |c| c.u_m[0]);
    }
    assert!(scaled == 100, "{}: the tight limits did not scale the task", M::NAME);
    assert!(sink.is_finite(), "{}: a step failed", M::NAME);
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn every_law_and_every_limited_law_allocates_nothing_for_every_inverse_size() {
    // σ_t = 2 (closed-form 2×2 inverse), 3 (planar pose, spatial position) and 6 (spatial
    // pose): every path of the Gram inversion, with filtering and with damping.
    use nmm::models::{car_2r_pose, car_3r_spatial, car_ur_pose, justin_7dof};
    fn q3<const N: usize>(n: usize) -> SVector<f64, N> {
        SVector::from_fn(|i, _| 0.1 + 0.17 * i as f64 + 0.01 * n as f64)
    }
    assert_eq!(allocations_of_every_law(&car_2r_pose::Model::<f64>::default(), q3(0)), 0, "car_2r_pose");
    assert_eq!(allocations_of_every_law(&car_3r_spatial::Model::<f64>::default(), q3(1)), 0, "car_3r_spatial");
    assert_eq!(allocations_of_every_law(&justin_7dof::Model::<f64>::default(), q3(2)), 0, "justin_7dof");
    assert_eq!(allocations_of_every_law(&car_ur_pose::Model::<f64>::default(), q3(3)), 0, "car_ur_pose");
    assert_eq!(allocations_of_every_law(&Model::<f64>::default(), q3(4)), 0, "car_2r");
}

/// car_2r with a model error: J_m is NaN wherever θ1 > 1 (a finite configuration).
struct Poisoned(Model<f64>);

impl nmm::runtime::Kinematics<f64, U6, U2, U2, U3, U1, U1> for Poisoned {
    const NAME: &'static str = "poisoned";
    const CONFIGURATION: &'static [&'static str] = Model::<f64>::CONFIGURATION;
    const TASK: &'static [&'static str] = Model::<f64>::TASK;
    fn shape(&self) -> nmm::runtime::Shape<U6, U2, U2, U3, U1, U1> {
        nmm::runtime::Shape::FIXED
    }
    fn task(&self, q: &SVector<f64, 6>) -> SVector<f64, 2> {
        self.0.task(q)
    }
    fn gp(&self, q: &SVector<f64, 6>) -> nmm::runtime::nalgebra::SMatrix<f64, 3, 1> {
        self.0.gp(q)
    }
    fn h(&self, q: &SVector<f64, 6>) -> f64 {
        self.0.h(q)
    }
    fn velocity_terms(&self, q: &SVector<f64, 6>) -> nmm::runtime::VelocityTerms<f64, U2, U2, U1> {
        let mut v = self.0.velocity_terms(q);
        v.jm[(0, 0)] = if q[0] > 1.0 { f64::NAN } else { v.jm[(0, 0)] };
        v
    }
    fn gradient_terms(&self, q: &SVector<f64, 6>) -> nmm::runtime::GradientTerms<f64, U2, U2, U3, U1, U1> {
        let mut g = self.0.gradient_terms(q);
        g.jm[(0, 0)] = if q[0] > 1.0 { f64::NAN } else { g.jm[(0, 0)] };
        g
    }
    fn bounded_gradient_terms(&self, q: &SVector<f64, 6>) -> nmm::runtime::GradientTerms<f64, U2, U2, U3, U1, U1> {
        let mut g = self.0.bounded_gradient_terms(q);
        g.jm[(0, 0)] = if q[0] > 1.0 { f64::NAN } else { g.jm[(0, 0)] };
        g
    }
    fn acceleration_terms(
        &self,
        q: &SVector<f64, 6>,
        u_m: &SVector<f64, 2>,
        u_p: &SVector<f64, 1>,
    ) -> nmm::runtime::AccelerationTerms<f64, U2, U2, U1, U1> {
        let mut a = self.0.acceleration_terms(q, u_m, u_p);
        a.jm[(0, 0)] = if q[0] > 1.0 { f64::NAN } else { a.jm[(0, 0)] };
        a
    }
}

#[test]
fn a_model_that_computes_nan_gives_non_finite_command() {
    let model = Poisoned(Model::<f64>::default());
    let (good, bad) =
        (SVector::<f64, 6>::from([0.5, 0.2, 0.3, 0.4, 0.5, 0.6]), SVector::from([1.5, 0.2, 0.3, 0.4, 0.5, 0.6]));
    let law5 = Pseudoinverse { gain: Vector2::repeat(0.5), regularization: REG };
    let law8 = Gradient {
        gain: Vector2::repeat(0.5),
        step: StepSize::Constant(1.0),
        regularization: REG,
        measure: Default::default(),
    };
    assert!(law5.step(&model, &good, &desired()).is_ok() && law8.step(&model, &good, &desired()).is_ok());
    assert_eq!(law5.step(&model, &bad, &desired()), Err(ControlError::NonFiniteCommand));
    assert_eq!(law8.step(&model, &bad, &desired()), Err(ControlError::NonFiniteCommand));
    let mut law10 = dynamic();
    let state = (law10.u_m, law10.u_p);
    assert_eq!(law10.step(&model, &bad, &desired(), 1e-3), Err(ControlError::NonFiniteCommand));
    assert_eq!((law10.u_m, law10.u_p), state, "a failed step leaves the state alone");
    assert!(law10.step(&model, &good, &desired(), 1e-3).is_ok());
}
