//! Stage 1: the `#[isolator(...)]` attribute and the struct it sits on.

use proc_macro2::Span;
use syn::spanned::Spanned;
use syn::{Data, DeriveInput, Fields, LitStr, Type};

use crate::emit::ScalarType;

/// The attribute's keys.
pub const ISOLATOR: &str = "isolator";
/// `spec = "path"`, relative to `CARGO_MANIFEST_DIR`.
pub const SPEC: &str = "spec";
/// `scalar = f64 | f32`.
pub const SCALAR: &str = "scalar";

/// A named field of the struct.
pub struct Field {
    /// Its name.
    pub name: String,
    /// Its type.
    pub ty: Type,
}

/// The parsed derive input.
pub struct Container {
    /// The struct's name.
    pub ident: syn::Ident,
    /// The `spec = "..."` literal.
    pub spec: LitStr,
    /// `scalar = ...`, if given, with its span.
    pub scalar: Option<(ScalarType, Span)>,
    /// The named fields (empty for unit and tuple structs).
    pub fields: Vec<Field>,
    /// How the struct is built with no fields, if it has none: `Name` or `Name {}`.
    pub fieldless: Option<proc_macro2::TokenStream>,
}

/// Parses the derive input: a non-generic struct with `#[isolator(spec = "...")]`.
/// Every problem is collected into one error.
pub fn parse(input: &DeriveInput) -> Result<Container, syn::Error> {
    let mut errors: Vec<syn::Error> = Vec::new();
    let ident = input.ident.clone();
    let (fields, fieldless) = match &input.data {
        Data::Struct(s) => match &s.fields {
            Fields::Named(named) => {
                let fields: Vec<Field> = named
                    .named
                    .iter()
                    .map(|f| Field {
                        name: f.ident.as_ref().map(|i| i.to_string()).unwrap_or_default(),
                        ty: f.ty.clone(),
                    })
                    .collect();
                let fieldless = fields.is_empty().then(|| quote::quote!(#ident {}));
                (fields, fieldless)
            }
            Fields::Unit => (Vec::new(), Some(quote::quote!(#ident))),
            Fields::Unnamed(u) => (
                Vec::new(),
                u.unnamed.is_empty().then(|| quote::quote!(#ident())),
            ),
        },
        Data::Enum(e) => {
            errors.push(syn::Error::new(
                e.enum_token.span,
                "#[derive(IsolatorModel)] works on structs only, not enums",
            ));
            (Vec::new(), None)
        }
        Data::Union(u) => {
            errors.push(syn::Error::new(
                u.union_token.span,
                "#[derive(IsolatorModel)] works on structs only, not unions",
            ));
            (Vec::new(), None)
        }
    };
    if !input.generics.params.is_empty() {
        errors.push(syn::Error::new(
            input.generics.span(),
            "#[derive(IsolatorModel)] does not support generic structs: the scalar type is \
             chosen with #[isolator(scalar = f32)]",
        ));
    }
    let mut spec: Option<LitStr> = None;
    let mut scalar = None;
    for attr in input.attrs.iter().filter(|a| a.path().is_ident(ISOLATOR)) {
        let result = attr.parse_nested_meta(|meta| {
            if meta.path.is_ident(SPEC) {
                let lit: LitStr = meta.value()?.parse()?;
                if spec.is_some() {
                    return Err(meta.error("duplicate `spec`"));
                }
                spec = Some(lit);
                Ok(())
            } else if meta.path.is_ident(SCALAR) {
                let ty: syn::Ident = meta.value()?.parse()?;
                let s = match ty.to_string().as_str() {
                    "f64" => ScalarType::F64,
                    "f32" => ScalarType::F32,
                    _ => {
                        return Err(syn::Error::new(
                            ty.span(),
                            "the scalar type must be `f64` or `f32`",
                        ));
                    }
                };
                scalar = Some((s, ty.span()));
                Ok(())
            } else {
                Err(meta.error(
                    "unknown isolator attribute: expected `spec = \"...\"` or `scalar = f64 | f32`",
                ))
            }
        });
        if let Err(e) = result {
            errors.push(e);
        }
    }
    if spec.is_none() && errors.is_empty() {
        errors.push(syn::Error::new(
            ident.span(),
            "missing #[isolator(spec = \"path/to/spec.toml\")]: the spec the model is built from",
        ));
    }
    if let Some(first) = errors.into_iter().reduce(|mut a, b| {
        a.combine(b);
        a
    }) {
        return Err(first);
    }
    Ok(Container {
        ident,
        spec: spec.expect("checked above"),
        scalar,
        fields,
        fieldless,
    })
}
