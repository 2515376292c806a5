//! The contract JSON (`model-output.md`), its `meta` object, and the controller JSON of a
//! robustness assessment.

use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;

use nalgebra::DMatrix;
use serde::ser::{SerializeMap, SerializeSeq};
use serde::{Serialize, Serializer};

use super::{ExportError, GLIMIT_VERSION, finite_contract, umbilical_count};
use crate::contract;
use crate::matrices::{FactorPair, Matrices};
use crate::model::IsolatorModel;

/// Why serializing cannot fail: the values are maps with `&str` keys, sequences and f64,
/// written into memory (serde_json's only failures are I/O, non-string map keys and errors
/// raised by `Serialize` impls, of which these have none).
const INFALLIBLE: &str = "serde_json writes &str-keyed maps, sequences and f64 into memory";

/// Where the matrices come from, recorded in the JSON's `meta` object and the scripts'
/// headers.
#[derive(Clone, Debug, PartialEq)]
pub struct Meta {
    /// The spec's `name`.
    pub spec_name: String,
    /// The spec file as given on the command line.
    pub spec_file: String,
    /// SHA-256 (FIPS 180-4) of the spec file's bytes, lower-case hex: what `sha256sum` prints.
    pub spec_sha256: String,
    /// The attitude the TM's first-order attitude terms are evaluated at (rad), 0 by default.
    pub theta: [f64; 3],
    /// The runtime parameters given with `--set`, in order.
    pub set: Vec<(String, f64)>,
}

impl Meta {
    /// The meta data of a spec file with the given contents, at theta = 0 and no `--set`.
    pub fn new(spec_name: &str, spec_file: &str, contents: &[u8]) -> Meta {
        use sha2::Digest;
        let digest = sha2::Sha256::digest(contents);
        let mut hex = String::with_capacity(64);
        for b in digest.iter() {
            hex.push_str(&format!("{b:02x}"));
        }
        Meta {
            spec_name: spec_name.replace(['\n', '\r'], " "),
            spec_file: spec_file.into(),
            spec_sha256: hex,
            theta: [0.0; 3],
            set: Vec::new(),
        }
    }

    /// The `meta` object for the matrices `m`: provenance, N, U, and the names and units of
    /// the states, inputs and outputs (with their groups), all from [`crate::contract`].
    pub fn value(&self, m: &Matrices) -> serde_json::Value {
        let n = m.module_count();
        let signals = |v: &[(String, &str)]| -> Vec<serde_json::Value> {
            v.iter()
                .map(|(n, u)| serde_json::json!({"name": n, "unit": u}))
                .collect()
        };
        let grouped = |groups: &[contract::Grouped]| -> Vec<serde_json::Value> {
            let (v, groups) = super::system::grouped(groups, n);
            groups
                .iter()
                .flat_map(|g| {
                    v[g.range.clone()]
                        .iter()
                        .map(|(n, u)| serde_json::json!({"name": n, "unit": u, "group": g.name}))
                })
                .collect()
        };
        let set: serde_json::Map<String, serde_json::Value> = self
            .set
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::json!(v)))
            .collect();
        serde_json::json!({
            "spec": self.spec_name,
            "spec_file": self.spec_file,
            "spec_sha256": self.spec_sha256,
            "glimit_version": GLIMIT_VERSION,
            "modules": m.module_count(),
            "umbilicals": umbilical_count(m),
            "theta_rad": self.theta,
            "set": set,
            "states": signals(&contract::owned(&contract::STATES)),
            "inputs": grouped(&contract::PLANT_INPUTS),
            "outputs": grouped(&contract::PLANT_OUTPUTS),
            "sensor_outputs": grouped(&contract::SENSOR_OUTPUTS),
        })
    }
}

/// The contract JSON (`model-output.md`) of any model: one object whose keys are the
/// contract names, each matrix an array of rows of f64, and `uncertainty` an object of
/// `{left, right}` factors.
///
/// # Panics
///
/// If an entry is not finite (JSON has no NaN). A model that passes
/// [`IsolatorModel::check`] has finite matrices; [`try_json_matrices`] returns the error
/// instead.
pub fn json<M, const NU: usize, const NY: usize, const NS: usize, const NG: usize>(
    model: &M,
) -> String
where
    M: IsolatorModel<NU, NY, NS, NG>,
{
    json_matrices(&Matrices::from_model(model))
}

