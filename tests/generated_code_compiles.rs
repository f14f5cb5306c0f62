//! The strongest oracle of the generator: random valid models of every base, arm and task
//! kind, with names picked to collide with whatever generated code might use, are generated
//! through the builder, compiled together in one scratch crate (`no_std` library, warnings
//! denied, plus a binary), and the compiled functions evaluated at random configurations
//! must give the interpreter's numbers. A model the loader accepts but whose code does not
//! compile, warns, or computes something else fails here.
//!
//! Budget: 24 models per run (`NMM_COMPILE_CASES` to change, `NMM_COMPILE_SEED` for other
//! draws); about a minute in CI. From clean (target/scratch removed) the scratch build took
//! 48.7 s on 2026-12-23: 16 s for nalgebra and the runtime, 9 s for the library, 24 s for the
//! binary that instantiates every function (20 s without clippy's driver).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use nmm::check::Rng;
use nmm::interpret::Interpreted;
use nmm::registry::Model as _;

/// Valid names that look like things generated code defines or uses.
const NAMES: &[&str] = &[
    "f",
    "h",
    "a",
    "b",
    "jm",
    "jp",
    "gp",
    "jbar",
    "grad_h",
    "sketch",
    "model",
    "models",
    "params_a",
    "core",
    "std",
    "alloc",
    "nmm",
    "nmm_runtime",
    "nalgebra",
    "matrix",
    "convert",
    "default",
    "sin_cos",
    "none",
    "some",
    "ok",
    "err",
    "nq",
    "name",
    "x1",
    "e",
    // (`t` is the log's time column: the loader refuses it as a variable's name.)
    "c",
    "zero_x",
    "data",
    "clone",
    "copy",
    "vec",
    "string",
    "box_x",
    "result",
    "option",
    "f32",
    "f64",
    "usize",
    "bool",
    "str",
    "main",
    "test",
    "super_x",
    "kinematics",
    "velocity_terms",
    "entry",
    "registry",
    "include",
    "env",
    "concat",
    "u",
    "v",
    "w",
    "phi_x",
    "theta",
    "link",
    "r",
    "s",
];

/// Generated temporaries and constants are `t<digits>` and `c_…`: the loader reserves them.
fn temporary(name: &str) -> bool {
    name.starts_with("c_") || (name.len() > 1 && name.starts_with('t') && name[1..].bytes().all(|b| b.is_ascii_digit()))
}

fn pick<'a>(rng: &mut Rng, from: &[&'a str]) -> &'a str {
    from[(rng.next_u64() % from.len() as u64) as usize]
}

/// `n` distinct names from [`NAMES`], none in `taken`.
fn names(rng: &mut Rng, n: usize, taken: &mut Vec<String>) -> Vec<String> {
    let mut out = Vec::new();
    while out.len() < n {
        let base = pick(rng, NAMES);
        let name = if taken.iter().any(|t| t == base) { format!("{base}_{}", taken.len()) } else { base.to_string() };
        let name = name.replace("__", "_");
        if !taken.contains(&name) && !temporary(&name) {
            taken.push(name.clone());
            out.push(name);
        }
    }
    out
}

/// A random positive length expression over the parameters.
fn length(rng: &mut Rng, params: &[(String, f64)]) -> String {
    let (p, _) = &params[(rng.next_u64() % params.len() as u64) as usize];
    match rng.next_u64() % 4 {
        0 => p.clone(),
        1 => format!("0.5 * {p} + 0.1"),
        2 => format!("sqrt({p}^2 + 0.01)"),
        _ => format!("{:.3}", rng.uniform(0.1, 0.9)),
    }
}

