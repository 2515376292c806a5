//! The exports of `glimit model`: the JSON with `meta`, the MATLAB/Octave and Python scripts,
//! the `.npz` archive and the check values, read back here and compared with the reference
//! evaluator, the controller and the contract's names and sizes (`glimit::contract`), for a
//! spec without and a spec with a `[control]` table.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::cli::{glimit, run};
use glimit::analysis::control::{ClosedLoop, Controller, Gains, Loops};
use glimit::contract;
use glimit::export::{ExportError, Meta, Systems};
use glimit::{Matrices, Reference};
use nalgebra::DMatrix;
use serde_json::Value;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("glimit-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The gains written into the `[control]` table of [`with_control`] (all four keys: no design
/// runs, the controller is exactly these).
const GAINS: Gains = Gains {
    position_hz: 0.008,
    acceleration_hz: 1.0,
    leak_hz: 1e-4,
    cancellation: 1.0,
};

/// specs/glimit.toml with a `[control]` table, written to a scratch file once for the whole
/// test binary (its tests run in parallel in one process: a file rewritten by each could be
/// read half-written by another).
fn with_control() -> PathBuf {
    static PATH: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    PATH.get_or_init(|| {
        let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml");
        let text = std::fs::read_to_string(base).unwrap();
        assert!(!text.contains("[control]"));
        let path = scratch("glimit-control.toml");
        std::fs::write(
            &path,
            format!(
                "{text}\n[control]\nposition_hz = {:e}\nacceleration_hz = {:e}\nleak_hz = {:e}\ncancellation = {:e}\n",
                GAINS.position_hz, GAINS.acceleration_hz, GAINS.leak_hz, GAINS.cancellation
            ),
        )
        .unwrap();
        path
    })
    .clone()
}

fn matrices_of(path: &Path) -> Matrices {
    Matrices::from_reference(&Reference::new(common::config_of(path)).unwrap())
}

fn systems_of(path: &Path, control: bool) -> (Matrices, Systems) {
    let m = matrices_of(path);
    let s = if control {
        let k = Controller::design(&m, &GAINS, Loops::BOTH).unwrap();
        Systems::new(&m, Some((&GAINS, &k)))
    } else {
        Systems::new(&m, None)
    };
    (m, s)
}

/// `back` is `x`, shape and every entry to the bit (an export read back).
fn assert_same_bits(back: &DMatrix<f64>, x: &DMatrix<f64>, what: &str) {
    assert_eq!(back.shape(), x.shape(), "{what}");
    assert!(
        back.iter()
            .zip(x.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "{what}"
    );
}

fn names(v: &[(String, &str)]) -> Vec<String> {
    v.iter().map(|(n, _)| n.clone()).collect()
}

#[test]
fn sha256_is_fips_180_4() {
    // FIPS 180-4's example "abc" and the empty message.
    assert_eq!(
        Meta::new("s", "f", b"abc").spec_sha256,
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
    assert_eq!(
        Meta::new("s", "f", b"").spec_sha256,
        "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
    );
}

#[test]
fn json_round_trips_and_meta_names_the_signals_for_every_spec() {
    for path in common::spec_paths() {
        let rel = format!("specs/{}", path.file_name().unwrap().to_string_lossy());
        let m = matrices_of(&path);
        let n = m.module_count();
        let json: Value = serde_json::from_str(&run(&["model", &rel, "--json"])).unwrap();
        for (key, x) in m.named() {
            let back = json[key].as_array().unwrap();
            assert_eq!(back.len(), x.nrows(), "{rel}: {key}");
            for (i, row) in back.iter().enumerate() {
                for (j, v) in row.as_array().unwrap().iter().enumerate() {
                    assert_eq!(
                        v.as_f64().unwrap().to_bits(),
                        x[(i, j)].to_bits(),
                        "{rel}: {key}[{i}][{j}]"
                    );
                }
            }
        }
        let meta = &json["meta"];
        // Groups in order, each signal with the contract's unit.
        let inputs = meta["inputs"].as_array().unwrap();
        let groups: Vec<&str> = inputs
            .iter()
            .map(|s| s["group"].as_str().unwrap())
            .collect();
        assert_eq!(groups[..6], ["w"; 6], "{rel}");
        assert!(groups[6..].iter().all(|g| *g == "u") && groups.len() == 6 + 2 * n);
        for (sig, (name, unit)) in inputs.iter().zip(contract::inputs(n)) {
            assert_eq!(
                (sig["name"].as_str(), sig["unit"].as_str()),
                (Some(name.as_str()), Some(unit))
            );
        }
        let sensors = meta["sensor_outputs"].as_array().unwrap();
        assert_eq!(
            sensors.len(),
            contract::MATRICES
                .iter()
                .find(|e| e.key == "c_sensor")
                .unwrap()
                .rows
                .of(n, 0)
        );
        assert_eq!(sensors[2 * n]["name"], "a_1x");
        assert_eq!(sensors[2 * n]["group"], "accel");
        assert_eq!(meta["states"][9]["name"], "theta_x_dot");
        assert_eq!(meta["states"][9]["unit"], "rad/s");
    }
}

#[test]
fn meta_records_set_and_theta() {
    let json: Value = serde_json::from_str(&run(&[
        "model",
        "specs/glimit-symbolic.toml",
        "--json",
        "--set",
        "mass=50",
        "--theta",
        "0.01,0,-0.02",
    ]))
    .unwrap();
    assert_eq!(json["meta"]["set"]["mass"].as_f64(), Some(50.0));
    assert_eq!(
        json["meta"]["theta_rad"],
        serde_json::json!([0.01, 0.0, -0.02])
    );
    assert_eq!(json["mass_matrix"][0][0].as_f64(), Some(50.0));
}

/// The blocks `NAME = [ rows ];` (MATLAB) or `NAME = np.array([ [row], ... ])` (Python) of a
/// script, parsed back into matrices.
fn script_matrices(text: &str, python: bool) -> BTreeMap<String, DMatrix<f64>> {
    let (open, close) = if python {
        (" = np.array([", "])")
    } else {
        (" = [", "];")
    };
    let mut out = BTreeMap::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        let Some(name) = line.strip_suffix(open) else {
            continue;
        };
        let mut rows: Vec<Vec<f64>> = Vec::new();
        for row in lines.by_ref() {
            if row == close {
                break;
            }
            let row = row.trim().trim_start_matches('[').trim_end_matches("],");
            let sep = if python { ',' } else { ' ' };
            rows.push(
                row.split(sep)
                    .map(|x| {
                        x.trim()
                            .parse::<f64>()
                            .unwrap_or_else(|e| panic!("{name}: `{x}`: {e}"))
                    })
                    .collect(),
            );
        }
        let (r, c) = (rows.len(), rows[0].len());
        out.insert(
            name.to_string(),
            DMatrix::from_row_iterator(r, c, rows.into_iter().flatten()),
        );
    }
    out
}

/// Every contract matrix, factor and (with a controller) the controller's and the closed
/// loop's matrices, by export name.
fn by_export(m: &Matrices, s: &Systems) -> Vec<(String, DMatrix<f64>)> {
    let mut v = Vec::new();
    for (key, x) in m.named() {
        v.push((contract::matrix(key).unwrap().export.to_string(), x.clone()));
    }
    for (key, pair) in m.named_factors() {
        let f = contract::FACTORS.iter().find(|f| f.key == key).unwrap();
        if !pair.left.is_empty() {
            v.push((format!("{}_left", f.export), pair.left.clone()));
        }
        if !pair.right.is_empty() {
            v.push((format!("{}_right", f.export), pair.right.clone()));
        }
    }
    for sys in s.all() {
        for (d, x) in sys.own_matrices() {
            v.push((d.export.to_string(), x.clone()));
        }
    }
    v
}

/// A spec without `[control]`: the MATLAB script carries the controller glimit designs for
/// it (the library's design, to the bit), and `--open-loop` leaves it out.
#[test]
#[ignore = "slow tier (the design search over the set through the binary): cargo test --workspace -- --ignored"]
fn the_designed_controller_is_exported() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml");
    let spec = glimit::spec::Spec::from_path(&path).unwrap();
    let reference = Reference::new(common::config_of(&path)).unwrap();
    let design = glimit::analysis::report::Report::design(&spec, &reference).unwrap();
    let m = matrices_of(&path);
    let k = Controller::design(&m, &design.gains, Loops::BOTH).unwrap();
    let s = Systems::new(&m, Some((&design.gains, &k)));
    let text = run(&["model", path.to_str().unwrap(), "--matlab"]);
    let parsed = script_matrices(&text, false);
    let expected: BTreeMap<String, DMatrix<f64>> = by_export(&m, &s).into_iter().collect();
    for name in ["Ac", "Bc", "Cc", "Dc", "A_cl"] {
        assert_same_bits(&parsed[name], &expected[name], name);
    }
    let g = &design.gains;
    assert!(text.contains(&format!("acceleration loop f_a = {} Hz", g.acceleration_hz)));
    let open = run(&["model", path.to_str().unwrap(), "--matlab", "--open-loop"]);
    assert!(!open.contains("K = ss(") && !open.contains("sys_cl = ss("));
    assert!(text.contains("K = ss(") && text.contains("sys_cl = ss("));
}

fn scripts_round_trip(python: bool) {
    let control = with_control();
    let quad = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/quad.toml");
    for (path, has_control) in [(quad, false), (control, true)] {
        let flag = if python { "--python" } else { "--matlab" };
        // Without a [control] table the exports carry the design; --open-loop leaves it out
        // (the design's export is `the_designed_controller_is_exported`'s).
        let open = if has_control {
            None
        } else {
            Some("--open-loop")
        };
        let mut args = vec!["model", path.to_str().unwrap(), flag];
        args.extend(open);
        let text = run(&args);
        let (m, s) = systems_of(&path, has_control);
        let parsed = script_matrices(&text, python);
        let expected = by_export(&m, &s);
        for (name, x) in &expected {
            let back = parsed
                .get(name)
                .unwrap_or_else(|| panic!("{flag}: no `{name}`"));
            assert_eq!(back.shape(), x.shape(), "{flag}: {name}");
            // `{:e}` is the shortest text that reads back to the same f64.
            for (a, b) in back.iter().zip(x.iter()) {
                assert_eq!(a.to_bits(), b.to_bits(), "{flag}: {name}");
            }
        }
        assert_eq!(parsed.len(), expected.len(), "{flag}: {:?}", parsed.keys());
        for sys in s.all() {
            let (states, inputs, outputs) =
                (names(&sys.states), names(&sys.inputs), names(&sys.outputs));
            if python {
                let quoted = |v: &[String]| {
                    format!(
                        "[{}]",
                        v.iter()
                            .map(|n| format!("\"{n}\""))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                };
                assert!(
                    text.contains(&format!("{} = ct.ss(", sys.name)),
                    "{}",
                    sys.name
                );
                for v in [&states, &inputs, &outputs] {
                    assert!(text.contains(&quoted(v)), "{}: {v:?}", sys.name);
                }
            } else {
                let cell = |v: &[String]| {
                    format!(
                        "{{{}}}",
                        v.iter()
                            .map(|n| format!("'{n}'"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                };
                let line = format!(
                    "'StateName', {}, 'InputName', {}, 'OutputName', {});",
                    cell(&states),
                    cell(&inputs),
                    cell(&outputs)
                );
                assert!(text.contains(&line), "{}: {line}", sys.name);
                for g in sys.input_groups.iter().chain(&sys.output_groups) {
                    let group = format!(
                        "{}.{}Group.{} = {}:{};",
                        sys.name,
                        if sys.input_groups.contains(g) {
                            "Input"
                        } else {
                            "Output"
                        },
                        g.name,
                        g.range.start + 1,
                        g.range.end
                    );
                    assert!(text.contains(&group), "{group}");
                }
            }
        }
        let n = m.module_count();
        let defines = |name: &str| {
            if python {
                text.contains(&format!("\n{name} = ct.ss("))
            } else {
                text.contains(&format!("\n{name} = ss("))
            }
        };
        assert_eq!(defines("K"), has_control, "{flag}");
        assert_eq!(defines("sys_cl"), has_control, "{flag}");
        assert!(defines("sys") && defines("sys_sensor"));
        if has_control {
            let cl = s.closed_loop.as_ref().unwrap();
            assert_eq!(cl.c.nrows(), contract::CLOSED_LOOP[2].rows.of(n, 0));
            assert_eq!(cl.outputs.len(), cl.c.nrows());
            assert_eq!(cl.states.len(), cl.a.nrows());
        }
    }
}

#[test]
fn matlab_script_round_trips_with_the_contracts_names() {
    scripts_round_trip(false);
}

#[test]
fn python_script_round_trips_with_the_contracts_names() {
    scripts_round_trip(true);
}

/// One `.npy` array: its dtype, shape and raw little-endian data.
struct Npy {
    descr: String,
    shape: Vec<usize>,
    data: Vec<u8>,
}

impl Npy {
    fn matrix(&self) -> DMatrix<f64> {
        assert_eq!(self.descr, "<f8");
        assert_eq!(self.shape.len(), 2);
        let values = self
            .data
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()));
        DMatrix::from_row_iterator(self.shape[0], self.shape[1], values)
    }

    fn strings(&self) -> Vec<String> {
        let width: usize = self.descr.strip_prefix("<U").unwrap().parse().unwrap();
        self.data
            .chunks(4 * width)
            .map(|item| {
                item.chunks(4)
                    .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
                    .take_while(|&c| c != 0)
                    .map(|c| char::from_u32(c).unwrap())
                    .collect()
            })
            .collect()
    }
}

/// CRC-32 (zip), table-driven: an implementation independent of the exporter's bitwise one.
fn crc32(bytes: &[u8]) -> u32 {
    let table: Vec<u32> = (0..256u32)
        .map(|n| {
            (0..8).fold(n, |c, _| {
                if c & 1 == 1 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                }
            })
        })
        .collect();
    !bytes.iter().fold(!0u32, |c, &b| {
        table[((c ^ u32::from(b)) & 0xff) as usize] ^ (c >> 8)
    })
}

fn u16_at(b: &[u8], i: usize) -> usize {
    u16::from_le_bytes([b[i], b[i + 1]]) as usize
}

fn u32_at(b: &[u8], i: usize) -> usize {
    u32::from_le_bytes(b[i..i + 4].try_into().unwrap()) as usize
}

/// A minimal `.npz` reader: the end record, the central directory, each stored entry with its
/// CRC checked, and the `.npy` 1.0 header.
fn read_npz(bytes: &[u8]) -> BTreeMap<String, Npy> {
    let end = bytes.len() - 22;
    assert_eq!(u32_at(bytes, end), 0x0605_4b50, "end of central directory");
    let (count, mut at) = (u16_at(bytes, end + 10), u32_at(bytes, end + 16));
    let mut out = BTreeMap::new();
    for _ in 0..count {
        assert_eq!(u32_at(bytes, at), 0x0201_4b50, "central record");
        assert_eq!(u16_at(bytes, at + 10), 0, "stored");
        let (crc, size) = (u32_at(bytes, at + 16) as u32, u32_at(bytes, at + 20));
        let (name_len, extra, comment) = (
            u16_at(bytes, at + 28),
            u16_at(bytes, at + 30),
            u16_at(bytes, at + 32),
        );
        let local = u32_at(bytes, at + 42);
        let name = std::str::from_utf8(&bytes[at + 46..at + 46 + name_len])
            .unwrap()
            .to_string();
        at += 46 + name_len + extra + comment;
        assert_eq!(u32_at(bytes, local), 0x0403_4b50, "{name}: local header");
        let start = local + 30 + u16_at(bytes, local + 26) + u16_at(bytes, local + 28);
        let data = &bytes[start..start + size];
        assert_eq!(crc32(data), crc, "{name}: CRC");
        assert_eq!(&data[..8], b"\x93NUMPY\x01\x00", "{name}");
        let header_len = u16_at(data, 8);
        let header = std::str::from_utf8(&data[10..10 + header_len]).unwrap();
        assert_eq!((10 + header_len) % 64, 0, "{name}: aligned");
        assert!(header.contains("'fortran_order': False"), "{header}");
        let descr = header
            .split("'descr': '")
            .nth(1)
            .unwrap()
            .split('\'')
            .next()
            .unwrap();
        let shape = header
            .split("'shape': (")
            .nth(1)
            .unwrap()
            .split(')')
            .next()
            .unwrap();
        let shape = shape
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect();
        let key = name.strip_suffix(".npy").unwrap().to_string();
        out.insert(
            key,
            Npy {
                descr: descr.to_string(),
                shape,
                data: data[10 + header_len..].to_vec(),
            },
        );
    }
    out
}

#[test]
fn npz_round_trips_every_matrix_and_name_with_and_without_control() {
    let quad = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/quad.toml");
    for (path, has_control) in [(quad, false), (with_control(), true)] {
        let file = scratch(if has_control {
            "control.npz"
        } else {
            "quad.npz"
        });
        let mut args = vec![
            "model",
            path.to_str().unwrap(),
            "--json",
            "--npz",
            file.to_str().unwrap(),
        ];
        if !has_control {
            args.push("--open-loop");
        }
        let json: Value = serde_json::from_str(&run(&args)).unwrap();
        let npz = read_npz(&std::fs::read(&file).unwrap());
        let (m, s) = systems_of(&path, has_control);
        let mut expected: Vec<(String, DMatrix<f64>)> = m
            .named()
            .into_iter()
            .map(|(k, x)| (k.to_string(), x.clone()))
            .collect();
        for (key, pair) in m.named_factors() {
            expected.push((format!("uncertainty.{key}.left"), pair.left.clone()));
            expected.push((format!("uncertainty.{key}.right"), pair.right.clone()));
        }
        for sys in s.all() {
            for (d, x) in sys.own_matrices() {
                expected.push((d.key.to_string(), x.clone()));
                assert_eq!(
                    (x.nrows(), x.ncols()),
                    (
                        d.rows.of(m.module_count(), 0),
                        d.cols.of(m.module_count(), 0)
                    ),
                    "{}",
                    d.key
                );
            }
        }
        for (key, x) in &expected {
            let back = npz.get(key).unwrap_or_else(|| panic!("no {key}")).matrix();
            assert_same_bits(&back, x, key);
        }
        let mut systems = 0;
        for sys in s.all() {
            for (what, signals) in [
                ("state", &sys.states),
                ("input", &sys.inputs),
                ("output", &sys.outputs),
            ] {
                let back = npz[&format!("{}.{what}_names", sys.name)].strings();
                assert_eq!(back, names(signals), "{} {what}", sys.name);
                let units = npz[&format!("{}.{what}_units", sys.name)].strings();
                assert_eq!(
                    units,
                    signals
                        .iter()
                        .map(|(_, u)| u.to_string())
                        .collect::<Vec<_>>()
                );
            }
            systems += 1;
        }
        assert_eq!(systems, if has_control { 4 } else { 2 });
        assert_eq!(npz.contains_key("controller.ac"), has_control);
        assert_eq!(npz["sys.state_names"].strings()[6], "x_dot");
        // Matrices, 6 name-and-unit arrays per system, meta: nothing else.
        assert_eq!(npz.len(), expected.len() + 6 * systems + 1);
        let meta = &npz["meta"];
        assert!(meta.shape.is_empty());
        let back: Value = serde_json::from_str(&meta.strings()[0]).unwrap();
        assert_eq!(back, json["meta"]);
    }
}

#[test]
fn check_values_agree_with_the_dense_response_and_the_closed_loop() {
    let path = with_control();
    let file = scratch("check.json");
    run(&[
        "model",
        path.to_str().unwrap(),
        "--check-values",
        file.to_str().unwrap(),
    ]);
    let check: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let systems = check["systems"].as_array().unwrap();
    let names: Vec<&str> = systems
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["sys", "sys_sensor", "K", "sys_cl"]);
    let m = matrices_of(&path);
    let k = Controller::design(&m, &GAINS, Loops::BOTH).unwrap();
    let cl = ClosedLoop::new(&m, &k);
    let sys_cl = &systems[3];
    assert_eq!(sys_cl["eigenvalues"].as_array().unwrap().len(), 24);
    // The reference spec's nominal closed loop with the TM-like gains is stable.
    assert!(
        sys_cl["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .all(|l| l[0].as_f64().unwrap() < 0.0)
    );
    // The transmissibility entry (base x to inertial x) against the dense LU of freq::response.
    let t = sys_cl["frequency_response"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["output"] == "x_ddot_inertial")
        .unwrap();
    assert_eq!(t["input"], "R0_ddot_x");
    for (i, hz) in t["hz"].as_array().unwrap().iter().enumerate() {
        let dense = glimit::analysis::freq::response(&cl, hz.as_f64().unwrap()).unwrap()[(0, 0)];
        let (re, im) = (t["re"][i].as_f64().unwrap(), t["im"][i].as_f64().unwrap());
        let diff = ((re - dense.re).powi(2) + (im - dense.im).powi(2)).sqrt();
        // Two solvers (Hessenberg and dense LU) of the same well-conditioned system.
        assert!(
            diff <= 1e-9 * dense.norm(),
            "{hz} Hz: {re}+{im}i vs {dense}"
        );
    }
    // Isolation: at 10 Hz the closed loop passes less than 1e-2 of the base acceleration.
    let last = t["hz"].as_array().unwrap().len() - 1;
    let mag = t["re"][last]
        .as_f64()
        .unwrap()
        .hypot(t["im"][last].as_f64().unwrap());
    assert!(mag < 1e-2, "{mag}");
}

#[test]
fn exports_refuse_a_non_finite_entry_by_name() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml");
    let mut m = matrices_of(&path);
    m.a[(7, 3)] = f64::NAN;
    let s = Systems::new(&m, None);
    let expected = |e: ExportError| match e {
        ExportError::NonFinite {
            what,
            row,
            col,
            value,
        } => {
            assert_eq!((what.as_str(), row, col), ("a", 7, 3));
            assert!(value.is_nan());
        }
        other => panic!("{other}"),
    };
    expected(glimit::export::try_json_matrices(&m).unwrap_err());
    expected(glimit::export::python(&m, &s, "t", None).unwrap_err());
    expected(glimit::export::npz(&m, &s, None).unwrap_err());
    expected(glimit::export::matlab_systems(&m, &s, "t", None).unwrap_err());
    let msg = glimit::export::try_json_matrices(&m)
        .unwrap_err()
        .to_string();
    assert_eq!(msg, "a[7][3] is NaN: the exports need finite numbers");
}

#[test]
fn an_unwritable_npz_path_is_an_error_that_names_it() {
    let out = glimit(&[
        "model",
        "specs/glimit.toml",
        "--npz",
        "/nonexistent-dir/x.npz",
        "--open-loop",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent-dir/x.npz: cannot write the output"),
        "{err}"
    );
}
