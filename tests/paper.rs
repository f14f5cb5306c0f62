//! The paper's Sect. V-A observations, pinned on our runs of its four scenarios (and of law (8)
//! with the line search the paper asks for), in f64 and
//! in f32. Tolerances are explained where they are set.

use nmm::registry::find;
use nmm::scenario::parse;
use nmm::sim::Log;
use nmm::summary::{summarize, Summary};

fn run(file: &str, f32: bool) -> (Log, Summary) {
    let text = std::fs::read_to_string(file).unwrap();
    let s = parse(file, &text).unwrap();
    let e = find(&s.model).unwrap();
    let log = if f32 {
        nmm::sim::run(e, &s, nmm::registry::Scalar::F32)
    } else {
        nmm::sim::run(e, &s, nmm::registry::Scalar::F64)
    }
    .unwrap();
    let summary = summarize(&log, e.inputs, e.dims.nm, e.dims.mp);
    assert_eq!(summary.failed_steps, 0, "{file}: failed steps");
    (log, summary)
}

fn at(log: &Log, name: &str, t: f64) -> f64 {
    log.column(name).unwrap()[(t / 0.001).round() as usize]
}

fn law5(f32: bool) {
    let (log, s) = run("scenarios/paper_law5.json", f32);
    // "tracking becomes impossible at t ≈ 12 s, as indicated also by the zeroing of the
    // manipulability index": lost between 11 and 13 s, H below 1e-3 after it (from 1.2 at
    // rest), and u_φ ≡ 0 all along.
    let lost = s.tracking_lost.expect("law (5) loses tracking");
    assert!((11.0..13.0).contains(&lost), "lost at {lost}");
    assert!(s.min_h < 1e-3 && s.min_h_time > lost, "min H {} at {}", s.min_h, s.min_h_time);
    assert_eq!(s.max_input.iter().find(|(n, _)| n == "omega").unwrap().1, 0.0);
    // Filtering keeps the commands bounded near the singularity: below 2 (m/s, rad/s).
    assert!(s.max_input.iter().all(|(_, v)| *v < 2.0), "{:?}", s.max_input);
    assert!(at(&log, "e_norm", 30.0) > 1.0);
}

fn law8_alpha1(f32: bool) {
    let (log, s) = run("scenarios/paper_law8.json", f32);
    // Tracks after the initial transient: with F = 0.5 I the error decays like e^(−t/2) from
    // about 1 m, so from t = 12 s on it stays below 5 mm; never filtered, no singularity (H ≥ 1).
    let e = log.column("e_norm").unwrap();
    assert!(
        e[12000..].iter().all(|x| *x < 5e-3),
        "max error after 12 s {}",
        e[12000..].iter().fold(0.0f64, |m, x| m.max(*x))
    );
    assert!(s.tracking_lost.is_none() && s.first_filtered.is_none());
    assert!(s.min_h > 1.0, "min H {}", s.min_h);
    assert!(s.final_error < 1e-4);
}

fn law8_alpha025(f32: bool) {
    let (log, s) = run("scenarios/paper_law8_alpha025.json", f32);
    // "At t ≈ 14 s, the NMM dangerously approaches a singular configuration, that is avoided
    // thanks to the numerical filtering ... this yields a deterioration of task tracking."
    assert!((13.5..14.5).contains(&s.min_h_time), "min H at {}", s.min_h_time);
    assert!(s.min_h < 0.3, "min H {}", s.min_h);
    let filtered = s.first_filtered.expect("filtering engages");
    assert!((13.0..14.5).contains(&filtered), "filtering from {filtered}");
    // Deterioration: the error grows from ~1 mm before 13 s to over 2 cm, and comes back.
    let before = at(&log, "e_norm", 13.0);
    let worst = log.column("e_norm").unwrap()[13000..17000].iter().fold(0.0f64, |m, x| m.max(*x));
    assert!(before < 3e-3 && worst > 2e-2, "before {before}, worst {worst}");
    assert!(s.final_error < 1e-3);
    // Filtering keeps the inputs bounded: nothing above 2.
    assert!(s.max_input.iter().all(|(_, v)| *v < 2.0), "{:?}", s.max_input);
}

fn law8_line_search(f32: bool) {
    // The paper leaves α "to be determined via line search techniques". From α = 0.25, where
    // the robot nears the singularity at 14 s and filtering engages (above), a line search
    // over α ∈ {1, 0.5, 0.25} keeps H above where filtering engages (σ_min ≥ ε = 0.2 all
    // along) without degrading the tracking.
    let (log, s) = run("scenarios/paper_law8_line_search.json", f32);
    let (_, constant) = run("scenarios/paper_law8_alpha025.json", f32);
    assert_eq!(s.first_filtered, None, "filtering engaged at {:?}", s.first_filtered);
    assert!(s.min_h > 1.0 && s.min_h > 4.0 * constant.min_h, "min H {} against {}", s.min_h, constant.min_h);
    assert!(s.rms_error <= constant.rms_error + 1e-4, "rms e {} against {}", s.rms_error, constant.rms_error);
    assert!(s.final_error < 1e-3);
    assert!(s.max_input.iter().all(|(_, v)| *v < 2.0), "{:?}", s.max_input);
    // α is chosen, not constant: each of the three values is taken at some steps.
    let alpha = log.column("alpha").unwrap();
    for a in [1.0, 0.5, 0.25] {
        let n = alpha.iter().filter(|&&x| x == a).count();
        assert!(n >= 10, "α = {a} at only {n} steps");
    }
    assert!(alpha.iter().all(|x| [1.0, 0.5, 0.25].contains(x)), "an α outside the bracket");
}

fn law10(f32: bool) {
    let (log, s) = run("scenarios/paper_law10.json", f32);
    // sqrt(det A Aᵀ) stays away from zero while the base moves (|v| > 0.05): above 0.5.
    let d = s.min_sqrt_det_aat.unwrap();
    assert!(d > 0.5, "min sqrt(det AAᵀ) while moving {d}");
    // Tracks: below 5 mm from 10 s on; final error below 0.1 mm.
    let e = log.column("e_norm").unwrap();
    assert!(e[10000..].iter().all(|x| *x < 5e-3));
    assert!(s.final_error < 1e-4);
    // "u_m and v go to zero by the end of the task", thanks to the null-space damping.
    for name in ["theta1_dot", "theta2_dot", "v"] {
        assert!(at(&log, name, 30.0).abs() < 1e-3, "{name} = {}", at(&log, name, 30.0));
    }
}

#[test]
fn law5_loses_tracking_near_12s_as_h_vanishes() {
    law5(false);
}

#[test]
fn law8_with_alpha_1_tracks() {
    law8_alpha1(false);
}

#[test]
fn law8_with_alpha_025_nears_a_singularity_at_14s_and_filtering_bounds_it() {
    law8_alpha025(false);
}

#[test]
fn law8_line_search_chooses_alpha_and_keeps_away_from_the_singularity_of_alpha_025() {
    law8_line_search(false);
}

#[test]
fn law10_keeps_a_regular_and_brings_velocities_to_zero() {
    law10(false);
}

#[test]
fn the_same_four_runs_in_f32_reach_the_same_conclusions() {
    law5(true);
    law8_alpha1(true);
    law8_alpha025(true);
    law8_line_search(true);
    law10(true);
}
