//! Evaluates one evaluator N times, for counting instructions under callgrind
//! (`bench/callgrind.sh`): `instructions EVALUATOR N`, EVALUATOR one of `generated`,
//! `generated-to`, `generated-update`, `reference`, `dynamic`, `w2-generated`, `w2-copy`, `w2-reference`,
//! `w2-dynamic`, `params`.

#[path = "../benches/workloads/mod.rs"]
mod workloads;

use std::hint::black_box;

use glimit::IsolatorModel;
use workloads::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (which, n) = match (args.get(1), args.get(2).and_then(|n| n.parse::<u64>().ok())) {
        (Some(w), Some(n)) => (w.as_str(), n),
        _ => {
            eprintln!("usage: instructions EVALUATOR N");
            std::process::exit(2);
        }
    };
    let mut reference = ReferenceW1::new();
    let reference2 = reference_w2();
    let tm = dynamic::Tm::new();
    let mut ss = w1_params(0).state_space();
    for i in 0..n {
        match which {
            "params" => {
                black_box(w1_params(i));
            }
            "generated" => {
                let ss = black_box(w1_params(i)).state_space();
                black_box(&ss);
            }
            "generated-to" => {
                black_box(w1_params(i)).state_space_to(&mut ss);
                black_box(&ss);
            }
            "generated-update" => {
                black_box(w1_params(i)).update_state_space(&mut ss);
                black_box(&ss);
            }
            "reference" => {
                let ss = reference.state_space(&black_box(w1_params(i)));
                black_box(&ss);
            }
            "dynamic" => {
                black_box(tm.state_space(Some(&black_box(w1_params(i)))));
            }
            "w2-generated" => {
                let ss = black_box(&W2).state_space();
                black_box(&ss);
            }
            "w2-copy" => {
                let ss = *black_box(&W2_PLANT);
                black_box(&ss);
            }
            "w2-reference" => {
                let ss = black_box(&reference2).state_space();
                black_box(&ss);
            }
            "w2-dynamic" => {
                black_box(black_box(&tm).state_space(None));
            }
            other => {
                eprintln!("unknown evaluator `{other}`");
                std::process::exit(2);
            }
        }
    }
}
