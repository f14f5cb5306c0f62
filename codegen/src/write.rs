//! The one stage that touches the file system: the [`Builder`] a `build.rs` calls.
//!
//! ```no_run
//! // In the `fn main` of the build.rs of a crate with its own `models/` folder:
//! nmm_codegen::Builder::new().model("models").build();
//! ```
//!
//! and in the crate, `pub mod models { include!(concat!(env!("OUT_DIR"), "/nmm_models.rs")); }`.
//!
//! Every model becomes `nmm_models/<name>.rs` in the output folder; the include file
//! [`INCLUDE_FILE`] includes them all. Optionally the builder also writes [`REGISTRY_FILE`]
//! (the models behind nmm's dynamic interface, for the command line) and [`TESTS_FILE`] (one
//! derivative-check `#[test]` per model and check, for `cargo test`). Files are rewritten
//! only when their bytes change, so an unchanged model recompiles nothing.

use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::{generate_with, Error, Generated, Options, Result, Trig};

/// The include file: `include!`s every generated module.
pub const INCLUDE_FILE: &str = "nmm_models.rs";
/// The registry file: `pub static REGISTRY: &[nmm::registry::Entry]` over every model.
pub const REGISTRY_FILE: &str = "nmm_registry.rs";
/// The tests file: one `#[test]` per model and derivative check.
pub const TESTS_FILE: &str = "nmm_tests.rs";
/// The folder of the generated modules, inside the output folder.
pub const MODULE_DIR: &str = "nmm_models";
/// Model files larger than this are refused (the largest shipped model is 5 KB).
pub const MAX_MODEL_BYTES: u64 = 1 << 20;

/// Generates modules from model files for a crate's `build.rs`, in the manner of
/// prost-build: a few options, then [`Builder::build`].
#[derive(Clone, Debug)]
pub struct Builder {
    inputs: Vec<PathBuf>,
    out_dir: Option<PathBuf>,
    options: Options,
    nmm: String,
    registry: Option<String>,
    tests: Option<Tests>,
}

/// Where the derivative tests of [`TESTS_FILE`] take each model from.
#[derive(Clone, Debug)]
enum Tests {
    /// The path of the module holding the generated modules: the tests build their own entries.
    Models(String),
    /// The path of a registry the crate compiles: the tests look their entries up in it.
    Registry(String),
}

impl Default for Builder {
    fn default() -> Self {
        Builder::new()
    }
}

/// What [`Builder::generate`] did.
#[derive(Clone, Debug)]
pub struct Output {
    /// Every model file and URDF read and every folder listed, for `cargo::rerun-if-changed`.
    pub watched: Vec<PathBuf>,
    /// The generated modules, in file-name order, with the file each came from.
    pub models: Vec<(Generated, String)>,
    /// Warnings for the build (laws that cannot serve a model's task).
    pub warnings: Vec<String>,
    /// The folder the files were written to.
    pub out_dir: PathBuf,
}

impl Builder {
    /// A builder with no models, writing into `OUT_DIR`, generated code naming the runtime
    /// `::nmm_runtime`.
    pub fn new() -> Builder {
        Builder {
            inputs: Vec::new(),
            out_dir: None,
            options: Options::default(),
            nmm: "::nmm".to_string(),
            registry: None,
            tests: None,
        }
    }

    /// Adds a model file, or a folder whose `*.json` files are all models.
    pub fn model(mut self, path: impl AsRef<Path>) -> Builder {
        self.inputs.push(path.as_ref().to_path_buf());
        self
    }