/// [`json`] of an already evaluated matrix set.
///
/// # Panics
///
/// If an entry is not finite, which [`Matrices::from_reference`] never gives
/// ([`Reference::new`](crate::Reference::new) refuses a model with a non-finite matrix,
/// [`ModelError::Overflow`](crate::ModelError::Overflow)); [`try_json_matrices`] returns the
/// error instead.
pub fn json_matrices(matrices: &Matrices) -> String {
    try_json_matrices(matrices).unwrap_or_else(|e| panic!("glimit::export::json_matrices: {e}"))
}

/// [`json_matrices`], or which entry is not finite.
pub fn try_json_matrices(matrices: &Matrices) -> Result<String, ExportError> {
    finite_contract(matrices)?;
    Ok(serde_json::to_string_pretty(&Contract(matrices, None)).expect(INFALLIBLE))
}

/// The contract JSON with the `meta` object ([`Meta::value`]) after the contract's keys,
/// which keep their names, order and shapes.
pub fn json_with_meta(matrices: &Matrices, meta: &Meta) -> Result<String, ExportError> {
    finite_contract(matrices)?;
    let value = meta.value(matrices);
    Ok(serde_json::to_string_pretty(&Contract(matrices, Some(&value))).expect(INFALLIBLE))
}

struct Rows<'a>(&'a DMatrix<f64>);

impl Serialize for Rows<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.nrows()))?;
        for row in self.0.row_iter() {
            seq.serialize_element(&row.iter().copied().collect::<Vec<f64>>())?;
        }
        seq.end()
    }
}

struct Pair<'a>(&'a FactorPair);

impl Serialize for Pair<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(2))?;
        map.serialize_entry("left", &Rows(&self.0.left))?;
        map.serialize_entry("right", &Rows(&self.0.right))?;
        map.end()
    }
}

struct Factors<'a>(&'a Matrices);

impl Serialize for Factors<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let factors = self.0.named_factors();
        let mut map = s.serialize_map(Some(factors.len()))?;
        for (key, pair) in factors {
            map.serialize_entry(key, &Pair(pair))?;
        }
        map.end()
    }
}

struct Contract<'a>(&'a Matrices, Option<&'a serde_json::Value>);

impl Serialize for Contract<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let named = self.0.named();
        let extra = usize::from(self.1.is_some());
        let mut map = s.serialize_map(Some(named.len() + 1 + extra))?;
        for (key, m) in named {
            map.serialize_entry(key, &Rows(m))?;
        }
        map.serialize_entry("uncertainty", &Factors(self.0))?;
        if let Some(meta) = self.1 {
            map.serialize_entry("meta", meta)?;
        }
        map.end()
    }
}

