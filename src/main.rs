//! `glimit`: the command-line front end.
//!
//! `glimit model SPEC [--json | --matlab] [--set NAME=VALUE ...] [--theta tx,ty,tz]` prints
//! the linearized model of a spec: every matrix of the contract and the open-loop modes.
//! Bad input prints one line per error, `file:line:col: key: message`, and exits with 2.

mod report;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use glimit::analysis::modes::Mode;
use glimit::analysis::simulate::Case;
use glimit::export::{json_matrices, matlab_matrices};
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
    /// Print the linearized model of a spec: the matrices of eqs. (60)-(94) and the modes.
    Model(ModelArgs),
    /// Write the full analysis (model, modes, the TM's three cases, transmissibility, plots)
    /// into a directory and print a summary.
    Report(ReportArgs),
    /// Run one of the TM's section 5 cases (1, 2 or 3) on the linear and the nonlinear model.
    Simulate(SimulateArgs),
    /// The open- and closed-loop transmissibility against the g-LIMIT goal.
    Freq(ReportArgs),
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
    /// Print exactly the contract JSON (model-output.md).
    #[arg(long, conflicts_with = "matlab")]
    json: bool,
    /// Print a MATLAB/Octave script that builds `ss(A, [B1 B2], C, [D1 D2])`.
    #[arg(long)]
    matlab: bool,
    /// Give a runtime parameter a value (overrides the spec's [parameters]); repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    set: Vec<(String, f64)>,
    /// Evaluate the TM's first-order attitude terms at theta = tx,ty,tz (rad). The TM's
    /// terms are reproduced literally; they are not exact Jacobians (errata E13).
    #[arg(long, value_name = "TX,TY,TZ", value_parser = parse_theta, allow_hyphen_values = true)]
    theta: Option<Vector3<f64>>,
}

fn parse_assignment(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not NAME=VALUE"))?;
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
        Command::Model(args) => model(&args),
        Command::Report(args) => analyse(&args, Task::Report),
        Command::Simulate(args) => analyse(&args.report, Task::Case(args.case)),
        Command::Freq(args) => analyse(&args, Task::Freq),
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

enum Task {
    Report,
    Case(u32),
    Freq,
}

/// `report`, `simulate` and `freq`.
fn analyse(args: &ReportArgs, task: Task) -> Result<String, Vec<String>> {
    let (spec, config) = load(&args.spec, &args.set)?;
    let file = args.spec.display().to_string();
    let fail = |e: &dyn std::fmt::Display| vec![format!("{file}: {e}")];
    let stem = args
        .spec
        .file_stem()
        .map_or("spec".into(), |s| s.to_string_lossy().into_owned());
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("target/glimit-report").join(&stem));
    std::fs::create_dir_all(&dir)
        .map_err(|e| fail(&format!("cannot create {}: {e}", dir.display())))?;
    let a = report::analysis(&spec, config).map_err(|e| fail(&e))?;
    let mut out = String::new();
    let _ = writeln!(out, "{} ({file}) -> {}", spec.name, dir.display());
    let g = a.gains;
    let _ = writeln!(
        out,
        "controller: position corner {} Hz, acceleration loop {} Hz, leak {} Hz",
        g.position_hz, g.acceleration_hz, g.leak_hz
    );
    let cases: Vec<u32> = match task {
        Task::Report => vec![1, 2, 3],
        Task::Case(n) => vec![n],
        Task::Freq => vec![],
    };
    let total = cases.len() + 2;
    let mut step = 1;
    if matches!(task, Task::Report) {
        report::progress(step, total, "model, JSON and MATLAB");
        std::fs::write(dir.join("model.json"), json_matrices(&a.matrices) + "\n")
            .map_err(|e| fail(&e))?;
        std::fs::write(
            dir.join("model.m"),
            matlab_matrices(&a.matrices, &spec.name),
        )
        .map_err(|e| fail(&e))?;
        let modes = a.matrices.modes().map_err(|e| fail(&e))?;
        let _ = writeln!(out, "open-loop modes:");
        for (i, m) in modes.iter().enumerate() {
            let zeta = if m.rigid {
                "rigid".to_string()
            } else {
                format!("{:.4}", m.damping_ratio)
            };
            let _ = writeln!(out, "  {}: {:.4} Hz, zeta {zeta}", i + 1, m.frequency_hz);
        }
        step += 1;
    }
    for n in cases {
        report::progress(
            step,
            total,
            &format!("case {n}: linear and nonlinear simulation"),
        );
        let case = Case::from_number(n).ok_or_else(|| fail(&"no such case"))?;
        let cmp = report::case(&a, case, &dir).map_err(|e| fail(&e))?;
        let worst = cmp.worst_relative().into_iter().fold(0.0f64, f64::max);
        let _ = write!(
            out,
            "case {n}: linear vs nonlinear, worst relative difference {worst:.2e} (case{n}.csv, case{n}.svg)"
        );
        if case == Case::InitialDisplacement {
            match cmp.settling_time() {
                Some(t) => {
                    let _ = write!(out, "; settles (2%) in {t:.1} s");
                }
                None => {
                    let _ = write!(out, "; does not settle within the run");
                }
            }
        }
        out.push('\n');
        step += 1;
    }
    if !matches!(task, Task::Case(_)) {
        report::progress(step, total, "transmissibility");
        let report::Freq {
            open,
            closed,
            stiffer,
            eigen_re: eig,
        } = report::freq(&a, &dir).map_err(|e| fail(&e))?;
        out.push_str(&report::attenuation_lines(&open, &closed, &stiffer));
        let worst = eig.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b));
        let _ = writeln!(
            out,
            "closed loop (both loops): {} eigenvalues, largest real part {worst:.3e} ({})",
            eig.len(),
            if worst < 0.0 { "stable" } else { "not stable" }
        );
        let _ = writeln!(out, "plots: transmissibility.svg, direct.svg");
    }
    Ok(out)
}

