//! SVG figures (plotters, no fonts needed): the held rate against each varied entry with its
//! 95 % Wilson interval, and the distribution of the final position errors.

use plotters::prelude::*;

use crate::error::SweepError;
use crate::row::Row;
use crate::spec::Sweep;
use crate::stats::Breakdown;

fn fail(e: impl std::fmt::Display) -> SweepError {
    SweepError::invalid("figure", e.to_string())
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const GREY: RGBColor = RGBColor(150, 150, 150);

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
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 400)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let n = b.groups.len().max(1);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}: held rate against {}", sweep.name(), b.parameter),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..1.0)
            .map_err(fail)?;
        let labels: Vec<String> = b.groups.iter().map(|g| g.value.clone()).collect();
        chart
            .configure_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .x_desc(b.parameter.as_str())
            .y_desc("held rate (95 % Wilson interval)")
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(fail)?;
        for (i, g) in b.groups.iter().enumerate() {
            let x = i as f64;
            chart
                .draw_series(LineSeries::new(
                    [(x, g.wilson95[0]), (x, g.wilson95[1])],
                    ShapeStyle::from(&GREY).stroke_width(2),
                ))
                .map_err(fail)?;
            for y in g.wilson95 {
                chart
                    .draw_series(LineSeries::new(
                        [(x - 0.08, y), (x + 0.08, y)],
                        ShapeStyle::from(&GREY).stroke_width(2),
                    ))
                    .map_err(fail)?;
            }
            if let Some(r) = g.rate {
                chart
                    .draw_series([Circle::new((x, r), 4, BLUE.filled())])
                    .map_err(fail)?;
            }
        }
        root.present().map_err(fail)?;
    }
    Ok(svg)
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
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 400)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "{}: final |p − p_d| of {} finished runs",
                    sweep.name(),
                    xs.len()
                ),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .x_desc("log10 final |p − p_d| [m] (grey: the held threshold)")
            .y_desc("runs")
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(fail)?;
        chart
            .draw_series(
                counts
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| **c > 0)
                    .map(|(b, c)| {
                        let a = lo + width * b as f64;
                        Rectangle::new([(a, 0.0), (a + width, *c as f64)], BLUE.mix(0.7).filled())
                    }),
            )
            .map_err(fail)?;
        chart
            .draw_series(LineSeries::new(
                [(threshold, 0.0), (threshold, top)],
                ShapeStyle::from(&GREY).stroke_width(2),
            ))
            .map_err(fail)?;
        root.present().map_err(fail)?;
    }
    Ok(svg)
}