/// The controller of a robustness assessment as JSON, so that anyone can rebuild the closed
/// loop: its state space with the sign convention, the gains, the uncertainty set, mu's peak,
/// the sweeps and the travel budget.
///
/// `x_c' = Ac x_c + Bc y_s`, `u = Cc x_c + Dc y_s`, `y_s = [dP (2N); A (2N)]` ordered as the
/// rows of the contract's `c_sensor`, `u = [F_1x F_1z F_2x F_2z ...]` as the columns of `b2`;
/// the loop is closed by substituting `u` into the plant: no further sign. Non-finite
/// figures (an unbounded margin) are written as `null`. `constraints` are the design's
/// constraints as this controller meets them (the value reached, the limit, whether it binds
/// or is violated; empty when they were not checked), written as `report.json` writes them.
pub fn controller_json(
    a: &crate::analysis::robust::Assessment,
    name: &str,
    constraints: &[crate::analysis::robust::design::Bound],
) -> String {
    use crate::analysis::robust::Points;
    let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        m.row_iter().map(|r| r.iter().copied().collect()).collect()
    };
    let k = &a.controller;
    let n = k.cc.nrows() / 2;
    let sweep = |s: &crate::analysis::robust::Sweep| {
        serde_json::json!({
            "points": match s.points {
                Points::Vertices => serde_json::json!("vertices"),
                Points::MonteCarlo { seed } => serde_json::json!({"monte_carlo": {"seed": seed}}),
            },
            "count": s.count,
            "stable": s.stable,
            "worst_largest_real_part": finite_or_null(s.worst_abscissa),
            "worst_point": s.worst,
        })
    };
    let set: Vec<serde_json::Value> = a
        .set
        .parameters
        .iter()
        .zip(&a.set.bounds)
        .zip(&a.blocks)
        .map(|((p, b), r)| {
            serde_json::json!({"name": p.key(), "lower": b[0], "upper": b[1], "nominal": p.nominal(), "unit": p.unit(), "lft_block_size": r})
        })
        .collect();
    let travel = match &a.travel {
        Ok(t) => serde_json::json!({
            "accelerometer_bias_1ug_m": t.bias.peak,
            "base_step_1ug_m": t.base.peak,
            "limit_m": a.set.ranges.travel_limit,
        }),
        Err(e) => serde_json::json!({"error": e.to_string()}),
    };
    let value = serde_json::json!({
        "spec": name,
        "convention": "x_c' = Ac x_c + Bc y_s; u = Cc x_c + Dc y_s; y_s = [position sensors (2N); accelerometers (2N)] in the order of c_sensor's rows; u = [F_1x F_1z ...] in the order of b2's columns; SI units (m, m/s^2, N)",
        "states": match a.gains {
            Some(_) => "[v (6): leaky integral of the inertial acceleration; z (6): integral of the relative position], rigid-body coordinates x y z theta_x theta_y theta_z",
            None => "the balanced states of the model-based reference (no physical meaning)",
        },
        "inputs": super::position_names(n).into_iter().chain(super::accel_names(n)).collect::<Vec<_>>(),
        "outputs": super::control_names(n),
        "ac": rows(&k.ac),
        "bc": rows(&k.bc),
        "cc": rows(&k.cc),
        "dc": rows(&k.dc),
        "gains": a.gains.map(|g| serde_json::json!({
            "position_hz": g.position_hz,
            "acceleration_hz": g.acceleration_hz,
            "leak_hz": g.leak_hz,
            "cancellation": g.cancellation,
        })),
        "uncertainty_set": set,
        "nominal_largest_real_part": finite_or_null(a.nominal_stability.abscissa()),
        "mu": a.mu.as_ref().map(|m| serde_json::json!({
            "bound": "complex full blocks, one per parameter (covers the real set)",
            "peak_upper": m.peak_upper,
            "peak_lower": m.peak_lower,
            "peak_hz": m.peak_hz,
            "robust_stability_margin": m.margin(),
        })),
        "vertices": a.vertices.as_ref().map(sweep),
        "monte_carlo": sweep(&a.monte_carlo),
        "travel": travel,
        "margins": margins_value(&a.margins),
        "constraints": bounds_value(constraints),
        "robustly_stable": a.robustly_stable(),
    });
    // A `Value` has string keys only, and serde_json writes a non-finite number as null.
    serde_json::to_string_pretty(&value).expect(INFALLIBLE)
}

/// The design's constraints, one object each (`constraint`, `value`, `limit`, `binding`,
/// `violated`), as `controller.json` and `report.json` write them.
pub(crate) fn bounds_value(
    list: &[crate::analysis::robust::design::Bound],
) -> Vec<serde_json::Value> {
    list.iter()
        .map(|b| {
            serde_json::json!({
                "constraint": b.constraint.key(),
                "value": finite_or_null(b.value),
                "limit": finite_or_null(b.limit),
                "binding": b.binding(),
                "violated": b.violated(),
            })
        })
        .collect()
}

/// The classical margins, one object per channel, as `controller.json` and `report.json`
/// write them (keys in docs/analysis.md): the margins a user reads first, then every
/// crossover. "None" (no crossover, so no limit) is `null` throughout.
pub(crate) fn margins_value(
    channels: &[crate::analysis::robust::margins::ChannelMargins],
) -> serde_json::Value {
    use serde_json::{Value, json};
    let names = super::control_names(channels.len() / 2);
    let gain = |c: Option<&crate::analysis::robust::margins::PhaseCrossover>| {
        c.map_or(
            Value::Null,
            |c| json!({ "factor": c.gain_margin, "hz": c.hz }),
        )
    };
    let list: Vec<Value> = channels
        .iter()
        .map(|m| {
            let (low, high) = m.disk_gains();
            json!({
                "channel": names.get(m.channel),
                "gain_margin_up": gain(m.gain_up()),
                "gain_margin_down": gain(m.gain_down()),
                "phase_margin": m.phase().map_or(Value::Null, |c| json!({ "deg": c.phase_margin_deg, "hz": c.hz })),
                "delay_margin": m.delay().map_or(Value::Null, |c| json!({ "s": c.delay_margin_s, "hz": c.hz })),
                "disk_margin": {
                    "alpha": finite_or_null(m.disk.alpha),
                    "hz": m.disk.hz.map_or(Value::Null, finite_or_null),
                    "gain_low": finite_or_null(low),
                    "gain_high": finite_or_null(high),
                    "phase_deg": finite_or_null(m.disk_phase_deg()),
                },
                "phase_crossovers": m.phase_crossovers.iter().map(|c| json!({ "hz": c.hz, "gain_margin": finite_or_null(c.gain_margin) })).collect::<Vec<_>>(),
                "gain_crossovers": m.gain_crossovers.iter().map(|c| json!({ "hz": c.hz, "phase_margin_deg": c.phase_margin_deg, "delay_margin_s": c.delay_margin_s })).collect::<Vec<_>>(),
            })
        })
        .collect();
    Value::Array(list)
}

fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// The LFT of `a`'s closed loop over its set, `M(j w)` at every frequency of mu's grid with
/// glimit's mu bounds, as JSON (`glimit robust --mu-samples`: the input of the independent
/// AB13MD check, `.ci/ab13md.py`).
pub fn mu_samples(
    config: &crate::Config,
    a: &crate::analysis::robust::Assessment,
) -> Result<String, alloc::boxed::Box<dyn std::error::Error + Send + Sync>> {
    use crate::analysis::robust::{Lft, mu, mu_grid};
    let lft = Lft::new(config, &a.set, &a.controller)?;
    let mut points = Vec::new();
    for hz in mu_grid(&lft)? {
        let Some(m) = lft.m(hz) else { continue };
        let b = mu::bounds(&m, &lft.blocks, None)?;
        let part = |f: &dyn Fn(&nalgebra::Complex<f64>) -> f64| -> Vec<Vec<f64>> {
            m.row_iter().map(|r| r.iter().map(f).collect()).collect()
        };
        points.push(serde_json::json!({
            "hz": hz,
            "re": part(&|z| z.re),
            "im": part(&|z| z.im),
            "upper": b.upper,
            "lower": b.lower,
        }));
    }
    Ok(serde_json::to_string(&serde_json::json!({
        "blocks": lft.blocks,
        "points": points,
    }))?)
}

/// The model-based reference's generalized plant, its full-order H2 controller and what the
/// library finds for their closed loop (the H2 norm from the Riccati solutions and from the
/// closed loop's Lyapunov equation, the closed-loop poles by the separation principle), and
/// the plant as the solver takes it (`scaled`, [`crate::analysis::synthesis::h2::Scaled`]),
/// for an independent synthesis to
/// check against (`glimit design SPEC --reference --plant FILE`). The plant is
/// `x' = A x + B1 w + B2 u`, `z = C1 x + D11 w + D12 u`, `y = C2 x + D21 w + D22 u`.
pub fn generalized_plant_json(
    name: &str,
    design: &crate::analysis::robust::design::reference::ReferenceDesign,
) -> String {
    let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        m.row_iter().map(|r| r.iter().copied().collect()).collect()
    };
    let p = &design.plant;
    let k = &design.synthesis.controller;
    let closed = p.close(k);
    let poles: Vec<[f64; 2]> = design
        .synthesis
        .poles(p)
        .iter()
        .map(|l| [l.re, l.im])
        .collect();
    let w = &design.weights;
    let scaled = crate::analysis::synthesis::h2::scaled(p).ok().map(|s| {
        let q = &s.plant;
        serde_json::json!({
            "a": rows(&q.a), "b1": rows(&q.b1), "b2": rows(&q.b2),
            "c1": rows(&q.c1), "c2": rows(&q.c2),
            "d11": rows(&q.d11), "d12": rows(&q.d12), "d21": rows(&q.d21), "d22": rows(&q.d22),
        })
    });
    let value = serde_json::json!({
        "spec": name,
        "convention": "x' = A x + B1 w + B2 u; z = C1 x + D11 w + D12 u; y = C2 x + D21 w + D22 u; controller xk' = Ak xk + Bk y, u = Ck xk + Dk y",
        "scaled": scaled,
        "a": rows(&p.a), "b1": rows(&p.b1), "b2": rows(&p.b2),
        "c1": rows(&p.c1), "c2": rows(&p.c2),
        "d11": rows(&p.d11), "d12": rows(&p.d12), "d21": rows(&p.d21), "d22": rows(&p.d22),
        "controller": {"a": rows(&k.a), "b": rows(&k.b), "c": rows(&k.c), "d": rows(&k.d)},
        "h2_norm_riccati": finite_or_null(design.synthesis.norm),
        "h2_norm_closed_loop": finite_or_null(closed.h2_norm()),
        "closed_loop_poles": poles,
        "weights": {
            "travel": w.travel, "effort": w.effort, "unmodelled": w.unmodelled,
            "position_noise_m": w.position_noise, "accel_noise_m_s2": w.accel_noise,
            "force_noise": w.force_noise, "rolloff_hz": w.rolloff_hz,
            "robustness": w.robustness, "robustness_hz": w.robustness_hz,
        },
    });
    serde_json::to_string_pretty(&value).expect("JSON of plain numbers")
}
