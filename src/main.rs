//! `glimit`: the command-line front end.
//!
//! `glimit check SPEC` validates a spec; `glimit init [PATH]` writes a commented template;
//! `glimit model SPEC` prints the linearized model; `glimit report SPEC` writes the whole
//! analysis (`glimit --help`, and `docs/` in the repository). Bad input prints one line per
//! error, `file:line:col: key: message`, and exits with 2.

mod cli;
mod compare;
mod report;
mod robust;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use cli::format::number;
use glimit::analysis::cases::Case;
use glimit::analysis::modes::Mode;
use glimit::analysis::report::{
    Options, Parts, Report, layout_errors, model_warnings, spec_warnings,
};
use glimit::analysis::robust::Design;
use glimit::analysis::robust::design::tradeoff;
use glimit::spec::Spec;
use glimit::{Matrices, Reference};
use nalgebra::{DMatrix, Vector3};

#[derive(Parser)]
#[command(
    name = "glimit",
    version,
    about = "Linearized equations of motion of g-LIMIT-like isolators"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a spec and print the composite body, the counts and the runtime parameters
    /// (the format: docs/spec-format.md).
    Check(CheckArgs),
    /// Write a commented template spec (the reference configuration, every key with its unit)
    /// to PATH (default glimit.toml); never overwrites.
    Init(InitArgs),
    /// Print the linearized model of a spec: the matrices of eqs. (60)-(94) and the modes.
    Model(ModelArgs),
    /// Write the full analysis (model, modes, the TM's three cases, transmissibility, plots)
    /// into a directory and print a summary.
    Report(ReportArgs),
    /// Run one of the TM's section 5 cases (1, 2 or 3) on the linear and the nonlinear model.
    Simulate(SimulateArgs),
    /// The open- and closed-loop transmissibility against the g-LIMIT goal.
    Freq(ReportArgs),
    /// Robustness over the declared uncertainty set ([robustness]): the controller (designed
    /// by glimit unless [control] gives it), mu, the vertices, a Monte Carlo on the exact
    /// plants, the travel budget, and the verdict on the goal.
    Robust(RobustArgs),
    /// Design the default controller under the declared constraints ([robustness], [design],
    /// [control]'s sampling) and print what it reached, what holds it back, and its gains
    /// as a [control] table.
    Design(DesignArgs),
}

#[derive(Args)]
struct DesignArgs {
    /// The spec file.
    spec: PathBuf,
    /// Give a runtime parameter a value; repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    set: Vec<(String, f64)>,
    /// Also the trade-off: the design again with the travel limit and the unmodelled
    /// dynamics' frequency each tightened and loosened (a full design per value, minutes),
    /// where the goal becomes reachable, `tradeoff.csv` and `tradeoff.svg`/`.png`.
    #[arg(long)]
    tradeoff: bool,
    /// Where `--tradeoff` writes its files [default: target/glimit-tradeoff/SPEC_STEM].
    #[arg(long, value_name = "DIR", requires = "tradeoff")]
    out: Option<PathBuf>,
    /// Also the model-based reference (a weighted H2 synthesis of the whole plant, reduced by
    /// balanced truncation) and both controllers through the same robust analysis, side by
    /// side: whether the structure or the physics limits the margin.
    #[arg(long)]
    reference: bool,
    /// Write the reference's generalized plant, its full-order controller and the library's
    /// closed-loop H2 norm and poles as JSON to this file (for an independent synthesis,
    /// `.ci/h2syn_check.py`).
    #[arg(long, value_name = "PATH", requires = "reference")]
    plant: Option<PathBuf>,
    /// Monte Carlo draws of `--reference`'s analyses (at least 1).
    #[arg(long, default_value_t = 10_000, requires = "reference", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    draws: usize,
    /// The seed of `--reference`'s Monte Carlo.
    #[arg(long, default_value_t = 1, requires = "reference")]
    seed: u64,
}

#[derive(Args)]
struct CheckArgs {
    /// The spec file.
    spec: PathBuf,
    /// Give a runtime parameter a value; repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    set: Vec<(String, f64)>,
}

#[derive(Args)]
struct InitArgs {
    /// Where to write the template.
    #[arg(default_value = "glimit.toml")]
    path: PathBuf,
}

