//! The `nmm` command line: subcommands parsed by clap (`--help` on every command,
//! `--version`, options in any order). A usage or input error is one line on stderr and exit
//! code 2; a run with failed steps, or a model that fails its checks, exits with 1.
//!
//! It lives here, apart from the crate that compiles the models, so that a model edit does
//! not recompile it: nmm's binary is `std::process::exit(nmm_tools::cli::main(&REGISTRY))`.

mod check;
mod eval;
mod info;
mod report;
mod run;
mod scaling;

use std::io::Write;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Generated kinematic controllers for nonholonomic mobile manipulators with steering wheels.
///
/// Without a command, runs the paper's case study (its four scenarios) into out/.
#[derive(Parser, Debug)]
#[command(
    name = "nmm",
    version,
    about = "Generated kinematic controllers for nonholonomic mobile manipulators with steering wheels",
    long_about = None,
    propagate_version = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// How a run is made and logged.
#[derive(clap::Args, Debug, Clone)]
pub struct RunOptions {
    /// Folder to write into: one subfolder per scenario.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Simulate in f32 (generated models only), as on a microcontroller's FPU.
    #[arg(long)]
    pub f32: bool,
    /// Write every N-th step to log.csv (the summary still sees every step).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub log_every: u64,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run scenario files: log, summary, figures and report per scenario, and one table.
    ///
    /// Each scenario's log.csv, summary.json, figures and report.html go into a folder of
    /// their own, with an index.html for all of them.
    Run {
        /// Scenario files (JSON).
        #[arg(required = true, value_name = "SCENARIO")]
        scenarios: Vec<PathBuf>,
        #[command(flatten)]
        options: RunOptions,
    },
    /// Redraw the guide's figures (default: the paper's four runs into docs/figures/).
    Figures {
        /// Scenario files (default: the paper's four).
        #[arg(value_name = "SCENARIO")]
        scenarios: Vec<PathBuf>,
        /// Folder to write into.
        #[arg(long, value_name = "DIR", default_value = "docs/figures")]
        out: PathBuf,
    },
    /// List the built-in models with their dimensions.
    Models,
    /// Answer JSON lines {"q": [...], "u_m": [...], "u_p": [...]} with every object of a model.
    Eval {
        /// A built-in model's name or a model file (evaluated by the interpreter).
        #[arg(value_name = "MODEL|FILE.json")]
        model: PathBuf,
    },
    /// Check every function of a model against finite differences and its rolling constraints.
    Check {
        /// A built-in model's name or a model file (evaluated by the interpreter).
        #[arg(value_name = "MODEL|FILE.json")]
        model: PathBuf,
        /// Random configurations per check.
        #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        points: u64,
    },
    /// Print the generated module of a model.
    Codegen {
        /// A built-in model's name or a model file.
        #[arg(value_name = "MODEL|FILE.json")]
        model: PathBuf,
    },
    /// Print the operation count of every generated function.
    Ops {
        /// A built-in model's name or a model file.
        #[arg(value_name = "MODEL|FILE.json")]
        model: PathBuf,
    },
    /// The base's wheels: Campion's type (δm, δs), each built wheel and castor, and a
    /// `wheels` base's wheel list as the loader expanded it (a preset's wheels).
    Wheels {
        /// A built-in model's name or a model file (evaluated by the interpreter).
        #[arg(value_name = "MODEL|FILE.json")]
        model: PathBuf,
    },
    /// How the generator grows with the arm, and every model's codegen time.
    Scaling {
        /// The largest arm generated: planar arms of 2 to min(N, 16) links, spatial chains
        /// of 6, 12, ... joints up to N.
        #[arg(long, value_name = "N", default_value_t = 30, value_parser = clap::value_parser!(u64).range(2..=64))]
        up_to: u64,
        /// Timed generations per row (the median is printed; default 5, 3 for spatial chains).
        #[arg(long, value_name = "R", value_parser = clap::value_parser!(u64).range(1..=100))]
        runs: Option<u64>,
    },
    /// Write report.html for runs made before, and index.html for a folder of runs.
    ///
    /// The reports are made from each run's log.csv and summary.json.
    Report {
        /// Run folders, or folders of run folders (like `out`).
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// The model, for runs whose summary.json does not name it: a built-in name or a file.
        #[arg(long, value_name = "MODEL|FILE.json")]
        model: Option<PathBuf>,
    },
}

