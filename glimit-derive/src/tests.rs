//! Snapshots of the generated code of every spec in `specs/`, formatted with prettyplease,
//! and the operation counts of the reference spec (W1).

use std::path::Path;

use crate::attr::{self, ScalarType};
use crate::ctxt::Ctxt;
use crate::expand::expand_spec;
use crate::fuse;
use crate::graph::{Graph, OpCount};
use crate::sym::Mat;
use crate::tm::{self, Model};

const W1: &str = "specs/glimit-symbolic.toml";

fn read(file: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(file)).unwrap()
}

/// The struct a user would write for a spec: a field of type f64 for every runtime parameter.
fn container_for(file: &str, text: &str) -> attr::Container {
    container_of(file, text, ScalarType::F64)
}

/// The struct a user would write for a spec in `scalar`: a field of that type for every
/// runtime parameter.
fn container_of(file: &str, text: &str, scalar: ScalarType) -> attr::Container {
    let spec = glimit_runtime::spec::Spec::parse("spec.toml", text).expect("valid spec");
    let fields: Vec<syn::Ident> = spec
        .parameter_names()
        .iter()
        .map(|n| syn::Ident::new(n, proc_macro2::Span::call_site()))
        .collect();
    let t = quote::format_ident!("{}", scalar.name());
    let input: syn::DeriveInput = if fields.is_empty() {
        syn::parse_quote!(
            #[isolator(spec = #file, scalar = #t)]
            pub struct Model;
        )
    } else {
        syn::parse_quote!(#[isolator(spec = #file)] pub struct Model { #(pub #fields: #t,)* })
    };
    let cx = Ctxt::new();
    let container = attr::parse(&cx, &input);
    cx.check().unwrap_or_else(|e| panic!("{e}"));
    container.unwrap()
}

fn generate(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let name = format!("specs/{}", path.file_name().unwrap().to_string_lossy());
    let container = container_for(&name, &text);
    let code = expand_spec(&container, &name, text.as_bytes(), None)
        .unwrap_or_else(|f| panic!("{}", f.error));
    let file: syn::File = syn::parse2(code).expect("generated code parses as a file");
    prettyplease::unparse(&file)
}

#[test]
fn generated_code_of_every_spec() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../specs");
    insta::glob!(dir, "*.toml", |path| {
        insta::assert_snapshot!(generate(path));
    });
}

#[test]
fn generation_is_deterministic() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(W1);
    assert_eq!(generate(&path), generate(&path));
}

#[test]
fn every_method_is_in_the_contract() {
    for key in [
        "mass_matrix",
        "damping_matrix",
        "stiffness_matrix",
        "minv_k",
        "minv_c",
        "position_sensor",
        "accel_sensor",
        "accel_base",
        "a",
        "b1",
        "b2",
        "c",
        "d1",
        "d2",
        "c_sensor",
        "d1_sensor",
        "d2_sensor",
    ] {
        assert!(glimit_runtime::contract::matrix(key).is_some(), "{key}");
    }
    for f in glimit_runtime::contract::FACTORS {
        assert!(crate::emit::docs::label(&format!("{}_left", f.key)).contains(f.symbol));
    }
}

/// W1's model on an optimizing graph and on a plain one (no folding, no sharing: the same
/// algebra as the reference evaluator runs it).
fn w1() -> [(Graph, Model); 2] {
    let spec = glimit_runtime::spec::Spec::parse(W1, &read(W1)).unwrap();
    [Graph::new(), Graph::plain()].map(|mut g| {
        let m = tm::build(&mut g, &spec);
        (g, m)
    })
}

/// The operations the lowered program of `outputs` runs, and how many are fused.
fn count(g: &Graph, outputs: &[&Mat]) -> (OpCount, usize) {
    fuse::lower(g, outputs, true).cost()
}

#[test]
fn state_space_operation_counts() {
    let [(g, model), (plain, plain_model)] = w1();
    let fields: Vec<syn::Ident> = g
        .params()
        .iter()
        .map(|n| syn::Ident::new(n, proc_macro2::Span::call_site()))
        .collect();
    // What update_state_space() (and the tail of state_space()) computes.
    let (ops, fused) = crate::emit::plant_program(&g, &fields, ScalarType::F64, &model).cost();
    let plant = |m: &Model| crate::emit::plant_outputs(m).map(|(_, x)| x.clone());
    let (plain, _) = count(&plain, &plant(&plain_model).iter().collect::<Vec<_>>());
    println!(
        "generated state_space(): {ops:?}, {fused} of the mul+add pairs fused\n\
         plain evaluation of the same algebra: {plain:?}"
    );
    insta::assert_debug_snapshot!((ops, fused, plain));
    assert!(fused > 0 && fused <= ops.adds.min(ops.muls), "{fused}");
    // Folding and sharing must pay, and W1 stays within issue 4's budget of 700 operations.
    assert!(
        ops.muls * 2 < plain.muls && ops.adds * 2 < plain.adds,
        "{ops:?} vs {plain:?}"
    );
    assert!(ops.adds + ops.muls + ops.divs <= 700, "{ops:?}");
}

