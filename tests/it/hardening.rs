//! Hardening (issue 11): every command finishes on legal-but-extreme specs, exits with 0 or
//! 2, and prints no non-finite number as a result; the reader's size limits and the
//! messages of the edge cases, each located where it belongs.
//!
//! The corpus is written into a temporary directory; every command runs under a timeout
//! (spawned and polled, killed and failed after [`TIMEOUT`]), two at a time.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use glimit::analysis::cases::{Case, Comparison};
use glimit::analysis::simulate::Trace;
use glimit::spec::Spec;
use nalgebra::DMatrix;

/// A command that runs longer than this hangs. Raised from 120 s when `report` gained the
/// slowest-robust-rate search (a bisection over the nominal plant and every vertex of the set,
/// about 14 s in a release build): on a 2-core machine shared with other jobs, reports of the
/// corpus's extreme gains exceeded 120 s in this test's build (the search is bounded: a fixed
/// tolerance over a fixed range). The test asserts termination; 300 s is still a hang to a user.
const TIMEOUT: Duration = Duration::from_secs(300);

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary directory for one test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("glimit-hardening-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The reference spec.
fn reference() -> String {
    std::fs::read_to_string(root().join("specs/glimit.toml")).unwrap()
}

/// The reference spec up to its first `[[umbilical]]`: no umbilicals, no `[uncertainty]`.
fn without_umbilicals() -> String {
    let text = reference();
    let at = text.find("[[umbilical]]").unwrap();
    text[..at].to_string()
}

/// The reference spec with only its first `n` modules.
fn with_modules(n: usize) -> String {
    let text = reference();
    let starts: Vec<usize> = text.match_indices("[[module]]").map(|(i, _)| i).collect();
    let end = text.find("[[umbilical]]").unwrap();
    let cut = starts.get(n).copied().unwrap_or(end);
    format!("{}{}", &text[..cut], &text[end..])
}

/// The legal-but-extreme specs: (file stem, text).
fn corpus() -> Vec<(String, String)> {
    let mut specs = vec![
        ("no-umbilicals".to_string(), without_umbilicals()),
        (
            "zero-umbilical".into(),
            without_umbilicals()
                + "[[umbilical]]\nattach = [0.18, 0.1, -0.03]\nstiffness = 0.0\ndamping = 0.0\n",
        ),
        (
            "damping-only".into(),
            without_umbilicals()
                + "[[umbilical]]\nattach = [0.18, 0.1, -0.03]\nstiffness = 0.0\ndamping = 0.3\n",
        ),
        (
            "negative-stiffness".into(),
            reference().replace(
                "damping = [0.30, 0.25, 0.35]",
                "damping = [0.30, 0.25, 0.35]\nstiffness_scale = -5.0",
            ),
        ),
        (
            "unstable-loop".into(),
            reference()
                + "\n[control]\nposition_hz = 50\nacceleration_hz = 0.001\nleak_hz = 100\ncancellation = 1.0\n",
        ),
        (
            "acceleration-100hz".into(),
            reference() + "\n[control]\nacceleration_hz = 100\n",
        ),
        ("one-module".into(), with_modules(1)),
        ("two-modules".into(), with_modules(2)),
    ];
    // Each gain at both ends, the others given too (so the controller is exactly this one,
    // not the design with one key overridden: that path is "acceleration-100hz" above).
    let others = [
        ("position_hz", "0.008"),
        ("acceleration_hz", "1.0"),
        ("leak_hz", "0.0001"),
        ("cancellation", "0.0"),
    ];
    for key in ["position_hz", "acceleration_hz", "leak_hz", "cancellation"] {
        let values: &[&str] = if key == "cancellation" {
            &["0", "1e3"]
        } else {
            &["1e-6", "1e3"]
        };
        for value in values {
            let mut table = String::from("\n[control]\n");
            for (k, v) in others {
                table += &format!("{k} = {}\n", if k == key { value } else { v });
            }
            specs.push((format!("{key}-{value}"), reference() + &table));
        }
    }
    // Three modules whose actuators, sensors and accelerometers nearly coincide (1e-9 m
    // apart): the maps are rank-deficient to working precision.
    let mut colocated = reference();
    for (from, to) in [
        ("[-0.110, 0.190526, 0.0]", "[0.220, 1e-9, 0.0]"),
        ("[-0.110, -0.190526, 0.0]", "[0.220, -1e-9, 0.0]"),
        ("[-0.100, 0.173205, 0.030]", "[0.200, 1e-9, 0.030]"),
        ("[-0.100, -0.173205, 0.030]", "[0.200, -1e-9, 0.030]"),
        ("[-0.120, 0.207846, -0.020]", "[0.240, 1e-9, -0.020]"),
        ("[-0.120, -0.207846, -0.020]", "[0.240, -1e-9, -0.020]"),
    ] {
        assert!(colocated.contains(from), "{from}");
        colocated = colocated.replace(from, to);
    }
    specs.push(("near-colocated".into(), colocated));
    specs
}

/// The words of `text` that are a non-finite number as Rust prints one (`NaN`, `inf`,
/// `-inf`), with their lines; words such as "infinite" do not count.
fn non_finite(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|line| {
            line.split(|c: char| !c.is_ascii_alphanumeric())
                .any(|w| matches!(w.to_ascii_lowercase().as_str(), "nan" | "inf" | "infinity"))
        })
        .collect()
}

