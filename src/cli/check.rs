//! `glimit check SPEC` (validate and describe) and `glimit init [PATH]` (a commented template).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use glimit::Config;
use glimit::spec::Spec;

/// The template `glimit init` writes: the reference configuration, every key commented with
/// its unit, the optional tables commented out.
pub const TEMPLATE: &str = include_str!("template.toml");

/// What `glimit check` prints for a spec that reads, resolves and validates: the composite
/// body, the counts, the runtime parameters and the optional tables present.
pub fn describe(file: &str, spec: &Spec, config: &Config) -> String {
    let mut out = String::new();
    let body = &config.body;
    let _ = writeln!(out, "{file}: ok: {}", spec.name);
    let _ = writeln!(
        out,
        "  {} modules, {} umbilicals, {} payloads; uncertain umbilical: {}",
        config.module_count(),
        config.umbilical_count(),
        spec.payloads.len(),
        config
            .uncertain_umbilical
            .map_or(String::from("none"), |i| (i + 1).to_string())
    );
    let _ = writeln!(
        out,
        "  composite body: M = {} kg, r_c = [{}, {}, {}] m",
        body.mass, body.cm.x, body.cm.y, body.cm.z
    );
    let rows: Vec<String> = body
        .inertia
        .row_iter()
        .map(|r| format!("[{}, {}, {}]", r[0], r[1], r[2]))
        .collect();
    let _ = writeln!(
        out,
        "  inertia about the CM (kg m^2): [{}]",
        rows.join(", ")
    );
    let n = config.module_count();
    let _ = writeln!(
        out,
        "  model: {} states, inputs w (6) + u ({}), outputs y_p ({}) and y_s ({})",
        12,
        2 * n,
        2 * n + 6,
        4 * n
    );
    if spec.parameters.is_empty() {
        let _ = writeln!(
            out,
            "  runtime parameters: none (every matrix is a constant)"
        );
    } else {
        let list: Vec<String> = spec
            .parameters
            .iter()
            .map(|p| format!("{} = {}", p.name, p.value))
            .collect();
        let _ = writeln!(
            out,
            "  runtime parameters ({}): {}",
            list.len(),
            list.join(", ")
        );
    }
    out
}

/// Writes the template to `path`, refusing to overwrite an existing file.
pub fn init(path: &Path) -> Result<String, Vec<String>> {
    let shown = path.display();
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                vec![format!("{shown}: already exists; not overwritten")]
            } else {
                vec![format!("{shown}: cannot write the template: {e}")]
            }
        })?;
    file.write_all(TEMPLATE.as_bytes())
        .map_err(|e| vec![format!("{shown}: cannot write the template: {e}")])?;
    Ok(format!(
        "wrote {shown}: the reference configuration, every key with its unit; edit it, then \
         `glimit check {shown}`\n"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_is_a_valid_spec_equal_in_values_to_the_reference() {
        let template = Spec::parse("template.toml", TEMPLATE).expect("the template parses");
        let reference = Spec::from_path(Path::new("specs/glimit.toml")).unwrap();
        let (t, r) = (
            template.resolve_with(&[]).unwrap(),
            reference.resolve_with(&[]).unwrap(),
        );
        // Everything but the name: the template is the reference configuration.
        assert_eq!(t.body, r.body);
        assert_eq!(t.modules, r.modules);
        assert_eq!(t.umbilicals, r.umbilicals);
        assert_eq!(t.disturbance, r.disturbance);
        assert_eq!(t.uncertain_umbilical, r.uncertain_umbilical);
    }

    #[test]
    fn every_commented_out_table_is_valid_when_uncommented() {
        // Uncommenting a whole optional block must give a valid spec: the template's
        // comments are examples a user will enable.
        let uncommented: String = TEMPLATE
            .lines()
            .map(|l| match l.strip_prefix("# ") {
                Some(rest)
                    if rest.starts_with('[')
                        || rest
                            .split_once(" = ")
                            .is_some_and(|(k, _)| !k.contains(' ') && !k.is_empty()) =>
                {
                    rest.to_string()
                }
                _ => l.to_string(),
            })
            .collect::<Vec<_>>()
            .join("\n");
        assert!(
            uncommented.contains("\n[robustness]")
                && uncommented.contains("\n[control]")
                && uncommented.contains("\n[noise]")
        );
        let spec = Spec::parse("uncommented.toml", &uncommented)
            .unwrap_or_else(|e| panic!("{e}\n{uncommented}"));
        let config = spec.resolve_with(&[]).unwrap();
        assert_eq!(spec.payloads.len(), 1);
        assert!(config.body.mass > 25.0);
        // The sampling keys and the [noise] block, every key of them.
        let control = spec.control.unwrap();
        assert_eq!(
            (
                control.sample_hz,
                control.delay_samples,
                control.actuator_hz
            ),
            (Some(2000.0), Some(1), Some(1000.0))
        );
        let noise = spec.noise.clone().unwrap();
        assert!(noise.base_psd.is_some() && noise.requirement.is_some());
        assert_eq!(noise.position_asd, Some(1e-7));
        assert!(spec.noise_model().is_ok() && spec.requirement().is_ok());
    }
}
