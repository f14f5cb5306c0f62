//! URDF arms through the loader: limits from the URDF under the model file's, renames, and
//! the vendored Panda's chain.

use nmm_codegen::model::limits::VarLimits;

fn load(path: &str) -> nmm_codegen::model::Robot {
    let text = std::fs::read_to_string(path).unwrap();
    nmm_codegen::model::load(path, &text).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_urdf_limits_become_the_models_and_the_model_file_adds_to_them() {
    let panda = load("../models/panda_car.json");
    let names: Vec<&str> = panda.arm.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "panda_joint1",
            "panda_joint2",
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7"
        ]
    );
    // panda.urdf: <limit lower="-3.0718" upper="-0.0698" velocity="2.175"/>; the model file
    // gives the acceleration only.
    assert_eq!(
        panda.limits.arm[3],
        VarLimits { min: Some(-3.0718), max: Some(-0.0698), velocity: Some(2.175), acceleration: Some(12.5) }
    );
    assert!(panda.sources.iter().any(|p| p.ends_with("urdf/panda/panda.urdf")), "{:?}", panda.sources);
}

#[test]
fn a_model_limit_replaces_the_urdf_bound_it_names() {
    // ur5_justin narrows the URDF's ±2π shoulder range and keeps its 3.15 rad/s.
    let ur5 = load("../models/ur5_justin.json");
    assert_eq!(ur5.limits.arm[0].min, Some(-3.1));
    assert_eq!(ur5.limits.arm[0].max, Some(3.1));
    assert_eq!(ur5.limits.arm[0].velocity, Some(3.15));
    // elbow_joint keeps the URDF's range, written there as ±3.14159265359.
    let written: f64 = "3.14159265359".parse().unwrap();
    assert_eq!((ur5.limits.arm[2].min, ur5.limits.arm[2].max), (Some(-written), Some(written)));
}

#[test]
fn renamed_joints_keep_their_place_and_inputs_follow_the_name() {
    let tiago = load("../models/tiago_diffdrive.json");
    assert_eq!(tiago.arm[0].name, "torso");
    assert_eq!(tiago.arm_inputs[0].name, "torso_dot");
    assert_eq!(tiago.arm[1].name, "arm_1_joint");
    // The prismatic torso: [0, 0.35] m at 0.07 m/s.
    assert_eq!(tiago.limits.arm[0].max, Some(0.35));
    assert_eq!(tiago.limits.arm[0].velocity, Some(0.07));
}

#[test]
fn units_follow_the_joint_types_the_base_and_the_task() {
    let tiago = load("../models/tiago_diffdrive.json");
    assert_eq!(tiago.config_units[..3], ["m", "rad", "rad"]);
    assert_eq!(tiago.config_units[8..], ["m", "m", "rad"]);
    // torso, then the differential drive's v (a speed) and ω (a yaw rate).
    assert_eq!(tiago.input_units[0], "m/s");
    assert_eq!(tiago.input_units[8..], ["m/s", "rad/s"]);
    assert_eq!(tiago.task_units, ["m", "m", "m", "rad", "rad", "rad"]);
    let car = load("../models/car_2r.json");
    assert_eq!(car.input_units, ["rad/s", "rad/s", "m/s", "rad/s"]);
    let custom = load("../models/car_2r_custom.json");
    assert!(custom.task_units.iter().all(|u| u.is_empty()), "{:?}", custom.task_units);
}