#[test]
fn the_non_finite_filter_sees_numbers_not_words() {
    assert_eq!(
        non_finite("zeta NaN\nx = -inf s\ninfinite; information; nano"),
        ["zeta NaN", "x = -inf s"]
    );
}

/// Runs the CLI with `args` under [`TIMEOUT`]: its output and how long it took.
fn run_with_timeout(args: &[String]) -> (Output, Duration) {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_glimit"))
        .current_dir(root())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drain the pipes while polling, so that a large output cannot block the child.
    let mut stdout = child.stdout.take().unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let out_reader = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut stdout, &mut v).ok();
        v
    });
    let err_reader = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut stderr, &mut v).ok();
        v
    });
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > TIMEOUT {
            child.kill().ok();
            child.wait().ok();
            panic!(
                "`glimit {}` did not finish within {TIMEOUT:?}",
                args.join(" ")
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let elapsed = start.elapsed();
    let output = Output {
        status,
        stdout: out_reader.join().unwrap(),
        stderr: err_reader.join().unwrap(),
    };
    (output, elapsed)
}

/// Runs the CLI and fails on a timeout, a panic, an exit code other than 0 or 2, an
/// error without a message, or a non-finite number printed as a result.
fn run_checked(args: &[String]) -> (Output, Duration) {
    let (out, elapsed) = run_with_timeout(args);
    let cmd = format!("glimit {}", args.join(" "));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code();
    assert!(
        matches!(code, Some(0 | 2)),
        "`{cmd}` exited with {:?}:\n{stderr}",
        out.status
    );
    assert!(!stderr.contains("panicked"), "`{cmd}` panicked:\n{stderr}");
    if code == Some(2) {
        // Warnings (one line each) may come first; then the error.
        let first = stderr.lines().find(|l| !l.starts_with("warning: "));
        assert!(
            first.is_some_and(|l| l.starts_with("error: ")),
            "`{cmd}`: {stderr}"
        );
    }
    let bad = non_finite(&stdout);
    assert!(
        bad.is_empty(),
        "`{cmd}` printed non-finite results: {bad:#?}"
    );
    let bad = non_finite(&stderr);
    assert!(
        bad.is_empty(),
        "`{cmd}` printed non-finite numbers: {bad:#?}"
    );
    (out, elapsed)
}

/// What a corpus spec is expected to do.
#[derive(Clone, Copy, Debug)]
enum Expected {
    /// Every command exits 0; `report`, `freq` and `robust` reach this verdict (the start of
    /// the summary's `verdict: ` line after those words).
    Verdict(&'static str),
    /// `model` exits 0 and every analysis command exits 2 with this in its error (the design
    /// never stops an analysis: it returns its best candidate, and the verdict says which
    /// constraint it misses).
    Error {
        /// A fragment of the error line.
        error: &'static str,
    },
}

/// The expected outcome of each corpus spec (as [`corpus`] names them).
fn expected(stem: &str) -> Expected {
    const UNSTABLE: &str = "misses the goal (the nominal closed loop is unstable";
    const MISSES: &str = "misses the goal (the nominal closed loop misses by";
    // The transmissibility meets the goal, a declared constraint does not: the 1 kHz loop's
    // travel (no cancellation, so the bias is held by the centring loop alone), the 100 Hz
    // loop's delay margin.
    const CONSTRAINT: &str = "misses the goal (the controller misses the";
    match stem {
        "acceleration_hz-1e-6"
        | "cancellation-1e3"
        | "leak_hz-1e3"
        | "position_hz-1e3"
        | "unstable-loop" => Expected::Verdict(UNSTABLE),
        // The design, with umbilicals 5 times negative (the platform pushed away from
        // centre), misses mu's limit and the nominal curve misses the goal by 0.1 dB.
        "cancellation-0" | "leak_hz-1e-6" | "position_hz-1e-6" | "negative-stiffness" => {
            Expected::Verdict(MISSES)
        }
        "acceleration_hz-1e3" | "acceleration-100hz" => Expected::Verdict(CONSTRAINT),
        // With no stiffness to cancel or to isolate against, the design meets the goal.
        "damping-only" | "no-umbilicals" | "zero-umbilical" => {
            Expected::Verdict("meets the goal robustly")
        }
        "near-colocated" => Expected::Error {
            error: "module[1].azimuth_deg: the position sensors cannot see the platform's rotation about x (theta_x)",
        },
        "one-module" => Expected::Error {
            error: "1 module gives 2 actuator inputs, fewer than the 6 DOF",
        },
        "two-modules" => Expected::Error {
            error: "2 modules give 4 actuator inputs, fewer than the 6 DOF",
        },
        _ => panic!("corpus spec {stem} has no expected outcome"),
    }
}

/// Checks one run of the corpus (`args`: the command, the spec, its options) against
/// [`expected`]: the exit code, and the verdict or the error it names.
fn outcome_as_expected(args: &[String], out: &Output) -> Result<(), String> {
    let stem = Path::new(&args[1]).file_stem().unwrap().to_string_lossy();
    let command = args[0].as_str();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code();
    let wrong = |what: &str| {
        Err(format!(
            "`glimit {}`: expected {what}, got exit {code:?}:\n{stdout}\n{stderr}",
            args.join(" ")
        ))
    };
    match (expected(&stem), command) {
        (_, "model") => {
            if code != Some(0) {
                return wrong("exit 0");
            }
        }
        (Expected::Error { error, .. }, _) => {
            let line = stderr.lines().find(|l| l.starts_with("error: "));
            if code != Some(2) || !line.is_some_and(|l| l.contains(error)) {
                return wrong(&format!("exit 2 with `{error}`"));
            }
        }
        (Expected::Verdict(verdict), "report" | "freq" | "robust") => {
            let line = stdout.lines().find(|l| l.starts_with("verdict: "));
            if code != Some(0) || !line.is_some_and(|l| l["verdict: ".len()..].starts_with(verdict))
            {
                return wrong(&format!("exit 0 with `verdict: {verdict}`"));
            }
        }
        (Expected::Verdict(_), "design") => {
            if code != Some(0) || !stdout.contains("\n[control]\n") {
                return wrong("exit 0 with a [control] table");
            }
        }
        (Expected::Verdict(_), _) => {
            if code != Some(0) || !stdout.contains(": linear vs nonlinear") {
                return wrong("exit 0 with the case's line");
            }
        }
    }
    Ok(())
}

#[test]
fn every_corpus_spec_has_an_expected_outcome_and_each_kind_occurs() {
    let outcomes: Vec<Expected> = corpus().iter().map(|(stem, _)| expected(stem)).collect();
    assert!(
        outcomes
            .iter()
            .any(|e| matches!(e, Expected::Verdict(v) if v.starts_with("meets")))
    );
    assert!(
        outcomes
            .iter()
            .any(|e| matches!(e, Expected::Verdict(v) if v.starts_with("misses")))
    );
    assert!(outcomes.iter().any(
        |e| matches!(e, Expected::Verdict(v) if v.starts_with("misses the goal (the controller"))
    ));
    assert!(outcomes.iter().any(|e| matches!(e, Expected::Error { .. })));
}

#[test]
fn the_corpus_check_fails_a_clean_error_where_a_verdict_is_expected_and_the_reverse() {
    use std::os::unix::process::ExitStatusExt;
    let output = |code: i32, stdout: &str, stderr: &str| Output {
        status: std::process::ExitStatus::from_raw(code << 8),
        stdout: stdout.as_bytes().to_vec(),
        stderr: stderr.as_bytes().to_vec(),
    };
    let args = |command: &str, stem: &str| vec![command.to_string(), format!("/tmp/{stem}.toml")];
    let verdict = "verdict: misses the goal (the nominal closed loop is unstable: ...)\n";
    let run = args("robust", "unstable-loop");
    assert!(outcome_as_expected(&run, &output(0, verdict, "")).is_ok());
    assert!(outcome_as_expected(&run, &output(2, "", "error: x: no such file")).is_err());
    let other = "verdict: misses the goal (the nominal closed loop misses by 1.0 dB ...)\n";
    assert!(outcome_as_expected(&run, &output(0, other, "")).is_err());
    let error = "error: one-module.toml: 1 module gives 2 actuator inputs, fewer than the 6 DOF\n";
    let run = args("report", "one-module");
    assert!(outcome_as_expected(&run, &output(2, "", error)).is_ok());
    assert!(outcome_as_expected(&run, &output(0, verdict, "")).is_err());
    assert!(outcome_as_expected(&args("model", "one-module"), &output(0, "", "")).is_ok());
    // A spec with a verdict runs every case.
    let mut case_1 = args("simulate", "negative-stiffness");
    case_1.extend(["--case".to_string(), "1".to_string()]);
    assert!(outcome_as_expected(&case_1, &output(0, "case 1: linear vs nonlinear", "")).is_ok());
    assert!(outcome_as_expected(&case_1, &output(2, "", error)).is_err());
}

/// What one run of the corpus gave: its time, exit code, command line and first stderr line.
type Timed = (Duration, Option<i32>, String, String);

/// What [`run_jobs`] gives: each job's arguments and output, in the order they finished,
/// their times, and the failures.
type Ran = (Vec<(Vec<String>, Output)>, Vec<Timed>, Vec<String>);

/// Runs `jobs` two at a time, each checked by [`run_checked`] and [`outcome_as_expected`].
fn run_jobs(jobs: &[Vec<String>]) -> Ran {
    let next = AtomicUsize::new(0);
    let outputs = Mutex::new(Vec::new());
    let times = Mutex::new(Vec::new());
    let failures = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(args) = jobs.get(i) else { break };
                    match std::panic::catch_unwind(|| run_checked(args)) {
                        Ok((out, elapsed)) => {
                            let stderr = String::from_utf8_lossy(&out.stderr);
                            let first = stderr.lines().next().unwrap_or("").to_string();
                            if let Err(e) = outcome_as_expected(args, &out) {
                                failures.lock().unwrap().push(e);
                            }
                            times.lock().unwrap().push((
                                elapsed,
                                out.status.code(),
                                args.join(" "),
                                first,
                            ));
                            outputs.lock().unwrap().push((args.clone(), out));
                        }
                        Err(e) => {
                            let message = e
                                .downcast_ref::<String>()
                                .cloned()
                                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                                .unwrap_or_default();
                            failures.lock().unwrap().push(message);
                        }
                    }
                }
            });
        }
    });
    (
        outputs.into_inner().unwrap(),
        times.into_inner().unwrap(),
        failures.into_inner().unwrap(),
    )
}

