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

/// The pose `f` of a one-joint URDF arm on a car-like base with the given `<axis xyz>` and
/// `mount_rpy`, at a few configurations.
fn one_joint_pose(axis: &str, mount_rpy: [f64; 3]) -> Vec<Vec<f64>> {
    static RUN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let run = RUN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("nmm_urdf_numbers_{}_{run}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = format!(
        r#"<robot name="r"><link name="base"/><link name="tip"/>
        <joint name="j" type="continuous"><parent link="base"/><child link="tip"/><origin xyz="0.1 0.2 0.3"/><axis xyz="{axis}"/></joint>
        <link name="tool"/><joint name="t" type="fixed"><parent link="tip"/><child link="tool"/><origin xyz="0.5 0 0"/></joint></robot>"#
    );
    std::fs::write(dir.join("arm.urdf"), urdf).unwrap();
    let model = serde_json::json!({
        "name": "numbers",
        "arm": { "kind": "urdf", "urdf": "arm.urdf", "root": "base", "tip": "tool", "mount_rpy": mount_rpy },
        "base": { "kind": "car_like", "drive": "front", "wheelbase": 1 },
        "task": { "kind": "spatial_pose" }
    });
    let file = dir.join("numbers.json");
    let program = nmm_codegen::interpret::Program::load(file.to_str().unwrap(), &model.to_string())
        .unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(&dir).unwrap();
    let f = program.function("f").unwrap();
    let params = program.param_values();
    [0.0, 0.7, -2.1].iter().map(|&q1| f.eval(&[q1, 0.3, -0.2, 0.4, 0.1], &[], &[], &params)).collect()
}

#[test]
fn an_axis_too_long_for_its_norm_is_the_same_axis() {
    // 0 0 1e200 squared overflows: normalised by its largest component it is z.
    let unit = one_joint_pose("0 0 1", [0.0; 3]);
    assert_eq!(one_joint_pose("0 0 1e200", [0.0; 3]), unit);
    // A joint that does not turn about z would give another pose.
    assert_ne!(one_joint_pose("0 1 0", [0.0; 3]), unit);
}

#[test]
fn a_huge_mount_angle_is_applied_as_written_not_snapped_to_a_quarter_turn() {
    // 1e17 is an f64 with no fraction: it used to be taken for a multiple of π/2.
    let written = one_joint_pose("0 0 1", [0.0, 0.0, 1e17]);
    let snapped = one_joint_pose("0 0 1", [0.0, 0.0, 0.0]);
    assert_ne!(written, snapped);
    // Its yaw turns the tool point about the mount's z: cos and sin of 1e17 as f64 computes them.
    let (c, s) = (1e17f64.cos(), 1e17f64.sin());
    let turned = one_joint_pose("0 0 1", [0.0, 0.0, s.atan2(c)]);
    for (a, b) in written.iter().flatten().zip(turned.iter().flatten()) {
        assert!((a - b).abs() < 1e-9, "{a} against {b}");
    }
}

/// Loads a model whose arm is `urdf` (its chain from `base` to `tip`) on a car-like base.
fn load_urdf(tag: &str, urdf: &str, tip: &str, task: &str) -> Result<nmm_codegen::model::Robot, String> {
    let dir = std::env::temp_dir().join(format!("nmm_urdf_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("arm.urdf"), urdf).unwrap();
    let model = serde_json::json!({
        "name": "big",
        "arm": { "kind": "urdf", "urdf": "arm.urdf", "root": "base", "tip": tip },
        "base": { "kind": "car_like", "drive": "front", "wheelbase": 1 },
        "task": { "kind": task }
    });
    let file = dir.join("big.json");
    let robot = nmm_codegen::model::load(file.to_str().unwrap(), &model.to_string()).map_err(|e| e.to_string());
    std::fs::remove_dir_all(&dir).unwrap();
    robot
}

#[test]
fn a_urdf_nested_100000_deep_is_refused_before_the_xml_parser_recurses() {
    let depth = 100_000;
    let urdf = format!(
        "<robot name=\"r\"><link name=\"base\"/><link name=\"tip\"/>{}{}<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"tip\"/></joint></robot>",
        "<x a='>'>".repeat(depth),
        "</x>".repeat(depth)
    );
    let err = load_urdf("deep", &urdf, "tip", "spatial_position").expect_err("accepted");
    assert!(err.contains(":1: elements nested more than 256 deep"), "{err}");
    // Quoted `>`, comments and self-closing tags are not nesting: 200 of each pass.
    let fine = format!(
        "<robot name=\"r\"><!-- <a><b> --><link name=\"base\"/><link name=\"tip\"/>{}{}<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"tip\"/></joint></robot>",
        "<x a='>'><y/>".repeat(200),
        "</x>".repeat(200)
    );
    load_urdf("shallow", &fine, "tip", "spatial_position").unwrap();
}

#[test]
fn a_urdf_with_150000_side_branches_is_read_in_linear_time() {
    // The chain base → tip, and 150,000 links hanging off base on joints of their own.
    let mut urdf = String::from("<robot name=\"r\"><link name=\"base\"/><link name=\"tip\"/>");
    urdf.push_str("<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"tip\"/></joint>");
    for i in 0..150_000 {
        urdf.push_str(&format!("<link name=\"l{i}\"/><joint name=\"s{i}\" type=\"fixed\"><parent link=\"base\"/><child link=\"l{i}\"/></joint>"));
    }
    urdf.push_str("</robot>");
    let start = std::time::Instant::now();
    let robot = load_urdf("wide", &urdf, "tip", "spatial_position").unwrap();
    assert_eq!(robot.arm.len(), 1);
    // Linear look-ups take well under a second here; the quadratic ones took 542 s.
    assert!(start.elapsed().as_secs() < 60, "{:?}", start.elapsed());
}

#[test]
fn a_200_joint_chain_is_refused_at_load_with_one_line() {
    let mut urdf = String::from("<robot name=\"r\"><link name=\"l0\"/>");
    for i in 1..=200 {
        urdf.push_str(&format!(
            "<link name=\"l{i}\"/><joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 1\"/><limit lower=\"-1\" upper=\"1\"/></joint>",
            i - 1
        ));
    }
    urdf.push_str("</robot>");
    let urdf = urdf.replace("\"l0\"", "\"base\"");
    let err = load_urdf("long", &urdf, "l200", "spatial_pose").expect_err("accepted");
    assert!(err.contains("arm joints") && !err.contains('\n'), "{err}");
}