/// Reads a spec and resolves its runtime parameters (`--set` over `[parameters]`), or the
/// error lines.
fn load(path: &Path, set: &[(String, f64)]) -> Result<(Spec, glimit::Config), Vec<String>> {
    let lines = |e: glimit::spec::SpecErrors| e.iter().map(|e| e.to_string()).collect::<Vec<_>>();
    let spec = Spec::from_path(path).map_err(lines)?;
    let config = spec.resolve_with(set).map_err(lines)?;
    Ok((spec, config))
}

/// The text `glimit model` prints, or its error lines.
fn model(args: &ModelArgs) -> Result<String, Vec<String>> {
    let (_, config) = load(&args.spec, &args.set)?;
    let file = args.spec.display().to_string();
    let mut reference = Reference::new(config).map_err(|e| vec![format!("{file}: {e}")])?;
    if let Some(theta) = args.theta {
        reference = reference
            .at_attitude(theta)
            .map_err(|e| vec![format!("{file}: {e}")])?;
    }
    let matrices = Matrices::from_reference(&reference);
    if args.json {
        let mut s = json_matrices(&matrices);
        s.push('\n');
        return Ok(s);
    }
    if args.matlab {
        return Ok(matlab_matrices(&matrices, &reference.config().name));
    }
    let modes = matrices.modes().map_err(|e| vec![format!("{file}: {e}")])?;
    Ok(human(&file, &reference, &matrices, &modes))
}

const MATRIX_NOTES: [(&str, &str); 17] = [
    ("mass_matrix", "M_X, eq. (60a)"),
    ("damping_matrix", "C_X, eq. (60b)"),
    ("stiffness_matrix", "K_X, eq. (60c)"),
    ("minv_k", "M_X^-1 K_X, eq. (75)"),
    ("minv_c", "M_X^-1 C_X, eq. (75)"),
    ("position_sensor", "T_X^P: dP = T_X^P X, eq. (74)"),
    ("accel_sensor", "T_X^A: A = T_X^A X'' + A_1 R0'', eq. (69)"),
    ("accel_base", "A_1, eq. (69)"),
    ("a", "A_p, eq. (76)"),
    ("b1", "B_1p, w = [R0''; f_d], eq. (76), errata E1"),
    ("b2", "B_2p, u = [F_1x F_1z ...], eq. (76)"),
    ("c", "C_p, y_p = [dP; X''], eq. (76)"),
    ("d1", "D_1p, eq. (76)"),
    ("d2", "D_2p, eq. (76)"),
    ("c_sensor", "y_s = [dP; A] per state"),
    ("d1_sensor", "y_s per w"),
    ("d2_sensor", "y_s per u"),
];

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
    for ((key, matrix), (_, note)) in m.named().into_iter().zip(MATRIX_NOTES) {
        write_matrix(&mut out, key, matrix, &format!(": {note}"));
    }
    for (key, pair) in m.named_factors() {
        for (side, x) in [("left", &pair.left), ("right", &pair.right)] {
            write_matrix(&mut out, &format!("uncertainty.{key}.{side}"), x, "");
        }
    }
    let _ = writeln!(out, "\nopen-loop modes (eigenvalues of A_p):");
    let _ = writeln!(out, "  mode   f_n (Hz)    zeta       eigenvalues (1/s)");
    for (i, mode) in modes.iter().enumerate() {
        let [l1, l2] = mode.eigenvalues;
        let (zeta, eig) = if mode.rigid {
            ("rigid".to_string(), "0, 0 (rigid-body mode)".to_string())
        } else if l1.im != 0.0 {
            (
                format!("{:.5}", mode.damping_ratio),
                format!("{:.6} +- {:.6}i", l1.re, l1.im),
            )
        } else {
            (
                format!("{:.5}", mode.damping_ratio),
                format!("{:.6}, {:.6}", l1.re, l2.re),
            )
        };
        let _ = writeln!(
            out,
            "  {:<4}   {:<10.6}  {:<9}  {eig}",
            i + 1,
            mode.frequency_hz,
            zeta
        );
    }
    out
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
