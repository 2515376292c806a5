#[derive(glimit::IsolatorModel)]
struct Model;

fn main() {}
