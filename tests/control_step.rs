//! A control step allocates nothing, and a NaN or infinite input gives an error value (and
//! the simulator then commands zero velocities), never NaN commands.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nmm::models::car_2r::Model;
use nmm::runtime::nalgebra::{SVector, Vector2};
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

fn desired() -> Desired<f64, 2> {
    Desired { t: Vector2::new(1.0, -1.0), t_dot: Vector2::new(0.1, 0.2), t_ddot: Vector2::new(0.0, 0.01) }
}

fn dynamic() -> Dynamic<f64, 2, 2, 1> {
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
    let law8 = Gradient { gain: Vector2::repeat(0.5), step: StepSize::Constant(1.0), regularization: REG };
    let law8ls = Gradient {
        gain: Vector2::repeat(0.5),
        step: StepSize::LineSearch { max: 1.0, shrink: 0.5, tries: 4, dt: 1e-3 },
        regularization: REG,
    };
    let mut law10 = dynamic();
    let before = ALLOCATIONS.with(Cell::get);
    let mut sink = 0.0;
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
    let law8 = Gradient { gain: Vector2::repeat(0.5), step: StepSize::Constant(1.0), regularization: REG };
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
