//! The attainable torque set as an SVG figure (plotters, no fonts needed, as the mission
//! figures of `cotransport-sim`): roll–pitch sections at zero yaw torque, one scale on both axes,
//! axes in N m.

use plotters::prelude::*;

use super::{AnalysisError, Section2};

/// One outline of the figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline<'a> {
    /// Legend text.
    pub label: String,
    /// The polygon, (τ_x, τ_y) in N m.
    pub section: &'a Section2,
    /// Filled (the main set) or dashed outline only (a reference set).
    pub filled: bool,
}

fn fail(e: impl std::fmt::Display) -> AnalysisError {
    AnalysisError::Figure(e.to_string())
}

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(127, 127, 127),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
];

/// Draws the outlines (at least one) with `title` above, as SVG text (700×700 px). The axes are
/// roll torque τ_x and pitch torque τ_y, N m, on one scale; the origin is marked by thin grey
/// lines.
pub fn torque_section_svg(title: &str, outlines: &[Outline<'_>]) -> Result<String, AnalysisError> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for o in outlines {
        for v in &o.section.vertices {
            for c in v {
                if !c.is_finite() {
                    return Err(fail(format!("non-finite vertex {v:?}")));
                }
                lo = lo.min(*c);
                hi = hi.max(*c);
            }
        }
    }
    if !lo.is_finite() {
        return Err(fail("nothing to draw"));
    }
    let half = 0.55 * (hi.abs().max(lo.abs())).max(1e-9) * 2.0;
    let range = -half..half;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (700, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(range.clone(), range.clone())
            .map_err(fail)?;
        chart
            .configure_mesh()
            .x_desc("roll torque τ_x [N m]")
            .y_desc("pitch torque τ_y [N m]")
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(fail)?;
        let grey = ShapeStyle::from(&RGBColor(170, 170, 170)).stroke_width(1);
        chart
            .draw_series(LineSeries::new([(-half, 0.0), (half, 0.0)], grey))
            .map_err(fail)?;
        chart
            .draw_series(LineSeries::new([(0.0, -half), (0.0, half)], grey))
            .map_err(fail)?;
        for (i, o) in outlines.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            let mut ring: Vec<(f64, f64)> =
                o.section.vertices.iter().map(|v| (v[0], v[1])).collect();
            if let Some(first) = ring.first().copied() {
                ring.push(first);
            }
            if o.filled {
                chart
                    .draw_series(std::iter::once(Polygon::new(ring.clone(), c.mix(0.2))))
                    .map_err(fail)?;
            }
            let style = ShapeStyle::from(&c).stroke_width(if o.filled { 2 } else { 1 });
            let drawn = if o.filled {
                chart
                    .draw_series(LineSeries::new(ring, style))
                    .map_err(fail)?
            } else {
                chart
                    .draw_series(DashedLineSeries::new(ring, 6, 4, style))
                    .map_err(fail)?
            };
            drawn
                .label(o.label.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()
            .map_err(fail)?;
        root.present().map_err(fail)?;
    }
    Ok(svg)
}
