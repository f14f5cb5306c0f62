//! Subcommands of `nmm`.

mod eval;
mod info;
mod run;
mod scaling;

use std::io::Write;

const USAGE: &str =
    "usage: nmm [run SCENARIO... [--out DIR] | figures [SCENARIO...] [--out DIR] | models | eval MODEL | codegen MODEL|FILE.json | ops MODEL|FILE.json | scaling | help]";

/// Runs the subcommand in `args`; errors are one-line messages.
pub fn run(args: &[String]) -> Result<(), String> {
    let rest = || args.iter().skip(1).map(String::as_str).collect::<Vec<_>>();
    match args.first().map(String::as_str) {
        None => run::run(&run::PAPER, std::path::Path::new("out"), run::Output::Everything),
        Some(cmd @ ("run" | "figures")) => {
            let (output, default_out) =
                if cmd == "run" { (run::Output::Everything, "out") } else { (run::Output::Figures, "docs/figures") };
            let rest = rest();
            let (files, out) = match rest.iter().position(|a| *a == "--out") {
                Some(i) => match rest.get(i + 1) {
                    Some(dir) if i + 2 == rest.len() => (&rest[..i], *dir),
                    Some(_) => return Err(format!("--out DIR must come last; {USAGE}")),
                    None => return Err("--out needs a directory".to_string()),
                },
                None => (&rest[..], default_out),
            };
            let files = if files.is_empty() && cmd == "figures" { &run::PAPER[..] } else { files };
            if files.is_empty() {
                return Err(format!("missing scenario file; {USAGE}"));
            }
            if let Some(flag) = files.iter().find(|f| f.starts_with("--")) {
                return Err(format!("unknown option `{flag}`; {USAGE}"));
            }
            run::run(files, std::path::Path::new(out), output)
        }
        Some("models") => no_more(&rest()).and_then(|()| info::models()),
        Some("eval") => eval::eval(&one(&rest(), "eval MODEL")?),
        Some("codegen") => info::codegen(&one(&rest(), "codegen MODEL|FILE.json")?),
        Some("ops") => info::ops(&one(&rest(), "ops MODEL|FILE.json")?),
        Some("scaling") => no_more(&rest()).and_then(|()| scaling::scaling()),
        Some("help" | "--help" | "-h") => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(format!("unknown command `{other}`; {USAGE}")),
    }
}

fn no_more(rest: &[&str]) -> Result<(), String> {
    match rest.first() {
        None => Ok(()),
        Some(extra) => Err(format!("unexpected argument `{extra}`; {USAGE}")),
    }
}

fn one(rest: &[&str], form: &str) -> Result<String, String> {
    match rest {
        [x] => Ok((*x).to_string()),
        [] => Err(format!("missing argument: nmm {form}")),
        [_, extra, ..] => Err(format!("unexpected argument `{extra}`: nmm {form}")),
    }
}

/// Writes to stdout, treating a closed pipe as the end of the output rather than a failure.
pub fn print(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(format!("cannot write output: {e}")),
        _ => Ok(()),
    }
}

/// The registered model called `name`, or a message listing the known ones.
pub fn model(name: &str) -> Result<&'static nmm::registry::Entry, String> {
    nmm::registry::find(name).ok_or_else(|| {
        let known: Vec<&str> = nmm::models::REGISTRY.iter().map(|e| e.name).collect();
        format!("unknown model `{name}` (known: {})", known.join(", "))
    })
}
