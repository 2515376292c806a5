// The stub impl after an error: using the model through the trait adds no second error.
use glimit::IsolatorModel;

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "tests/bad-specs/unknown-key.toml")]
struct Model;

fn main() {
    let _ = Model.state_space();
    let _ = glimit::export::json(&Model);
}
