//! Times the Monte Carlo over the uncertainty set: 10 000 draws (seed 1), each an exact
//! perturbed plant (the model re-evaluated, actuator gains applied) closed with the robust
//! design's controller, its eigenvalues for stability and, if stable, the worst site's
//! transmissibility on 201 log-spaced frequencies from 1 mHz to 100 Hz
//! (`analysis::robust::sweep::sweep`, in parallel with rayon on its global pool: set
//! `RAYON_NUM_THREADS` to choose the number of threads).
//!
//! With `--export DIR` it first writes, for every draw, the closed loop the sweep builds, as
//! little-endian f64 row-major raw files, so that `bench/montecarlo_numpy.py` can do the same
//! frequency-domain work on the same closed loops:
//!
//! - `A.bin`: draws x 24 x 24, the closed loop's state matrix;
//! - `B.bin`: draws x 24 x 3, its input matrix from the base acceleration R0'';
//! - `C.bin`: draws x 3S x 24, the sites' acceleration `[I, -skew(r)] C_accel`, S sites;
//! - `D.bin`: draws x 3S x 3, their feedthrough `[I, -skew(r)] D_accel[:, 0..3]`;
//! - `abscissa.bin`: draws, the largest real part of each closed loop's eigenvalues;
//! - `meta.json`: the shapes, the grid, the sites, and the sweep's result (stable count,
//!   envelope), for the check.
//!
//! Usage: `cargo run --release --example montecarlo -- [--draws N] [--seed S]
//! [--spec PATH] [--export DIR] [--repeat R]`. The sweep is timed R times (default 1);
//! each time is printed, then the minimum.

use std::error::Error;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use glimit::Config;
use glimit::analysis::control::ClosedLoop;
use glimit::analysis::eigen::{eigenvalues, spectral_abscissa};
use glimit::analysis::freq::{Site, log_grid, site_map, sites};
use glimit::analysis::robust::sweep::{monte_carlo, sweep};
use glimit::analysis::robust::{Constraints, Points, Ranges, UncertaintySet, design};
use glimit::spec::Spec;
use nalgebra::DMatrix;

struct Args {
    draws: usize,
    seed: u64,
    spec: PathBuf,
    export: Option<PathBuf>,
    repeat: usize,
}

fn args() -> Result<Args, Box<dyn Error>> {
    let mut a = Args {
        draws: 10_000,
        seed: 1,
        spec: PathBuf::from("specs/glimit.toml"),
        export: None,
        repeat: 1,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--draws" => a.draws = value()?.parse()?,
            "--seed" => a.seed = value()?.parse()?,
            "--spec" => a.spec = PathBuf::from(value()?),
            "--export" => a.export = Some(PathBuf::from(value()?)),
            "--repeat" => a.repeat = value()?.parse::<usize>()?.max(1),
            _ => return Err(format!("unknown argument {flag}").into()),
        }
    }
    Ok(a)
}

/// The number of threads rayon's global pool starts with: `RAYON_NUM_THREADS` when it is a
/// positive number, else the available parallelism (rayon's own rule).
fn rayon_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// Appends `m` row-major as little-endian f64.
fn put(out: &mut impl Write, m: &DMatrix<f64>) -> std::io::Result<()> {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            out.write_all(&m[(i, j)].to_le_bytes())?;
        }
    }
    Ok(())
}

fn writer(dir: &Path, name: &str) -> std::io::Result<BufWriter<fs::File>> {
    Ok(BufWriter::with_capacity(
        1 << 20,
        fs::File::create(dir.join(name))?,
    ))
}

