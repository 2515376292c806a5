//! Thinning a trace for drawing without losing a peak.
//!
//! A simulated trace has one sample per time step (12 001 for case 3) but a plot has only so
//! many pixel columns. Two steps, both in the plot's pixel coordinates:
//!
//! 1. [`m4`]: per pixel column, the first, the smallest, the largest and the last sample, in
//!    time order (the M4 aggregation of Jugel et al., "M4: a visualization-oriented time
//!    series data aggregation", PVLDB 7(10), 2014). Every column's extreme values are kept
//!    exactly, and the lines that join neighbouring columns are those of the full trace: the
//!    rasterized line is the same as the full trace's.
//! 2. [`simplify`]: Ramer-Douglas-Peucker on what is left, with a tolerance well below a
//!    pixel, and the trace's overall smallest and largest samples always kept: smooth stretches
//!    (a sine, a settled signal) shrink to the few points that draw them to within the
//!    tolerance, so that the SVG stays small.
//!
//! Both return indices into the trace, so the points drawn are samples of it, unchanged.

/// Where a trace is drawn: the x range and y range of the plot and its size in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The x value at the left and at the right edge.
    pub x: (f64, f64),
    /// The y value at the bottom and at the top edge.
    pub y: (f64, f64),
    /// Width and height of the plotting area (pixels).
    pub pixels: (u32, u32),
}

impl Frame {
    /// `(x, y)` in pixels from the bottom-left corner (not rounded); along an axis of zero
    /// width (a flat range) every value is at pixel 0, not NaN.
    fn to_pixels(self, x: f64, y: f64) -> (f64, f64) {
        let along = |v: f64, (a, b): (f64, f64), n: u32| {
            if b > a {
                (v - a) / (b - a) * f64::from(n)
            } else {
                0.0
            }
        };
        (
            along(x, self.x, self.pixels.0),
            along(y, self.y, self.pixels.1),
        )
    }

    /// The pixel column of `x`, clamped to the plot (a sample just outside the x range shares
    /// the edge column).
    fn column(self, x: f64) -> i64 {
        let c = self.to_pixels(x, self.y.0).0.floor();
        c.clamp(0.0, f64::from(self.pixels.0.max(1) - 1)) as i64
    }
}

/// Per pixel column of `frame`, the indices of the first, smallest, largest and last finite
/// sample of `(xs, ys)`, ascending and without repeats. `xs` must be ascending (times);
/// non-finite samples are skipped.
pub fn m4(xs: &[f64], ys: &[f64], frame: &Frame) -> Vec<usize> {
    let mut out = Vec::new();
    let mut column: Option<(i64, [usize; 4])> = None;
    let flush = |out: &mut Vec<usize>, group: [usize; 4]| {
        let mut g = group;
        g.sort_unstable();
        for i in g {
            if out.last() != Some(&i) {
                out.push(i);
            }
        }
    };
    for (i, (&x, &y)) in xs.iter().zip(ys).enumerate() {
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        let c = frame.column(x);
        match &mut column {
            Some((current, [_, lo, hi, last])) if *current == c => {
                if y < ys[*lo] {
                    *lo = i;
                }
                if y > ys[*hi] {
                    *hi = i;
                }
                *last = i;
            }
            _ => {
                if let Some((_, group)) = column.take() {
                    flush(&mut out, group);
                }
                column = Some((c, [i; 4]));
            }
        }
    }
    if let Some((_, group)) = column {
        flush(&mut out, group);
    }
    out
}

