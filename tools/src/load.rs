//! Finding what a command names: one of the built-in models (a registry such as nmm's
//! `nmm::models::REGISTRY`, given to each call) or a model file, and a scenario with the
//! model it runs on. The command line and the Python package load the same way, so a
//! scenario file means the same in both.

use std::path::{Path, PathBuf};

use crate::registry::{Entry, Model};
use crate::scenario::{is_model_file, parse_with, ModelInfo, Scenario};

/// What a model argument names: a built-in model, or a model file (any path, UTF-8 or not).
pub enum Target {
    /// A built-in model's name.
    Builtin(String),
    /// A model file.
    File(PathBuf),
}

impl Target {
    /// A file if the argument looks like one (ends in `.json` or has a folder), else a name.
    pub fn of(arg: &Path) -> Target {
        match arg.to_str() {
            Some(s) if !is_model_file(s) => Target::Builtin(s.to_string()),
            _ => Target::File(arg.to_path_buf()),
        }
    }
}

/// The model of `builtins` called `name`, or a message listing the known ones.
pub fn builtin(builtins: &'static [Entry], name: &str) -> Result<&'static Entry, String> {
    crate::registry::find_in(builtins, name).ok_or_else(|| {
        let known: Vec<&str> = builtins.iter().map(|e| e.name).collect();
        format!("unknown model `{name}` (known: {}; or give a model file, FILE.json)", known.join(", "))
    })
}

/// A built-in model, or a model file loaded into the interpreter.
pub enum Loaded {
    /// Generated code, compiled into nmm.
    Builtin(&'static Entry),
    /// A model file, evaluated by the interpreter.
    File(Box<crate::interpret::Interpreted>),
}

impl Loaded {
    /// The model behind the dynamic interface.
    pub fn get(&self) -> &(dyn Model + Sync) {
        match self {
            Loaded::Builtin(e) => *e,
            Loaded::File(m) => m.as_ref(),
        }
    }
}

/// A model of `builtins` by name, or a model file loaded into the interpreter.
pub fn model(builtins: &'static [Entry], target: &Target) -> Result<Loaded, String> {
    match target {
        Target::File(path) => Ok(Loaded::File(Box::new(crate::interpret::Interpreted::load(path)?))),
        Target::Builtin(name) => Ok(Loaded::Builtin(builtin(builtins, name)?)),
    }
}

/// What a model tells a scenario about itself.
pub fn info(model: &dyn Model) -> ModelInfo {
    ModelInfo {
        dims: model.dims(),
        configuration: model.configuration().iter().map(|s| s.to_string()).collect(),
        inputs: model.inputs().iter().map(|s| s.to_string()).collect(),
        rotation: model.rotation(),
    }
}

/// A scenario and the model it runs on.
pub struct ScenarioRun {
    /// The validated scenario.
    pub scenario: Scenario,
    /// Its model.
    pub model: Loaded,
    /// The model as `nmm report` finds it again: a built-in name or the model file's path.
    pub source: String,
}

/// Largest scenario file read.
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// The scenario in `text`, read from `shown` (used in messages); a `model` that is a file
/// path is resolved relative to `base` (the scenario file's folder).
pub fn scenario(builtins: &'static [Entry], shown: &str, text: &str, base: &Path) -> Result<ScenarioRun, String> {
    if text.len() > MAX_SCENARIO_BYTES {
        return Err(format!("{shown}: larger than {MAX_SCENARIO_BYTES} bytes"));
    }
    let mut found: Option<(Loaded, String)> = None;
    let cell = std::cell::RefCell::new(&mut found);
    let scenario = parse_with(shown, text, &|name| {
        let (target, source) = if is_model_file(name) {
            (Target::File(base.join(name)), base.join(name).display().to_string())
        } else {
            (Target::Builtin(name.to_string()), name.to_string())
        };
        let m = model(builtins, &target)?;
        let info = info(m.get());
        **cell.borrow_mut() = Some((m, source));
        Ok(info)
    })
    .map_err(|e| e.to_string())?;
    let (model, source) = found.ok_or_else(|| format!("{shown}: no model"))?;
    Ok(ScenarioRun { scenario, model, source })
}

/// The scenario file at `file`.
pub fn scenario_file(builtins: &'static [Entry], file: &Path) -> Result<ScenarioRun, String> {
    let text = nmm_codegen::write::read_model(file).map_err(|e| e.to_string())?;
    scenario(builtins, &file.display().to_string(), &text, file.parent().unwrap_or(Path::new(".")))
}

/// `summary.json` of a run: the summary and what `nmm report` needs to draw it again.
pub fn summary_json(summary: &crate::summary::Summary, run: &ScenarioRun) -> serde_json::Value {
    let mut json = summary.to_json();
    if let Some(map) = json.as_object_mut() {
        map.insert("scenario".into(), run.scenario.name.clone().into());
        map.insert("model".into(), run.source.clone().into());
        map.insert("law".into(), run.scenario.law.name().into());
    }
    json
}