#[derive(Args)]
struct RobustArgs {
    /// The spec file.
    spec: PathBuf,
    /// Give a runtime parameter a value; repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    set: Vec<(String, f64)>,
    #[command(flatten)]
    sampling: Sampling,
    /// Print the controller JSON (state space, gains, set, margins) instead of the summary.
    #[arg(long)]
    json: bool,
    /// Also write the LFT's M(jw) at every frequency of mu's grid, with glimit's bounds, as
    /// JSON to this file (for an independent check of the bounds, `.ci/ab13md.py`).
    #[arg(long, value_name = "PATH")]
    mu_samples: Option<PathBuf>,
}

#[derive(Args)]
struct ReportArgs {
    /// The spec file.
    spec: PathBuf,
    /// Output directory (default: target/glimit-report/<spec name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Give a runtime parameter a value; repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    set: Vec<(String, f64)>,
    #[command(flatten)]
    sampling: Sampling,
    /// Also the model-based reference beside the report's controller, in the summary
    /// (`report` only: `simulate` and `freq` refuse it; `glimit design SPEC --reference`
    /// runs it with the design alone).
    #[arg(long)]
    reference: bool,
}

/// The Monte Carlo over the declared uncertainty set.
#[derive(Args)]
struct Sampling {
    /// Monte Carlo draws on the exact perturbed plants (at least 1).
    #[arg(long, default_value_t = 10_000, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    draws: usize,
    /// The Monte Carlo's seed (draw i is ChaCha8 stream i of it: reproducible on any
    /// number of threads).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print each stage's wall time to stderr when the command ends (design, modes, cases,
    /// mu, vertices, Monte Carlo, margins, residual, sampled loop, rate search, files).
    #[arg(long)]
    timings: bool,
}

#[derive(Args)]
struct SimulateArgs {
    #[command(flatten)]
    report: ReportArgs,
    /// The case: 1 direct force (controllers off), 2 base sine (acceleration loop),
    /// 3 initial displacement (both loops).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=3))]
    case: u32,
}

#[derive(Args)]
struct ModelArgs {
    /// The spec file (TOML, see the spec format).
    spec: PathBuf,
    /// Print the contract JSON (model-output.md) with its `meta` object.
    #[arg(long, conflicts_with_all = ["matlab", "python"])]
    json: bool,
    /// Print a MATLAB/Octave script: the matrices, `sys`, `sys_sensor`, the analysis'
    /// controller `K` and the closed loop `sys_cl`, with named signals.
    #[arg(long, conflicts_with = "python")]
    matlab: bool,
    /// Print a Python script that builds the same systems with python-control (>= 0.10).
    #[arg(long)]
    python: bool,
    /// Also write the matrices, the signal names and `meta` as a NumPy .npz to this file.
    #[arg(long, value_name = "PATH")]
    npz: Option<PathBuf>,
    /// Also write glimit's eigenvalues and frequency responses of every exported system as
    /// JSON to this file (for the independent checks `.ci/octave_check.sh`,
    /// `.ci/python_check.sh`).
    #[arg(long, value_name = "PATH")]
    check_values: Option<PathBuf>,
    /// Give a runtime parameter a value (overrides the spec's [parameters]); repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    set: Vec<(String, f64)>,
    /// Evaluate the TM's first-order attitude terms at theta = tx,ty,tz (rad). The TM's
    /// terms are reproduced literally; they are not exact Jacobians (errata E13).
    #[arg(long, value_name = "TX,TY,TZ", value_parser = parse_theta, allow_hyphen_values = true)]
    theta: Option<Vector3<f64>>,
    /// Export the plant alone: no controller `K` and no closed loop `sys_cl`. Without it the
    /// MATLAB, Python, .npz and check-value exports carry the analysis' controller: the
    /// [control] table's gains, or glimit's design for every gain it omits (a design takes
    /// seconds; `glimit design SPEC` prints its gains as a [control] table).
    #[arg(long)]
    open_loop: bool,
}

