#[derive(glimit::IsolatorModel)]
#[isolator(spec = "tests/bad-specs/truncated.toml")]
struct Model;

fn main() {}
