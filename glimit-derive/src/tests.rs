//! Snapshots of the generated code of every spec in `specs/`, formatted with prettyplease.

use std::path::Path;

use crate::attr;
use crate::expand::expand_spec;

/// The struct a user would write for a spec: a field of type f64 for every runtime parameter.
fn container_for(file: &str, text: &str) -> attr::Container {
    let spec = glimit_runtime::spec::Spec::parse("spec.toml", text).expect("valid spec");
    let fields: Vec<syn::Ident> = spec
        .parameter_names()
        .iter()
        .map(|n| syn::Ident::new(n, proc_macro2::Span::call_site()))
        .collect();
    let input: syn::DeriveInput = if fields.is_empty() {
        syn::parse_quote!(
            #[isolator(spec = #file)]
            pub struct Model;
        )
    } else {
        syn::parse_quote!(#[isolator(spec = #file)] pub struct Model { #(pub #fields: f64,)* })
    };
    attr::parse(&input).unwrap_or_else(|e| panic!("{e}"))
}

fn generate(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let name = format!("specs/{}", path.file_name().unwrap().to_string_lossy());
    let container = container_for(&name, &text);
    let generated = expand_spec(&container, &name, text.as_bytes(), None)
        .unwrap_or_else(|f| panic!("{}", f.error));
    let file: syn::File = syn::parse2(generated.code).expect("generated code parses as a file");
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
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs/glimit-symbolic.toml");
    assert_eq!(generate(&path), generate(&path));
}

#[test]
fn state_space_operation_counts() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs/glimit-symbolic.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let container = container_for("specs/glimit-symbolic.toml", &text);
    let generated = expand_spec(
        &container,
        "specs/glimit-symbolic.toml",
        text.as_bytes(),
        None,
    )
    .unwrap_or_else(|f| panic!("{}", f.error));
    let (ops, plain) = generated.state_space_ops;
    // Products added once, printed as `fma(x, y, z)`: one instruction each where the target
    // has FMA (each is still one mul and one add above).
    let code = generated.code.to_string();
    let update = &code[code.find("fn update_state_space").unwrap()..];
    let update = &update[..update[1..].find(" fn ").map_or(update.len(), |i| i + 1)];
    let fused = update.matches("fma (").count();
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

/// Measures (does not assert) the expansion time of the 14-symbol spec, as a user's build
/// runs it: `cargo test -p glimit-derive expansion_time -- --nocapture`.
#[test]
fn expansion_time() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs/glimit-symbolic.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let container = container_for("specs/glimit-symbolic.toml", &text);
    let mut times: Vec<std::time::Duration> = (0..11)
        .map(|_| {
            let start = std::time::Instant::now();
            let g = expand_spec(
                &container,
                "specs/glimit-symbolic.toml",
                text.as_bytes(),
                None,
            );
            let elapsed = start.elapsed();
            assert!(g.is_ok());
            elapsed
        })
        .collect();
    times.sort();
    println!(
        "expansion of specs/glimit-symbolic.toml: median {:?} (min {:?}, max {:?})",
        times[5], times[0], times[10]
    );
}

/// Operation counts by output for the 14-symbol spec (W1): printed by
/// `cargo test -p glimit-derive operation_counts -- --nocapture`.
#[test]
fn operation_counts_by_output() {
    use crate::graph::Graph;
    use glimit_runtime::spec::{ScalarValue, Spec};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs/glimit-symbolic.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let spec = Spec::parse("specs/glimit-symbolic.toml", &text).unwrap();
    let names: Vec<String> = spec
        .parameter_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut g = Graph::new();
    let scalar = |g: &mut Graph, s: &glimit_runtime::spec::Scalar| match &s.value {
        ScalarValue::Number(x) => g.constant(*x),
        ScalarValue::Param(n) => g.param(names.iter().position(|m| m == n).unwrap() as u32),
    };
    let m = crate::build::build(&mut g, &spec, &scalar);
    let count = |ids: Vec<crate::graph::Id>| g.count(&g.reachable(ids));
    let state_space: Vec<crate::graph::Id> = [&m.a, &m.b1, &m.b2, &m.c, &m.d1, &m.d2]
        .iter()
        .flat_map(|x| x.e.clone())
        .collect();
    let rows = [
        ("state_space (A, B1, B2, C, D1, D2)", state_space.clone()),
        ("  A_p", m.a.e.clone()),
        ("  B_1p", m.b1.e.clone()),
        ("  B_2p", m.b2.e.clone()),
        (
            "sensor_output (c, d1, d2 _sensor)",
            [
                m.c_sensor.e.clone(),
                m.d1_sensor.e.clone(),
                m.d2_sensor.e.clone(),
            ]
            .concat(),
        ),
        ("position_sensor", m.position_sensor.e.clone()),
        ("accel_sensor", m.accel_sensor.e.clone()),
        ("uncertainty (all factors)", {
            let mut v = Vec::new();
            for (l, r) in [
                m.stiffness.clone(),
                m.damping.clone(),
                Some(m.cg.clone()),
                Some(m.cg_input.clone()),
            ]
            .into_iter()
            .flatten()
            {
                v.extend(l.e);
                v.extend(r.e);
            }
            v
        }),
    ];
    println!(
        "{:<36} {:>5} {:>5} {:>5} {:>5} {:>6}",
        "output", "adds", "muls", "divs", "negs", "total"
    );
    for (name, ids) in rows {
        let c = count(ids);
        let total = c.adds + c.muls + c.divs + c.negs;
        println!(
            "{name:<36} {:>5} {:>5} {:>5} {:>5} {:>6}",
            c.adds, c.muls, c.divs, c.negs, total
        );
    }
    // C and D repeat A and B: sharing makes them free.
    let ab = count([m.a.e.clone(), m.b1.e.clone(), m.b2.e.clone()].concat());
    let all = count(state_space);
    assert_eq!(ab, all);
}