    /// Writes into `dir` instead of `OUT_DIR`.
    pub fn out_dir(mut self, dir: impl AsRef<Path>) -> Builder {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// The path generated code uses for the runtime crate, for a crate that reaches it
    /// through a re-export (`::nmm::runtime`) or under another name. Default `::nmm_runtime`.
    pub fn runtime_path(mut self, path: &str) -> Builder {
        self.options.runtime = path.to_string();
        self
    }

    /// Which routine generated code calls for sine and cosine. Default [`Trig::Inline`].
    pub fn trig(mut self, trig: Trig) -> Builder {
        self.options.trig = trig;
        self
    }

    /// The path of the `nmm` crate in the registry and tests files. Default `::nmm`.
    pub fn nmm_path(mut self, path: &str) -> Builder {
        self.nmm = path.to_string();
        self
    }

    /// Also writes [`REGISTRY_FILE`], a `REGISTRY` of every model for nmm's dynamic
    /// interface; `models` is the path of the module holding the included models (for
    /// example `crate::models`). Needs `nmm` (with `std`) where it is included.
    pub fn registry(mut self, models: &str) -> Builder {
        self.registry = Some(models.to_string());
        self
    }

    /// Also writes [`TESTS_FILE`]: one `#[test]` per model and derivative check, for an
    /// integration test to include; `models` is the path of the module holding the included
    /// models as the test sees it (for example `my_robot::models`). Needs `nmm` as a
    /// dev-dependency.
    pub fn derivative_tests(mut self, models: &str) -> Builder {
        self.tests = Some(Tests::Models(models.to_string()));
        self
    }

    /// Also writes [`TESTS_FILE`] as [`Builder::derivative_tests`] does, with the tests taking
    /// each model's entry from the crate's own registry: `registry` is the path of a `REGISTRY`
    /// (the [`Builder::registry`] file's, or any collection of `nmm::registry::Entry` that
    /// derefs to a slice and lists every model) as the test sees it, for example
    /// `my_robot::models::REGISTRY`. The tests then check the code the crate compiled, and the
    /// generated functions, which are `#[inline]`, are not compiled a second time into the
    /// test (nmm's and nmm-robots' derivative tests took 23.7 s to build with entries of their
    /// own, 1.3 s so).
    pub fn derivative_tests_from_registry(mut self, registry: &str) -> Builder {
        self.tests = Some(Tests::Registry(registry.to_string()));
        self
    }

    /// Generates every model and writes the files. Does not print anything.
    pub fn generate(&self) -> Result<Output> {
        let out_dir = match &self.out_dir {
            Some(dir) => dir.clone(),
            None => std::env::var_os("OUT_DIR").map(PathBuf::from).ok_or_else(|| Error {
                file: "build.rs".to_string(),
                path: String::new(),
                message: "OUT_DIR is not set: call the builder from a build script, or give it an out_dir".to_string(),
            })?,
        };
        let tests = match &self.tests {
            Some(Tests::Models(p)) => Some(("derivative_tests", p)),
            Some(Tests::Registry(p)) => Some(("derivative_tests_from_registry", p)),
            None => None,
        };
        for (what, p) in [self.registry.as_ref().map(|p| ("registry", p)), tests].into_iter().flatten() {
            check_module_path(p).map_err(|message| Error {
                file: "build.rs".to_string(),
                path: what.to_string(),
                message,
            })?;
        }
        check_runtime_path(&self.options.runtime).map_err(|message| Error {
            file: "build.rs".to_string(),
            path: "runtime_path".to_string(),
            message,
        })?;
        check_module_path(self.nmm.strip_prefix("::").unwrap_or(&self.nmm)).map_err(|message| Error {
            file: "build.rs".to_string(),
            path: "nmm_path".to_string(),
            message,
        })?;
        let mut watched = Vec::new();
        let mut files = Vec::new();
        for input in &self.inputs {
            if input.is_dir() {
                watched.push(input.clone());
                files.extend(model_files(input)?);
            } else {
                files.push(input.clone());
            }
        }
        let mut models: Vec<(Generated, String)> = Vec::new();
        for path in &files {
            watched.push(path.clone());
            let file = path.display().to_string();
            let text = read_model(path)?;
            let g = generate_with(&file, &text, &self.options)?;
            watched.extend(g.sources.iter().cloned());
            if let Some((_, other_file)) = models.iter().find(|(o, _)| o.name == g.name) {
                return Err(Error {
                    file,
                    path: "name".into(),
                    message: format!("model name `{}` is already used by {other_file}", g.name),
                });
            }
            models.push((g, file));
        }
        let io = |path: &Path| {
            let file = path.display().to_string();
            move |e: std::io::Error| Error { file, path: String::new(), message: format!("cannot write: {e}") }
        };
        let module_dir = out_dir.join(MODULE_DIR);
        fs::create_dir_all(&module_dir).map_err(io(&module_dir))?;
        for (g, _) in &models {
            write_if_changed(&module_dir.join(format!("{}.rs", g.name)), &g.code)?;
        }
        write_if_changed(&out_dir.join(INCLUDE_FILE), &include_file(&models))?;
        if let Some(paths) = &self.registry {
            write_if_changed(&out_dir.join(REGISTRY_FILE), &registry_file(&models, &self.nmm, paths))?;
        }
        if let Some(tests) = &self.tests {
            write_if_changed(&out_dir.join(TESTS_FILE), &tests_file(&models, &self.nmm, tests))?;
        }
        let warnings = models.iter().flat_map(|(g, _)| g.warnings.clone()).collect();
        Ok(Output { watched, models, warnings, out_dir })
    }

    /// For `build.rs`: generates, prints `cargo::rerun-if-changed` for every model file and
    /// folder and `cargo::warning` for every warning; a bad model prints one `cargo::error`
    /// line (file, JSON path, problem), which fails the build without a backtrace.
    pub fn build(&self) {
        for input in &self.inputs {
            println!("cargo::rerun-if-changed={}", input.display());
        }
        match self.generate() {
            Ok(out) => {
                for path in &out.watched {
                    println!("cargo::rerun-if-changed={}", path.display());
                }
                for w in &out.warnings {
                    println!("cargo::warning={w}");
                }
            }
            Err(e) => println!("cargo::error={e}"),
        }
    }
}

/// A module path for generated `use` items: identifiers separated by `::`, optionally
/// absolute.
fn check_module_path(path: &str) -> std::result::Result<(), String> {
    if crate::emit::rebase::is_path(path) {
        Ok(())
    } else {
        Err(format!("`{path}` is not a module path like `my_crate::models`"))
    }
}

/// A path that names the runtime crate from any module of the user's crate: `::name…`
/// (an extern crate) or `crate::…` (a re-export in the crate itself). `self`, `super` and
/// `Self` would name the generated module's neighbours, and `::crate` or `::self` nothing.
fn check_runtime_path(path: &str) -> std::result::Result<(), String> {
    let (absolute, rest) = match path.strip_prefix("::") {
        Some(rest) => (true, rest),
        None => (false, path),
    };
    let first = rest.split("::").next().unwrap_or("");
    let refused = matches!(first, "self" | "super" | "Self") || (absolute && first == "crate");
    if !crate::emit::rebase::is_path(rest) || refused || !(absolute || first == "crate") {
        return Err(format!(
            "`{path}` cannot name the runtime crate from generated code: give `::nmm_runtime`, `::nmm::runtime` or `crate::path::to::runtime`"
        ));
    }
    Ok(())
}

fn include_file(models: &[(Generated, String)]) -> String {
    let mut s = String::from("// @generated by nmm-codegen: one module per model file. Do not edit.\n\n");
    for (g, _) in models {
        s.push_str(&format!("include!(\"{MODULE_DIR}/{}.rs\");\n", g.name));
    }
    s
}

fn registry_file(models: &[(Generated, String)], nmm: &str, paths: &str) -> String {
    let mut s = String::from("// @generated by nmm-codegen: the registry of every model. Do not edit.\n\n");
    s.push_str("/// Every generated model, in file-name order, behind nmm's dynamic interface.\n");
    s.push_str(&format!("pub static REGISTRY: &[{nmm}::registry::Entry] = &[\n"));
    for (g, file) in models {
        s.push_str(&format!(
            "    {{\n        use {paths}::{name} as model;\n        {nmm}::registry_entry!(model, {file:?}, Some(include_str!(\"{MODULE_DIR}/{name}.rs\")), Some({ops:?}))\n    }},\n",
            name = g.name,
            ops = crate::emit::ops::listing(&g.ops),
        ));
    }
    s.push_str("];\n");
    s
}

fn tests_file(models: &[(Generated, String)], nmm: &str, tests: &Tests) -> String {
    let mut s = String::from("// @generated by nmm-codegen: derivative checks of every model. Do not edit.\n\n");
    s.push_str("/// One test per model and check: the generated functions against finite differences.\n");
    s.push_str("mod nmm_derivative_tests {\n");
    match tests {
        Tests::Models(paths) => {
            s.push_str(&format!("    use {paths} as models;\n"));
            s.push_str(&format!("    {nmm}::derivative_tests!(models:"));
        }
        Tests::Registry(registry) => s.push_str(&format!("    {nmm}::derivative_tests!(registry: {registry};")),
    }
    for (i, (g, file)) in models.iter().enumerate() {
        s.push_str(&format!("{} {} = {file:?}", if i == 0 { "" } else { "," }, g.name));
    }
    s.push_str(");\n}\n");
    s
}

/// Model files (`*.json`) of a folder, sorted by name so the output is deterministic.
pub fn model_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let io = |e: std::io::Error| Error { file: dir.display().to_string(), path: String::new(), message: e.to_string() };
    let mut files: Vec<PathBuf> =
        fs::read_dir(dir).map_err(io)?.map(|e| e.map(|e| e.path())).collect::<std::io::Result<_>>().map_err(io)?;
    files.retain(|p| p.extension().is_some_and(|e| e == "json"));
    files.sort();
    Ok(files)
}

