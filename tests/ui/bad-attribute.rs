#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml", scalar = f16, colour = "red")]
struct Model;

fn main() {}
