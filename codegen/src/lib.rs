//! nmm-codegen: JSON descriptions of nonholonomic mobile manipulators → specialized Rust.
//!
//! The pipeline is a pure function per model, one module per stage:
//! [`model`] (JSON → validated [`model::Robot`]) → [`expr`] (hash-consed DAG) →
//! [`derive`](mod@derive) (the paper's objects, by symbolic differentiation) → [`optimize`] (CSE
//! schedule, sin/cos fusion) → [`emit`] (the items as tokens, the bodies as text, formatted source).
//! Only [`write`](mod@write) touches the file system.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod derive;
pub mod emit;
pub mod error;
pub mod expr;
pub mod interpret;
pub mod model;
pub mod optimize;
pub mod synthetic;
pub mod write;

pub use error::{Error, Result};
pub use write::{Builder, Output};

/// The generated module of one model.
#[derive(Clone, Debug)]
pub struct Generated {
    /// Module name.
    pub name: String,
    /// Dimensions in the paper's notation.
    pub dims: model::Dims,
    /// Formatted Rust source of the module, with its banner.
    pub code: String,
    /// Operation count of each generated function, in module order.
    pub ops: Vec<(&'static str, emit::OpCount)>,
    /// Warnings for the build: the model generates, but some laws cannot serve its task.
    pub warnings: Vec<String>,
    /// Files read besides the model file (a `urdf` arm's URDF): a change to them must rebuild.
    pub sources: Vec<std::path::PathBuf>,
}

/// Laws that cannot track a task of this size: (5) and (8) invert J̄ with μ_m + μ_p columns,
/// (10) inverts A with μ_u columns.
pub fn task_size_warnings(file: &str, d: model::Dims) -> Vec<String> {
    let mut out = Vec::new();
    if d.nt > d.nbar() {
        out.push(format!(
            "{file}: σ_t = {} > μ_m + μ_p = {}: laws (5) and (8) cannot track this task (running them is an error)",
            d.nt,
            d.nbar()
        ));
    }
    if d.nt > d.nu() {
        out.push(format!(
            "{file}: σ_t = {} > μ_u = {}: law (10) cannot track this task either (running it is an error)",
            d.nt,
            d.nu()
        ));
    }
    out
}

/// How generated code refers to the outside world.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Options {
    /// Path of the runtime crate in generated code (default `::nmm_runtime`); must be
    /// absolute (`::name…` or `crate::…`).
    pub runtime: String,
    /// Which routine generated code calls for sine and cosine (default [`Trig::Inline`]).
    pub trig: Trig,
    /// What lays out the function bodies (default [`Formatter::Layout`]).
    pub formatter: Formatter,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            runtime: emit::rebase::DEFAULT_RUNTIME.to_string(),
            trig: Trig::default(),
            formatter: Formatter::default(),
        }
    }
}

/// What formats the generated function bodies; both give the same text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Formatter {
    /// The emitter writes the bodies' lines itself ([`emit::layout`]), with prettyplease's
    /// line breaking: a long chain's bodies in a fraction of the time a parse takes.
    #[default]
    Layout,
    /// The bodies are written on one line each and the whole module is parsed by syn and
    /// printed by prettyplease: slow on long chains; the reference the layout is tested against.
    Prettyplease,
}

/// Which routine computes the sines and cosines of generated code.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Trig {
    /// nmm-runtime's kernels, inlined: all angles of a function in one
    /// `trig::sin_cos([..])` call; f32 in double precision where the processor has double
    /// vector registers, pure f32 elsewhere (a Cortex-M4F links no double-precision routine).
    #[default]
    Inline,
    /// The scalar's own `sin_cos`, one call per angle: std's with std, libm's without.
    Std,
    /// The libm crate's `sincos`/`sincosf` for all angles of a function in one
    /// `trig::libm_sin_cos([..])` call, with or without std.
    Libm,
}

/// Refuses a model whose derived functions divide by zero (or leave the reals) whatever the
/// configuration, at the model's parameter values: a zero wheelbase or track, coincident
/// wheels. Each expression of the file was checked as it was read; this covers what the
/// base, arm and task kinds derive from them.
fn check_parameter_values(robot: &model::Robot, objects: &derive::Objects) -> Result<()> {
    let params: Vec<f64> = robot.params.iter().map(|p| p.value).collect();
    for f in emit::module::functions(robot, objects) {
        let mut roots = Vec::new();
        f.value.entries(&mut roots);
        if let Some(v) = expr::eval::non_finite_parameter_part(&robot.graph, &roots, &params) {
            return Err(Error {
                file: robot.file.clone(),
                path: "parameters".to_string(),
                message: format!(
                    "at these values the generated `{}` computes {v} from the parameters alone (a zero length, coincident wheels or another degenerate geometry)",
                    f.name
                ),
            });
        }
    }
    Ok(())
}

/// Generates the module of the model in `text`, read from `file` (used in messages).
pub fn generate(file: &str, text: &str) -> Result<Generated> {
    generate_with(file, text, &Options::default())
}

/// [`generate`] with the given [`Options`].
pub fn generate_with(file: &str, text: &str, options: &Options) -> Result<Generated> {
    let runtime = emit::rebase::parse_path(&options.runtime).map_err(|message| Error {
        file: file.to_string(),
        path: String::new(),
        message,
    })?;
    let mut robot = model::load(file, text)?;
    let objects = derive::derive(&mut robot);
    check_parameter_values(&robot, &objects)?;
    let module = emit::module(&robot, &objects, options.trig, &options.runtime);
    let tokens = if options.runtime == emit::rebase::DEFAULT_RUNTIME {
        module.tokens
    } else {
        emit::rebase::rebase(module.tokens, &runtime)
    };
    let text = emit::format::format(tokens, &module.functions, options.formatter).map_err(|e| Error {
        file: file.to_string(),
        path: String::new(),
        message: format!("internal error: {e}"),
    })?;
    let code = format!(
        "// @generated by nmm-codegen from `{file}`. Do not edit: change the model file and rebuild.\n\n{text}"
    );
    let ops = module.functions.into_iter().map(|f| (f.name, f.ops)).collect();
    let dims = robot.dims();
    let warnings = task_size_warnings(file, dims);
    Ok(Generated { name: robot.name, dims, code, ops, warnings, sources: robot.sources })
}