/// The text of a model file: a regular file of at most [`MAX_MODEL_BYTES`], in UTF-8.
/// FIFOs, devices and folders are refused before anything is read.
pub fn read_model(path: &Path) -> Result<String> {
    let file = path.display().to_string();
    let err = |message: String| Error { file: file.clone(), path: String::new(), message };
    let meta = fs::metadata(path).map_err(|e| err(format!("cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(err("not a regular file".to_string()));
    }
    if meta.len() > MAX_MODEL_BYTES {
        return Err(err(format!("{} bytes: larger than the limit of {MAX_MODEL_BYTES} bytes", meta.len())));
    }
    let mut bytes = Vec::new();
    fs::File::open(path)
        .and_then(|f| f.take(MAX_MODEL_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| err(format!("cannot read: {e}")))?;
    if bytes.len() as u64 > MAX_MODEL_BYTES {
        return Err(err(format!("larger than the limit of {MAX_MODEL_BYTES} bytes")));
    }
    String::from_utf8(bytes).map_err(|e| err(format!("not UTF-8 (byte {})", e.utf8_error().valid_up_to())))
}

fn write_if_changed(path: &Path, text: &str) -> Result<()> {
    if fs::read_to_string(path).is_ok_and(|old| old == text) {
        return Ok(());
    }
    fs::write(path, text).map_err(|e| Error {
        file: path.display().to_string(),
        path: String::new(),
        message: format!("cannot write: {e}"),
    })
}
