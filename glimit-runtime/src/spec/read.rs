//! Stage 1: TOML text to a [`Spec`], with the location of every value.
//!
//! The text is parsed by the `toml` crate into its spanned document tree (`DeTable`), then
//! walked by hand so that *every* problem is reported, each with its own key and position,
//! rather than the first one serde would stop at.

use std::borrow::ToOwned;
use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::error::{Location, SpecError, SpecErrorKind, SpecErrors};
use super::{
    Azimuth, Body, ControlSpec, DesignSpec, Inertia, ModuleSpec, NoiseSpec, Parameter, Payload,
    Point, RobustnessSpec, Scalar, ScalarValue, Spec, Tensor, UmbilicalSpec,
};

const ROOT_KEYS: &[&str] = &[
    "name",
    "parameters",
    "platform",
    "payload",
    "disturbance",
    "module",
    "umbilical",
    "uncertainty",
    "control",
    "robustness",
    "design",
    "noise",
];
const BODY_KEYS: &[&str] = &["mass", "cm", "inertia"];
const PAYLOAD_KEYS: &[&str] = &["name", "mass", "cm", "inertia"];
const INERTIA_KEYS: &[&str] = &["xx", "yy", "zz", "xy", "xz", "yz"];
const DISTURBANCE_KEYS: &[&str] = &["point"];
const MODULE_KEYS: &[&str] = &[
    "azimuth_deg",
    "azimuth",
    "actuator",
    "accelerometer",
    "position_sensor",
];
const UMBILICAL_KEYS: &[&str] = &[
    "attach",
    "stiffness",
    "damping",
    "stiffness_scale",
    "damping_scale",
];
const UNCERTAINTY_KEYS: &[&str] = &["umbilical"];
const CONTROL_KEYS: &[&str] = &[
    "position_hz",
    "acceleration_hz",
    "leak_hz",
    "cancellation",
    "sample_hz",
    "delay_samples",
    "actuator_hz",
];
const NOISE_KEYS: &[&str] = &[
    "accelerometer_asd",
    "accelerometer_corner_hz",
    "accelerometer_bias",
    "position_asd",
    "force_asd",
    "base_psd",
    "requirement",
];

/// The longest computation delay `control.delay_samples` accepts (samples): the sampled-data
/// analysis' `MAX_DELAY`.
pub const MAX_DELAY_SAMPLES: usize = 64;
const DESIGN_KEYS: &[&str] = &["delay_margin_ms", "unmodelled_level", "unmodelled_hz"];
const ROBUSTNESS_KEYS: &[&str] = &[
    "stiffness",
    "damping",
    "actuator_gain",
    "mass",
    "cm_offset",
    "travel_limit",
];

/// At most this many `[[module]]`, `[[umbilical]]` and `[[payload]]` tables each.
pub const MAX_TABLES: usize = 256;
/// At most this many bytes of spec text (4 MiB).
pub const MAX_BYTES: u64 = 4 << 20;

/// Rust keywords, which cannot name a struct field.
const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
];

/// Whether `s` can name a runtime parameter: a Rust identifier that is not a keyword.
pub fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    let Some(first) = chars.next() else {
        return false;
    };
    (first == '_' || first.is_ascii_alphabetic())
        && chars.all(|c| c == '_' || c.is_ascii_alphanumeric())
        && s != "_"
        && !KEYWORDS.contains(&s)
}

struct Reader<'a> {
    file: &'a str,
    line_starts: Vec<usize>,
    text: &'a str,
    errors: Vec<SpecError>,
}

type Value<'i> = Spanned<DeValue<'i>>;

