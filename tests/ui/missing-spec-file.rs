#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/no-such-spec.toml")]
struct Model;

fn main() {}