fn parse_assignment(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not NAME=VALUE"))?;
    if name.trim().is_empty() {
        return Err(format!(
            "`{s}`: the parameter name is empty (give NAME=VALUE)"
        ));
    }
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{value}` is not a number (in `{s}`)"))?;
    if !value.is_finite() {
        return Err(format!("`{s}`: the value is not finite"));
    }
    Ok((name.trim().to_string(), value))
}

fn parse_theta(s: &str) -> Result<Vector3<f64>, String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!(
            "`{s}` is not three comma-separated angles tx,ty,tz (rad)"
        ));
    }
    let mut v = Vector3::zeros();
    for (i, p) in parts.iter().enumerate() {
        v[i] = p
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{p}` is not a finite angle (rad)"))?;
    }
    Ok(v)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check(args) => check(&args),
        Command::Init(args) => cli::check::init(&args.path),
        Command::Model(args) => model(&args),
        Command::Report(args) => analyse(&args, Task::Report),
        Command::Simulate(args) => analyse(&args.report, Task::Case(args.case)),
        Command::Freq(args) => analyse(&args, Task::Freq),
        Command::Robust(args) => robust_command(&args),
        Command::Design(args) => design_command(&args),
    };
    match result {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(lines) => {
            for line in lines {
                eprintln!("error: {line}");
            }
            ExitCode::from(2)
        }
    }
}

/// `glimit check`: the spec reads, resolves and validates (the model's own checks included:
/// [`load`] builds the reference evaluator).
fn check(args: &CheckArgs) -> Result<String, Vec<String>> {
    let (spec, reference) = load_for_control(&args.spec, &args.set)?;
    let file = args.spec.display().to_string();
    Ok(cli::check::describe(&file, &spec, reference.config()))
}

enum Task {
    Report,
    Case(u32),
    Freq,
}

/// `--out`, or `target/glimit-report/<spec name>/`, created.
fn output_dir(args: &ReportArgs) -> Result<PathBuf, Vec<String>> {
    created_dir(&args.spec, args.out.as_deref(), "target/glimit-report")
}

/// `out`, or `ROOT/<spec file stem>/`, created.
fn created_dir(spec: &Path, out: Option<&Path>, root: &str) -> Result<PathBuf, Vec<String>> {
    let stem = spec
        .file_stem()
        .map_or("spec".into(), |s| s.to_string_lossy().into_owned());
    let dir = out.map_or_else(|| Path::new(root).join(&stem), Path::to_path_buf);
    std::fs::create_dir_all(&dir).map_err(|e| {
        vec![format!(
            "{}: cannot create the output directory: {e}",
            dir.display()
        )]
    })?;
    Ok(dir)
}

/// `report`, `simulate` and `freq`: the library's [`Report`], then its files and summary.
fn analyse(args: &ReportArgs, task: Task) -> Result<String, Vec<String>> {
    let (spec, reference) = load_for_control(&args.spec, &args.set)?;
    let file = args.spec.display().to_string();
    let fail = |e: &dyn std::fmt::Display| vec![format!("{file}: {e}")];
    if args.reference && !matches!(task, Task::Report) {
        return Err(fail(
            &"--reference is for `glimit report` (and `glimit design`)",
        ));
    }
    let dir = output_dir(args)?;
    let parts = match task {
        Task::Report => Parts::Report,
        Task::Case(n) => Parts::Case(Case::from_number(n).ok_or_else(|| fail(&"no such case"))?),
        Task::Freq => Parts::Freq,
    };
    let write_error = |e: report::WriteError| match e {
        report::WriteError::Output(path, e) => output_error(&path, &e),
        report::WriteError::Export(e) => fail(&e),
    };
    report::preflight(parts, &dir).map_err(write_error)?;
    let started = std::time::SystemTime::now();
    let mut steps = cli::progress::Steps::new(
        parts.stages().len() + 1 + usize::from(args.reference),
        args.sampling.timings,
    );
    let options = Options {
        draws: args.sampling.draws,
        seed: args.sampling.seed,
    };
    let report = Report::run(&spec, &reference, parts, options, &mut |stage| {
        steps.start(&cli::summary::stage_text(stage))
    })
    .map_err(|e| fail(&e))?;
    let mut comparison = String::new();
    if args.reference {
        steps.start("model-based reference");
        let Some(fixed) = report.row() else {
            return Err(fail(&"the report has no robustness part to compare"));
        };
        let c = Report::comparison(&spec, &reference, fixed, options).map_err(|e| fail(&e))?;
        comparison.push('\n');
        for line in compare::lines(&c) {
            let _ = writeln!(comparison, "{line}");
        }
    }
    steps.start("plots and files");
    let text = cli::summary::summary(&report, &file, &dir.display().to_string()) + &comparison;
    let bytes = std::fs::read(&args.spec).map_err(|e| fail(&e))?;
    let meta = glimit::export::Meta::new(&spec.name, &file, &bytes);
    report::write_all(&report, &meta, &text, &dir).map_err(write_error)?;
    drop(steps);
    Ok(text + &files_written(&dir, started))
}