/// The subset of `keep` (ascending indices into `(xs, ys)`) that draws the same polyline to
/// within `tolerance` pixels (Ramer-Douglas-Peucker, iterative): every dropped sample lies
/// within `tolerance` of the segment between the kept samples around it. The first, the last,
/// the smallest and the largest sample of `keep` are always kept.
pub fn simplify(
    xs: &[f64],
    ys: &[f64],
    keep: &[usize],
    frame: &Frame,
    tolerance: f64,
) -> Vec<usize> {
    if keep.len() <= 2 {
        return keep.to_vec();
    }
    let p: Vec<(f64, f64)> = keep
        .iter()
        .map(|&i| frame.to_pixels(xs[i], ys[i]))
        .collect();
    let mut kept = vec![false; p.len()];
    let last = p.len() - 1;
    let (lo, hi) = extremes(keep.iter().map(|&i| ys[i]));
    for k in [0, lo, hi, last] {
        kept[k] = true;
    }
    // The spans between the always-kept points, each split at its farthest point until every
    // point is within the tolerance of its span's chord.
    let mut anchors: Vec<usize> = (0..p.len()).filter(|&k| kept[k]).collect();
    anchors.dedup();
    let mut stack: Vec<(usize, usize)> = anchors.windows(2).map(|w| (w[0], w[1])).collect();
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (far, distance) = (a + 1..b)
            .map(|k| (k, distance_to_segment(p[k], p[a], p[b])))
            .fold((a, -1.0), |best, d| if d.1 > best.1 { d } else { best });
        if distance > tolerance {
            kept[far] = true;
            stack.push((a, far));
            stack.push((far, b));
        }
    }
    keep.iter()
        .zip(&kept)
        .filter_map(|(&i, &k)| k.then_some(i))
        .collect()
}

/// The positions of the smallest and the largest value (the first of equal ones).
fn extremes(values: impl Iterator<Item = f64>) -> (usize, usize) {
    let (mut lo, mut hi) = ((0, f64::INFINITY), (0, f64::NEG_INFINITY));
    for (k, v) in values.enumerate() {
        if v < lo.1 {
            lo = (k, v);
        }
        if v > hi.1 {
            hi = (k, v);
        }
    }
    (lo.0, hi.0)
}

/// The distance (pixels) from `p` to the segment `a`-`b`.
pub(crate) fn distance_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a.0 + t * dx, a.1 + t * dy);
    ((p.0 - qx).powi(2) + (p.1 - qy).powi(2)).sqrt()
}

/// The tolerance of [`for_drawing`]: a quarter pixel, below what a 1-2 px line shows.
pub const TOLERANCE_PX: f64 = 0.25;

