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

/// A warning when the steering angles' position limits hold a pole of G_p: the generated
/// `base_singularity` (a function of φ alone) changes sign inside the box, on a grid of 41
/// points per angle at the model's parameter values.
pub fn pole_in_steering_limits(file: &str, robot: &model::Robot, objects: &derive::Objects) -> Option<String> {
    let steering = &robot.limits.steering;
    let ranges: Vec<(f64, f64)> = steering.iter().map(|v| Some((v.min?, v.max?))).collect::<Option<_>>()?;
    if ranges.is_empty() || ranges.len() > 2 || robot.base_singularity.is_none() {
        return None;
    }
    let params: Vec<f64> = robot.params.iter().map(|p| p.value).collect();
    let nm = robot.arm.len() + robot.pose.len();
    let n: usize = 41;
    let (mut lo, mut hi): ((f64, Vec<f64>), (f64, Vec<f64>)) = ((f64::INFINITY, vec![]), (f64::NEG_INFINITY, vec![]));
    let points = n.pow(ranges.len() as u32);
    for k in 0..points {
        let phi: Vec<f64> = ranges
            .iter()
            .enumerate()
            .map(|(j, (a, b))| a + (b - a) * ((k / n.pow(j as u32)) % n) as f64 / (n - 1) as f64)
            .collect();
        let g = &robot.graph;
        let v = expr::eval::eval(g, &[objects.base_singularity], &|s| match g.symbol(s).kind {
            expr::SymKind::Param(i) => params[i],
            expr::SymKind::Config(i) if i >= nm => phi.get(i - nm).copied().unwrap_or(0.0),
            _ => 0.0,
        })[0];
        if v < lo.0 {
            lo = (v, phi.clone());
        }
        if v > hi.0 {
            hi = (v, phi);
        }
    }
    (lo.0 < 0.0 && hi.0 > 0.0).then(|| {
        let names: Vec<&str> = robot.steering.iter().map(|v| v.name.as_str()).collect();
        format!(
            "{file}: the position limits of ({}) hold a pole of G_p: base_singularity is {:.3} at ({}) and {:.3} at ({}), so the drive inputs stop determining the motion somewhere between",
            names.join(", "),
            lo.0,
            lo.1.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", "),
            hi.0,
            hi.1.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", "),
        )
    })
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
    let mut warnings = task_size_warnings(file, dims);
    warnings.extend(pole_in_steering_limits(file, &robot, &objects));
    Ok(Generated { name: robot.name, dims, code, ops, warnings, sources: robot.sources })
}