/// The line that ends `report`, `simulate` and `freq`: every file of `dir` this run wrote
/// (modified since `started`), by name, with its size.
fn files_written(dir: &Path, started: std::time::SystemTime) -> String {
    let mut files: Vec<(String, u64)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let meta = e.metadata().ok()?;
            let fresh = meta.is_file() && meta.modified().ok()? >= started;
            fresh.then(|| (e.file_name().to_string_lossy().into_owned(), meta.len()))
        })
        .collect();
    files.sort();
    let list: Vec<String> = files
        .iter()
        .map(|(name, bytes)| format!("{name} ({})", size(*bytes)))
        .collect();
    format!("files written to {}: {}\n", dir.display(), list.join(", "))
}

/// A byte count as people read it: `812 B`, `41.3 KB`, `2.40 MB` (decimal units; a count
/// that would round to `1000.0 KB` reads `1.00 MB`).
fn size(bytes: u64) -> String {
    let b = bytes as f64;
    if bytes < 1000 {
        format!("{bytes} B")
    } else if bytes < 999_950 {
        format!("{:.1} KB", b / 1e3)
    } else {
        format!("{:.2} MB", b / 1e6)
    }
}

/// Reads a spec, resolves its runtime parameters (`--set` over `[parameters]`) and builds its
/// reference evaluator (the model's own checks), or the error lines; prints the warnings
/// (the library's, the spec's before its model is built), once each.
fn load(path: &Path, set: &[(String, f64)]) -> Result<(Spec, Reference), Vec<String>> {
    let (spec, reference) = load_model(path, set)?;
    let file = path.display().to_string();
    for w in model_warnings(&reference) {
        eprintln!("warning: {}", w.line(&file));
    }
    Ok((spec, reference))
}

/// [`load`] for the commands that close a loop (`check` among them): a layout whose maps
/// miss a rigid-body direction is an error, located at the first module's azimuth.
fn load_for_control(path: &Path, set: &[(String, f64)]) -> Result<(Spec, Reference), Vec<String>> {
    let (spec, reference) = load_model(path, set)?;
    let errors = layout_errors(&spec, &reference);
    if !errors.is_empty() {
        return Err(errors.iter().map(|e| e.to_string()).collect());
    }
    let file = path.display().to_string();
    for w in model_warnings(&reference) {
        eprintln!("warning: {}", w.line(&file));
    }
    Ok((spec, reference))
}

/// The spec read and resolved, its own warnings printed, and its reference evaluator.
fn load_model(path: &Path, set: &[(String, f64)]) -> Result<(Spec, Reference), Vec<String>> {
    let lines = |e: glimit::spec::SpecErrors| e.iter().map(|e| e.to_string()).collect::<Vec<_>>();
    let spec = Spec::from_path(path).map_err(lines)?;
    let config = spec.resolve_with(set).map_err(lines)?;
    let file = path.display().to_string();
    for w in spec_warnings(&spec) {
        eprintln!("warning: {}", w.line(&file));
    }
    let reference = Reference::new(config).map_err(|e| vec![format!("{file}: {e}")])?;
    Ok((spec, reference))
}

/// The model at the attitude `theta` (`--theta`), warning beyond the small-angle range.
fn at_attitude(reference: Reference, theta: Vector3<f64>) -> Result<Reference, String> {
    if theta.amax() > 0.1 {
        eprintln!(
            "warning: --theta {}: beyond 0.1 rad, outside the small-angle range the TM's first-order attitude terms assume",
            theta
                .iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(",")
        );
    }
    reference.at_attitude(theta).map_err(|e| e.to_string())
}

/// The analysis' controller for the exports (`[control]`'s gains, and the design for any it
/// omits), closed around `matrices`.
fn export_controller(
    spec: &Spec,
    reference: &Reference,
    matrices: &Matrices,
) -> Result<
    (
        glimit::analysis::control::Gains,
        glimit::analysis::control::Controller,
    ),
    String,