/// Operation counts by output for W1, the table of BENCHMARKS.md: every row is the
/// snapshot's, and the rows agree with each other.
#[test]
fn operation_counts_by_output() {
    let [(g, m), _] = w1();
    let p = &m.plant;
    let f = &m.uncertainty;
    let factors: Vec<&Mat> = [
        f.stiffness.as_ref(),
        f.damping.as_ref(),
        Some(&f.cg),
        Some(&f.cg_input),
    ]
    .into_iter()
    .flatten()
    .flat_map(|(l, r)| [l, r])
    .collect();
    let rows: Vec<(&str, Vec<&Mat>)> = vec![
        (
            "state_space (A, B1, B2, C, D1, D2)",
            vec![&p.a, &p.b1, &p.b2, &p.c, &p.d1, &p.d2],
        ),
        ("  A_p", vec![&p.a]),
        ("  B_1p", vec![&p.b1]),
        ("  B_2p", vec![&p.b2]),
        (
            "sensor_output (c, d1, d2 _sensor)",
            vec![&p.c_sensor, &p.d1_sensor, &p.d2_sensor],
        ),
        ("position_sensor", vec![&m.sensors.position_sensor]),
        ("accel_sensor", vec![&m.sensors.accel_sensor]),
        ("uncertainty (all factors)", factors),
    ];
    let mut table = format!(
        "{:<36} {:>5} {:>5} {:>5} {:>5} {:>6} {:>6}\n",
        "output", "adds", "muls", "divs", "negs", "total", "fused"
    );
    let mut counts = Vec::new();
    for (name, outputs) in &rows {
        let (c, fused) = count(&g, outputs);
        let total = c.adds + c.muls + c.divs + c.negs;
        table.push_str(&format!(
            "{name:<36} {:>5} {:>5} {:>5} {:>5} {total:>6} {fused:>6}\n",
            c.adds, c.muls, c.divs, c.negs
        ));
        counts.push(c);
    }
    println!("{table}");
    insta::assert_snapshot!(table);
    // C and D repeat A and B: sharing makes them free.
    let (ab, _) = count(&g, &[&p.a, &p.b1, &p.b2]);
    assert_eq!(ab, counts[0]);
    // A, B1 and B2 share M_X^-1's blocks: together they cost less than apart.
    let apart = counts[1].adds + counts[2].adds + counts[3].adds;
    assert!(counts[0].adds < apart, "{} vs {apart}", counts[0].adds);
    // W1's geometry is numeric: the sensor rows are constants.
    assert_eq!(counts[5], OpCount::default());
    assert_eq!(counts[6], OpCount::default());
}

/// A number that is finite in f64 but not in f32 (a stiffness of 1e39 N/m, a legal spec) is a
/// compile error for an f32 model, not a panic of the macro, and an f64 model still expands.
#[test]
fn numbers_beyond_f32_are_an_error_of_f32_models() {
    let stiff = read(W1).replace(
        "stiffness = [12.0, 9.0, 15.0]",
        "stiffness = [1e39, 9.0, 15.0]",
    );
    assert_ne!(stiff, read(W1));
    let expand = |scalar| {
        let container = container_of(W1, &stiff, scalar);
        expand_spec(&container, W1, stiff.as_bytes(), None).map_err(|f| f.error.to_string())
    };
    let error = expand(ScalarType::F32).unwrap_err();
    assert!(
        error.contains("the folded model holds the number 1e39, beyond the range of f32"),
        "{error}"
    );
    assert!(expand(ScalarType::F64).is_ok());
    // Within f32's range, an f32 model of the same spec expands.
    let within = read(W1).replace(
        "stiffness = [12.0, 9.0, 15.0]",
        "stiffness = [1e37, 9.0, 15.0]",
    );
    let container = container_of(W1, &within, ScalarType::F32);
    assert!(expand_spec(&container, W1, within.as_bytes(), None).is_ok());
}

