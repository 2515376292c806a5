#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml")]
struct Model<T> {
    t: T,
}

fn main() {}