> {
    let chosen = spec
        .controller(reference.config(), &spec.ranges())
        .map_err(|e| e.to_string())?;
    let k = chosen.controller(matrices).map_err(|e| e.to_string())?;
    Ok((chosen.gains, k))
}

/// The text `glimit model` prints, or its error lines.
fn model(args: &ModelArgs) -> Result<String, Vec<String>> {
    let (spec, reference) = load(&args.spec, &args.set)?;
    let file = args.spec.display().to_string();
    let fail = |e: &dyn std::fmt::Display| vec![format!("{file}: {e}")];
    let reference = match args.theta {
        Some(theta) => at_attitude(reference, theta).map_err(|e| fail(&e))?,
        None => reference,
    };
    let matrices = Matrices::from_reference(&reference);
    // Every export but the JSON carries the closed loop when the spec has a controller.
    let closes = args.matlab || args.python || args.npz.is_some() || args.check_values.is_some();
    if !(args.json || closes) {
        let modes = matrices.modes().map_err(|e| fail(&e))?;
        return Ok(human(&file, &reference, &matrices, &modes));
    }
    use glimit::export::{ExportError, Meta, Systems};
    // The files are written after the design: check first that they can be.
    for path in [&args.npz, &args.check_values].into_iter().flatten() {
        probe_output(path)?;
    }
    let contents = std::fs::read(&args.spec).map_err(|e| fail(&e))?;
    let meta = Meta {
        theta: args.theta.map_or([0.0; 3], |t| [t.x, t.y, t.z]),
        set: args.set.clone(),
        ..Meta::new(&spec.name, &file, &contents)
    };
    let controller = if closes && !args.open_loop {
        Some(export_controller(&spec, &reference, &matrices).map_err(|e| fail(&e))?)
    } else {
        None
    };
    let systems = Systems::new(&matrices, controller.as_ref().map(|(g, k)| (g, k)));
    let export = |e: ExportError| vec![format!("{file}: cannot export: {e}")];
    let write =
        |path: &Path, bytes: &[u8]| std::fs::write(path, bytes).map_err(|e| output_error(path, &e));
    if let Some(path) = &args.npz {
        write(
            path,
            &glimit::export::npz(&matrices, &systems, Some(&meta)).map_err(export)?,
        )?;
    }
    if let Some(path) = &args.check_values {
        let text =
            glimit::export::check_values(&systems, &glimit::export::CHECK_HZ).map_err(export)?;
        write(path, (text + "\n").as_bytes())?;
    }
    if args.json {
        return Ok(glimit::export::json_with_meta(&matrices, &meta).map_err(export)? + "\n");
    }
    if args.matlab {
        return glimit::export::matlab_systems(&matrices, &systems, &spec.name, Some(&meta))
            .map_err(export);
    }
    if args.python {
        return glimit::export::python(&matrices, &systems, &spec.name, Some(&meta))
            .map_err(export);
    }
    let modes = matrices.modes().map_err(|e| fail(&e))?;
    Ok(human(&file, &reference, &matrices, &modes))
}

/// `: SYMBOL: what, eq. (N)` after a matrix's name, from the contract (`what` left out when
/// it only repeats the symbol).
fn contract_note(symbol: &str, what: &str, equation: &str) -> String {
    let eq = if equation.contains(',') {
        "eqs."
    } else {
        "eq."
    };
    if what == symbol {
        format!(": {symbol}, {eq} ({equation})")
    } else {
        format!(": {symbol}: {what}, {eq} ({equation})")
    }
}

fn human(file: &str, r: &Reference, m: &Matrices, modes: &[Mode]) -> String {
    let config = r.config();
    let body = &config.body;
    let mut out = String::new();
    let _ = writeln!(out, "{} ({file})", config.name);
    let _ = writeln!(
        out,
        "N = {} modules, U = {} umbilicals; composite body M = {} kg, r_c = [{}, {}, {}] m",
        config.module_count(),
        config.umbilical_count(),
        body.mass,
        body.cm.x,
        body.cm.y,
        body.cm.z
    );
    let theta = r.theta();
    if theta == Vector3::zeros() {
        let _ = writeln!(out, "linearized at theta = 0");
    } else {
        let _ = writeln!(
            out,
            "TM attitude terms at theta = [{}, {}, {}] rad (reproduced literally, errata E13)",
            theta.x, theta.y, theta.z
        );
    }
    for (e, matrix) in m.entries() {
        let note = contract_note(e.symbol, e.what, e.equation);
        write_matrix(&mut out, e.key, matrix, &note);
    }
    for (f, pair) in m.factor_entries() {
        let note = contract_note(f.symbol, f.what, f.equation);
        for (side, x) in [("left", &pair.left), ("right", &pair.right)] {
            write_matrix(&mut out, &format!("uncertainty.{}.{side}", f.key), x, &note);
        }
    }
    modes_table(&mut out, modes);
    out
}

