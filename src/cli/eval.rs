//! `nmm eval MODEL`: JSON lines in, every object of the model out, for cross-checking.

use std::io::BufRead;

use nmm::registry::{Entry, Objects, Point};
use serde_json::{json, Value};

use super::{model, print};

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

fn point(e: &Entry, line: &str) -> Result<Point, String> {
    let v: Value = serde_json::from_str(line).map_err(|err| format!("invalid JSON: {err}"))?;
    if !v.is_object() {
        return Err("expected an object {\"q\": [...], \"u_m\": [...], \"u_p\": [...]}".to_string());
    }
    if let Some(key) = v.as_object().and_then(|o| o.keys().find(|k| !["q", "u_m", "u_p"].contains(&k.as_str()))) {
        return Err(format!("unknown field `{key}` (expected q, u_m, u_p)"));
    }
    Ok(Point {
        q: numbers(&v, "q", e.dims.nq)?,
        u_m: numbers(&v, "u_m", e.dims.nm)?,
        u_p: numbers(&v, "u_p", e.dims.mp)?,
    })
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
pub fn eval(name: &str) -> Result<(), String> {
    let e = model(name)?;
    let stdin = std::io::stdin();
    for (i, line) in stdin.lock().lines().enumerate() {
        let line = line.map_err(|err| format!("cannot read stdin: {err}"))?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = match point(e, &line).and_then(|p| (e.eval_f64)(&p)) {
            Ok(o) => to_json(&o),
            Err(msg) => json!({ "line": i + 1, "error": msg }),
        };
        print(&format!("{answer}\n"))?;
    }
    Ok(())
}
