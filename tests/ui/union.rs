#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml")]
union Model {
    a: f64,
}

fn main() {}
