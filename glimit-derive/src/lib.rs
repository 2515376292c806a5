//! `#[derive(IsolatorModel)]`: compile-time unrolling of the g-LIMIT equations of motion.
//!
//! Use it through the `glimit` facade (`#[derive(glimit::IsolatorModel)]`), which provides
//! the paths the generated code needs. The logic is plain `proc_macro2` code in the modules
//! below, in pipeline order: `attr` (the attribute and the struct), the shared spec reader
//! of `glimit-runtime`, `build` (the TM's algebra over the expression `graph` via
//! `sym`), `emit` (schedule and print) and `expand` (the whole, and errors).

#![warn(missing_docs)]

pub(crate) mod attr;
pub(crate) mod build;
pub(crate) mod emit;
pub(crate) mod expand;
pub(crate) mod graph;
pub(crate) mod sym;

#[cfg(test)]
mod tests;

/// Implements `glimit::IsolatorModel` for a struct from the spec named in
/// `#[isolator(spec = "path", scalar = f64 | f32)]` (the path relative to the crate's
/// `CARGO_MANIFEST_DIR`). See the `glimit` crate documentation.
#[proc_macro_derive(IsolatorModel, attributes(isolator))]
pub fn derive_isolator_model(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    expand::derive(input.into()).into()
}
