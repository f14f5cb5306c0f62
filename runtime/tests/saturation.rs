//! The SNS saturation step against an independent solution: at many random configurations,
//! the task scale `saturate` finds is compared with the largest feasible one, the optimum of
//! the linear program  max s  s.t.  M w = s y,  lo ≤ w ≤ hi,  0 ≤ s ≤ 1,  solved by Clarabel
//! (an interior-point solver). The command must stay in the box and realise the scaled task.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nmm_runtime::nalgebra::{Const, SMatrix, SVector};
use nmm_runtime::{saturate, Inputs, Regularization, TaskMap};

const NM: usize = 3;
const MP: usize = 1;
const NPHI: usize = 1;
const N: usize = NM + MP + NPHI;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The largest s with M w = s y, lo ≤ w ≤ hi, 0 ≤ s ≤ 1 (variables w_1..w_N, s).
fn optimal_scale<const NT: usize>(m: &SMatrix<f64, NT, N>, y: &SVector<f64, NT>, lo: &[f64; N], hi: &[f64; N]) -> f64 {
    let vars = N + 1;
    // Constraint rows: NT equalities, then w_i ≤ hi_i, −w_i ≤ −lo_i, s ≤ 1, −s ≤ 0.
    let rows = NT + 2 * N + 2;
    let mut dense = vec![vec![0.0; vars]; rows];
    let mut b = vec![0.0; rows];
    for i in 0..NT {
        for j in 0..N {
            dense[i][j] = m[(i, j)];
        }
        dense[i][N] = -y[i];
    }
    for j in 0..N {
        dense[NT + j][j] = 1.0;
        b[NT + j] = hi[j];
        dense[NT + N + j][j] = -1.0;
        b[NT + N + j] = -lo[j];
    }
    dense[NT + 2 * N][N] = 1.0;
    b[NT + 2 * N] = 1.0;
    dense[NT + 2 * N + 1][N] = -1.0;
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..vars {
        for (i, row) in dense.iter().enumerate() {
            if row[j] != 0.0 {
                rowval.push(i);
                nzval.push(row[j]);
            }
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(rows, vars, colptr, rowval, nzval);
    let p = CscMatrix::zeros((vars, vars));
    let mut q = vec![0.0; vars];
    q[N] = -1.0;
    let cones = [SupportedConeT::ZeroConeT(NT), SupportedConeT::NonnegativeConeT(2 * N + 2)];
    let settings =
        DefaultSettingsBuilder::default().verbose(false).tol_gap_abs(1e-10).tol_gap_rel(1e-10).build().unwrap();
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
    solver.solve();
    assert!(matches!(solver.solution.status, SolverStatus::Solved), "{:?}", solver.solution.status);
    solver.solution.x[N]
}

#[test]
fn the_task_scale_is_the_largest_feasible_one() {
    check::<2>(7, false);
}

#[test]
fn the_task_scale_is_the_largest_feasible_one_for_three_rows_and_a_null_space_term() {
    check::<3>(8, true);
}

fn check<const NT: usize>(seed: u64, with_null: bool) {
    let mut rng = Rng(seed);
    let reg = Regularization::Damped { lambda: 1e-7 };
    let (mut worse, mut cases, mut scaled) = (0.0f64, 0, 0);
    for _ in 0..2000 {
        let m = SMatrix::<f64, NT, N>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let y = SVector::<f64, NT>::from_fn(|_, _| rng.uniform(-3.0, 3.0));
        let mut lo = [0.0; N];
        let mut hi = [0.0; N];
        for j in 0..N {
            // Boxes around 0 (the command "stay still" is always feasible), some lopsided.
            lo[j] = -rng.uniform(0.05, 1.5);
            hi[j] = rng.uniform(0.05, 1.5);
        }
        let map = TaskMap {
            m: m.fixed_columns::<NM>(0).into_owned(),
            p: m.fixed_columns::<MP>(NM).into_owned(),
            phi: m.fixed_columns::<NPHI>(NM + MP).into_owned(),
        };
        let to_inputs = |v: &[f64; N]| {
            let mut x = Inputs::<f64, Const<NM>, Const<MP>, Const<NPHI>>::zeros();
            for (i, &vi) in v.iter().enumerate() {
                x.set(i, vi);
            }
            x
        };
        let (l, h) = (to_inputs(&lo), to_inputs(&hi));
        let mut z = Inputs::<f64, Const<NM>, Const<MP>, Const<NPHI>>::zeros();
        if with_null {
            for i in 0..N {
                z.set(i, rng.uniform(-0.5, 0.5));
            }
        }
        let s = saturate(&map, &y, &z, &l, &h, reg);
        let w = s.command;
        assert!(w.within(&l, &h, 0.0), "the command leaves the box");
        let achieved = map.m * w.m + map.p * w.p + map.phi * w.phi;
        let scale = s.saturation.scale;
        assert!((achieved - y * scale).norm() <= 1e-5 * (1.0 + y.norm()), "M w = {achieved}, s y = {}", y * scale);
        let best = optimal_scale(&m, &y, &lo, &hi);
        assert!(scale <= best + 1e-6, "SNS reports s = {scale}, above the optimum {best}");
        worse = worse.max(best - scale);
        cases += 1;
        if best < 1.0 {
            scaled += 1;
        }
    }
    println!("{cases} cases, {scaled} needing a scale below 1; largest shortfall from the optimum {worse:.2e}");
    assert!(worse <= 1e-6, "SNS stops {worse} below the largest feasible scale");
}
