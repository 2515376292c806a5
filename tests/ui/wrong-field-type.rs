#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/quad.toml")]
struct Model {
    k_cool: i32,
}

fn main() {}
