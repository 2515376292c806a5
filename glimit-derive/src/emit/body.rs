//! Method bodies: each output starts as one literal of its constant entries (or as zeros)
//! and the entries that depend on runtime parameters are written with
//! `set(&mut m, row, col, value)`, in the order of the [`Schedule`], each output's
//! statements after a doc comment naming its TM block. A method that writes into a place
//! its caller owns writes only those entries (an in-place update) or, column by column,
//! every entry ([`Entries`]).

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::attr::ScalarType;
use crate::fuse::{self, Program};
use crate::graph::Graph;
use crate::schedule::{Schedule, Step};
use crate::sym::Mat;

use super::expr::{Printer, literal};

/// One output of a method.
pub struct Output<'m> {
    /// The comment before its statements (`A_p (eq. 76)`).
    pub label: String,
    /// The local it is built in (`m`, `stiffness_left`), or the place it is written to
    /// (`ss.a`) by an in-place update.
    pub place: TokenStream,
    /// Its entries.
    pub mat: &'m Mat,
    /// The `const` holding its constant entries (`M` for `m`).
    pub konst: syn::Ident,
    /// A scalar (1x1) output is a plain `let`, not a matrix.
    pub scalar: bool,
}

impl<'m> Output<'m> {
    /// An output built in the local `name`.
    pub fn local(label: String, name: &str, mat: &'m Mat) -> Output<'m> {
        let ident = format_ident!("{}", name);
        Output {
            label,
            place: quote!(#ident),
            mat,
            konst: format_ident!("{}", name.to_uppercase()),
            scalar: false,
        }
    }

    /// A scalar output, a `let` named `name`.
    pub fn scalar(label: String, name: &str, id: &'m Mat) -> Output<'m> {
        Output {
            scalar: true,
            ..Output::local(label, name, id)
        }
    }

    /// The output `name` written into `place` (`ss.a`) by an in-place update.
    pub fn place(label: String, place: TokenStream, name: &str, mat: &'m Mat) -> Output<'m> {
        Output {
            place,
            ..Output::local(label, name, mat)
        }
    }
}

/// Which entries [`Emitter::statements`] writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Entries {
    /// Those that depend on runtime parameters: an in-place update of a plant whose
    /// constant entries are already there.
    Computed,
    /// Every entry, whatever the place held. The constant entries of a column are written
    /// just before its first computed entry (the columns without any, first), its zeros
    /// before its other constants. So the zeros stored one after another, with no other
    /// store between them, are one column's (or those of whole columns of zeros): LLVM
    /// merges a run of four or more into a `memset`, which compiles to stores up to 32 bytes
    /// and to a call beyond (see BENCHMARKS.md), and a run that went on into the next column
    /// would be that call.
    Every,
}

/// Writes bodies over the algebra graph `g`.
pub struct Emitter<'a> {
    /// The model's graph.
    pub g: &'a Graph,
    /// The field of each parameter.
    pub fields: &'a [syn::Ident],
    /// The scalar type.
    pub scalar: ScalarType,
}

fn index(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

fn doc(text: &str) -> TokenStream {
    let text = format!(" {text}");
    quote!(#[doc = #text])
}

impl Emitter<'_> {
    /// `SMatrix<T, R, C>`.
    pub fn ty(&self, rows: usize, cols: usize) -> TokenStream {
        let t = format_ident!("{}", self.scalar.name());
        let (r, c) = (index(rows), index(cols));
        quote!(::glimit::__private::nalgebra::SMatrix<#t, #r, #c>)
    }

    /// The zero matrix of `m`'s shape.
    pub fn zeros(&self, m: &Mat) -> TokenStream {
        let zero = literal(self.scalar, 0.0);
        let (r, c) = (index(m.rows), index(m.cols));
        quote!(from_columns([[#zero; #r]; #c]))
    }

    /// Whether every constant entry of `m` is zero (so it starts as [`Self::zeros`]).
    fn no_constants(&self, m: &Mat) -> bool {
        m.e.iter()
            .all(|id| self.g.value(*id).is_none_or(|x| x == 0.0))
    }

    /// `m`'s constant entries as one row-major literal (zeros where an entry is computed).
    pub fn literal(&self, m: &Mat) -> TokenStream {
        if self.no_constants(m) {
            return self.zeros(m);
        }
        let constant = |i, j| self.g.value(m.at(i, j)).unwrap_or(0.0);
        let rows = (0..m.rows).map(|i| {
            let row = (0..m.cols).map(|j| literal(self.scalar, constant(i, j)));
            quote!([#(#row),*])
        });
        quote!(from_rows([#(#rows),*]))
    }

    /// `set(&mut place, i, j, c);` for every non-zero constant entry, in storage order, each
    /// output's after a comment.
    pub fn constants(&self, outputs: &[Output<'_>]) -> TokenStream {
        let mut out = TokenStream::new();
        for o in outputs {
            let columns = (0..o.mat.cols).map(|j| self.constant_column(o, j, false));
            let columns: TokenStream = columns.collect();
            if !columns.is_empty() {
                out.extend(doc(&format!("{}: the constant entries", o.label)));
                out.extend(columns);
            }
        }
        out
    }

    /// `set(&mut place, i, j, c);` for the constant entries of column `j` of `o`, in row
    /// order: the non-zero ones, after the zeros when `zeros` asks for those too.
    fn constant_column(&self, o: &Output<'_>, j: usize, zeros: bool) -> TokenStream {
        let constant = |i| self.g.value(o.mat.at(i, j)).map(|x| (i, x));
        let zero = (0..o.mat.rows)
            .filter_map(constant)
            .filter(|(_, x)| *x == 0.0);
        let other = (0..o.mat.rows)
            .filter_map(constant)
            .filter(|(_, x)| *x != 0.0);
        let entries = zero.filter(|_| zeros).chain(other);
        let place = &o.place;
        entries
            .map(|(i, x)| {
                let (x, i, j) = (literal(self.scalar, x), index(i), index(j));
                quote!(set(&mut #place, #i, #j, #x);)
            })
            .collect()
    }

    /// The lowered program of `outputs` (FMA contraction on).
    pub fn program(&self, outputs: &[Output<'_>]) -> Program {
        let mats: Vec<&Mat> = outputs.iter().map(|o| o.mat).collect();
        fuse::lower(self.g, &mats, true)
    }

    /// The statements computing the entries of `outputs` that depend on runtime parameters,
    /// written into their places, and, with [`Entries::Every`], the constant entries too.
    pub fn statements(
        &self,
        outputs: &[Output<'_>],
        program: &Program,
        schedule: &Schedule,
        entries: Entries,
    ) -> TokenStream {
        let printer = Printer {
            g: &program.g,
            fields: self.fields,
            scalar: self.scalar,
            temps: &schedule.temps,
        };
        let mut out = TokenStream::new();
        // With `Entries::Every`, `pending[k][j]` says that the constant entries of column j
        // of output k are still to be written, just before the column's first computed entry.
        let mut pending: Vec<Vec<bool>> = outputs.iter().map(|o| vec![false; o.mat.cols]).collect();
        if entries == Entries::Every {
            for step in &schedule.steps {
                if let Step::Store { output, col, .. } = *step {
                    pending[output][col] = true;
                }
            }
            // The columns without computed entries, first.
            for (o, pending) in outputs.iter().zip(&pending) {
                let constant: TokenStream = (0..o.mat.cols)
                    .filter(|j| !pending[*j])
                    .map(|j| self.constant_column(o, j, true))
                    .collect();
                if !constant.is_empty() {
                    out.extend(doc(&format!("{}: the columns of constants", o.label)));
                    out.extend(constant);
                }
            }
        }
        for step in &schedule.steps {
            match *step {
                // One output: the method's doc names it.
                Step::Begin(k) if outputs.len() > 1 => out.extend(doc(&outputs[k].label)),
                Step::Begin(_) => {}
                Step::Let { temp, id } => {
                    let (t, e) = (format_ident!("t{}", temp), printer.definition(id));
                    out.extend(quote!(let #t = #e;));
                }
                Step::Store {
                    output,
                    row,
                    col,
                    id,
                } => {
                    if std::mem::replace(&mut pending[output][col], false) {
                        out.extend(self.constant_column(&outputs[output], col, true));
                    }
                    let (o, e) = (&outputs[output], printer.expr(id));
                    let place = &o.place;
                    if o.scalar {
                        out.extend(quote!(let #place = #e;));
                    } else {
                        let (i, j) = (index(row), index(col));
                        out.extend(quote!(set(&mut #place, #i, #j, #e);));
                    }
                }
            }
        }
        out
    }

    /// The body of a method computing `outputs`, each in its local: the statements, and the
    /// expression of each output's value (its local, or the `const` of an all-constant one).
    pub fn body(&self, outputs: &[Output<'_>]) -> (TokenStream, Vec<TokenStream>) {
        let program = self.program(outputs);
        let mut out = TokenStream::new();
        let mut values = Vec::new();
        for (o, m) in outputs.iter().zip(&program.outputs) {
            let computed = m.e.iter().any(|id| program.g.value(*id).is_none());
            let place = &o.place;
            // One output: the method's doc names it.
            let label = if outputs.len() > 1 {
                doc(&o.label)
            } else {
                TokenStream::new()
            };
            if o.scalar {
                if !computed {
                    let x = literal(self.scalar, self.g.value(o.mat.e[0]).unwrap_or(0.0));
                    out.extend(quote!(#label let #place = #x;));
                }
                values.push(place.clone());
                continue;
            }
            let ty = self.ty(o.mat.rows, o.mat.cols);
            let init = self.literal(o.mat);
            let name = &o.konst;
            if !computed {
                out.extend(quote!(#label const #name: #ty = #init;));
                values.push(quote!(#name));
            } else if self.no_constants(o.mat) {
                out.extend(quote!(let mut #place: #ty = #init;));
                values.push(place.clone());
            } else {
                let what = doc(&format!("{}: the constant entries", o.label));
                out.extend(quote!(
                    #what
                    const #name: #ty = #init;
                    let mut #place = #name;
                ));
                values.push(place.clone());
            }
        }
        out.extend(self.statements(
            outputs,
            &program,
            &Schedule::new(&program),
            Entries::Computed,
        ));
        (out, values)
    }
}
