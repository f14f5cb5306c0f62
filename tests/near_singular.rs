//! The derivative checks where finite differences lose accuracy: a UR10 on a CyCab-like base
//! with a Z-Y-X Euler-angle pose task, within 2° of pitch ±π/2, where b has entries of
//! hundreds to thousands. There a fourth-order difference at the check's fixed step misses
//! the bound on correct code; the check refines it (Richardson) and passes.

use nmm::check::{self, Check, Config, Rng};
use nmm::interpret::Interpreted;
use nmm::registry::{Model, Point};

const FILE: &str = "tests/near_singular/ur10_cycab.json";

/// Random configurations of the check's kind whose pitch is within 0.2°–2° of ±π/2.
fn near_pitch_singularity(m: &dyn Model, wanted: usize) -> Vec<Point> {
    let pitch = m.task().iter().position(|t| *t == "pitch_ee").expect("a pitch coordinate");
    let mut rng = Rng::new(7);
    let mut points = Vec::new();
    for _ in 0..400_000 {
        let p = check::random_point(m, &mut rng).unwrap();
        let off = std::f64::consts::FRAC_PI_2 - check::task(m, &p.q).unwrap()[pitch].abs();
        if (0.2f64.to_radians()..2f64.to_radians()).contains(&off) {
            points.push(p);
            if points.len() == wanted {
                break;
            }
        }
    }
    assert_eq!(points.len(), wanted, "too few configurations near pitch ±π/2");
    points
}

#[test]
fn the_acceleration_check_holds_near_pitch_pi_2_where_a_fixed_step_difference_does_not() {
    let text = std::fs::read_to_string(FILE).unwrap();
    let m = Interpreted::from_text(FILE, &text).unwrap();
    let d = m.dims();
    let points = near_pitch_singularity(&m, 12);
    // The fixed-step reference alone: b by the fourth-order second difference at H2.
    let mut missed = 0;
    let mut largest = 0.0f64;
    for p in &points {
        let b = check::eval(&m, p).unwrap().b;
        let still = vec![0.0; d.nphi];
        let fixed = check::d2(
            |s| check::flow(&m, &p.q, &p.u_m, &p.u_p, &still, s).and_then(|q| check::task(&m, &q)).unwrap(),
            check::H2,
        );
        largest = largest.max(b.iter().fold(0.0f64, |a, x| a.max(x.abs())));
        if check::rel_err(&b, &fixed) > Config::default().tol {
            missed += 1;
        }
    }
    assert!(largest > 100.0, "b's entries are only {largest} here");
    assert!(missed > 0, "the fixed-step difference met the bound at every point: the case is not exercised");
    // The check itself passes at the same points, with its refined reference.
    let report =
        check::run_at(&m, Check::AccelerationMap, &points, &Config::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(report.worst.iter().all(|w| w.error < 1e-6), "{:?}", report.worst);
    eprintln!("{missed} of {} points miss the bound with the fixed step; largest |b| {largest:.0}", points.len());
}
