//! The driver: parse the attribute, read the spec, check the struct against it, build the
//! symbolic model, emit the code; on any error, the errors and a stub impl.
//! [`expand_spec`] is the file-free core that the snapshot tests and the benchmark drive.

use std::path::PathBuf;

use glimit_runtime::spec::{Spec, SpecErrors};
use proc_macro2::TokenStream;
use quote::quote;
use syn::DeriveInput;

use crate::attr::{self, Container, ScalarType};
use crate::check;
use crate::ctxt::Ctxt;
use crate::emit::{self, Dims};
use crate::graph::{Graph, Id};
use crate::tm;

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
    let cx = Ctxt::new();
    let container = attr::parse(&cx, &input);
    let result = match (cx.check(), container) {
        (Ok(()), Some(container)) => expand(&container).map_err(|f| (f, Some(container))),
        (Err(error), container) => Err((Failure { error, dims: None }, container)),
        // `parse` reports why whenever it returns no container; this is its message.
        (Ok(()), None) => Err((
            syn::Error::new(input.ident.span(), "missing #[isolator(spec = \"...\")]").into(),
            None,
        )),
    };
    match result {
        Ok(code) => code,
        Err((Failure { error, dims }, container)) => {
            let error = error.to_compile_error();
            let stub = input.generics.params.is_empty().then(|| {
                let dims = dims.unwrap_or(Dims { n: 1, u: 0 });
                emit::stub(container.as_ref(), &input.ident, dims)
            });
            quote!(#error #stub)
        }
    }
}

/// A failed expansion: the errors, and the model's sizes when the spec was read.
pub struct Failure {
    /// Every error, combined.
    pub error: syn::Error,
    /// N and U, for the stub impl's sizes.
    pub dims: Option<Dims>,
}

impl From<syn::Error> for Failure {
    fn from(error: syn::Error) -> Self {
        Failure { error, dims: None }
    }
}

fn expand(container: &Container) -> Result<TokenStream, Failure> {
    let relative = container.spec.value();
    let root = std::env::var_os(ROOT_OVERRIDE)
        .or_else(|| std::env::var_os("CARGO_MANIFEST_DIR"))
        .map(PathBuf::from)
        .ok_or_else(|| {
            syn::Error::new(
                container.spec.span(),
                format!(
                    "cannot locate the spec `{relative}`: CARGO_MANIFEST_DIR is not set (spec \
                     paths are relative to the crate's root, which cargo provides)"
                ),
            )
        })?;
    let path = root.join(&relative);
    let bytes = std::fs::read(&path).map_err(|e| {
        syn::Error::new(
            container.spec.span(),
            format!(
                "cannot read the spec `{relative}` (from {}): {e}",
                path.display()
            ),
        )
    })?;
    let include = path.to_string_lossy().into_owned();
    expand_spec(container, &relative, &bytes, Some(&include))
}

fn spec_errors(container: &Container, errors: &SpecErrors) -> syn::Error {
    let cx = Ctxt::new();
    for e in errors.iter() {
        cx.error_spanned_by(&container.spec, e);
    }
    match cx.check() {
        Err(e) => e,
        Ok(()) => syn::Error::new(container.spec.span(), "invalid spec"),
    }
}

/// Expands one spec for one container: the testable core (no file system, except that
/// `include`, when given, is the absolute path emitted in `include_bytes!` so that cargo
/// rebuilds when the spec changes).
pub fn expand_spec(
    container: &Container,
    file: &str,
    bytes: &[u8],
    include: Option<&str>,
) -> Result<TokenStream, Failure> {
    let spec = Spec::parse_bytes(file, bytes).map_err(|e| spec_errors(container, &e))?;
    let dims = Some(Dims {
        n: spec.modules.len(),
        u: spec.umbilicals.len(),
    });
    let fail = |error: syn::Error| Failure { error, dims };
    let cx = Ctxt::new();
    let checked = check::fields(&cx, container, &spec, file);
    cx.check().map_err(fail)?;
    // A spec without runtime parameters is checked completely now: bodies, finiteness.
    if checked.parameters.is_empty() {
        spec.resolve(&|_| None, "field")
            .map_err(|e| fail(spec_errors(container, &e)))?;
    }
    let mut g = Graph::new();
    let model = tm::build(&mut g, &spec);
    if g.overflowed() {
        return Err(fail(syn::Error::new(
            container.spec.span(),
            format!("{file}: the spec's numbers overflow f64 arithmetic when the model is folded"),
        )));
    }
    // f32 code holds every literal as an f32: a number of the folded model beyond f32's range
    // would be an infinite literal (which `Literal` refuses), so it is an error here.
    if checked.scalar == ScalarType::F32 {
        let emitted = g.reachable(model.entries());
        let beyond = (0..g.len())
            .filter(|&i| emitted[i])
            .filter_map(|i| g.value(Id(i as u32)))
            .find(|x| (*x as f32).is_infinite());
        if let Some(x) = beyond {
            return Err(fail(syn::Error::new(
                container.spec.span(),
                format!(
                    "{file}: the folded model holds the number {x:e}, beyond the range of f32 \
                     (|x| <= {:e}): use `scalar = f64`",
                    f32::MAX
                ),
            )));
        }
    }
    // Every parameter the graph uses is a checked field.
    let fields: Vec<syn::Ident> = g
        .params()
        .iter()
        .map(|name| {
            checked.field(name).map(|f| f.ident.clone()).ok_or_else(|| {
                fail(syn::Error::new(
                    container.spec.span(),
                    format!("{file}: `{name}` names no field of `{}`", container.ident),
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let parameters: Vec<&syn::Ident> = checked.parameters.iter().map(|f| &f.ident).collect();
    Ok(emit::emit(&emit::Input {
        container,
        spec: &spec,
        g: &g,
        model: &model,
        fields: &fields,
        parameters: &parameters,
        scalar: checked.scalar,
        include,
    }))
}