/// The samples of `(xs, ys)` to draw in `frame`: [`m4`], then [`simplify`] to
/// [`TOLERANCE_PX`].
pub fn for_drawing(xs: &[f64], ys: &[f64], frame: &Frame) -> Vec<usize> {
    simplify(xs, ys, &m4(xs, ys, frame), frame, TOLERANCE_PX)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic trace with noise, a few spikes of one sample each and a flat stretch
    /// (an LCG: no rand needed here).
    fn trace(n: usize) -> (Vec<f64>, Vec<f64>) {
        let mut s: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let xs: Vec<f64> = (0..n).map(|k| k as f64 * 0.05).collect();
        let ys = xs
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let spike = match k % 997 {
                    0 => 40.0,
                    500 => -35.0,
                    _ => 0.0,
                };
                let flat = if (3000..4000).contains(&k) { 0.0 } else { 1.0 };
                flat * ((0.7 * t).sin() + 0.05 * next()) + spike
            })
            .collect();
        (xs, ys)
    }

    fn frame(xs: &[f64], ys: &[f64], width: u32) -> Frame {
        let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Frame {
            x: (xs[0], *xs.last().unwrap()),
            y: (lo, hi),
            pixels: (width, 300),
        }
    }

    /// Per pixel column, the smallest and the largest value of the samples whose indices are
    /// listed.
    fn column_extremes(
        xs: &[f64],
        ys: &[f64],
        idx: impl Iterator<Item = usize>,
        f: &Frame,
    ) -> std::collections::BTreeMap<i64, (f64, f64)> {
        let mut out = std::collections::BTreeMap::new();
        for i in idx {
            let e = out
                .entry(f.column(xs[i]))
                .or_insert((f64::INFINITY, f64::NEG_INFINITY));
            e.0 = e.0.min(ys[i]);
            e.1 = e.1.max(ys[i]);
        }
        out
    }

    #[test]
    fn m4_keeps_every_columns_extreme_values() {
        let (xs, ys) = trace(12_001);
        for width in [1, 7, 300, 917, 20_000] {
            let f = frame(&xs, &ys, width);
            let kept = m4(&xs, &ys, &f);
            assert!(
                kept.windows(2).all(|w| w[0] < w[1]),
                "ascending, no repeats"
            );
            assert!(kept.len() <= 4 * width as usize);
            // The spikes are single samples: a min/max that dropped one would fail here.
            assert_eq!(
                column_extremes(&xs, &ys, kept.iter().copied(), &f),
                column_extremes(&xs, &ys, 0..xs.len(), &f),
                "width {width}"
            );
            assert_eq!((kept[0], *kept.last().unwrap()), (0, xs.len() - 1));
        }
        // Fewer samples than columns: nothing is dropped.
        let f = frame(&xs[..100], &ys[..100], 1000);
        assert_eq!(m4(&xs[..100], &ys[..100], &f), (0..100).collect::<Vec<_>>());
    }

    #[test]
    fn an_empty_a_single_and_a_constant_trace_in_a_flat_frame_stay_finite() {
        let flat = Frame {
            x: (0.0, 0.0),
            y: (2.0, 2.0),
            pixels: (0, 300),
        };
        assert_eq!(for_drawing(&[], &[], &flat), Vec::<usize>::new());
        assert_eq!(for_drawing(&[0.0], &[2.0], &flat), vec![0]);
        // A settled signal on an axis with no height: its two ends draw it.
        let xs: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
        let ys = vec![2.0; xs.len()];
        let f = Frame {
            x: (0.0, 9.99),
            y: (2.0, 2.0),
            pixels: (900, 300),
        };
        let (px, py) = f.to_pixels(5.0, 2.0);
        assert!(px.is_finite() && py == 0.0, "{px}, {py}");
        assert_eq!(for_drawing(&xs, &ys, &f), vec![0, xs.len() - 1]);
        assert_eq!(for_drawing(&xs, &ys, &flat), vec![0, xs.len() - 1]);
    }

    #[test]
    fn m4_skips_non_finite_samples() {
        let xs = [0.0, 1.0, 2.0, 3.0];
        let ys = [1.0, f64::NAN, f64::INFINITY, 2.0];
        let f = Frame {
            x: (0.0, 3.0),
            y: (0.0, 2.0),
            pixels: (100, 100),
        };
        assert_eq!(m4(&xs, &ys, &f), vec![0, 3]);
    }

    #[test]
    fn simplify_stays_within_the_tolerance_and_keeps_the_peaks() {
        let (xs, ys) = trace(12_001);
        let f = frame(&xs, &ys, 900);
        let m = m4(&xs, &ys, &f);
        let kept = simplify(&xs, &ys, &m, &f, TOLERANCE_PX);
        assert!(kept.len() < m.len(), "{} of {}", kept.len(), m.len());
        // Every sample M4 kept lies within the tolerance of the drawn segment around it.
        let px = |i: usize| f.to_pixels(xs[i], ys[i]);
        let mut seg = 0;
        for &i in &m {
            while kept[seg + 1] < i {
                seg += 1;
            }
            let d = distance_to_segment(px(i), px(kept[seg]), px(kept[seg + 1]));
            assert!(d <= TOLERANCE_PX + 1e-9, "sample {i}: {d} px off");
        }
        // The largest and the smallest value are drawn exactly.
        let max = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = ys.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(kept.iter().any(|&i| ys[i] == max) && kept.iter().any(|&i| ys[i] == min));
        // A straight line is two points.
        let line: Vec<f64> = xs.iter().map(|x| 3.0 * x - 1.0).collect();
        let fl = frame(&xs, &line, 900);
        assert_eq!(for_drawing(&xs, &line, &fl), vec![0, xs.len() - 1]);
    }

    #[test]
    fn for_drawing_keeps_every_columns_extremes_to_the_tolerance() {
        let (xs, ys) = trace(12_001);
        let f = frame(&xs, &ys, 900);
        let kept = for_drawing(&xs, &ys, &f);
        let full = column_extremes(&xs, &ys, 0..xs.len(), &f);
        let px = |i: usize| f.to_pixels(xs[i], ys[i]);
        // Each column's extreme samples lie on the drawn polyline (to the tolerance).
        for (c, (lo, hi)) in full {
            for v in [lo, hi] {
                let i = (0..xs.len())
                    .find(|&i| f.column(xs[i]) == c && ys[i] == v)
                    .unwrap();
                let seg = kept.partition_point(|&k| k <= i).clamp(1, kept.len() - 1);
                let d = distance_to_segment(px(i), px(kept[seg - 1]), px(kept[seg]));
                assert!(d <= TOLERANCE_PX + 1e-9, "column {c}: {d} px off");
            }
        }
        assert!(kept.len() < 4 * 900, "{}", kept.len());
    }
}
