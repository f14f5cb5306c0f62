//! Run reports: what `nmm run` writes, that `nmm report` makes the same page again from the
//! log, and a real browser (headless Chromium) opening it: no script error, the animation
//! advances, the plots hold the logged data.
//!
//! The browser test runs where `chromium` is installed (or `NMM_CHROMIUM` names it) and is
//! skipped with a loud line elsewhere, unless `NMM_REQUIRE_BROWSER=1` (CI sets it), where a
//! missing browser fails. It also saves a screenshot to target/report-test/screenshot.png,
//! and to the path in `NMM_SCREENSHOT_TO` if set (the README's is made so).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn nmm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nmm")).args(args).output().expect("nmm runs")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the scenarios into a fresh folder under target/report-test.
fn runs(name: &str, scenarios: &[&str]) -> PathBuf {
    let dir = root().join("target/report-test").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    let mut args = vec!["run"];
    args.extend(scenarios);
    args.extend(["--out", dir.to_str().unwrap()]);
    let out = nmm(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    dir
}

#[test]
fn a_run_writes_a_self_contained_report_and_an_index() {
    let dir = runs("written", &["scenarios/paper_law10.json", "scenarios/car_3r_spatial_law10.json"]);
    let page = std::fs::read_to_string(dir.join("paper_law10/report.html")).unwrap();
    assert!(page.len() < 3 << 20, "a 30 s run at 1 kHz gives {} bytes", page.len());
    // Nothing is fetched: no address, no external script or style.
    for needle in ["http://", "https://", "<script src", "<link"] {
        assert!(!page.contains(needle), "the report refers to `{needle}`");
    }
    for needle in ["\"frames\":{\"t\":[", "\"panels\":[", "task errors", "√det AAᵀ", "\"summary\":{"] {
        assert!(page.contains(needle), "the report lacks `{needle}`");
    }
    // The planar arm has no side view, the spatial one has.
    assert!(page.contains("\"side\":null"));
    let spatial = std::fs::read_to_string(dir.join("car_3r_spatial_law10/report.html")).unwrap();
    assert!(spatial.contains("\"side\":{\"bounds\":"));
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for run in ["paper_law10", "car_3r_spatial_law10"] {
        assert!(index.contains(&format!("href=\"./{run}/report.html\"")), "index lacks {run}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("paper_law10/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["model"], "car_2r");
    assert_eq!(summary["scenario"], "paper_law10");
}

#[test]
fn nmm_report_makes_the_same_page_again_from_the_log() {
    let dir = runs("again", &["scenarios/paper_law8.json"]);
    let page = dir.join("paper_law8/report.html");
    let first = std::fs::read(&page).unwrap();
    std::fs::remove_file(&page).unwrap();
    let out = nmm(&["report", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read(&page).unwrap() == first, "the report from log.csv differs from the run's");
    // A folder that holds no run is an error of one line.
    let out = nmm(&["report", root().join("docs").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
}

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("NMM_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"].iter().map(PathBuf::from).find(|p| p.is_file())
}

/// Headless Chromium on `url` with the flags a closed network needs; `extra` chooses what
/// it does (dump the DOM, take a screenshot).
fn browse(browser: &Path, profile: &Path, extra: &[&str], url: &str) -> Output {
    let _ = std::fs::remove_dir_all(profile);
    Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs")
}

#[test]
fn the_report_loads_animates_and_holds_the_data_in_a_browser() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("NMM_REQUIRE_BROWSER").is_none(),
            "NMM_REQUIRE_BROWSER is set but no chromium was found (install Debian's `chromium`)"
        );
        eprintln!("SKIPPED: no chromium found; the report was not opened in a browser");
        return;
    };
    let dir = runs("browser", &["scenarios/justin_7dof_law10.json"]);
    let report = dir.join("justin_7dof_law10/report.html");
    let url = format!("file://{}", report.display());
    // `?selftest`: the page plays at 5× and after two (virtual) seconds writes its state.
    let out = browse(
        &browser,
        &dir.join("profile"),
        &["--virtual-time-budget=5000", "--dump-dom"],
        &format!("{url}?selftest"),
    );
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom.find("<pre id=\"selftest\">").unwrap_or_else(|| panic!("no self-test in the page:\n{dom:.2000}"));
    let text = &dom[start + 19..];
    let text = &text[..text.find("</pre>").unwrap()];
    let state: serde_json::Value = serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"));
    assert_eq!(state["errors"], serde_json::json!([]), "the page reported errors");
    assert_eq!(state["advanced"], true, "the animation did not advance: {state}");
    assert!(state["frames"].as_u64().unwrap() >= 300, "{state}");
    assert!(state["panels"].as_u64().unwrap() >= 8, "{state}");
    // Every plotted series has its 2 × 1000 bucket extremes of the 30 s log.
    assert!(state["points"].as_u64().unwrap() >= 20_000, "{state}");
    eprintln!("self-test: {state}");
    // The page's first drawing, in ms after navigation started (the target is well under a
    // second; the bound leaves room for a loaded machine).
    assert!(state["drawn_ms"].as_f64().unwrap() < 3000.0, "{state}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("Uncaught"), "script errors:\n{stderr}");

    // A screenshot at t = 15 s, for a person to look at.
    let shot = root().join("target/report-test/screenshot.png");
    let _ = std::fs::remove_file(&shot);
    let size = "--window-size=1200,1500";
    let target = format!("--screenshot={}", shot.display());
    let out = browse(&browser, &dir.join("profile"), &[size, &target], &format!("{url}?t=15"));
    assert!(shot.is_file(), "no screenshot: {}", String::from_utf8_lossy(&out.stderr));
    let png = std::fs::read(&shot).unwrap();
    assert!(png.len() > 30_000 && png.starts_with(b"\x89PNG"), "the screenshot is empty");
    if let Some(to) = std::env::var_os("NMM_SCREENSHOT_TO") {
        std::fs::copy(&shot, to).unwrap();
    }
}

/// A scenario file written into `dir` from `base` with some fields replaced.
fn scenario_from(dir: &Path, base: &str, file: &str, fields: serde_json::Value) -> PathBuf {
    let mut s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(root().join(base)).unwrap()).unwrap();
    for (k, v) in fields.as_object().unwrap() {
        s[k] = v.clone();
    }
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(file);
    std::fs::write(&path, s.to_string()).unwrap();
    path
}

/// What a hostile user can put into a page: a summary naming a scenario and model with
/// markup in them, a scenario named like the template's placeholder, a run folder named
/// like a script link.
const HOSTILE: &str = "<img src=x onerror=\"document.body.setAttribute('data-pwned','1')\">__DATA__";

fn hostile_runs(name: &str) -> PathBuf {
    let dir = root().join("target/report-test").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    let file = scenario_from(
        &dir.join("scenarios"),
        "scenarios/paper_law8.json",
        "s.json",
        serde_json::json!({ "name": "__DATA__", "duration": 2.0 }),
    );
    let out = dir.join("runs");
    let o = nmm(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = out.join("javascript:alert(1)");
    std::fs::rename(out.join("__DATA__"), &run).unwrap();
    let summary_file = run.join("summary.json");
    let mut summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary_file).unwrap()).unwrap();
    summary["scenario"] = HOSTILE.into();
    summary["note"] = HOSTILE.into();
    std::fs::write(&summary_file, summary.to_string()).unwrap();
    let o = nmm(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

#[test]
fn names_from_files_go_into_the_page_as_text_and_links_stay_relative() {
    let out = hostile_runs("hostile");
    let page = std::fs::read_to_string(out.join("javascript:alert(1)/report.html")).unwrap();
    // No markup from the data: every `<` of it is escaped, in the title and in the data.
    assert!(!page.contains("<img"), "markup from the summary reached the page");
    assert!(page.contains("<title>nmm: &lt;img src=x"), "the title is not the escaped scenario name");
    // The placeholder in the name is text: the data block appears once, in its script.
    assert_eq!(page.matches("const D = {").count(), 1);
    assert!(page.contains("__DATA__ law (8)</title>"), "{}", &page[..page.find("</title>").unwrap() + 8]);
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(!index.contains("href=\"javascript:"), "a run folder became a script link");
    assert!(index.contains("href=\"./javascript%3Aalert%281%29/report.html\""), "{index}");
    assert!(!index.contains("<img src=x"), "markup from a summary reached the index");
}

#[test]
fn writes_replace_symbolic_links_instead_of_following_them() {
    let dir = runs("links", &["scenarios/paper_law8_alpha025.json"]);
    let run = dir.join("paper_law8_alpha025");
    let outside = root().join("target/report-test/links-outside.txt");
    std::fs::write(&outside, "not nmm's").unwrap();
    for file in ["report.html", "motion.png"] {
        std::fs::remove_file(run.join(file)).unwrap();
        std::os::unix::fs::symlink(&outside, run.join(file)).unwrap();
    }
    std::fs::remove_file(dir.join("index.html")).unwrap();
    std::os::unix::fs::symlink(&outside, dir.join("index.html")).unwrap();
    let o = nmm(&["report", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // `nmm run` into the same folder: its summary.json, log.csv and figures as links too.
    for file in ["summary.json", "log.csv", "errors.png"] {
        std::fs::remove_file(run.join(file)).unwrap();
        std::os::unix::fs::symlink(&outside, run.join(file)).unwrap();
    }
    let o = nmm(&["run", "scenarios/paper_law8_alpha025.json", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "not nmm's", "a write followed a link");
    for file in ["report.html", "motion.png", "summary.json", "log.csv", "errors.png"] {
        assert!(std::fs::symlink_metadata(run.join(file)).unwrap().is_file(), "{file} is still a link");
    }
    assert!(std::fs::symlink_metadata(dir.join("index.html")).unwrap().is_file());
}

#[test]
fn a_summary_that_is_not_a_regular_file_is_refused_at_once() {
    let dir = runs("fifo", &["scenarios/paper_law8_alpha025.json"]);
    let summary = dir.join("paper_law8_alpha025/summary.json");
    std::fs::remove_file(&summary).unwrap();
    let made = Command::new("mkfifo").arg(&summary).status().expect("mkfifo runs");
    assert!(made.success());
    let mut child = Command::new(env!("CARGO_BIN_EXE_nmm"))
        .args(["report", dir.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed().as_secs() > 30 {
            let _ = child.kill();
            panic!("nmm report waits on a FIFO summary.json");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(2));
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert!(err.contains("summary.json: not a regular file") && err.lines().count() == 1, "{err}");
}

#[test]
fn nmm_report_of_a_run_longer_than_the_figures_rows_makes_the_same_page() {
    // 60 s at 1 kHz: 60,001 rows, over the 40,000 the figures keep, so both thin them.
    let dir = root().join("target/report-test/long");
    let file = scenario_from(&dir, "scenarios/paper_law10.json", "long.json", serde_json::json!({ "duration": 60.0 }));
    let out = dir.join("runs");
    let o = nmm(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let page = out.join("long/report.html");
    let first = std::fs::read(&page).unwrap();
    std::fs::remove_file(&page).unwrap();
    let o = nmm(&["report", out.join("long").to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read(&page).unwrap() == first, "the report from log.csv differs from the run's");
}

#[test]
fn no_script_from_the_data_runs_in_a_browser() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("NMM_REQUIRE_BROWSER").is_none(),
            "NMM_REQUIRE_BROWSER is set but no chromium was found"
        );
        eprintln!("SKIPPED: no chromium found; the hostile report was not opened in a browser");
        return;
    };
    let out = hostile_runs("hostile-browser");
    for page in ["javascript:alert(1)/report.html?selftest", "index.html"] {
        let url = format!("file://{}/{page}", out.display());
        let o = browse(&browser, &out.join("profile"), &["--virtual-time-budget=5000", "--dump-dom"], &url);
        let dom = String::from_utf8_lossy(&o.stdout);
        assert!(dom.contains("</html>"), "{page}: no page:\n{dom:.2000}");
        assert!(!dom.contains("data-pwned=\"1\""), "{page}: script from the data ran");
        assert!(!String::from_utf8_lossy(&o.stderr).contains("Uncaught"), "{page}: script errors");
    }
    // The hostile name is shown, as text, in the summary table.
    let url = format!("file://{}/javascript:alert(1)/report.html?selftest", out.display());
    let o = browse(&browser, &out.join("profile"), &["--virtual-time-budget=5000", "--dump-dom"], &url);
    let dom = String::from_utf8_lossy(&o.stdout);
    assert!(dom.contains("&lt;img src=x onerror="), "the scenario's name is not shown as text");
    assert!(dom.contains("\"errors\":[]"), "the page reported errors");
}

#[test]
fn index_html_prints_the_failed_step_count_as_a_count() {
    let dir = std::env::temp_dir().join(format!("nmm-index-count-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let summary = serde_json::json!({ "model": "car_2r", "law": "(10)", "rms_error": 0.25, "failed_steps": 0 });
    nmm::report::index(&dir, &[("a_run".to_string(), summary)]).unwrap();
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(index.contains("<td>0.2500</td>") && index.contains("<td>0</td>"), "{index}");
    assert!(!index.contains("0.0000"), "{index}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn nmm_report_from_another_folder_says_how_to_find_the_model_file() {
    // A run of a model file records the file as `nmm run` was given it: from elsewhere that
    // path does not resolve, and the message says what to do.
    let dir = runs("elsewhere", &["tests/wheels/ackermann_2r_law8.json"]);
    let run = dir.join("ackermann_2r_law8");
    let out = Command::new(env!("CARGO_BIN_EXE_nmm"))
        .args(["report", run.to_str().unwrap()])
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("run `nmm report` from that folder, or give --model FILE"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    // With --model it works from anywhere.
    let model = root().join("tests/wheels/ackermann_2r.json");
    let out = Command::new(env!("CARGO_BIN_EXE_nmm"))
        .args(["report", run.to_str().unwrap(), "--model", model.to_str().unwrap()])
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