/// The open-loop modes as a table: natural frequency, damping and eigenvalues per mode.
fn modes_table(out: &mut String, modes: &[Mode]) {
    let _ = writeln!(out, "\nopen-loop modes (eigenvalues of A_p):");
    let _ = writeln!(out, "  mode   f_n (Hz)    zeta       eigenvalues (1/s)");
    for (i, mode) in modes.iter().enumerate() {
        let (f, zeta, eig) = match *mode {
            Mode::Oscillatory {
                frequency_hz,
                damping_ratio,
                eigenvalue: l,
            } => (
                number(frequency_hz, 6),
                format!("{damping_ratio:.5}"),
                format!("{} +- {}i", number(l.re, 6), number(l.im, 6)),
            ),
            Mode::Rigid { multiplicity } => (
                format!("{:.6}", 0.0),
                "rigid".to_string(),
                if multiplicity == 2 { "0, 0" } else { "0" }.to_string() + " (rigid-body mode)",
            ),
            Mode::Real { eigenvalue } => {
                let note = cli::summary::real_mode_note(mode);
                let l = number(eigenvalue, 6);
                ("-".to_string(), "-".to_string(), format!("{l} ({note})"))
            }
        };
        let _ = writeln!(out, "  {:<4}   {f:<10}  {zeta:<9}  {eig}", i + 1);
    }
}

/// `name (RxC)` and `suffix` on a line of its own after a blank one, then the rows.
fn write_matrix(out: &mut String, name: &str, m: &DMatrix<f64>, suffix: &str) {
    let _ = writeln!(out, "\n{name} ({}x{}){suffix}", m.nrows(), m.ncols());
    for row in m.row_iter() {
        let cells: Vec<String> = row
            .iter()
            .map(|x| format!("{:>12}", format!("{x:.4e}")))
            .collect();
        let _ = writeln!(out, " {}", cells.join(""));
    }
}

/// A failed write of `path`, as the error line every command prints for it.
fn output_error(path: &Path, e: &dyn std::fmt::Display) -> Vec<String> {
    vec![format!("{}: cannot write the output: {e}", path.display())]
}

/// Fails now, with the error that writing `path` later would give, if it cannot be written
/// (a missing directory, a directory in its place, no permission): so a command that
/// designs or analyses first does not spend that time on an output it cannot write. The
/// probe opens for appending (an existing file is left as it is) and removes a file it
/// created.
fn probe_output(path: &Path) -> Result<(), Vec<String>> {
    let existed = path.exists();
    match std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
    {
        Ok(_) => {
            if !existed {
                std::fs::remove_file(path).map_err(|e| output_error(path, &e))?;
            }
            Ok(())
        }
        Err(e) => Err(output_error(path, &e)),
    }
}

/// `glimit robust`.
fn robust_command(args: &RobustArgs) -> Result<String, Vec<String>> {
    let (spec, reference) = load_for_control(&args.spec, &args.set)?;
    let file = args.spec.display().to_string();
    if let Some(path) = &args.mu_samples {
        probe_output(path)?;
    }
    let fail = |e: &dyn std::fmt::Display| vec![format!("{file}: {e}")];
    let mut steps = cli::progress::Steps::new(Parts::Robust.stages().len(), args.sampling.timings);
    let options = Options {
        draws: args.sampling.draws,
        seed: args.sampling.seed,
    };
    let report = Report::run(&spec, &reference, Parts::Robust, options, &mut |stage| {
        steps.start(&cli::summary::stage_text(stage))
    })
    .map_err(|e| fail(&e))?;
    drop(steps);
    let Some(r) = &report.robustness else {
        return Err(fail(&"no robustness section"));
    };
    if let Some(path) = &args.mu_samples {
        let text =
            glimit::export::mu_samples(reference.config(), &r.assessment).map_err(|e| fail(&e))?;
        std::fs::write(path, text).map_err(|e| output_error(path, &e))?;
    }
    if args.json {
        return Ok(glimit::export::controller_json(
            &r.assessment,
            &spec.name,
            &report.controller.constraints,
        ) + "\n");
    }
    let mut out = String::new();
    let _ = writeln!(out, "{} ({file})", spec.name);
    let _ = writeln!(out, "{}", robust::controller_lines(&report.controller));
    out.push_str(&robust::summary(r));
    Ok(out)
}

