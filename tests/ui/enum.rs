#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml")]
enum Model {
    A,
}

fn main() {}
