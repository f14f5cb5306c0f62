//! `nmm models`, `nmm codegen`, `nmm ops`, `nmm wheels`: what the generator made.

use super::{builtin, print, Target};

/// Lists every model with its dimensions and the order of q.
pub fn models() -> Result<(), String> {
    let w = super::builtins().iter().map(|e| e.name.len()).max().unwrap_or(0).max(16);
    let mut out = format!(
        "{:<w$} {:>4} {:>4} {:>4} {:>4} {:>4}  {}\n",
        "model", "ν_q", "μ_m", "μ_p", "μ_φ", "σ_t", "q (in order) | task"
    );
    for e in super::builtins() {
        let d = e.dims;
        out.push_str(&format!(
            "{:<w$} {:>4} {:>4} {:>4} {:>4} {:>4}  ({}) | ({})\n",
            e.name,
            d.nq,
            d.nm,
            d.mp,
            d.nphi,
            d.nt,
            e.configuration.join(", "),
            e.task.join(", ")
        ));
    }
    print(&out)
}

/// Generates the module of a registered model (from its file) or of a model file (now).
fn generate(target: &Target) -> Result<nmm_codegen::Generated, String> {
    let file = match target {
        Target::File(path) => path.clone(),
        Target::Builtin(name) => std::path::PathBuf::from(builtin(name)?.file),
    };
    let text = nmm_codegen::write::read_model(&file).map_err(|e| e.to_string())?;
    nmm_codegen::generate(&file.display().to_string(), &text).map_err(|e| e.to_string())
}

/// Prints the generated module. For a registered model this is the module the build
/// compiled, so it works away from the source tree too.
pub fn codegen(target: &Target) -> Result<(), String> {
    if let Target::Builtin(name) = target {
        if let Some(code) = builtin(name)?.generated {
            return print(code);
        }
    }
    print(&generate(target)?.code)
}

/// Prints the operation count of every generated function: for a registered model the
/// listing its build made (so it works away from the source tree), for a file one made now.
pub fn ops(target: &Target) -> Result<(), String> {
    if let Target::Builtin(name) = target {
        if let Some(listing) = builtin(name)?.ops {
            return print(listing);
        }
    }
    let g = generate(target)?;
    print(&nmm_codegen::emit::ops::listing(&g.ops))
}

/// Prints the base's wheels: Campion's type, each wheel and castor, and the wheel list.
pub fn wheels(target: &Target) -> Result<(), String> {
    let loaded = super::model(target)?;
    let e = loaded.get();
    let w = e.wheel_info();
    let (dm, ds) = w.delta;
    let mut out = format!("{}: delta_m = {dm}, delta_s = {ds}\n", e.name());
    if w.wheels.is_empty() && w.castors.is_empty() {
        out.push_str("no wheels: the base is given by its G_p columns (kind custom)\n");
        return print(&out);
    }
    out.push_str(&format!("{:<16} {:<16} {:>8}\n", "wheel", "type", "gamma"));
    for (i, name) in w.wheels.iter().enumerate() {
        out.push_str(&format!("{:<16} {:<16} {:>8}\n", name, w.kinds[i], w.gamma[i]));
    }
    for (name, [x, y, d]) in w.castors.iter().zip(&w.castor_geometry) {
        out.push_str(&format!("{name:<16} {:<16} {:>8}  axis ({x}, {y}), offset {d}\n", "castor", ""));
    }
    out.push_str(&format!(
        "rotation rates (rad/s): {}\n",
        if w.has_rates { "yes" } else { "no (the model gives no radii)" }
    ));
    if !w.wheel_list.is_empty() {
        out.push_str("wheel list:\n");
        out.push_str(&w.wheel_list);
        out.push('\n');
    }
    print(&out)
}
