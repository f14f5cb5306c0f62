//! The Rust in the docs is code that compiles: every ```rust block of the README and the
//! guide is lines of a file that CI builds, named by a comment `// PATH` (or `// PATH: why`)
//! before them; PATH is looked up in examples/own-crate, then in the repository. Each line
//! must appear in that file in order, whitespace aside; comments that only explain are
//! skipped. The crate-level doc test of nmm runs the car_2r control loop itself.

fn blocks(text: &str) -> Vec<(usize, Vec<&str>)> {
    let mut out = Vec::new();
    let mut lines = text.lines().enumerate();
    while let Some((n, line)) = lines.next() {
        if line.starts_with("```rust") {
            out.push((n + 1, lines.by_ref().map(|(_, l)| l).take_while(|l| !l.starts_with("```")).collect()));
        }
    }
    out
}

/// The file a marker comment names, if it names one.
fn marker(line: &str) -> Option<std::path::PathBuf> {
    let rest = line.trim().strip_prefix("// ")?;
    let path = rest.split([':', ' ']).next()?;
    if !path.ends_with(".rs") {
        return None;
    }
    ["examples/own-crate", "."].iter().map(|root| std::path::Path::new(root).join(path)).find(|p| p.is_file())
}

fn squeeze(s: &str) -> String {
    s.chars().filter(|c| !c.is_whitespace()).collect()
}

#[test]
fn every_rust_snippet_is_code_ci_builds() {
    let mut files = vec![std::path::PathBuf::from("README.md")];
    files.extend(std::fs::read_dir("docs/guide").unwrap().map(|e| e.unwrap().path()));
    let mut checked = 0;
    for doc in files.iter().filter(|p| p.extension().is_some_and(|e| e == "md")) {
        let text = std::fs::read_to_string(doc).unwrap();
        for (at, lines) in blocks(&text) {
            let mut source: Option<(std::path::PathBuf, String, usize)> = None;
            for line in lines {
                if let Some(path) = marker(line) {
                    let code = squeeze(&std::fs::read_to_string(&path).unwrap());
                    source = Some((path, code, 0));
                    continue;
                }
                let code = line.split(" // ").next().unwrap_or(line);
                let t = code.trim();
                if t.is_empty() || (t.starts_with("//") && !t.starts_with("///")) {
                    continue;
                }
                let Some((path, file, from)) = source.as_mut() else {
                    panic!(
                        "{}:{at}: a Rust snippet needs a `// PATH` comment naming the file it is from",
                        doc.display()
                    )
                };
                let want = squeeze(t);
                match file[*from..].find(&want) {
                    Some(k) => *from += k + want.len(),
                    None => {
                        panic!("{}:{at}: `{t}` is not in {} (after the lines before it)", doc.display(), path.display())
                    }
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 30, "only {checked} snippet lines checked");
    println!("{checked} snippet lines checked");
}

#[test]
fn every_relative_link_in_the_docs_points_to_a_file() {
    let mut files = vec![std::path::PathBuf::from("README.md")];
    for dir in ["docs", "docs/guide"] {
        files.extend(std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()));
    }
    let mut checked = 0;
    for doc in files.iter().filter(|p| p.extension().is_some_and(|e| e == "md")) {
        let text = std::fs::read_to_string(doc).unwrap();
        for rest in text.match_indices("](").map(|(k, _)| &text[k + 2..]) {
            let Some(end) = rest.find(')') else { continue };
            let target = rest[..end].split('#').next().unwrap_or("");
            if target.is_empty() || target.contains("://") || target.contains(' ') {
                continue;
            }
            let path = doc.parent().unwrap().join(target);
            assert!(path.exists(), "{}: the link `{target}` points to nothing ({})", doc.display(), path.display());
            checked += 1;
        }
    }
    assert!(checked >= 15, "only {checked} links checked");
    println!("{checked} links checked");
}