/// `glimit design`: the design and its [control] table.
fn design_command(args: &DesignArgs) -> Result<String, Vec<String>> {
    let (spec, reference) = load_for_control(&args.spec, &args.set)?;
    let file = args.spec.display().to_string();
    // The trade-off's files are written after every design: check first that they can be.
    let tradeoff_dir = if args.tradeoff {
        let dir = created_dir(&args.spec, args.out.as_deref(), "target/glimit-tradeoff")?;
        for name in report::tradeoff::FILES {
            probe_output(&dir.join(name))?;
        }
        Some(dir)
    } else {
        None
    };
    if let Some(path) = &args.plant {
        probe_output(path)?;
    }
    let d = Report::design(&spec, &reference).map_err(|e| vec![format!("{file}: {e}")])?;
    let mut out = String::new();
    let _ = writeln!(out, "{} ({file})", spec.name);
    for line in robust::design_lines(&d) {
        let _ = writeln!(out, "{line}");
    }
    out.push_str(&robust::control_table(&d.gains));
    if args.reference {
        let options = Options {
            draws: args.draws,
            seed: args.seed,
        };
        let fail = |e: glimit::analysis::report::ReportError| vec![format!("{file}: {e}")];
        let fixed = Report::design_row(&spec, &reference, &d, options).map_err(fail)?;
        let c = Report::comparison(&spec, &reference, fixed, options).map_err(fail)?;
        out.push('\n');
        for line in compare::lines(&c) {
            let _ = writeln!(out, "{line}");
        }
        if let Some(path) = &args.plant {
            let text = glimit::export::generalized_plant_json(&spec.name, &c.design);
            std::fs::write(path, text + "\n").map_err(|e| output_error(path, &e))?;
        }
    }
    if let Some(dir) = tradeoff_dir {
        out.push('\n');
        out.push_str(&tradeoff(&file, &dir, &spec, &reference, &d)?);
    }
    Ok(out)
}

/// `glimit design --tradeoff`: the library's fronts (`d`, the design at the declared
/// constraints, stands for their values), their lines and files in `dir`.
fn tradeoff(
    file: &str,
    dir: &Path,
    spec: &Spec,
    reference: &Reference,
    d: &Design,
) -> Result<String, Vec<String>> {
    let mut steps = cli::progress::Steps::new(tradeoff::most_designs(), false);
    let fronts = Report::tradeoff(spec, reference, d, &mut |axis, value| {
        steps.start(&format!("designing at {} = {value:.4e}", axis.key()));
    })
    .map_err(|e| vec![format!("{file}: {e}")])?;
    drop(steps);
    let caption = format!(
        "{}: the default controller, designed at each value",
        spec.name
    );
    report::tradeoff::write(&fronts, dir, &caption).map_err(|e| output_error(dir, &e))?;
    let mut out = String::new();
    for line in report::tradeoff::lines(&fronts) {
        let _ = writeln!(out, "{line}");
    }
    let _ = writeln!(
        out,
        "wrote {}",
        report::tradeoff::FILES
            .map(|f| dir.join(f).display().to_string())
            .join(", ")
    );
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_in_the_unit_that_fits_and_never_as_1000_of_one() {
        assert_eq!(size(0), "0 B");
        assert_eq!(size(999), "999 B");
        assert_eq!(size(1000), "1.0 KB");
        assert_eq!(size(41_300), "41.3 KB");
        assert_eq!(size(999_949), "999.9 KB");
        assert_eq!(size(999_950), "1.00 MB");
        assert_eq!(size(2_400_000), "2.40 MB");
        assert_eq!(size(u64::MAX), "18446744073709.55 MB");
    }
}
