//! Progress on stderr for the long commands: an indicatif bar of the analysis' steps, drawn
//! only when stderr is a terminal (indicatif hides it otherwise), with the elapsed time;
//! with `--timings`, each step's wall time on stderr when the command ends.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The steps of one command.
pub struct Steps {
    bar: ProgressBar,
    /// Each step started, with when (kept only for `--timings`).
    timings: Option<Vec<(String, Instant)>>,
}

impl Steps {
    /// A bar of `total` steps; with `timings`, each step's wall time is printed to stderr
    /// when the bar is dropped.
    pub fn new(total: usize, timings: bool) -> Steps {
        let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("{spinner} [{pos}/{len}] {wide_msg} {elapsed:>4}")
        {
            bar.set_style(style);
        }
        bar.enable_steady_tick(Duration::from_millis(200));
        Steps {
            bar,
            timings: timings.then(Vec::new),
        }
    }

    /// Starts step `what` (the bar counts the steps finished before it).
    pub fn start(&mut self, what: &str) {
        if let Some(t) = &mut self.timings {
            t.push((what.to_string(), Instant::now()));
        }
        if self.bar.message().is_empty() {
            self.bar.set_message(what.to_string());
        } else {
            self.bar.inc(1);
            self.bar.set_message(what.to_string());
        }
    }
}

impl Drop for Steps {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
        if let Some(t) = &self.timings {
            eprint!("{}", table(t, Instant::now()));
            eprintln!(
                "closed-loop responses solved in Hessenberg form (no exact Schur form: the \
                 unrefined low frequencies): {}",
                glimit::analysis::freq::hessenberg_fallbacks()
            );
        }
    }
}

/// The timings table: each step's wall time (to the next step's start, the last to `end`)
/// and the total.
fn table(steps: &[(String, Instant)], end: Instant) -> String {
    let mut out = String::from("timings (wall time of each stage):\n");
    let ends = steps.iter().skip(1).map(|s| s.1).chain([end]);
    for ((what, start), stop) in steps.iter().zip(ends) {
        out.push_str(&format!(
            "{:>9.3} s  {what}\n",
            (stop - *start).as_secs_f64()
        ));
    }
    if let Some((_, first)) = steps.first() {
        out.push_str(&format!("{:>9.3} s  total\n", (end - *first).as_secs_f64()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_stage_runs_to_the_next_one_and_the_last_to_the_end() {
        let t0 = Instant::now();
        let steps = [
            (String::from("a"), t0),
            (String::from("b"), t0 + Duration::from_millis(1500)),
        ];
        let text = table(&steps, t0 + Duration::from_millis(4000));
        assert_eq!(
            text,
            "timings (wall time of each stage):\n    1.500 s  a\n    2.500 s  b\n    4.000 s  total\n"
        );
        assert_eq!(table(&[], t0), "timings (wall time of each stage):\n");
    }
}
