//! `nmm eval MODEL|FILE.json`: JSON lines in, every object of the model out, for
//! cross-checking. Input is read as bytes: a line that is not UTF-8 (or too long) gets an
//! error line, and the next lines are answered.

use std::io::{BufRead, Read};

use crate::registry::{Model, Objects, Point, Scalar, WheelInfo, WheelInputs, WheelOutputs};
use serde_json::{json, Value};

use super::{model, print};

/// Longest input line answered (a 16-joint model's point is under 2 KB).
const MAX_LINE: usize = 1 << 20;

fn numbers(v: &Value, key: &str, len: usize) -> Result<Vec<f64>, String> {
    match v.get(key) {
        None if key != "q" => Ok(vec![0.0; len]),
        None => Err("missing field `q`".to_string()),
        Some(Value::Array(items)) => {
            items.iter().map(|x| x.as_f64().ok_or_else(|| format!("`{key}` must be an array of numbers"))).collect()
        }
        Some(_) => Err(format!("`{key}` must be an array of numbers")),
    }
}

/// The fields an input line may have.
const FIELDS: [&str; 6] = ["q", "u_m", "u_p", "u_phi", "u_p_dot", "psi"];

fn point(e: &dyn Model, line: &str) -> Result<(Point, WheelInputs), String> {
    // A key given twice is refused, as in model and scenario files (serde_json keeps the last).
    let v: Value = nmm_codegen::model::json::parse_document("", line).map_err(|err| err.message)?;
    if !v.is_object() {
        return Err("expected an object {\"q\": [...], \"u_m\": [...], \"u_p\": [...]}".to_string());
    }
    if let Some(key) = v.as_object().and_then(|o| o.keys().find(|k| !FIELDS.contains(&k.as_str()))) {
        return Err(format!("unknown field `{key}` (expected {})", FIELDS.join(", ")));
    }
    let d = e.dims();
    let castors = e.wheel_info().castors.len();
    let p = Point { q: numbers(&v, "q", d.nq)?, u_m: numbers(&v, "u_m", d.nm)?, u_p: numbers(&v, "u_p", d.mp)? };
    let w = WheelInputs {
        u_phi: numbers(&v, "u_phi", d.nphi)?,
        u_p_dot: numbers(&v, "u_p_dot", d.mp)?,
        psi: numbers(&v, "psi", castors)?,
    };
    Ok((p, w))
}

/// The objects and the wheel commands as one JSON object (see [`to_json`]).
fn with_wheels(o: &Objects, info: &WheelInfo, w: &WheelOutputs) -> Value {
    let mut v = to_json(o);
    if let Some(map) = v.as_object_mut() {
        let entries = [
            ("wheels", json!(info.wheels)),
            ("wheel_rates", json!(w.rates)),
            ("steering_rates", json!(w.steering_rates)),
            ("castors", json!(info.castors)),
            ("castor_rates", json!(w.castor_rates)),
            ("castor_speeds", json!(w.castor_speeds)),
            ("base_singularity", json!(w.singularity)),
        ];
        for (k, x) in entries {
            map.insert(k.to_string(), x);
        }
    }
    v
}

/// The objects as one JSON object; non-finite numbers (e.g. ∇H where H = 0) become null.
pub fn to_json(o: &Objects) -> Value {
    json!({
        "f": o.f, "jbar": o.jbar, "jm": o.jm, "jp": o.jp, "gp": o.gp, "dgp_dphi": o.dgp_dphi,
        "a": o.a, "b": o.b, "h": o.h, "grad_h": o.grad_h,
        "wheel_angles": o.wheel_angles, "wheel_speeds": o.wheel_speeds,
    })
}

/// Answers each line of stdin; a bad line gets an error line and the next lines go on.
pub fn eval(name: &super::Target) -> Result<(), String> {
    let loaded = model(name)?;
    let e = loaded.get();
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let mut bytes = Vec::new();
    for i in 0.. {
        bytes.clear();
        let n = (&mut input)
            .take(MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut bytes)
            .map_err(|err| format!("cannot read stdin: {err}"))?;
        if n == 0 {
            break;
        }
        let answer = if bytes.len() > MAX_LINE && !bytes.ends_with(b"\n") {
            // Skip the rest of an overlong line.
            let mut rest = Vec::new();
            while !rest.ends_with(b"\n") {
                rest.clear();
                let k = (&mut input).take(1 << 16).read_until(b'\n', &mut rest).map_err(|err| err.to_string())?;
                if k == 0 {
                    break;
                }
            }
            json!({ "line": i + 1, "error": format!("line longer than {MAX_LINE} bytes") })
        } else {
            match std::str::from_utf8(&bytes) {
                Err(err) => json!({ "line": i + 1, "error": format!("not UTF-8: {err}") }),
                Ok(line) if line.trim().is_empty() => continue,
                Ok(line) => {
                    let answer = point(e, line).and_then(|(p, w)| {
                        let o = e.eval(&p, Scalar::F64)?;
                        let wheels = e.wheel_commands(&p.q, &p.u_p, &w)?;
                        Ok(with_wheels(&o, &e.wheel_info(), &wheels))
                    });
                    match answer {
                        Ok(v) => v,
                        Err(msg) => json!({ "line": i + 1, "error": msg }),
                    }
                }
            }
        };
        print(&format!("{answer}\n"))?;
    }
    Ok(())
}
