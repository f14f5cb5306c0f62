//! Synthetic model files of any size, for measuring how generation grows (`nmm scaling`,
//! the growth tests): arms of n joints on car_2r's car-like base.
//!
//! ```
//! let g = nmm_codegen::generate("models/scaling.json", &nmm_codegen::synthetic::spatial_chain(6)).unwrap();
//! assert_eq!(g.name, "chain_6");
//! ```

/// A planar arm of `n` links of 0.15 m with the planar position task (σ_t = 2).
pub fn planar_chain(n: usize) -> String {
    let joints: Vec<String> = (1..=n).map(|k| format!(r#"{{ "name": "theta{k}", "length": "l_link" }}"#)).collect();
    format!(
        r#"{{ "name": "car_{n}r", "parameters": {{ "l": 0.7, "d": 0.4, "l_link": 0.15 }},
  "arm": {{ "kind": "planar", "mount": ["d", 0], "joints": [{}] }},
  "base": {{ "kind": "car_like", "drive": "front", "wheelbase": "l" }},
  "task": {{ "kind": "planar_position" }} }}"#,
        joints.join(", ")
    )
}

/// A spatial DH chain of `n` revolute joints (twists alternating ±π/2, link offsets of
/// 0.05–0.1 m, repeating every six joints) with the geometric pose task (σ_t = 6).
pub fn spatial_chain(n: usize) -> String {
    let joints: Vec<String> = (1..=n)
        .map(|k| {
            let a = if k % 3 == 0 { 0.05 } else { 0.1 };
            let alpha = if k % 2 == 1 { "pi/2" } else { "-pi/2" };
            let d = if k % 2 == 0 { 0.08 } else { 0.0 };
            format!(
                r#"{{ "name": "q{k}", "a": {a}, "alpha": "{alpha}", "d": {d}, "theta": {} }}"#,
                0.1 * (k % 6) as f64
            )
        })
        .collect();
    format!(
        r#"{{ "name": "chain_{n}", "parameters": {{ "l": 0.7 }},
  "arm": {{ "kind": "dh", "mount": [0.3, 0, 0.4], "joints": [{}] }},
  "base": {{ "kind": "car_like", "drive": "front", "wheelbase": "l" }},
  "task": {{ "kind": "spatial_pose", "orientation": "geometric" }} }}"#,
        joints.join(", ")
    )
}