/// What a command achieved when it did not fail outright.
pub enum Outcome {
    /// Everything as expected.
    Success,
    /// It ran, but something failed (steps of a run, checks of a model): exit code 1.
    Failed(String),
}

/// Parses the arguments, runs the command and returns the exit code.
pub fn main(builtins: &'static [Entry]) -> i32 {
    // Set once, before anything reads it.
    let _ = BUILTINS.set(builtins);
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            // clap's messages span lines (usage, hints); ours are one line.
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("invalid arguments");
            let first = first.strip_prefix("error: ").unwrap_or(first);
            eprintln!("nmm: error: {} (see `nmm --help`)", one_line(first));
            return 2;
        }
        Err(e) => {
            let _ = e.print();
            return 0;
        }
    };
    match run(cli) {
        Ok(Outcome::Success) => 0,
        Ok(Outcome::Failed(msg)) => {
            eprintln!("nmm: {}", one_line(&msg));
            1
        }
        Err(e) => {
            eprintln!("nmm: error: {}", one_line(&e));
            2
        }
    }
}

fn run(cli: Cli) -> Result<Outcome, String> {
    match cli.command {
        None => {
            let options = RunOptions { out: None, f32: false, log_every: 1 };
            let files: Vec<PathBuf> = run::PAPER.iter().map(PathBuf::from).collect();
            run::run(&files, &options, run::Output::Everything)
        }
        Some(Command::Run { scenarios, options }) => run::run(&scenarios, &options, run::Output::Everything),
        Some(Command::Figures { scenarios, out }) => {
            let files = if scenarios.is_empty() { run::PAPER.iter().map(PathBuf::from).collect() } else { scenarios };
            let options = RunOptions { out: Some(out), f32: false, log_every: 1 };
            run::run(&files, &options, run::Output::Figures)
        }
        Some(Command::Models) => info::models().map(|()| Outcome::Success),
        Some(Command::Eval { model }) => eval::eval(&target(&model)).map(|()| Outcome::Success),
        Some(Command::Check { model, points }) => check::check(&target(&model), points as usize),
        Some(Command::Codegen { model }) => info::codegen(&target(&model)).map(|()| Outcome::Success),
        Some(Command::Ops { model }) => info::ops(&target(&model)).map(|()| Outcome::Success),
        Some(Command::Wheels { model }) => info::wheels(&target(&model)).map(|()| Outcome::Success),
        Some(Command::Scaling { up_to, runs }) => {
            scaling::scaling(up_to as usize, runs.map(|r| r as usize)).map(|()| Outcome::Success)
        }
        Some(Command::Report { dirs, model }) => report::reports(&dirs, model.as_deref()),
    }
}

use crate::load::{Loaded, ScenarioRun, Target};
use crate::registry::Entry;

/// The built-in models `main` was given.
static BUILTINS: std::sync::OnceLock<&'static [Entry]> = std::sync::OnceLock::new();

fn builtins() -> &'static [Entry] {
    BUILTINS.get().copied().unwrap_or(&[])
}

fn builtin(name: &str) -> Result<&'static Entry, String> {
    crate::load::builtin(builtins(), name)
}

fn model(target: &Target) -> Result<Loaded, String> {
    crate::load::model(builtins(), target)
}

fn scenario(shown: &str, text: &str, base: &std::path::Path) -> Result<ScenarioRun, String> {
    crate::load::scenario(builtins(), shown, text, base)
}

fn target(arg: &std::path::Path) -> Target {
    Target::of(arg)
}

/// Messages may quote user input: control characters are escaped so an error stays one line.
fn one_line(s: &str) -> String {
    s.chars().flat_map(|c| if c.is_control() { c.escape_default().collect::<Vec<_>>() } else { vec![c] }).collect()
}

/// Writes to stdout, treating a closed pipe as the end of the output rather than a failure.
pub fn print(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(format!("cannot write output: {e}")),
        _ => Ok(()),
    }
}
