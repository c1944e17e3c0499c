//! SVG figures (`cotransport-plot`, as every figure of the workspace): the held rate against
//! each varied entry with its 95 % Wilson interval, and the distribution of the final position
//! errors.

use cotransport_plot::{Axis, GREY, Mark, Panel, color, svg};

use crate::error::SweepError;
use crate::row::Row;
use crate::spec::Sweep;
use crate::stats::Breakdown;

fn fail(e: cotransport_plot::PlotError) -> SweepError {
    SweepError::invalid("figure", e.0)
}

/// A file name for a column: letters and digits kept, anything else `-`.
pub fn slug(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    s.trim_matches('-').to_owned()
}

/// The held rate per group of `b`, with its interval as a vertical bar, groups in order.
pub fn success_svg(sweep: &Sweep, b: &Breakdown) -> Result<String, SweepError> {
    let labels = b.groups.iter().map(|g| g.value.clone()).collect();
    let mut panel = Panel::new(format!(
        "{}: held rate against {}",
        sweep.name(),
        b.parameter
    ))
    .categories(b.parameter.as_str(), labels)
    .y_axis("held rate (95 % Wilson interval)", (0.0, 1.0));
    for (i, g) in b.groups.iter().enumerate() {
        let x = i as f64;
        let [lo, hi] = g.wilson95;
        panel = panel.mark(Mark::line(vec![(x, lo), (x, hi)], GREY)).marks(
            g.wilson95
                .map(|y| Mark::line(vec![(x - 0.08, y), (x + 0.08, y)], GREY)),
        );
        if let Some(r) = g.rate {
            panel = panel.mark(Mark::Dot {
                at: (x, r),
                radius: 4,
                color: color(0),
            });
        }
    }
    svg((640, 400), None, (1, 1), &[panel]).map_err(fail)
}

/// Histogram of `log10` of the final `|p − p_d|` of the finished runs, with the criterion's
/// threshold as a vertical line.
pub fn final_errors_svg(sweep: &Sweep, rows: &[Row]) -> Result<String, SweepError> {
    let xs: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.metrics.as_ref())
        .map(|m| m.end_position_final_m.max(1e-12).log10())
        .collect();
    let threshold = sweep.file().held.position.log10();
    let (lo, hi) = xs
        .iter()
        .fold((threshold, threshold), |(a, b), x| (a.min(*x), b.max(*x)));
    let (lo, hi) = (lo.floor() - 0.25, hi.ceil() + 0.25);
    const BINS: usize = 40;
    let width = (hi - lo) / BINS as f64;
    let mut counts = [0u64; BINS];
    for x in &xs {
        let b = (((x - lo) / width) as usize).min(BINS - 1);
        counts[b] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    let bars = counts
        .iter()
        .enumerate()
        .filter(|(_, c)| **c > 0)
        .map(|(b, c)| {
            let a = lo + width * b as f64;
            Mark::Bar {
                from: (a, 0.0),
                to: (a + width, *c as f64),
                color: color(0),
                opacity: 0.7,
            }
        });
    let panel = Panel::new(format!(
        "{}: final |p − p_d| of {} finished runs",
        sweep.name(),
        xs.len()
    ))
    .x_axis(
        "log10 final |p − p_d| [m] (grey: the held threshold)",
        (lo, hi),
    )
    .y_axis("runs", (0.0, top))
    .marks(bars)
    .mark(Mark::rule(Axis::X, threshold, GREY).width(2));
    svg((640, 400), None, (1, 1), &[panel]).map_err(fail)
}
