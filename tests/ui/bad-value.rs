#[derive(glimit::IsolatorModel)]
#[isolator(spec = "tests/bad-specs/inertia-not-positive-definite.toml")]
struct Model;

fn main() {}
