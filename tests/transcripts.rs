//! The guide's and README's transcripts are tests: every ```console block runs its `$ nmm …`
//! commands from the repository root and compares what they print (stdout, then stderr)
//! with the text below them. In the expected text `[..]` stands for any part of a line and a
//! line `...` for any number of lines (timings, long listings); a last line `[exit: N]` is
//! the expected exit code (0 if absent). A generator change that changes a printed op count
//! or number fails here until the docs say the new one.

use std::path::{Path, PathBuf};
use std::process::Command;

fn docs() -> Vec<PathBuf> {
    let mut files = vec![PathBuf::from("README.md")];
    let mut guide: Vec<PathBuf> = std::fs::read_dir("docs/guide").unwrap().map(|e| e.unwrap().path()).collect();
    guide.sort();
    files.extend(guide.into_iter().filter(|p| p.extension().is_some_and(|e| e == "md")));
    files
}

/// One `$ command` and the text after it, with where it is written.
struct Transcript {
    at: String,
    args: Vec<String>,
    expected: Vec<String>,
    exit: i32,
}

fn transcripts(file: &Path) -> Vec<Transcript> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut out = Vec::new();
    let mut lines = text.lines().enumerate();
    while let Some((_, line)) = lines.next() {
        if line.trim_end() != "```console" {
            continue;
        }
        let mut block: Vec<(usize, &str)> = Vec::new();
        for (n, l) in lines.by_ref() {
            if l.starts_with("```") {
                break;
            }
            block.push((n + 1, l));
        }
        for (n, l) in &block {
            if let Some(cmd) = l.strip_prefix("$ ") {
                let expected: Vec<String> = block
                    .iter()
                    .skip_while(|(m, _)| m <= n)
                    .take_while(|(_, l)| !l.starts_with("$ "))
                    .map(|(_, l)| l.to_string())
                    .collect();
                let (expected, exit) = match expected.last().and_then(|l| l.strip_prefix("[exit: ")) {
                    Some(code) => {
                        (expected[..expected.len() - 1].to_vec(), code.trim_end_matches(']').parse().unwrap())
                    }
                    None => (expected, 0),
                };
                let args: Vec<String> = cmd.split_whitespace().map(String::from).collect();
                assert_eq!(args[0], "nmm", "{}:{n}: transcripts run nmm", file.display());
                out.push(Transcript {
                    at: format!("{}:{n}", file.display()),
                    args: args[1..].to_vec(),
                    expected,
                    exit,
                });
            }
        }
    }
    out
}

/// Whether `line` matches `pattern`, where `[..]` matches any text.
fn line_matches(pattern: &str, line: &str) -> bool {
    let parts: Vec<&str> = pattern.split("[..]").collect();
    if parts.len() == 1 {
        return pattern == line;
    }
    let Some(mut rest) = line.strip_prefix(parts[0]) else { return false };
    for (i, part) in parts.iter().enumerate().skip(1) {
        if i == parts.len() - 1 {
            return rest.ends_with(part);
        }
        match rest.find(part) {
            Some(k) => rest = &rest[k + part.len()..],
            None => return false,
        }
    }
    true
}

/// Whether `lines` match `pattern`, where a pattern line `...` matches any number of lines.
fn matches(pattern: &[String], lines: &[&str]) -> bool {
    match pattern.split_first() {
        None => lines.is_empty(),
        Some((p, rest)) if p == "..." => (0..=lines.len()).any(|k| matches(rest, &lines[k..])),
        Some((p, rest)) => !lines.is_empty() && line_matches(p, lines[0]) && matches(rest, &lines[1..]),
    }
}

/// What `t` printed, if it differs from what the docs show.
fn difference(t: &Transcript) -> Option<String> {
    let out = Command::new(env!("CARGO_BIN_EXE_nmm")).args(&t.args).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = text.lines().map(str::trim_end).collect();
    let code = out.status.code().unwrap_or(-1);
    (code != t.exit || !matches(&t.expected, &lines)).then(|| {
        format!("{}: `nmm {}` exited {code} (expected {}) and printed:\n{text}\n", t.at, t.args.join(" "), t.exit)
    })
}

#[test]
fn every_transcript_in_the_docs_prints_what_it_shows() {
    let all: Vec<Transcript> = docs().iter().flat_map(|f| transcripts(f)).collect();
    // The simulation runs take seconds each: one worker per core.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
    let mut failures: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                s.spawn(|| {
                    let mut found = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(t) = all.get(k) else { return found };
                        found.extend(difference(t));
                    }
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    failures.sort();
    let count = all.len();
    assert!(failures.is_empty(), "{} of {count} transcripts differ:\n{}", failures.len(), failures.join("\n"));
    assert!(count >= 10, "only {count} transcripts found");
    println!("{count} transcripts checked");
}

#[test]
fn the_pattern_language_matches_what_it_should_and_nothing_else() {
    assert!(line_matches("a [..] c", "a b b c") && !line_matches("a [..] c", "a b b d"));
    assert!(line_matches("[..]x", "yyx") && line_matches("x[..]", "xyy") && !line_matches("x", "xy"));
    let p: Vec<String> = ["a", "...", "d"].map(String::from).to_vec();
    assert!(matches(&p, &["a", "b", "c", "d"]) && matches(&p, &["a", "d"]) && !matches(&p, &["a", "b"]));
}