fn type_name(v: &DeValue<'_>) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a datetime",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

impl<'a> Reader<'a> {
    fn new(file: &'a str, text: &'a str) -> Self {
        let mut line_starts = std::vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Reader {
            file,
            line_starts,
            text,
            errors: Vec::new(),
        }
    }

    fn location(&self, offset: usize, key: &str) -> Location {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset);
        let start = self.line_starts[line - 1];
        let col = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count())
            + 1;
        Location {
            line: line as u32,
            col: col as u32,
            key: key.to_owned(),
        }
    }

    fn error(&mut self, offset: usize, key: &str, kind: SpecErrorKind) {
        let location = self.location(offset, key);
        self.errors.push(SpecError {
            file: self.file.to_owned(),
            location,
            kind,
        });
    }

    fn wrong_type(&mut self, v: &Value<'_>, key: &str, expected: &'static str) {
        let found = type_name(v.get_ref());
        self.error(
            v.span().start,
            key,
            SpecErrorKind::WrongType { expected, found },
        );
    }

    /// Reports keys of `table` not in `allowed`.
    fn unknown_keys(&mut self, table: &DeTable<'_>, path: &str, allowed: &'static [&'static str]) {
        for (k, _) in table.iter() {
            if !allowed.contains(&k.get_ref().as_ref()) {
                self.error(
                    k.span().start,
                    &join(path, k.get_ref()),
                    SpecErrorKind::UnknownKey { expected: allowed },
                );
            }
        }
    }

    /// An optional number that must be >= 0 (`Negative` otherwise).
    fn non_negative(&mut self, t: &DeTable<'_>, table: &str, key: &str) -> Option<f64> {
        let v = Self::get(t, key)?;
        let path = join(table, key);
        let x = self.number(v, &path)?;
        if x >= 0.0 {
            Some(x)
        } else {
            self.error(v.span().start, &path, SpecErrorKind::Negative(x));
            None
        }
    }

    /// An optional `[lower, upper]` scale range: two numbers, `0 <= lower <= upper`
    /// (`0 < lower` when `positive`).
    fn range(&mut self, t: &DeTable<'_>, key: &str, positive: bool) -> Option<[f64; 2]> {
        let v = Self::get(t, key)?;
        let path = join("robustness", key);
        let a = self.array(v, &path)?;
        if a.len() != 2 {
            self.error(
                v.span().start,
                &path,
                SpecErrorKind::WrongLength {
                    expected: 2,
                    found: a.len(),
                },
            );
            return None;
        }
        let lo = self.number(&a[0], &format!("{path}[0]"));
        let hi = self.number(&a[1], &format!("{path}[1]"));
        let (lo, hi) = (lo?, hi?);
        if positive && lo <= 0.0 {
            self.error(
                a[0].span().start,
                &format!("{path}[0]"),
                SpecErrorKind::NotPositive(lo),
            );
            return None;
        }
        if lo < 0.0 {
            self.error(
                a[0].span().start,
                &format!("{path}[0]"),
                SpecErrorKind::Negative(lo),
            );
            return None;
        }
        if lo > hi {
            self.error(
                v.span().start,
                &path,
                SpecErrorKind::InvertedRange { lo, hi },
            );
            return None;
        }
        Some([lo, hi])
    }

    /// The `[design]` table: the design's constraints beyond the set and the travel limit.
    fn design(&mut self, t: &DeTable<'_>) -> DesignSpec {
        self.unknown_keys(t, "design", DESIGN_KEYS);
        let mut ranged = |key: &str, ok: fn(f64) -> bool, range: &'static str| {
            let v = Self::get(t, key)?;
            let path = join("design", key);
            let x = self.number(v, &path)?;
            if ok(x) {
                Some(x)
            } else {
                self.error(
                    v.span().start,
                    &path,
                    SpecErrorKind::OutOfRange { value: x, range },
                );
                None
            }
        };
        DesignSpec {
            delay_margin_ms: ranged("delay_margin_ms", |x| x >= 0.0, "a delay of 0 ms or more"),
            unmodelled_level: ranged(
                "unmodelled_level",
                |x| (0.0..1.0).contains(&x),
                "a fraction in [0, 1) (the relative uncertainty at low frequency)",
            ),
            unmodelled_hz: ranged(
                "unmodelled_hz",
                |x| x >= 0.01,
                "a frequency of at least 0.01 Hz (the goal band's bottom: a model wrong by 100 % there is no model)",
            ),
        }
    }

    /// The `[robustness]` table: the declared uncertainty set and the travel limit.
    fn robustness(&mut self, t: &DeTable<'_>) -> RobustnessSpec {
        self.unknown_keys(t, "robustness", ROBUSTNESS_KEYS);
        let travel_limit = Self::get(t, "travel_limit").and_then(|v| {
            let x = self.number(v, "robustness.travel_limit")?;
            if x > 0.0 {
                Some(x)
            } else {
                self.error(
                    v.span().start,
                    "robustness.travel_limit",
                    SpecErrorKind::NotPositive(x),
                );
                None
            }
        });
        RobustnessSpec {
            stiffness: self.range(t, "stiffness", false),
            damping: self.range(t, "damping", false),
            actuator_gain: self.range(t, "actuator_gain", false),
            mass: self.range(t, "mass", true),
            cm_offset: self.non_negative(t, "robustness", "cm_offset"),
            travel_limit,
        }
    }

    fn get<'t, 'i>(table: &'t DeTable<'i>, key: &str) -> Option<&'t Value<'i>> {
        table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key)
            .map(|(_, v)| v)
    }

    /// A required key; reports it missing at `at` (the table's header).
    fn required<'t, 'i>(
        &mut self,
        table: &'t DeTable<'i>,
        at: usize,
        path: &str,
        key: &str,
    ) -> Option<&'t Value<'i>> {
        let v = Self::get(table, key);
        if v.is_none() {
            self.error(at, &join(path, key), SpecErrorKind::MissingKey);
        }
        v
    }

    fn table<'t, 'i>(&mut self, v: &'t Value<'i>, key: &str) -> Option<&'t DeTable<'i>> {
        match v.get_ref() {
            DeValue::Table(t) => Some(t),
            _ => {
                self.wrong_type(v, key, "a table");
                None
            }
        }
    }

    fn array<'t, 'i>(&mut self, v: &'t Value<'i>, key: &str) -> Option<&'t [Value<'i>]> {
        match v.get_ref() {
            DeValue::Array(a) => Some(a),
            _ => {
                self.wrong_type(v, key, "an array");
                None
            }
        }
    }

    fn number(&mut self, v: &Value<'_>, key: &str) -> Option<f64> {
        let x = match v.get_ref() {
            DeValue::Integer(i) => {
                let digits = i.as_str().replace('_', "");
                match i64::from_str_radix(&digits, i.radix()) {
                    Ok(i) => Some(i as f64),
                    Err(_) => {
                        self.error(v.span().start, key, SpecErrorKind::IntegerOutOfRange);
                        return None;
                    }
                }
            }
            DeValue::Float(f) => {
                let s = f.as_str().replace('_', "");
                s.strip_prefix('+').unwrap_or(&s).parse::<f64>().ok()
            }
            _ => {
                self.wrong_type(v, key, "a number");
                return None;
            }
        };
        match x {
            Some(x) if x.is_finite() => Some(x),
            _ => {
                self.error(v.span().start, key, SpecErrorKind::NonFinite);
                None
            }
        }
    }

    fn string(&mut self, v: &Value<'_>, key: &str) -> Option<String> {
        match v.get_ref() {
            DeValue::String(s) => Some(s.to_string()),
            _ => {
                self.wrong_type(v, key, "a string");
                None
            }
        }
    }

    fn scalar(&mut self, v: &Value<'_>, key: &str) -> Option<Scalar> {
        let location = self.location(v.span().start, key);
        let value = match v.get_ref() {
            DeValue::String(s) => {
                if !is_identifier(s) {
                    self.error(
                        v.span().start,
                        key,
                        SpecErrorKind::NotIdentifier(s.to_string()),
                    );
                    return None;
                }
                ScalarValue::Param(s.to_string())
            }
            DeValue::Integer(_) | DeValue::Float(_) => ScalarValue::Number(self.number(v, key)?),
            _ => {
                self.wrong_type(v, key, "a number or a parameter name");
                return None;
            }
        };
        Some(Scalar { value, location })
    }

    /// An array of exactly `N` items, each read by `item`.
    fn fixed<T, const N: usize>(
        &mut self,
        v: &Value<'_>,
        key: &str,
        mut item: impl FnMut(&mut Self, &Value<'_>, &str) -> Option<T>,
    ) -> Option<[T; N]> {
        let items = self.array(v, key)?;
        if items.len() != N {
            self.error(
                v.span().start,
                key,
                SpecErrorKind::WrongLength {
                    expected: N,
                    found: items.len(),
                },
            );
            return None;
        }
        let read: Vec<Option<T>> = items
            .iter()
            .enumerate()
            .map(|(i, x)| item(self, x, &format!("{key}[{i}]")))
            .collect();
        let read: Option<Vec<T>> = read.into_iter().collect();
        read?.try_into().ok()
    }

    fn point(&mut self, v: &Value<'_>, key: &str) -> Option<Point> {
        self.fixed(v, key, Self::scalar)
    }

    fn matrix(&mut self, v: &Value<'_>, key: &str) -> Option<[[Scalar; 3]; 3]> {
        self.fixed(v, key, Self::point)
    }

    fn tensor(&mut self, v: &Value<'_>, key: &str) -> Option<Tensor> {
        match v.get_ref() {
            DeValue::Array(items) if items.first().is_some_and(|x| x.get_ref().is_array()) => {
                self.matrix(v, key).map(Tensor::Full)
            }
            DeValue::Array(_) => self.point(v, key).map(Tensor::Diagonal),
            DeValue::String(_) | DeValue::Integer(_) | DeValue::Float(_) => {
                self.scalar(v, key).map(Tensor::Isotropic)
            }
            _ => {
                self.wrong_type(v, key, "a number, [kx, ky, kz] or a 3x3 array");
                None
            }
        }
    }

    fn inertia(&mut self, v: &Value<'_>, key: &str) -> Option<Inertia> {
        match v.get_ref() {
            DeValue::Table(t) => {
                self.unknown_keys(t, key, INERTIA_KEYS);
                let at = v.span().start;
                let get = |r: &mut Self, k: &str| {
                    let path = join(key, k);
                    r.required(t, at, key, k).and_then(|x| r.scalar(x, &path))
                };
                let [xx, yy, zz, xy, xz, yz] =
                    ["xx", "yy", "zz", "xy", "xz", "yz"].map(|k| get(self, k));
                Some(Inertia::Products {
                    diagonal: [xx?, yy?, zz?],
                    products: [xy?, xz?, yz?],
                })
            }
            DeValue::Array(_) => self.matrix(v, key).map(Inertia::Matrix),
            _ => {
                self.wrong_type(
                    v,
                    key,
                    "an inline table { xx, yy, zz, xy, xz, yz } or a 3x3 array",
                );
                None
            }
        }
    }

    fn body(&mut self, table: &DeTable<'_>, at: usize, path: &str) -> Option<Body> {
        let location = self.location(at, path);
        let mass = self.required(table, at, path, "mass").and_then(|v| {
            let key = join(path, "mass");
            let s = self.scalar(v, &key)?;
            if let Some(m) = s.number() {
                if m <= 0.0 {
                    self.error(v.span().start, &key, SpecErrorKind::NonPositiveMass(m));
                } else if m < f64::MIN_POSITIVE {
                    self.error(v.span().start, &key, SpecErrorKind::SubnormalMass(m));
                }
            }
            Some(s)
        });
        let cm = self
            .required(table, at, path, "cm")
            .and_then(|v| self.point(v, &join(path, "cm")));
        let inertia = self
            .required(table, at, path, "inertia")
            .and_then(|v| self.inertia(v, &join(path, "inertia")));
        Some(Body {
            mass: mass?,
            cm: cm?,
            inertia: inertia?,
            location,
        })
    }

    /// The tables of an array of tables (`[[module]]`), with their paths `key[1]`, `key[2]`...
    fn tables<'t, 'i>(
        &mut self,
        v: &'t Value<'i>,
        key: &str,
    ) -> Vec<(String, usize, &'t DeTable<'i>)> {
        let Some(items) = self.array(v, key) else {
            return Vec::new();
        };
        if let Some(extra) = items.get(MAX_TABLES) {
            let kind = SpecErrorKind::TooMany {
                what: match key {
                    "module" => "module",
                    "umbilical" => "umbilical",
                    _ => "payload",
                },
                limit: MAX_TABLES,
            };
            self.error(
                extra.span().start,
                &format!("{key}[{}]", MAX_TABLES + 1),
                kind,
            );
            return Vec::new();
        }
        let mut out = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            let path = format!("{key}[{}]", i + 1);
            if let Some(t) = self.table(item, &path) {
                out.push((path, item.span().start, t));
            }
        }
        out
    }

    fn module(&mut self, t: &DeTable<'_>, at: usize, path: &str) -> Option<ModuleSpec> {
        self.unknown_keys(t, path, MODULE_KEYS);
        let deg = Self::get(t, "azimuth_deg");
        let rad = Self::get(t, "azimuth");
        let azimuth = match (deg, rad) {
            (Some(d), None) => self
                .scalar(d, &join(path, "azimuth_deg"))
                .map(Azimuth::Degrees),
            (None, Some(r)) => self.scalar(r, &join(path, "azimuth")).map(Azimuth::Radians),
            (Some(_), Some(r)) => {
                self.error(
                    r.span().start,
                    &join(path, "azimuth"),
                    SpecErrorKind::AzimuthBoth,
                );
                None
            }
            (None, None) => {
                self.error(
                    at,
                    &join(path, "azimuth_deg"),
                    SpecErrorKind::AzimuthMissing,
                );
                None
            }
        };
        let point = |r: &mut Self, k: &str| {
            r.required(t, at, path, k)
                .and_then(|v| r.point(v, &join(path, k)))
        };
        let actuator = point(self, "actuator");
        let accelerometer = point(self, "accelerometer");
        let position_sensor = point(self, "position_sensor");
        Some(ModuleSpec {
            azimuth: azimuth?,
            actuator: actuator?,
            accelerometer: accelerometer?,
            position_sensor: position_sensor?,
        })
    }

    fn umbilical(&mut self, t: &DeTable<'_>, at: usize, path: &str) -> Option<UmbilicalSpec> {
        self.unknown_keys(t, path, UMBILICAL_KEYS);
        let attach = self
            .required(t, at, path, "attach")
            .and_then(|v| self.point(v, &join(path, "attach")));
        let tensor = |r: &mut Self, k: &str| {
            r.required(t, at, path, k)
                .and_then(|v| r.tensor(v, &join(path, k)))
        };
        let stiffness = tensor(self, "stiffness");
        let damping = tensor(self, "damping");
        let scale = |r: &mut Self, k: &str| match Self::get(t, k) {
            None => Some(None),
            Some(v) => r.scalar(v, &join(path, k)).map(Some),
        };
        let stiffness_scale = scale(self, "stiffness_scale");
        let damping_scale = scale(self, "damping_scale");
        Some(UmbilicalSpec {
            attach: attach?,
            stiffness: stiffness?,
            damping: damping?,
            stiffness_scale: stiffness_scale?,
            damping_scale: damping_scale?,
        })
    }

    fn parameters(&mut self, v: &Value<'_>) -> Vec<Parameter> {
        let Some(t) = self.table(v, "parameters") else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for (k, value) in t.iter() {
            let name = k.get_ref().to_string();
            let key = join("parameters", &name);
            if !is_identifier(&name) {
                self.error(k.span().start, &key, SpecErrorKind::NotIdentifier(name));
                continue;
            }
            if let Some(x) = self.number(value, &key) {
                let location = self.location(k.span().start, &key);
                out.push(Parameter {
                    name,
                    value: x,
                    location,
                });
            }
        }
        out.sort_by_key(|p| (p.location.line, p.location.col));
        out
    }

    /// The whole document: each top-level section read by its own method, every error of
    /// every section collected. `None` when a required section, or a module, is unusable.
    fn spec(&mut self, root: &DeTable<'_>) -> Option<Spec> {
        self.unknown_keys(root, "", ROOT_KEYS);
        let name = self
            .required(root, 0, "", "name")
            .and_then(|v| self.string(v, "name"));
        let parameters =
            Self::get(root, "parameters").map_or_else(Vec::new, |v| self.parameters(v));
        let platform = self.platform(root);
        let payloads = self.payloads(root);
        let disturbance = self.disturbance(root);
        let modules = self.modules(root);
        let umbilicals = self.umbilicals(root);
        let count = umbilicals.as_ref().ok().map(Vec::len);
        let uncertain_umbilical = self.uncertainty(root, count);
        let control = self.control(root);
        let robustness = Self::get(root, "robustness")
            .and_then(|v| self.table(v, "robustness"))
            .map(|t| self.robustness(t));
        let design = Self::get(root, "design")
            .and_then(|v| self.table(v, "design"))
            .map(|t| self.design(t));
        let noise = Self::get(root, "noise")
            .and_then(|v| self.table(v, "noise"))
            .map(|t| self.noise(t));
        Some(Spec {
            control,
            design,
            robustness,
            noise,
            file: self.file.to_owned(),
            name: name?,
            parameters,
            platform: platform?,
            payloads,
            disturbance: disturbance?,
            modules: modules?,
            umbilicals: umbilicals.unwrap_or_else(|partial| partial),
            uncertain_umbilical,
        })
    }

    /// `[platform]`: the platform's rigid body.
    fn platform(&mut self, root: &DeTable<'_>) -> Option<Body> {
        let v = self.required(root, 0, "", "platform")?;
        let t = self.table(v, "platform")?;
        self.unknown_keys(t, "platform", BODY_KEYS);
        self.body(t, v.span().start, "platform")
    }

    /// `[[payload]]`s: the ones read completely (the others are reported).
    fn payloads(&mut self, root: &DeTable<'_>) -> Vec<Payload> {
        let mut payloads = Vec::new();
        let Some(v) = Self::get(root, "payload") else {
            return payloads;
        };
        for (path, at, t) in self.tables(v, "payload") {
            self.unknown_keys(t, &path, PAYLOAD_KEYS);
            let name = self
                .required(t, at, &path, "name")
                .and_then(|v| self.string(v, &join(&path, "name")));
            let body = self.body(t, at, &path);
            if let (Some(name), Some(body)) = (name, body) {
                payloads.push(Payload { name, body });
            }
        }
        payloads
    }

    /// `disturbance.point`, r_d.
    fn disturbance(&mut self, root: &DeTable<'_>) -> Option<Point> {
        let v = self.required(root, 0, "", "disturbance")?;
        let t = self.table(v, "disturbance")?;
        self.unknown_keys(t, "disturbance", DISTURBANCE_KEYS);
        let p = self.required(t, v.span().start, "disturbance", "point")?;
        self.point(p, "disturbance.point")
    }

    /// `[[module]]`s; `None` when one of them is unusable (the model needs all of them).
    fn modules(&mut self, root: &DeTable<'_>) -> Option<Vec<ModuleSpec>> {
        let mut modules = Vec::new();
        let mut ok = true;
        if let Some(v) = Self::get(root, "module") {
            if matches!(v.get_ref(), DeValue::Array(a) if a.is_empty()) {
                self.error(v.span().start, "module", SpecErrorKind::NoModules);
            }
            for (path, at, t) in self.tables(v, "module") {
                match self.module(t, at, &path) {
                    Some(m) => modules.push(m),
                    None => ok = false,
                }
            }
        }
        ok.then_some(modules)
    }

    /// `[[umbilical]]`s: `Ok` with all of them, or `Err` with the ones read when some are
    /// unusable or there are too many (then the count is unknown, and an uncertainty index
    /// cannot be checked against it).
    fn umbilicals(&mut self, root: &DeTable<'_>) -> Result<Vec<UmbilicalSpec>, Vec<UmbilicalSpec>> {
        let Some(v) = Self::get(root, "umbilical") else {
            return Ok(Vec::new());
        };
        let mut umbilicals = Vec::new();
        let mut ok = true;
        for (path, at, t) in self.tables(v, "umbilical") {
            match self.umbilical(t, at, &path) {
                Some(u) => umbilicals.push(u),
                None => ok = false,
            }
        }
        // Over the limit, `tables` reported it and read none.
        ok &= !matches!(v.get_ref(), DeValue::Array(a) if a.len() > MAX_TABLES);
        if ok { Ok(umbilicals) } else { Err(umbilicals) }
    }

    /// `uncertainty.umbilical` (1-based in the file, 0-based here), checked against the
    /// number of umbilicals when it is known.
    fn uncertainty(&mut self, root: &DeTable<'_>, umbilicals: Option<usize>) -> Option<usize> {
        let v = Self::get(root, "uncertainty")?;
        let t = self.table(v, "uncertainty")?;
        self.unknown_keys(t, "uncertainty", UNCERTAINTY_KEYS);
        let i = self.required(t, v.span().start, "uncertainty", "umbilical")?;
        let key = "uncertainty.umbilical";
        let DeValue::Integer(_) = i.get_ref() else {
            self.wrong_type(i, key, "an integer (1-based umbilical index)");
            return None;
        };
        let index = self.number(i, key)? as i64;
        let count = umbilicals?;
        if index >= 1 && (index as usize) <= count {
            Some(index as usize - 1)
        } else {
            self.error(
                i.span().start,
                key,
                SpecErrorKind::NoSuchUmbilical { index, count },
            );
            None
        }
    }

    /// The `[control]` table: positive bandwidths and a non-negative cancellation.
    fn control(&mut self, root: &DeTable<'_>) -> Option<ControlSpec> {
        let v = Self::get(root, "control")?;
        let t = self.table(v, "control")?;
        self.unknown_keys(t, "control", CONTROL_KEYS);
        let mut hz = |key: &str| -> Option<f64> {
            let v = Self::get(t, key)?;
            let path = join("control", key);
            let x = self.number(v, &path)?;
            if x > 0.0 {
                Some(x)
            } else {
                self.error(v.span().start, &path, SpecErrorKind::NotPositive(x));
                None
            }
        };
        let position_hz = hz("position_hz");
        let acceleration_hz = hz("acceleration_hz");
        let leak_hz = hz("leak_hz");
        let sample_hz = hz("sample_hz");
        let actuator_hz = hz("actuator_hz");
        let delay_samples = Self::get(t, "delay_samples").and_then(|v| {
            let key = "control.delay_samples";
            let DeValue::Integer(_) = v.get_ref() else {
                self.wrong_type(v, key, "an integer (samples)");
                return None;
            };
            let x = self.number(v, key)? as i64;
            match usize::try_from(x) {
                Ok(d) if d <= MAX_DELAY_SAMPLES => Some(d),
                _ => {
                    self.error(
                        v.span().start,
                        key,
                        SpecErrorKind::DelayOutOfRange {
                            value: x,
                            max: MAX_DELAY_SAMPLES,
                        },
                    );
                    None
                }
            }
        });
        Some(ControlSpec {
            position_hz,
            acceleration_hz,
            leak_hz,
            cancellation: self.non_negative(t, "control", "cancellation"),
            sample_hz,
            delay_samples,
            actuator_hz,
        })
    }

    /// A table of `[hz, value]` points: at least two, each a pair of numbers, frequencies
    /// positive and strictly increasing, values non-negative (positive with `positive`).
    fn points(&mut self, v: &Value<'_>, path: &str, positive: bool) -> Option<Vec<(f64, f64)>> {
        let items = self.array(v, path)?;
        let mut out = Vec::with_capacity(items.len());
        let mut ok = true;
        for (i, item) in items.iter().enumerate() {
            let key = format!("{path}[{i}]");
            let Some(pair) = self.fixed::<f64, 2>(item, &key, |r, x, k| r.number(x, k)) else {
                ok = false;
                continue;
            };
            let [hz, value] = pair;
            let entries = match item.get_ref() {
                DeValue::Array(a) => a,
                _ => continue,
            };
            let (at_hz, at_value) = (entries[0].span().start, entries[1].span().start);
            if hz <= 0.0 {
                self.error(at_hz, &format!("{key}[0]"), SpecErrorKind::NotPositive(hz));
                ok = false;
            } else if let Some(&(previous, _)) = out.last()
                && hz <= previous
            {
                self.error(
                    at_hz,
                    &format!("{key}[0]"),
                    SpecErrorKind::NotIncreasing { hz, previous },
                );
                ok = false;
            }
            if positive && value <= 0.0 {
                self.error(
                    at_value,
                    &format!("{key}[1]"),
                    SpecErrorKind::NotPositive(value),
                );
                ok = false;
            } else if value < 0.0 {
                self.error(
                    at_value,
                    &format!("{key}[1]"),
                    SpecErrorKind::Negative(value),
                );
                ok = false;
            }
            out.push((hz, value));
        }
        if items.len() < 2 {
            self.error(
                v.span().start,
                path,
                SpecErrorKind::TooFewPoints(items.len()),
            );
            return None;
        }
        ok.then_some(out)
    }

    /// The `[noise]` table: non-negative noise figures and the two tables of points.
    fn noise(&mut self, t: &DeTable<'_>) -> NoiseSpec {
        self.unknown_keys(t, "noise", NOISE_KEYS);
        let mut get = |key: &str| self.non_negative(t, "noise", key);
        let accelerometer_asd = get("accelerometer_asd");
        let accelerometer_corner_hz = get("accelerometer_corner_hz");
        let accelerometer_bias = get("accelerometer_bias");
        let position_asd = get("position_asd");
        let force_asd = get("force_asd");
        let base_psd =
            Self::get(t, "base_psd").and_then(|v| self.points(v, "noise.base_psd", false));
        let requirement =
            Self::get(t, "requirement").and_then(|v| self.points(v, "noise.requirement", true));
        NoiseSpec {
            accelerometer_asd,
            accelerometer_corner_hz,
            accelerometer_bias,
            position_asd,
            force_asd,
            base_psd,
            requirement,
        }
    }
}

