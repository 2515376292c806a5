//! The pipeline: parse the attribute, read and check the spec, build the symbolic model,
//! emit the code. [`expand_spec`] is the file-free core that the snapshot tests drive.

use std::path::PathBuf;

use glimit_runtime::spec::{ScalarValue, Spec, SpecError, SpecErrorKind};
use proc_macro2::TokenStream;
use quote::quote;
use syn::DeriveInput;

use crate::attr::{self, Container};
use crate::build::{self, Model};
use crate::emit::{Printer, ScalarType};
use crate::graph::{Graph, Node, OpCount};
use crate::sym::Mat;

/// The environment variable that overrides `CARGO_MANIFEST_DIR` as the root of spec paths.
/// Only for the derive's own UI tests (trybuild builds them in a scratch crate).
pub const ROOT_OVERRIDE: &str = "GLIMIT_SPEC_ROOT";

/// The derive: the generated code, or the compile errors plus a stub impl (so that the
/// user sees the real error, not a cascade of "trait not implemented").
pub fn derive(input: TokenStream) -> TokenStream {
    let input: DeriveInput = match syn::parse2(input) {
        Ok(input) => input,
        Err(e) => return e.to_compile_error(),
    };
    match expand(&input) {
        Ok(code) => code,
        Err(Failure { error, dims }) => {
            let error = error.to_compile_error();
            let stub = if input.generics.params.is_empty() {
                stub(&input.ident, dims.unwrap_or((1, 0)))
            } else {
                TokenStream::new()
            };
            quote!(#error #stub)
        }
    }
}

/// A failed expansion: the errors, and the model's (N, U) when the spec was read.
pub struct Failure {
    /// Every error, combined.
    pub error: syn::Error,
    /// (N, U), for the stub impl's sizes.
    pub dims: Option<(usize, usize)>,
}

impl From<syn::Error> for Failure {
    fn from(error: syn::Error) -> Self {
        Failure { error, dims: None }
    }
}

fn expand(input: &DeriveInput) -> Result<TokenStream, Failure> {
    let container = attr::parse(input)?;
    let root = std::env::var_os(ROOT_OVERRIDE)
        .or_else(|| std::env::var_os("CARGO_MANIFEST_DIR"))
        .map(PathBuf::from)
        .unwrap_or_default();
    let relative = container.spec.value();
    let path = root.join(&relative);
    let bytes = std::fs::read(&path).map_err(|e| {
        syn::Error::new(
            container.spec.span(),
            format!(
                "cannot read the spec `{}` (from {}): {e}",
                relative,
                path.display()
            ),
        )
    })?;
    let include = path.to_string_lossy().into_owned();
    let generated = expand_spec(&container, &relative, &bytes, Some(&include))?;
    Ok(generated.code)
}

/// What [`expand_spec`] produces.
pub struct Generated {
    /// The code.
    pub code: TokenStream,
    /// Operation counts of `state_space()`: the generated code, and the same algebra
    /// evaluated plainly (no folding, no sharing), as the reference evaluator does.
    #[cfg_attr(not(test), allow(dead_code))] // reported by the unit tests
    pub state_space_ops: (OpCount, OpCount),
}

fn spec_error(container: &Container, errors: impl IntoIterator<Item = String>) -> syn::Error {
    errors
        .into_iter()
        .map(|m| syn::Error::new(container.spec.span(), m))
        .reduce(|mut a, b| {
            a.combine(b);
            a
        })
        .unwrap_or_else(|| syn::Error::new(container.spec.span(), "invalid spec"))
}

/// Expands one spec for one container: the testable core (no file system, except that
/// `include`, when given, is the absolute path emitted in `include_bytes!` so that cargo
/// rebuilds when the spec changes).
pub fn expand_spec(
    container: &Container,
    file: &str,
    bytes: &[u8],
    include: Option<&str>,
) -> Result<Generated, Failure> {
    let spec = Spec::parse_bytes(file, bytes)
        .map_err(|e| spec_error(container, e.iter().map(|e| e.to_string())))?;
    let dims = Some((spec.modules.len(), spec.umbilicals.len()));
    let fail = |error: syn::Error| Failure { error, dims };

    // Runtime parameters: each must name a field of the scalar type.
    let mut fields: Vec<String> = Vec::new();
    let mut errors: Vec<syn::Error> = Vec::new();
    let struct_name = container.ident.to_string();
    for s in spec.scalars() {
        let ScalarValue::Param(name) = &s.value else {
            continue;
        };
        if container.fields.iter().any(|f| &f.name == name) {
            if !fields.contains(name) {
                fields.push(name.clone());
            }
        } else {
            let e = SpecError {
                file: file.to_string(),
                location: s.location.clone(),
                kind: SpecErrorKind::UnknownParameter {
                    name: name.clone(),
                    context: format!("field of `{struct_name}`"),
                },
            };
            errors.push(syn::Error::new(container.spec.span(), e.to_string()));
        }
    }
    let scalar = scalar_type(container, &fields, &mut errors);
    if let Some(e) = errors.into_iter().reduce(|mut a, b| {
        a.combine(b);
        a
    }) {
        return Err(fail(e));
    }
    // A spec without runtime parameters is checked completely now: composite body, overflow.
    if fields.is_empty() {
        spec.resolve(&|_| None, "field")
            .map_err(|e| fail(spec_error(container, e.iter().map(|e| e.to_string()))))?;
    }

    let mut g = Graph::new();
    let param_of = |g: &mut Graph, s: &glimit_runtime::spec::Scalar| match &s.value {
        ScalarValue::Number(x) => g.constant(*x),
        ScalarValue::Param(name) => {
            let i = fields.iter().position(|f| f == name).unwrap_or(0);
            g.param(i as u32)
        }
    };
    let model = build::build(&mut g, &spec, &param_of);
    if g.overflowed() {
        return Err(fail(syn::Error::new(
            container.spec.span(),
            format!("{file}: the spec's numbers overflow f64 arithmetic when the model is folded"),
        )));
    }
    // The counts cost a second, unoptimized build: only the unit tests ask for them.
    let ops = if cfg!(test) {
        let mut plain = Graph::plain();
        let plain_model = build::build(&mut plain, &spec, &param_of);
        let roots = |m: &Model| -> Vec<crate::graph::Id> {
            state_space_outputs(m)
                .iter()
                .flat_map(|(_, x)| x.e.clone())
                .collect()
        };
        (
            g.count(&g.reachable(roots(&model))),
            plain.count(&plain.reachable(roots(&plain_model))),
        )
    } else {
        (OpCount::default(), OpCount::default())
    };
    let code = emit(container, &spec, &g, &model, &fields, scalar, include);
    let code: TokenStream = code.parse().map_err(|e| {
        fail(syn::Error::new(
            container.spec.span(),
            format!("internal error: generated code does not parse: {e}"),
        ))
    })?;
    Ok(Generated {
        code,
        state_space_ops: ops,
    })
}

fn scalar_type(
    container: &Container,
    fields: &[String],
    errors: &mut Vec<syn::Error>,
) -> ScalarType {
    // A type from a `macro_rules!` `$t:ty` arrives wrapped in an invisible group.
    fn type_of(ty: &syn::Type) -> Option<ScalarType> {
        match ty {
            syn::Type::Group(g) => type_of(&g.elem),
            syn::Type::Paren(p) => type_of(&p.elem),
            syn::Type::Path(p) if p.qself.is_none() && p.path.is_ident("f64") => {
                Some(ScalarType::F64)
            }
            syn::Type::Path(p) if p.qself.is_none() && p.path.is_ident("f32") => {
                Some(ScalarType::F32)
            }
            _ => None,
        }
    }
    let named: Vec<&attr::Field> = container
        .fields
        .iter()
        .filter(|f| fields.contains(&f.name))
        .collect();
    let scalar = match container.scalar {
        Some((s, _)) => s,
        None => named
            .iter()
            .find_map(|f| type_of(&f.ty))
            .unwrap_or(ScalarType::F64),
    };
    for f in named {
        if type_of(&f.ty) != Some(scalar) {
            errors.push(syn::Error::new_spanned(
                &f.ty,
                format!(
                    "field `{}` is named by the spec, so it must have the model's scalar type `{}`",
                    f.name,
                    scalar.name()
                ),
            ));
        }
    }
    scalar
}

/// The `StateSpace` struct literal, each field of [`state_space_outputs`] the expression
/// `value(field, matrix)` (its `const` template, or zeros).
fn state_space_literal(m: &Model, value: impl Fn(&str, &Mat) -> String) -> String {
    let fields: Vec<String> = state_space_outputs(m)
        .into_iter()
        .map(|(k, x)| format!("{k}: {}", value(k, x)))
        .collect();
    format!(
        "::glimit::__private::StateSpace {{ {} }}",
        fields.join(", ")
    )
}

fn state_space_outputs(m: &Model) -> Vec<(&'static str, &Mat)> {
    vec![
        ("a", &m.a),
        ("b1", &m.b1),
        ("b2", &m.b2),
        ("c", &m.c),
        ("d1", &m.d1),
        ("d2", &m.d2),
    ]
}

/// The outputs of eq. (76) as the fields of a plant `ss` (`ss.a`, ...).
fn plant_fields(m: &Model) -> Vec<(String, &Mat)> {
    state_space_outputs(m)
        .into_iter()
        .map(|(k, m)| (format!("ss.{k}"), m))
        .collect()
}

/// One generated inherent method.
struct Method {
    name: &'static str,
    doc: &'static str,
    ret: String,
    outputs: Vec<(&'static str, Mat)>,
    result: String,
}

fn emit(
    container: &Container,
    spec: &Spec,
    g: &Graph,
    model: &Model,
    fields: &[String],
    scalar: ScalarType,
    include: Option<&str>,
) -> String {
    let t = scalar.name();
    let name = container.ident.to_string();
    let (n, u) = (model.n, model.u);
    let (nu, ny, ns, ng) = (2 * n, 2 * n + 6, 4 * n, 3 * u);
    let smat =
        |r: usize, c: usize| format!("::glimit::__private::nalgebra::SMatrix<{t}, {r}, {c}>");
    let constness =
        if (0..g.len()).any(|i| matches!(g.node(crate::graph::Id(i as u32)), Node::Trig(..))) {
            ""
        } else {
            "const "
        };
    let single = |name: &'static str, doc: &'static str, m: &Mat| Method {
        name,
        doc,
        ret: smat(m.rows, m.cols),
        outputs: vec![("m", m.clone())],
        result: "m".to_string(),
    };
    let factor =
        |l: &str, r: &str| format!("::glimit::__private::Factor {{ left: {l}, right: {r} }}");
    let mut unc_outputs = Vec::new();
    let optional = |key: &str,
                    pair: &Option<(Mat, Mat)>,
                    outputs: &mut Vec<(&'static str, Mat)>,
                    l: &'static str,
                    r: &'static str| match pair {
        Some((left, right)) => {
            outputs.push((l, left.clone()));
            outputs.push((r, right.clone()));
            format!(
                "{key}: ::glimit::__private::core::option::Option::Some({})",
                factor(l, r)
            )
        }
        None => format!("{key}: ::glimit::__private::core::option::Option::None"),
    };
    let stiffness = optional(
        "stiffness",
        &model.stiffness,
        &mut unc_outputs,
        "k_left",
        "k_right",
    );
    let damping = optional(
        "damping",
        &model.damping,
        &mut unc_outputs,
        "c_left",
        "c_right",
    );
    unc_outputs.push(("cg_left", model.cg.0.clone()));
    unc_outputs.push(("cg_right", model.cg.1.clone()));
    unc_outputs.push(("b_left", model.cg_input.0.clone()));
    unc_outputs.push(("b_right", model.cg_input.1.clone()));
    let methods = vec![
        single(
            "mass_matrix",
            "M_X, the mass matrix of eq. (60a).",
            &model.mass_matrix,
        ),
        single(
            "damping_matrix",
            "C_X, the damping matrix of eq. (60b).",
            &model.damping_matrix,
        ),
        single(
            "stiffness_matrix",
            "K_X, the stiffness matrix of eq. (60c).",
            &model.stiffness_matrix,
        ),
        single(
            "minv_k",
            "M_X^-1 K_X (eq. 75), with the closed-form M_X^-1 of eq. (83).",
            &model.minv_k,
        ),
        single(
            "minv_c",
            "M_X^-1 C_X (eq. 75), with the closed-form M_X^-1 of eq. (83).",
            &model.minv_c,
        ),
        single(
            "position_sensor",
            "T_X^P, the position-sensor map dP = T_X^P X of eq. (74).",
            &model.position_sensor,
        ),
        single(
            "accel_sensor",
            "T_X^A, the accelerometer map A = T_X^A X'' + A_1 R0'' of eq. (69).",
            &model.accel_sensor,
        ),
        single(
            "accel_base",
            "A_1, the base-acceleration term of eq. (69).",
            &model.accel_base,
        ),
        Method {
            name: "state_space",
            doc: "The plant of eq. (76), x_p' = A x_p + B1 w + B2 u, y_p = C x_p + D1 w + D2 u \
                  (errata E1, E2).",
            ret: format!("::glimit::__private::StateSpace<{t}, {nu}, {ny}>"),
            outputs: state_space_outputs(model)
                .into_iter()
                .map(|(k, m)| (k, m.clone()))
                .collect(),
            // Built in `ss` (below).
            result: "ss".to_string(),
        },
        Method {
            name: "sensor_output",
            doc: "The sensor outputs y_s = [dP; A] (eqs. 69, 74, 76).",
            ret: format!("::glimit::__private::SensorOutput<{t}, {nu}, {ns}>"),
            outputs: vec![
                ("c", model.c_sensor.clone()),
                ("d1", model.d1_sensor.clone()),
                ("d2", model.d2_sensor.clone()),
            ],
            result: "::glimit::__private::SensorOutput { c, d1, d2 }".to_string(),
        },
        Method {
            name: "uncertainty",
            doc: "The section 4 uncertainty factors: eqs. (91), (92), (93) generalised to every \
                  umbilical, and (94) (errata E8-E12).",
            ret: format!("::glimit::__private::Uncertainty<{t}, {nu}, {ng}>"),
            outputs: unc_outputs,
            result: format!(
                "::glimit::__private::Uncertainty {{ {stiffness}, {damping}, cg: {}, cg_input: {} }}",
                factor("cg_left", "cg_right"),
                factor("b_left", "b_right")
            ),
        },
    ];

    let printer = Printer {
        g,
        fields,
        scalar,
        fuse: true,
    };
    let mut out = String::new();
    out.push_str("const _: () = {\n");
    out.push_str("#[allow(unused_imports)] use ::glimit::__private::{fma, fmaf};\n");
    if let Some(path) = include {
        out.push_str(&format!(
            "#[doc = \" The spec, so that cargo rebuilds when it changes.\"] const _: &[u8] = ::glimit::__private::core::include_bytes!({path:?});\n"
        ));
    }
    let doc_spec = format!(
        " Generated by `#[derive(IsolatorModel)]` from `{}` ({}).",
        container.spec.value(),
        spec.name
    );
    out.push_str(&format!(
        "#[automatically_derived] #[allow(clippy::approx_constant, clippy::excessive_precision, \
         clippy::too_many_lines, clippy::unreadable_literal, clippy::neg_multiply)] impl {name} {{\n"
    ));
    // The plant's parameter-dependent entries written into `ss`: the body of
    // `update_state_space()`, and of `state_space()` after its constant entries.
    let ss_fields = plant_fields(model);
    let plant: Vec<(&str, &Mat)> = ss_fields.iter().map(|(k, m)| (k.as_str(), *m)).collect();
    let update = printer.update(&plant);
    for m in &methods {
        let outputs: Vec<(&str, &Mat)> = m.outputs.iter().map(|(k, v)| (*k, v)).collect();
        let body = if m.name != "state_space" {
            printer.body(&outputs)
        } else if update.is_empty() {
            // Nothing depends on runtime parameters: the plant is one `const`.
            let literal = state_space_literal(model, |k, _| k.to_uppercase());
            format!(
                "{}const SS: {} = {literal};\nlet ss = SS;\n",
                printer.templates(&outputs),
                m.ret
            )
        } else {
            // Built where it is returned: zeros, the non-zero constants, then the entries
            // of the in-place update, written out here rather than called (a plant copied
            // from a `const` template, or one returned from a call, costs a copy of its
            // 4.6 KB more; see BENCHMARKS.md).
            let zeros = state_space_literal(model, |_, x| printer.zeros(x));
            format!(
                "let mut ss = {zeros};\n{}{update}",
                printer.constants(&plant)
            )
        };
        out.push_str(&format!(
            "#[doc = {:?}] #[doc = \"\"] #[doc = {doc_spec:?}] #[must_use] pub {constness}fn {}(&self) -> {} {{\n{body}{}\n}}\n",
            format!(" {}", m.doc),
            m.name,
            m.ret,
            m.result
        ));
    }
    {
        let body = if update.is_empty() {
            "let _ = (self, ss);\n"
        } else {
            update.as_str()
        };
        out.push_str(&format!(
            "#[doc = \" Updates a plant made by `state_space()` in place for the current runtime\"] \
             #[doc = \" parameters: only the entries that depend on them are rewritten (the constant\"] \
             #[doc = \" ones keep what `state_space()` wrote). Eq. (76).\"] \
             #[doc = \"\"] #[doc = {doc_spec:?}] \
             pub {constness}fn update_state_space(&self, ss: &mut ::glimit::__private::StateSpace<{t}, {nu}, {ny}>) {{\n{body}}}\n"
        ));
    }
    if let (Some(value), "const ") = (&container.fieldless, constness) {
        let value = value.to_string();
        for m in &methods {
            out.push_str(&format!(
                "#[doc = {:?}] pub const {}: {} = ({value}).{}();\n",
                format!(" {} As a constant.", m.doc),
                m.name.to_uppercase(),
                m.ret,
                m.name
            ));
        }
    }
    out.push_str("}\n");

    // The trait, delegating to the inherent methods.
    let mut check = String::new();
    for f in fields {
        check.push_str(&format!(
            "::glimit::__private::validate::finite_parameter(self.{f} as f64, \"the field `{f}`\")?;\n"
        ));
    }
    for body in &model.bodies {
        let symbolic = std::iter::once(body.mass)
            .chain(body.inertia.e.iter().copied())
            .any(|id| g.value(id).is_none());
        if !symbolic {
            continue;
        }
        let mass = Mat {
            rows: 1,
            cols: 1,
            e: vec![body.mass],
        };
        let code = printer.body(&[("mass", &mass), ("inertia", &body.inertia)]);
        check.push_str(&format!(
            "{{ // {what}\n{code}let inertia = ::glimit::__private::nalgebra::Matrix3::<f64>::from_fn(|i, j| inertia[(i, j)] as f64);\n\
             ::glimit::__private::validate::validate_body(mass[(0, 0)] as f64, &inertia)?; }}\n",
            what = body.what.replace('\n', " ")
        ));
    }
    check.push_str(
        "let ss = Self::state_space(self);\n\
         ::glimit::__private::validate::finite(ss.a.as_slice())?;\n\
         ::glimit::__private::validate::finite(ss.b1.as_slice())?;\n\
         ::glimit::__private::validate::finite(ss.b2.as_slice())?;\n\
         ::glimit::__private::validate::finite(ss.c.as_slice())?;\n\
         ::glimit::__private::validate::finite(ss.d1.as_slice())?;\n\
         ::glimit::__private::validate::finite(ss.d2.as_slice())?;\n\
         ::glimit::__private::core::result::Result::Ok(())",
    );
    out.push_str(&format!(
        "#[automatically_derived] impl ::glimit::__private::IsolatorModel<{nu}, {ny}, {ns}, {ng}> for {name} {{\n\
         type Scalar = {t};\n\
         fn check(&self) -> ::glimit::__private::core::result::Result<(), ::glimit::__private::ModelError> {{\n{check}\n}}\n"
    ));
    for m in &methods {
        out.push_str(&format!(
            "fn {0}(&self) -> {1} {{ Self::{0}(self) }}\n",
            m.name, m.ret
        ));
    }
    out.push_str("}\n};\n");
    out
}

/// The impl emitted after an error: right sizes when known, bodies that never run.
fn stub(ident: &syn::Ident, (n, u): (usize, usize)) -> TokenStream {
    let (nu, ny, ns, ng) = (2 * n, 2 * n + 6, 4 * n, 3 * u);
    let m = |r: usize, c: usize| quote!(::glimit::__private::nalgebra::SMatrix<f64, #r, #c>);
    let (m6, mp, mb) = (m(6, 6), m(nu, 6), m(nu, 3));
    quote! {
        const _: () = {
            #[automatically_derived]
            impl ::glimit::__private::IsolatorModel<#nu, #ny, #ns, #ng> for #ident {
                type Scalar = f64;
                fn check(&self) -> ::glimit::__private::core::result::Result<(), ::glimit::__private::ModelError> { ::glimit::__private::core::unimplemented!() }
                fn mass_matrix(&self) -> #m6 { ::glimit::__private::core::unimplemented!() }
                fn damping_matrix(&self) -> #m6 { ::glimit::__private::core::unimplemented!() }
                fn stiffness_matrix(&self) -> #m6 { ::glimit::__private::core::unimplemented!() }
                fn minv_k(&self) -> #m6 { ::glimit::__private::core::unimplemented!() }
                fn minv_c(&self) -> #m6 { ::glimit::__private::core::unimplemented!() }
                fn position_sensor(&self) -> #mp { ::glimit::__private::core::unimplemented!() }
                fn accel_sensor(&self) -> #mp { ::glimit::__private::core::unimplemented!() }
                fn accel_base(&self) -> #mb { ::glimit::__private::core::unimplemented!() }
                fn state_space(&self) -> ::glimit::__private::StateSpace<f64, #nu, #ny> { ::glimit::__private::core::unimplemented!() }
                fn sensor_output(&self) -> ::glimit::__private::SensorOutput<f64, #nu, #ns> { ::glimit::__private::core::unimplemented!() }
                fn uncertainty(&self) -> ::glimit::__private::Uncertainty<f64, #nu, #ng> { ::glimit::__private::core::unimplemented!() }
            }
        };
    }
}