/// Writes every draw's closed loop (see the module documentation); returns the number of
/// stable draws by glimit's own eigenvalues.
fn export(
    dir: &Path,
    config: &Config,
    set: &UncertaintySet,
    controller: &glimit::analysis::control::Controller,
    points: &[Vec<f64>],
    sites: &[Site],
) -> Result<usize, Box<dyn Error>> {
    fs::create_dir_all(dir)?;
    let map = site_map(sites);
    let (mut a, mut b, mut c, mut d, mut abscissa) = (
        writer(dir, "A.bin")?,
        writer(dir, "B.bin")?,
        writer(dir, "C.bin")?,
        writer(dir, "D.bin")?,
        writer(dir, "abscissa.bin")?,
    );
    let mut stable = 0;
    for p in points {
        let plant = set.plant(config, p)?;
        let cl = ClosedLoop::new(&plant, controller);
        let s = spectral_abscissa(&eigenvalues(&cl.a)?);
        stable += usize::from(s < 0.0);
        put(&mut a, &cl.a)?;
        put(&mut b, &cl.b.columns(0, 3).into_owned())?;
        put(&mut c, &(&map * &cl.c_accel))?;
        put(&mut d, &(&map * cl.d_accel.columns(0, 3)))?;
        abscissa.write_all(&s.to_le_bytes())?;
    }
    for w in [&mut a, &mut b, &mut c, &mut d, &mut abscissa] {
        w.flush()?;
    }
    Ok(stable)
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = args()?;
    let spec = Spec::from_path(&args.spec)?;
    let config = spec.resolve_with(&[])?;
    let ranges = Ranges::default();

    let start = Instant::now();
    let design = design(&config, &ranges, &Constraints::new(&ranges))?;
    let design_s = start.elapsed().as_secs_f64();
    let g = design.gains;
    let controller = design.controller;

    let set = UncertaintySet::new(ranges, config.umbilical_count(), config.module_count());
    let points = monte_carlo(&set, args.draws, args.seed);
    let grid = log_grid(1e-3, 1e2, 40);
    let sites = sites(&config);
    let threads = rayon_threads();
    println!(
        "spec {}: {} parameters, {} sites, design {design_s:.2} s",
        args.spec.display(),
        set.len(),
        sites.len()
    );
    println!(
        "design gains: position {} Hz, acceleration {} Hz, leak {} Hz, cancellation {}",
        g.position_hz, g.acceleration_hz, g.leak_hz, g.cancellation
    );
    println!(
        "{} draws (seed {}) x {} frequencies, rayon threads {threads}",
        args.draws,
        args.seed,
        grid.len()
    );

    let mut times = Vec::with_capacity(args.repeat);
    let mut result = None;
    for _ in 0..args.repeat {
        let start = Instant::now();
        let r = sweep(
            &config,
            &set,
            &controller,
            &points,
            Points::MonteCarlo { seed: args.seed },
            &grid,
            &sites,
        )?;
        let t = start.elapsed().as_secs_f64();
        println!(
            "sweep {t:.4} s, {:.1} draws/s",
            args.draws as f64 / t.max(1e-12)
        );
        times.push(t);
        result = Some(r);
    }
    let r = result.expect("at least one repetition");
    let best = times.iter().copied().fold(f64::INFINITY, f64::min);
    let peak = r.envelope.iter().copied().fold(0.0, f64::max);
    println!(
        "glimit threads={threads} time_s={best:.6} draws_per_s={:.1} stable={}/{} ({:.4}) \
         envelope_max={peak:.17e} worst_abscissa={:.6e}",
        args.draws as f64 / best.max(1e-12),
        r.stable,
        r.count,
        r.stable as f64 / r.count.max(1) as f64,
        r.worst_abscissa
    );

    if let Some(dir) = &args.export {
        let start = Instant::now();
        let stable = export(dir, &config, &set, &controller, &points, &sites)?;
        if stable != r.stable {
            return Err(format!("export: {stable} stable draws, the sweep {}", r.stable).into());
        }
        let n = 2 * config.module_count();
        let states = 24;
        let rows = 3 * sites.len();
        let meta = serde_json::json!({
            "spec": args.spec.display().to_string(),
            "draws": args.draws,
            "seed": args.seed,
            "states": states,
            "inputs": 3,
            "actuators": n,
            "sites": sites.iter().map(|s| s.name.clone()).collect::<Vec<_>>(),
            "site_rows": rows,
            "dtype": "<f8",
            "order": "row-major",
            "shapes": {
                "A": [args.draws, states, states],
                "B": [args.draws, states, 3],
                "C": [args.draws, rows, states],
                "D": [args.draws, rows, 3],
                "abscissa": [args.draws],
            },
            "grid_hz": grid,
            "gains": {
                "position_hz": g.position_hz,
                "acceleration_hz": g.acceleration_hz,
                "leak_hz": g.leak_hz,
                "cancellation": g.cancellation,
            },
            "glimit": {
                "stable": r.stable,
                "count": r.count,
                "worst_abscissa": r.worst_abscissa,
                "envelope": r.envelope,
                "envelope_max": peak,
                "time_s": best,
                "threads": threads,
            },
        });
        fs::write(dir.join("meta.json"), serde_json::to_string_pretty(&meta)?)?;
        println!(
            "exported {} closed loops to {} in {:.2} s",
            args.draws,
            dir.display(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