/// The `set(&mut ss.X, i, j, value)` statements of the generated method `name`, in order:
/// (X, i, j, whether the value is the literal 0.0).
fn sets_of(file: &syn::File, name: &str) -> Vec<(String, usize, usize, bool)> {
    let method = file
        .items
        .iter()
        .flat_map(|item| match item {
            syn::Item::Const(c) => match &*c.expr {
                syn::Expr::Block(b) => b.block.stmts.clone(),
                _ => Vec::new(),
            },
            _ => Vec::new(),
        })
        .filter_map(|stmt| match stmt {
            syn::Stmt::Item(syn::Item::Impl(i)) if i.trait_.is_none() => Some(i.items),
            _ => None,
        })
        .flatten()
        .find_map(|item| match item {
            syn::ImplItem::Fn(f) if f.sig.ident == name => Some(f),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no method {name}"));
    let int = |e: &syn::Expr| match e {
        syn::Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Int(i),
            ..
        }) => i.base10_parse::<usize>().unwrap(),
        _ => panic!("not an index: {}", quote::quote!(#e)),
    };
    method
        .block
        .stmts
        .iter()
        .filter_map(|stmt| match stmt {
            syn::Stmt::Expr(syn::Expr::Call(call), _) => Some(call),
            _ => None,
        })
        .filter(|call| matches!(&*call.func, syn::Expr::Path(p) if p.path.is_ident("set")))
        .map(|call| {
            let args: Vec<&syn::Expr> = call.args.iter().collect();
            let place = args[0];
            let place = quote::quote!(#place).to_string();
            let key = place.rsplit('.').next().unwrap().trim().to_string();
            let zero = matches!(args[3], syn::Expr::Lit(syn::ExprLit { lit: syn::Lit::Float(f), .. })
                if f.base10_parse::<f64>().unwrap() == 0.0);
            (key, int(args[1]), int(args[2]), zero)
        })
        .collect()
}

/// `state_space_to()` writes every entry of the plant exactly once, and a run of zeros
/// stored one after another never leaves its column (so it stays stores; see
/// `Entries::Every`), on each spec with runtime parameters, in f64 and f32. (An all-numeric
/// spec's `state_space_to()` assigns the `const` plant.)
#[test]
fn state_space_to_writes_every_entry_once_and_zeros_column_by_column() {
    for file in ["specs/glimit-symbolic.toml", "specs/quad.toml"] {
        for scalar in [ScalarType::F64, ScalarType::F32] {
            let text = read(file);
            let container = container_of(file, &text, scalar);
            let spec = glimit_runtime::spec::Spec::parse(file, &text).unwrap();
            let code = expand_spec(&container, file, text.as_bytes(), None)
                .unwrap_or_else(|f| panic!("{}", f.error));
            let parsed: syn::File = syn::parse2(code).unwrap();
            let sets = sets_of(&parsed, "state_space_to");
            let mut g = Graph::new();
            let model = tm::build(&mut g, &spec);
            let shapes = crate::emit::plant_outputs(&model).map(|(k, m)| (k, m.rows, m.cols));
            let entries: usize = shapes.iter().map(|(_, r, c)| r * c).sum();
            let mut seen = std::collections::BTreeSet::new();
            for (k, i, j, _) in &sets {
                let (_, r, c) = shapes
                    .iter()
                    .find(|(key, ..)| key == k)
                    .unwrap_or_else(|| panic!("{file}: unknown place {k}"));
                assert!(i < r && j < c, "{file}: {k}[{i}, {j}] is outside {r}x{c}");
                assert!(
                    seen.insert((k.clone(), *i, *j)),
                    "{file}: {k}[{i}, {j}] twice"
                );
            }
            assert_eq!(
                seen.len(),
                entries,
                "{file} {scalar:?}: not every entry is written"
            );
            for run in sets.split(|(.., zero)| !zero).filter(|run| !run.is_empty()) {
                let (k, _, j, _) = &run[0];
                assert!(
                    run.iter().all(|(k2, _, j2, _)| k2 == k && j2 == j),
                    "{file}: a run of zeros crosses from {k} column {j}: {run:?}"
                );
            }
            // And the in-place update writes none of the constant entries.
            let update = sets_of(&parsed, "update_state_space");
            let (computed, constant): (Vec<_>, Vec<_>) = model
                .plant
                .a
                .e
                .iter()
                .enumerate()
                .partition(|(_, id)| g.value(**id).is_none());
            let in_a: Vec<_> = update.iter().filter(|(k, ..)| k == "a").collect();
            assert_eq!(
                in_a.len(),
                computed.len(),
                "{file}: update writes A's computed entries"
            );
            assert!(!constant.is_empty(), "{file}: A has constant entries");
        }
    }
}