/// Reads `text` into a [`Spec`], or every error found.
pub(super) fn read(file: &str, text: &str) -> Result<Spec, SpecErrors> {
    if text.len() as u64 > MAX_BYTES {
        return Err(too_large(file, text.len() as u64));
    }
    let mut reader = Reader::new(file, text);
    let root = match DeTable::parse(text) {
        Ok(root) => root,
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            let message = e.message().trim().replace('\n', " ");
            // Name the key when the error points at one (a duplicate key, say).
            let snippet = text.get(span.clone()).unwrap_or("").trim();
            let is_key = !snippet.is_empty()
                && snippet.len() <= 64
                && snippet
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
            reader.error(
                span.start,
                if is_key { snippet } else { "" },
                SpecErrorKind::Syntax(message),
            );
            return Err(SpecErrors::sorted(reader.errors));
        }
    };
    let spec = reader.spec(root.get_ref());
    match spec {
        Some(spec) if reader.errors.is_empty() => Ok(spec),
        _ => Err(SpecErrors::sorted(reader.errors)),
    }
}

/// The spec is larger than [`MAX_BYTES`] (at least `size` bytes).
fn too_large(file: &str, size: u64) -> SpecErrors {
    SpecErrors(std::vec![SpecError {
        file: file.to_owned(),
        location: Location::file(),
        kind: SpecErrorKind::TooLarge {
            size,
            limit: MAX_BYTES,
        },
    }])
}

/// The bytes of a spec file, read only if it is at most [`MAX_BYTES`] long (its size is
/// checked first, and the read stops one byte past the limit should the file grow); or the
/// error, for the file as a whole (no position).
pub(super) fn read_file(path: &std::path::Path) -> Result<Vec<u8>, SpecErrors> {
    use std::io::Read as _;
    let file = path.display().to_string();
    let io = |e: std::io::Error| {
        SpecErrors(std::vec![SpecError {
            file: file.clone(),
            location: Location::file(),
            kind: SpecErrorKind::Io(e.to_string()),
        }])
    };
    let f = std::fs::File::open(path).map_err(io)?;
    let size = f.metadata().map_err(io)?.len();
    if size > MAX_BYTES {
        return Err(too_large(&file, size));
    }
    let mut bytes = Vec::with_capacity(size as usize);
    f.take(MAX_BYTES + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > MAX_BYTES {
        return Err(too_large(&file, bytes.len() as u64));
    }
    Ok(bytes)
}