/// The `[control]` table `glimit design` printed (from its header to the end).
fn control_table(stdout: &str) -> Option<&str> {
    stdout.find("[control]\n").map(|at| &stdout[at..])
}

/// Every command on every spec of the corpus, two at a time. `design` first, on each spec
/// with no `[control]` of its own: it is designed once by `glimit design` (and again by
/// `report`, which designs as a user's report does), and `freq`, `robust` and the cases then
/// run on it with the designed `[control]` table appended (the same controller: the design
/// rounds its gains to the digits the table prints) instead of designing it again each.
#[test]
#[ignore = "slow tier (the extreme corpus through every command, 126 runs of the binary): cargo test --workspace -- --ignored"]
fn every_command_finishes_on_extreme_specs_without_non_finite_results() {
    let dir = temp_dir("corpus");
    let designed_dir = dir.join("designed");
    std::fs::create_dir_all(&designed_dir).unwrap();
    let corpus = corpus();
    let start = Instant::now();
    let mut designs = Vec::new();
    for (stem, text) in &corpus {
        let path = dir.join(format!("{stem}.toml"));
        std::fs::write(&path, text).unwrap();
        if !text.contains("[control]") {
            designs.push(vec!["design".into(), path.to_string_lossy().into_owned()]);
        }
    }
    let (outputs, mut times, mut failures) = run_jobs(&designs);
    let mut jobs: Vec<Vec<String>> = Vec::new();
    for (stem, text) in &corpus {
        let spec = dir
            .join(format!("{stem}.toml"))
            .to_string_lossy()
            .into_owned();
        let designed = outputs
            .iter()
            .find(|(args, _)| args[1] == spec)
            .and_then(|(_, out)| control_table(std::str::from_utf8(&out.stdout).ok()?));
        // The spec the commands after the design run on.
        let then = match designed {
            Some(table) => {
                let path = designed_dir.join(format!("{stem}.toml"));
                std::fs::write(&path, format!("{text}\n{table}")).unwrap();
                path.to_string_lossy().into_owned()
            }
            None => spec.clone(),
        };
        let out = |what: &str| {
            dir.join(format!("out-{stem}-{what}"))
                .to_string_lossy()
                .into_owned()
        };
        jobs.push(vec!["model".into(), spec.clone()]);
        // A small Monte Carlo: the point is that every command finishes.
        jobs.push(vec![
            "report".into(),
            spec.clone(),
            "--out".into(),
            out("report"),
            "--draws".into(),
            "100".into(),
        ]);
        jobs.push(vec![
            "freq".into(),
            then.clone(),
            "--out".into(),
            out("freq"),
            "--draws".into(),
            "100".into(),
        ]);
        jobs.push(vec![
            "robust".into(),
            then.clone(),
            "--draws".into(),
            "100".into(),
        ]);
        for case in ["1", "2", "3"] {
            jobs.push(vec![
                "simulate".into(),
                then.clone(),
                "--case".into(),
                case.into(),
                "--out".into(),
                out(&format!("case{case}")),
            ]);
        }
    }
    let (_, more_times, more_failures) = run_jobs(&jobs);
    times.extend(more_times);
    failures.extend(more_failures);
    times.sort_by_key(|t| std::cmp::Reverse(t.0));
    let errors = times.iter().filter(|t| t.1 == Some(2)).count();
    println!(
        "{} commands in {:.1} s ({} exited with 2); the longest:",
        designs.len() + jobs.len(),
        start.elapsed().as_secs_f64(),
        errors
    );
    let short = |cmd: &str| cmd.replace(&format!("{}/", dir.display()), "");
    for (elapsed, code, cmd, _) in times.iter().take(5) {
        println!(
            "  {:6.2} s  exit {code:?}  glimit {}",
            elapsed.as_secs_f64(),
            short(cmd)
        );
    }
    println!("exit 2:");
    for (_, _, cmd, first) in times.iter().filter(|t| t.1 == Some(2)) {
        println!("  glimit {}\n    {}", short(cmd), short(first));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs the CLI on a spec text written to `dir/name`.
fn run_on(dir: &Path, name: &str, text: &str, args: &[&str]) -> (String, String, Option<i32>) {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let mut all = vec![args[0].to_string(), path.to_string_lossy().into_owned()];
    all.extend(args[1..].iter().map(|s| s.to_string()));
    let (out, _) = run_checked(&all);
    (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
        out.status.code(),
    )
}

#[test]
fn modes_are_pairs_real_or_rigid_never_nan() {
    let dir = temp_dir("modes");
    let negative = reference().replace(
        "damping = [0.30, 0.25, 0.35]",
        "damping = [0.30, 0.25, 0.35]\nstiffness_scale = -5.0",
    );
    let (out, _, code) = run_on(&dir, "negative.toml", &negative, &["model"]);
    assert_eq!(code, Some(0));
    let modes: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.starts_with("open-loop modes"))
        .skip(2)
        .collect();
    assert!(
        modes
            .iter()
            .any(|l| l.contains("real, UNSTABLE, doubling time")),
        "{modes:#?}"
    );
    assert!(
        modes.iter().any(|l| l.contains("real, tau = ")),
        "{modes:#?}"
    );
    let damping_only = without_umbilicals()
        + "[[umbilical]]\nattach = [0.18, 0.1, -0.03]\nstiffness = 0.0\ndamping = 0.3\n";
    let (out, _, code) = run_on(&dir, "damping.toml", &damping_only, &["model"]);
    assert_eq!(code, Some(0));
    assert!(
        out.contains("real, tau = ") && out.contains("rigid"),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_diverging_simulation_says_so() {
    let dir = temp_dir("diverge");
    // A closed loop that is unstable (a 50 Hz position corner on a 1 mHz acceleration loop):
    // case 3's 600 s run grows past f64 range.
    let text = reference()
        + "\n[control]\nposition_hz = 50\nacceleration_hz = 0.001\nleak_hz = 100\ncancellation = 1.0\n";
    let out = dir.join("out");
    let (stdout, _, code) = run_on(
        &dir,
        "unstable.toml",
        &text,
        &["simulate", "--case", "3", "--out", out.to_str().unwrap()],
    );
    assert_eq!(code, Some(0));
    assert!(
        stdout.contains("case 3: linear vs nonlinear, diverged at t = "),
        "{stdout}"
    );
    assert!(!stdout.contains("worst relative difference"), "{stdout}");
    // A 100 Hz acceleration loop is stiff, not unstable: the nonlinear model's RK4 takes
    // substeps (it used to blow up to 3.4e254 and NaN) and agrees with the linear one.
    let fast = reference() + "\n[control]\nacceleration_hz = 100\n";
    let (stdout, _, code) = run_on(
        &dir,
        "fast.toml",
        &fast,
        &["simulate", "--case", "2", "--out", out.to_str().unwrap()],
    );
    assert_eq!(code, Some(0));
    let worst: f64 = stdout
        .split("worst relative difference ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(worst < 1e-2, "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}

fn trace(values: &[f64]) -> Trace {
    Trace {
        time: (0..values.len()).map(|i| i as f64).collect(),
        sensors: DMatrix::from_fn(values.len(), 4, |i, _| values[i]),
        displacement: DMatrix::zeros(values.len(), 6),
        diverged_at: None,
    }
}

#[test]
fn the_worst_relative_difference_propagates_nan() {
    let cmp = Comparison {
        case: Case::DirectForce,
        linear: trace(&[0.0, 1.0, f64::NAN]),
        truth: trace(&[0.0, 1.0, 2.0]),
    };
    assert!(cmp.worst_relative().iter().all(|x| x.is_nan()));
    let mut diverged = cmp.clone();
    diverged.linear = trace(&[0.0, 1.0, 3.0]);
    assert!(diverged.worst_relative().iter().all(|x| !x.is_nan()));
    diverged.truth.diverged_at = Some(3.0);
    assert_eq!(diverged.diverged_at(), Some(3.0));
    assert!(diverged.worst_relative().iter().all(|x| x.is_nan()));
}

/// A spec of the reference platform with `n` copies of `[[what]]` with `body` (and one
/// module when `what` is not `module`), and the line of the 257th header.
fn many(what: &str, body: &str, n: usize) -> (String, u32) {
    let mut text = without_umbilicals();
    let first = text.find("[[module]]").unwrap();
    text.truncate(first);
    if what != "module" {
        text.push_str(&format!("[[module]]\n{MODULE}\n"));
    }
    let mut line_257 = 0;
    for i in 0..n {
        if i == 256 {
            line_257 = text.lines().count() as u32 + 1;
        }
        text.push_str(&format!("[[{what}]]\n{body}\n"));
    }
    (text, line_257)
}

const MODULE: &str = "azimuth_deg = 90.0\nactuator = [0.22, 0.0, 0.0]\n\
                      accelerometer = [0.2, 0.0, 0.03]\nposition_sensor = [0.24, 0.0, -0.02]";
const UMBILICAL: &str = "attach = [0.18, 0.1, -0.03]\nstiffness = 1.0\ndamping = 0.01";
const PAYLOAD: &str = "name = \"p\"\nmass = 0.01\ncm = [0.0, 0.0, 0.1]\n\
                       inertia = { xx = 1e-4, yy = 1e-4, zz = 1e-4, xy = 0.0, xz = 0.0, yz = 0.0 }";

#[test]
fn at_most_256_modules_umbilicals_and_payloads() {
    for (what, body) in [
        ("module", MODULE),
        ("umbilical", UMBILICAL),
        ("payload", PAYLOAD),
    ] {
        let (text, _) = many(what, body, 256);
        if let Err(e) = Spec::parse("many.toml", &text) {
            panic!("256 {what}s: {e}");
        }
        let (text, line) = many(what, body, 257);
        let e = Spec::parse("many.toml", &text).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "many.toml:{line}:1: {what}[257]: too many [[{what}]] tables: at most 256 are \
                 allowed"
            )
        );
    }
}

#[test]
fn a_spec_over_4_mib_is_refused_from_text_and_from_a_path() {
    let limit = 4usize << 20;
    let mut text = reference();
    text.push_str(&"#".repeat(limit + 1 - text.len()));
    text.push('\n');
    let e = Spec::parse("big.toml", &text).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "big.toml: the spec is {} bytes, more than the limit of 4194304 bytes (4 MiB)",
            text.len()
        )
    );
    // Exactly 4 MiB is fine.
    text.truncate(limit - 1);
    text.push('\n');
    assert!(Spec::parse("big.toml", &text).is_ok());
    // From a path, the size is checked before the file is read.
    let dir = temp_dir("big");
    let path = dir.join("huge.toml");
    let file = std::fs::File::create(&path).unwrap();
    file.set_len(64 << 20).unwrap();
    let (out, _) = run_checked(&["model".into(), path.to_string_lossy().into_owned()]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        format!(
            "error: {}: the spec is {} bytes, more than the limit of 4194304 bytes (4 MiB)\n",
            path.display(),
            64 << 20
        )
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn messages_name_what_is_wrong() {
    let dir = temp_dir("messages");
    // A missing file: no position in it.
    let (out, _) = run_checked(&["model".into(), "no/such/spec.toml".into()]);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.starts_with("error: no/such/spec.toml: cannot read the spec: "),
        "{stderr}"
    );
    // An empty --set name.
    let (out, _) = run_checked(&[
        "model".into(),
        "specs/glimit-symbolic.toml".into(),
        "--set".into(),
        "=5".into(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains("`=5`: the parameter name is empty"),
        "{stderr}"
    );
    // A parameter whose finite value overflows the model is named.
    let text = reference()
        .replace("[platform]", "[parameters]\noff = 0.0\n\n[platform]")
        .replace(
            "cm = [0.010, -0.005, 0.080]",
            "cm = [\"off\", -0.005, 0.080]",
        );
    let (_, stderr, code) = run_on(&dir, "off.toml", &text, &["model", "--set", "off=1e200"]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("platform.cm[0] (parameter `off` = 1e200): the model cannot be built"),
        "{stderr}"
    );
    // 1 module, in the singular.
    let (_, stderr, code) = run_on(
        &dir,
        "one.toml",
        &with_modules(1),
        &[
            "simulate",
            "--case",
            "1",
            "--out",
            dir.join("one").to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains(": 1 module gives 2 actuator inputs, fewer than the 6 DOF"),
        "{stderr}"
    );
    let (_, stderr, _) = run_on(
        &dir,
        "two.toml",
        &with_modules(2),
        &["freq", "--out", dir.join("two").to_str().unwrap()],
    );
    assert!(
        stderr.contains(": 2 modules give 4 actuator inputs"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn output_errors_name_the_output_not_the_spec() {
    let dir = temp_dir("output");
    let spec = "specs/glimit.toml";
    // The output directory is a file.
    let file = dir.join("a-file");
    std::fs::write(&file, "").unwrap();
    let (out, _) = run_checked(&[
        "freq".into(),
        spec.into(),
        "--out".into(),
        file.to_string_lossy().into_owned(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.starts_with(&format!(
            "error: {}: cannot create the output directory: ",
            file.display()
        )),
        "{stderr}"
    );
    assert!(!stderr.contains(spec), "{stderr}");
    // A file of the output cannot be written (a directory stands in its place).
    let out_dir = dir.join("out");
    std::fs::create_dir_all(out_dir.join("case1.csv")).unwrap();
    let (out, _) = run_checked(&[
        "simulate".into(),
        spec.into(),
        "--case".into(),
        "1".into(),
        "--out".into(),
        out_dir.to_string_lossy().into_owned(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.starts_with(&format!(
            "error: {}: cannot write the output: ",
            out_dir.display()
        )),
        "{stderr}"
    );
    assert!(!stderr.contains(spec), "{stderr}");
    std::fs::create_dir_all(out_dir.join("model.json")).unwrap();
    let (out, _) = run_checked(&[
        "report".into(),
        spec.into(),
        "--out".into(),
        out_dir.to_string_lossy().into_owned(),
    ]);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.starts_with(&format!(
            "error: {}: cannot write the output: ",
            out_dir.join("model.json").display()
        )),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unwritable_export_fails_before_the_design() {
    // `model --npz/--check-values` design first and write after. On a one-module spec the
    // design fails with its own error; that the unwritable path's error comes instead shows
    // the path was checked first, and the writable path on the same spec shows the design
    // would otherwise have run. (`robust --mu-samples` probes the same way, but a spec its
    // design rejects is rejected by its loading already, before either.)
    let dir = temp_dir("export-first");
    let spec = dir.join("one-module.toml");
    std::fs::write(&spec, with_modules(1)).unwrap();
    let spec = spec.to_string_lossy().into_owned();
    let missing = dir.join("missing-dir").join("x.out");
    let written = dir.join("x.out");
    let design_error = "1 module gives 2 actuator inputs, fewer than the 6 DOF";
    for (command, flag) in [("model", "--npz"), ("model", "--check-values")] {
        for (path, writable) in [(&missing, false), (&written, true)] {
            let args = [command, &spec, flag, &path.to_string_lossy()].map(str::to_string);
            let (out, _) = run_checked(&args);
            let stderr = String::from_utf8(out.stderr).unwrap();
            assert_eq!(out.status.code(), Some(2), "{command} {flag}: {stderr}");
            let path_error = format!("error: {}: cannot write the output: ", path.display());
            if writable {
                assert!(stderr.contains(design_error), "{command} {flag}: {stderr}");
                assert!(!path.exists(), "{command} {flag}: the probe left a file");
            } else {
                assert!(
                    stderr.starts_with(&path_error),
                    "{command} {flag}: {stderr}"
                );
                assert!(!stderr.contains(design_error), "{command} {flag}: {stderr}");
            }
        }
    }
    // An existing file is probed without being truncated (the write replaces it later).
    std::fs::write(&written, "kept").unwrap();
    let args = ["model", &spec, "--npz", &written.to_string_lossy()].map(str::to_string);
    let (out, _) = run_checked(&args);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&written).unwrap(), "kept");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_output_in_the_way_fails_before_anything_is_computed_or_written() {
    // The report computes first and writes after; a directory standing where its last file
    // (summary.txt) goes must stop it before the analysis, not after: no case file appears.
    // (Were the check missing, the run would compute for minutes and still fail, but with
    // its case files written, so the assertions below would fail.)
    let dir = temp_dir("in-the-way");
    for (args, first) in [
        (
            vec!["simulate", "specs/glimit.toml", "--case", "1"],
            "case1.csv",
        ),
        (vec!["report", "specs/glimit.toml"], "model.json"),
    ] {
        let out_dir = dir.join(args[0]);
        std::fs::create_dir_all(out_dir.join("summary.txt")).unwrap();
        let mut args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        args.extend(["--out".into(), out_dir.to_string_lossy().into_owned()]);
        let (out, _) = run_checked(&args);
        assert_eq!(out.status.code(), Some(2));
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert!(
            stderr.starts_with(&format!(
                "error: {}: cannot write the output: ",
                out_dir.join("summary.txt").display()
            )),
            "{stderr}"
        );
        assert!(!out_dir.join(first).exists(), "{first} was written");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn suspect_configurations_get_one_line_warnings_and_keep_their_exit_code() {
    let dir = temp_dir("warnings");
    let (_, stderr, code) = run_on(&dir, "reference.toml", &reference(), &["model"]);
    assert_eq!(
        (code, stderr.as_str()),
        (Some(0), ""),
        "the reference spec is not suspect"
    );
    let negative = reference().replace(
        "damping = [0.30, 0.25, 0.35]",
        "damping = [0.30, 0.25, 0.35]\nstiffness_scale = -5.0",
    );
    let (_, stderr, code) = run_on(&dir, "negative.toml", &negative, &["model"]);
    assert_eq!(code, Some(0));
    assert!(
        stderr.contains("warning: ")
            && stderr.contains("umbilical 1: the stiffness is negative in some direction")
            && stderr.contains("the open-loop plant A_p is unstable"),
        "{stderr}"
    );
    assert!(
        stderr.lines().all(|l| l.starts_with("warning: ")),
        "{stderr}"
    );
    let colocated = corpus()
        .into_iter()
        .find(|(name, _)| name == "near-colocated")
        .unwrap()
        .1;
    // Colocated to 1e-9 m in y and at one x: z and pitch coincide at every module, so each
    // map misses directions (rank 3 of 6), said as such, not as a condition number.
    let (_, stderr, code) = run_on(&dir, "colocated.toml", &colocated, &["model"]);
    assert_eq!(code, Some(0));
    assert!(
        stderr.contains("the position sensors cannot see the platform")
            && stderr.contains("has rank 3 of 6")
            && !stderr.contains("ill-conditioned"),
        "{stderr}"
    );
    // 1e-8 m apart in x and y: full rank, but a condition number near 1e9: ill-conditioned.
    let mut near = reference();
    for (from, to) in [
        ("[-0.110, 0.190526, 0.0]", "[0.22000001, 1e-8, 0.0]"),
        ("[-0.110, -0.190526, 0.0]", "[0.22000001, -1e-8, 0.0]"),
        ("[-0.100, 0.173205, 0.030]", "[0.20000001, 1e-8, 0.030]"),
        ("[-0.100, -0.173205, 0.030]", "[0.20000001, -1e-8, 0.030]"),
        ("[-0.120, 0.207846, -0.020]", "[0.24000001, 1e-8, -0.020]"),
        ("[-0.120, -0.207846, -0.020]", "[0.24000001, -1e-8, -0.020]"),
    ] {
        near = near.replace(from, to);
    }
    let (_, stderr, code) = run_on(&dir, "near.toml", &near, &["model"]);
    assert_eq!(code, Some(0));
    assert_eq!(
        stderr
            .matches("map is ill-conditioned (condition number")
            .count(),
        3,
        "{stderr}"
    );
    assert!(!stderr.contains("cannot"), "{stderr}");
    let (_, stderr, code) = run_on(
        &dir,
        "theta.toml",
        &reference(),
        &["model", "--theta", "0.2,0,0"],
    );
    assert_eq!(code, Some(0));
    assert!(stderr.contains("beyond 0.1 rad"), "{stderr}");
    let (_, stderr, _) = run_on(
        &dir,
        "theta-small.toml",
        &reference(),
        &["model", "--theta", "0.05,0,0"],
    );
    assert!(!stderr.contains("beyond 0.1 rad"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unused_parameter_is_a_warning_and_setting_it_is_refused() {
    let dir = temp_dir("unused");
    // A [parameters] table before [platform] (top-level keys precede tables in TOML).
    let text = reference();
    let at = text.find("[platform]").unwrap();
    let text = format!(
        "{}[parameters]\nspare = 2.0\n\n{}",
        &text[..at],
        &text[at..]
    );
    let (_, stderr, code) = run_on(&dir, "unused.toml", &text, &["model"]);
    assert_eq!(code, Some(0));
    assert!(
        stderr.contains("parameters.spare: declared but no key uses it (`--set spare` is refused)"),
        "{stderr}"
    );
    let (_, stderr, code) = run_on(&dir, "unused.toml", &text, &["model", "--set", "spare=3"]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("unused.toml: --set spare: `spare` names no runtime parameter used by this spec (it is declared in [parameters], but no key uses it)"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