/// A random URDF chain l0 → … → tip whose moving joints are `joints` (some written in upper
/// case, which the loader lower-cases), with fixed joints between them, axes along and off
/// the coordinate axes, rpy origins with exact and inexact quarter turns, and a floating
/// joint off the chain, which the loader ignores.
fn random_urdf(rng: &mut Rng, joints: &[String]) -> String {
    let mut links = vec!["l0".to_string()];
    let mut body = String::new();
    let rpy = ["0", "1.5707963267948966", "-1.5707963267948966", "0.3", "3.141592653589793", "1.57079632679"];
    let axes = ["0 0 1", "0 1 0", "1 0 0", "0 -1 0", "0.6 0 0.8", "1 1 1"];
    let mut joint = |name: &str, kind: &str, rng: &mut Rng, links: &mut Vec<String>| {
        let (parent, child) = (links.last().unwrap().clone(), format!("l{}", links.len()));
        let xyz: Vec<String> = (0..3).map(|_| format!("{:.3}", rng.uniform(-0.4, 0.4))).collect();
        let r: Vec<&str> = (0..3).map(|_| pick(rng, &rpy)).collect();
        let limit =
            if rng.uniform(0.0, 1.0) < 0.5 { r#"<limit lower="-2" upper="2" velocity="1.5" effort="1"/>"# } else { "" };
        body.push_str(&format!(
            "  <joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{child}\"/><origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/>{limit}</joint>\n",
            xyz.join(" "),
            r.join(" "),
            pick(rng, &axes)
        ));
        links.push(child);
    };
    for (i, j) in joints.iter().enumerate() {
        if rng.uniform(0.0, 1.0) < 0.3 {
            joint(&format!("weld_{i}"), "fixed", rng, &mut links);
        }
        let kind = ["revolute", "continuous", "prismatic", "revolute"][(rng.next_u64() % 4) as usize];
        let kind = if i == 0 { "revolute" } else { kind };
        let name = if rng.uniform(0.0, 1.0) < 0.3 { j.to_uppercase() } else { j.clone() };
        joint(&name, kind, rng, &mut links);
    }
    joint("to_tip", "fixed", rng, &mut links);
    let tip = links.pop().unwrap();
    let mut text = String::from("<?xml version=\"1.0\"?>\n<robot name=\"random\">\n");
    for l in &links {
        text.push_str(&format!("  <link name=\"{l}\"/>\n"));
    }
    text.push_str(&body.replace(&format!("<child link=\"{tip}\"/>"), "<child link=\"tip\"/>"));
    text.push_str("  <link name=\"tip\"/>\n  <link name=\"off_chain\"/>\n");
    text.push_str(
        "  <joint name=\"free\" type=\"floating\"><parent link=\"l0\"/><child link=\"off_chain\"/></joint>\n</robot>\n",
    );
    text
}

/// A random valid model, as JSON text, its name, and the URDF its arm reads, if any.
fn random_model(rng: &mut Rng, index: usize) -> (String, String, Option<String>) {
    let mut taken: Vec<String> =
        ["x", "y", "theta", "phi", "phi_f", "phi_r", "phi_1", "phi_2", "v", "omega", "omega_f", "omega_r"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    taken.extend(["omega_1", "omega_2", "omega_phi", "v_l", "v_r"].map(String::from));
    // The first two take names that once collided with the include file and its folder.
    let model_name = match index {
        0 => "models".to_string(),
        1 => "nmm_models".to_string(),
        _ => format!("{}_{index}", pick(rng, NAMES)).replace("__", "_").replace("c_", "cc_"),
    };
    let params: Vec<(String, f64)> =
        names(rng, 4, &mut taken).into_iter().map(|n| (n, (rng.uniform(0.2, 0.9) * 1000.0).round() / 1000.0)).collect();
    let spatial_arm = rng.uniform(0.0, 1.0) < 0.5;
    let n_joints = 1 + (rng.next_u64() % if spatial_arm { 6 } else { 5 }) as usize;
    let joints = names(rng, n_joints, &mut taken);
    let mut urdf = None;
    let arm = if spatial_arm && rng.uniform(0.0, 1.0) < 0.5 {
        urdf = Some(random_urdf(rng, &joints));
        format!(
            r#"{{ "kind": "urdf", "urdf": "{model_name}.urdf", "root": "l0", "tip": "tip", "mount": [0.2, 0, "{}"], "mount_rpy": [0, 0, 0.1], "tool": [0.05, 0, 0], "tool_rpy": [0.2, 0, 0] }}"#,
            params[0].0
        )
    } else if spatial_arm {
        let convention = if rng.uniform(0.0, 1.0) < 0.5 { "standard" } else { "modified" };
        let js: Vec<String> = joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let kind =
                    if i > 0 && rng.uniform(0.0, 1.0) < 0.2 { r#", "type": "prismatic", "theta": 0.3"# } else { "" };
                let alpha = ["0", "pi / 2", "-pi / 2", "0.3"][(rng.next_u64() % 4) as usize];
                format!(
                    r#"{{ "name": "{j}", "a": "{}", "d": "{}", "alpha": "{alpha}"{kind} }}"#,
                    length(rng, &params),
                    length(rng, &params)
                )
            })
            .collect();
        format!(
            r#"{{ "kind": "dh", "convention": "{convention}", "mount": [0.2, 0, "{}"], "mount_rpy": [0, 0, 0.1], "joints": [{}], "tool": [0.05, 0, 0] }}"#,
            params[0].0,
            js.join(", ")
        )
    } else {
        let js: Vec<String> =
            joints.iter().map(|j| format!(r#"{{ "name": "{j}", "length": "{}" }}"#, length(rng, &params))).collect();
        format!(r#"{{ "kind": "planar", "mount": ["{}", 0], "joints": [{}] }}"#, params[1].0, js.join(", "))
    };
    let base = match rng.next_u64() % 6 {
        0 => format!(r#"{{ "kind": "car_like", "drive": "front", "wheelbase": "{}" }}"#, length(rng, &params)),
        1 => format!(r#"{{ "kind": "car_like", "drive": "rear", "wheelbase": "{}" }}"#, length(rng, &params)),
        2 => format!(
            r#"{{ "kind": "cycab_like", "drive": "{}", "front_axle": "{}", "rear_axle": "{}" }}"#,
            if rng.uniform(0.0, 1.0) < 0.5 { "front" } else { "rear" },
            length(rng, &params),
            length(rng, &params)
        ),
        3 => format!(
            r#"{{ "kind": "justin_like", "steered": {}, "wheels": [{{ "x": "{p}", "y": 0.3 }}, {{ "x": "-{p}", "y": -0.3 }}, {{ "x": 0.1, "y": -0.35 }}] }}"#,
            1 + rng.next_u64() % 2,
            p = params[2].0
        ),
        4 => format!(r#"{{ "kind": "differential_drive", "track": "{}" }}"#, length(rng, &params)),
        _ => format!(
            r#"{{ "kind": "custom", "pose": ["x", "y", "theta"], "steering": ["phi"], "drive_inputs": ["v"], "steering_inputs": ["omega"],
               "gp_columns": [["cos(theta) * cos(phi)", "sin(theta) * cos(phi)", "sin(phi) / {}"]], "frame": ["x", "y", "theta"] }}"#,
            params[3].0
        ),
    };
    let task = match (spatial_arm, rng.next_u64() % 3) {
        (true, 0) => r#"{ "kind": "spatial_position" }"#.to_string(),
        (true, 1) if n_joints >= 3 => r#"{ "kind": "spatial_pose" }"#.to_string(),
        (false, 0) => r#"{ "kind": "planar_pose" }"#.to_string(),
        (false, 1) => {
            let t = names(rng, 2, &mut taken);
            format!(
                r#"{{ "kind": "custom", "outputs": [{{ "name": "{}", "expr": "x + {} * cos(theta + {})" }}, {{ "name": "{}", "expr": "y + atan2({p}, 1 + {p}) * sin(theta)" }}] }}"#,
                t[0],
                params[0].0,
                joints[0],
                t[1],
                p = params[1].0
            )
        }
        _ => r#"{ "kind": "planar_position" }"#.to_string(),
    };
    let params_json: Vec<String> = params.iter().map(|(n, v)| format!(r#""{n}": {v}"#)).collect();
    // Limits on some arm joints, so that their emission is compiled too.
    let limits: Vec<String> = joints
        .iter()
        .filter(|_| rng.uniform(0.0, 1.0) < 0.5)
        .map(|j| format!(r#""{j}": {{ "position": [-2.5, 2.5], "velocity": 1.5, "acceleration": 3 }}"#))
        .collect();
    let limits = if limits.is_empty() { String::new() } else { format!(r#", "limits": {{ {} }}"#, limits.join(", ")) };
    let text = format!(
        r#"{{ "name": "{model_name}", "description": "random model {index}", "parameters": {{ {} }},
  "arm": {arm},
  "base": {base},
  "task": {task}{limits} }}"#,
        params_json.join(", ")
    );
    (model_name, text, urdf)
}

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Row-major printing helpers and one `println!` per function, in the scratch binary.
/// A model's name, its interpreter, and the points (q, u_m, u_p) it is evaluated at.
type Case = (String, Interpreted, Vec<[Vec<f64>; 3]>);

fn main_rs(models: &[Case]) -> String {
    let mut s = String::from(
        r#"use nmm_runtime::nalgebra::{SMatrix, SVector};
use nmm_scratch::models::*;

fn m<const R: usize, const C: usize>(x: &SMatrix<f64, R, C>) -> Vec<f64> {
    (0..R).flat_map(|i| (0..C).map(move |j| x[(i, j)])).collect()
}
fn out(model: &str, f: &str, v: &[f64]) {
    println!("{model} {f} {v:?}");
}
fn main() {
"#,
    );
    for (name, _, points) in models {
        for [q, um, up] in points {
            let _ = writeln!(
                s,
                "    {{ use {name} as k; let q = SVector::from({q:?}); let u_m = SVector::from({um:?}); let u_p = SVector::from({up:?}); let p = k::Params::<f64>::default();"
            );
            for f in ["f", "jm", "jp", "gp", "jbar", "h", "grad_h", "h_bounded", "grad_h_bounded", "sketch"] {
                let call = if f.starts_with("h") { format!("[k::{f}(&q, &p)]") } else { format!("m(&k::{f}(&q, &p))") };
                let _ = writeln!(s, "      out({name:?}, {f:?}, &{call});");
            }
            for f in ["wheel_angles", "wheel_speeds", "a"] {
                let _ = writeln!(s, "      out({name:?}, {f:?}, &m(&k::{f}(&q, &u_p, &p)));");
            }
            let _ = writeln!(s, "      out({name:?}, \"b\", &m(&k::b(&q, &u_m, &u_p, &p)));");
            let _ = writeln!(
                s,
                "      out({name:?}, \"dgp_dphi\", &k::dgp_dphi(&q, &p).iter().flat_map(m).collect::<Vec<_>>());"
            );
            let _ = writeln!(
                s,
                "      let v = k::velocity_terms(&q, &p); out({name:?}, \"velocity_terms\", &[m(&v.f), m(&v.jm), m(&v.jpgp)].concat());"
            );
            let _ = writeln!(
                s,
                "      let g = k::gradient_terms(&q, &p); out({name:?}, \"gradient_terms\", &[m(&g.f), m(&g.jm), m(&g.jpgp), m(&g.gp), vec![g.h], m(&g.grad_m), m(&g.grad_p), m(&g.grad_phi)].concat());"
            );
            let _ = writeln!(
                s,
                "      let g = k::bounded_gradient_terms(&q, &p); out({name:?}, \"bounded_gradient_terms\", &[m(&g.f), m(&g.jm), m(&g.jpgp), m(&g.gp), vec![g.h], m(&g.grad_m), m(&g.grad_p), m(&g.grad_phi)].concat());"
            );
            let _ = writeln!(
                s,
                "      let a = k::acceleration_terms(&q, &u_m, &u_p, &p); out({name:?}, \"acceleration_terms\", &[m(&a.f), m(&a.jm), m(&a.jpgp), m(&a.a_phi), m(&a.b)].concat());"
            );
            s.push_str("    }\n");
        }
    }
    s.push_str("}\n");
    s
}

fn parse_values(list: &str) -> Vec<f64> {
    let inner = list.trim().trim_start_matches('[').trim_end_matches(']');
    if inner.trim().is_empty() {
        return Vec::new();
    }
    inner.split(", ").map(|x| x.parse::<f64>().unwrap_or_else(|_| panic!("bad number {x}"))).collect()
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn random_models_compile_warning_free_and_compute_what_the_interpreter_computes() {
    let cases = env_number("NMM_COMPILE_CASES", 24) as usize;
    let mut rng = Rng::new(env_number("NMM_COMPILE_SEED", 0x6e6d6d));
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scratch = root.join("target/scratch/crate");
    let _ = std::fs::remove_dir_all(scratch.join("models"));
    std::fs::create_dir_all(scratch.join("models")).unwrap();
    std::fs::create_dir_all(scratch.join("src/bin")).unwrap();

    let mut models = Vec::new();
    for i in 0..cases {
        let (name, text, urdf) = random_model(&mut rng, i);
        if let Some(urdf) = urdf {
            std::fs::write(scratch.join(format!("models/{name}.urdf")), urdf).unwrap();
        }
        let file = scratch.join(format!("models/{name}.json"));
        std::fs::write(&file, &text).unwrap();
        let m = Interpreted::from_text(&file.display().to_string(), &text)
            .unwrap_or_else(|e| panic!("a random valid model was refused: {e}\n{text}"));
        let d = m.dims();
        let points =
            (0..3).map(|_| [rng.vec(d.nq, -1.5, 1.5), rng.vec(d.nm, -1.0, 1.0), rng.vec(d.mp, -1.0, 1.0)]).collect();
        models.push((name, m, points));
    }
    let out = nmm_codegen::Builder::new()
        .model(scratch.join("models"))
        .out_dir(scratch.join("src"))
        .generate()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.models.len(), cases);

    let runtime = root.join("runtime");
    std::fs::write(
        scratch.join("Cargo.toml"),
        format!(
            "[package]\nname = \"nmm_scratch\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n[dependencies]\nnmm-runtime = {{ path = {:?}, features = [\"std\"] }}\n\n# A feature of its own called `std`, which once broke the generated registry.\n[features]\ndefault = [\"std\"]\nstd = []\n\n[workspace]\n",
            runtime.display()
        ),
    )
    .unwrap();
    // The runtime's `std` feature gives nalgebra the platform's sin and cos, which the
    // interpreter uses too (without it, libm's may differ in the last bit). The library itself
    // stays `no_std`.
    // The workspace's lock file pins the same versions as nmm's own build: nothing to fetch.
    std::fs::copy(root.join("Cargo.lock"), scratch.join("Cargo.lock")).unwrap();
    std::fs::write(
        scratch.join("src/lib.rs"),
        "//! Random models, compiled as a user's no_std crate would.\n#![no_std]\n#![deny(warnings, missing_docs)]\n\n/// The generated models.\npub mod models {\n    include!(\"nmm_models.rs\");\n}\n",
    )
    .unwrap();
    std::fs::write(scratch.join("src/bin/eval.rs"), main_rs(&models)).unwrap();

    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    // Users run clippy on their crates: the generated code must pass it, warnings denied. One
    // build does both, with clippy's driver as the compiler of the scratch crate (as `cargo
    // clippy` runs it, here in a full build): a `cargo clippy` before the run built the
    // dependencies a second time, about a fifth of this test.
    let clippy = Path::new(&cargo).with_file_name("clippy-driver");
    let output = Command::new(&cargo)
        .args(["run", "--quiet", "--bin", "eval"])
        .current_dir(&scratch)
        .env("CARGO_TARGET_DIR", root.join("target/scratch/target"))
        .env("RUSTC_WORKSPACE_WRAPPER", &clippy)
        .env("RUSTFLAGS", "-D warnings")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "the generated code of random models does not build or clippy refuses it:\n{stderr}"
    );
    assert!(!stderr.contains("warning"), "the generated code warns:\n{stderr}");

    let stdout = String::from_utf8(output.stdout).unwrap();
    let mut lines = stdout.lines();
    let mut compared = 0;
    for (name, m, points) in &models {
        for [q, um, up] in points {
            for _ in 0..19 {
                let line = lines.next().unwrap_or_else(|| panic!("{name}: output ends early"));
                let (head, values) = line.split_once(" [").map(|(h, v)| (h, format!("[{v}"))).unwrap();
                let (model, function) = head.split_once(' ').unwrap();
                assert_eq!(model, name);
                let got = parse_values(&values);
                let want = m.call(function, q, um, up);
                assert_eq!(got.len(), want.len(), "{name}.{function}");
                for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert!(same(*g, *w), "{name}.{function}[{k}] at q = {q:?}: compiled {g:e}, interpreted {w:e}");
                }
                compared += 1;
            }
        }
    }
    assert_eq!(compared, cases * 3 * 19);
    assert!(lines.next().is_none(), "more output than functions");
}
