//! Fuzzing the spec reader with proptest: arbitrary text and mutations of real specs.
//! No input may panic the reader, the resolver or the evaluator, and whatever is accepted
//! evaluates to finite matrices.
//!
//! The run is bounded (256 cases per property by default, so CI stays fast); set
//! `PROPTEST_CASES=100000` for a long run.

use glimit::spec::Spec;
use glimit::{Matrices, Reference};
use proptest::prelude::*;

const SPECS: [&str; 4] = [
    include_str!("../../specs/glimit.toml"),
    include_str!("../../specs/glimit-symbolic.toml"),
    include_str!("../../specs/stable.toml"),
    include_str!("../../specs/quad.toml"),
];

/// Tokens that make mutations reach deep into the reader rather than fail at the lexer.
const TOKENS: [&str; 24] = [
    "[",
    "]",
    "{",
    "}",
    ",",
    "=",
    "\"",
    "\n",
    "[[module]]\n",
    "[[umbilical]]\n",
    "[[payload]]\n",
    "[uncertainty]\n",
    "nan",
    "inf",
    "-0.0",
    "1e308",
    "0",
    "\"mass\"",
    "\"k u\"",
    "azimuth = 1\n",
    "umbilical = 0\n",
    "xy = -5.0",
    "'''",
    "\u{ff}",
];

/// Reads, resolves and evaluates; returns normally whatever the input.
fn exercise(bytes: &[u8]) {
    let Ok(spec) = Spec::parse_bytes("fuzz.toml", bytes) else {
        return;
    };
    let Ok(config) = spec.resolve_with(&[]) else {
        return;
    };
    let reference = Reference::new(config).expect("a resolved spec is a valid configuration");
    let m = Matrices::from_reference(&reference);
    for (key, matrix) in m.named() {
        // The reader's magnitude bound refuses a spec whose model could overflow.
        assert!(matrix.iter().all(|x| x.is_finite()), "{key} is not finite");
    }
}

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, usize),
    Replace(usize, usize, usize),
    Truncate(usize),
    DuplicateLine(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1..40usize).prop_map(|(a, n)| Mutation::Delete(a, n)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(a, t)| Mutation::Insert(a, t)),
        (any::<usize>(), 1..8usize, 0..TOKENS.len())
            .prop_map(|(a, n, t)| Mutation::Replace(a, n, t)),
        any::<usize>().prop_map(Mutation::Truncate),
        any::<usize>().prop_map(Mutation::DuplicateLine),
    ]
}

fn apply(text: &str, mutations: &[Mutation]) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    for m in mutations {
        let len = bytes.len().max(1);
        match *m {
            Mutation::Delete(a, n) => {
                let a = a % len;
                let b = (a + n).min(bytes.len());
                bytes.drain(a.min(b)..b);
            }
            Mutation::Insert(a, t) => {
                let a = a % (bytes.len() + 1);
                bytes.splice(a..a, TOKENS[t].bytes());
            }
            Mutation::Replace(a, n, t) => {
                let a = a % len;
                let b = (a + n).min(bytes.len());
                bytes.splice(a.min(b)..b, TOKENS[t].bytes());
            }
            Mutation::Truncate(a) => bytes.truncate(a % len),
            Mutation::DuplicateLine(a) => {
                let text = String::from_utf8_lossy(&bytes).into_owned();
                let lines: Vec<&str> = text.lines().collect();
                if !lines.is_empty() {
                    let i = a % lines.len();
                    let mut out: Vec<&str> = lines.clone();
                    out.insert(i, lines[i]);
                    bytes = out.join("\n").into_bytes();
                }
            }
        }
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_do_not_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        exercise(&bytes);
    }

    #[test]
    fn arbitrary_text_does_not_panic(text in "\\PC{0,400}") {
        exercise(text.as_bytes());
    }

    #[test]
    fn mutated_specs_do_not_panic(
        which in 0..SPECS.len(),
        mutations in prop::collection::vec(mutation(), 1..6),
    ) {
        exercise(&apply(SPECS[which], &mutations));
    }
}

/// The mutations do reach the checks beyond the TOML syntax: some mutants are rejected for
/// physics or schema reasons, and some are accepted.
#[test]
fn mutations_reach_past_the_syntax_check() {
    let (mut accepted, mut schema, mut syntax) = (0, 0, 0);
    for i in 0..400usize {
        let m = [Mutation::Replace(
            i.wrapping_mul(7919),
            1 + i % 5,
            i % TOKENS.len(),
        )];
        let bytes = apply(SPECS[i % SPECS.len()], &m);
        match Spec::parse_bytes("fuzz.toml", &bytes).and_then(|s| s.resolve_with(&[])) {
            Ok(_) => accepted += 1,
            Err(e) if e.to_string().contains("TOML syntax") => syntax += 1,
            Err(_) => schema += 1,
        }
    }
    assert!(
        accepted > 10 && schema > 10 && syntax > 10,
        "{accepted} {schema} {syntax}"
    );
}
