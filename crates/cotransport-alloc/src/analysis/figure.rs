//! The attainable torque set as an SVG figure (`cotransport-plot`, as every figure of the
//! workspace): roll–pitch sections at zero yaw torque, one scale on both axes, axes in N m.

use cotransport_plot::{Axis, Mark, Panel, color, plotters::style::RGBColor, svg};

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

/// Outline `i`'s colour: blue, grey, orange, green, …
fn outline_color(i: usize) -> RGBColor {
    color([0, 7, 1, 2][i % 4])
}

/// Draws the outlines (at least one) with `title` above, as SVG text (700×700 px). The axes are
/// roll torque τ_x and pitch torque τ_y, N m, on one scale; the origin is marked by thin grey
/// lines.
pub fn torque_section_svg(title: &str, outlines: &[Outline<'_>]) -> Result<String, AnalysisError> {
    let fail = |e: String| AnalysisError::Figure(e);
    let mut extent = 0.0_f64;
    for o in outlines {
        for v in &o.section.vertices {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(fail(format!("non-finite vertex {v:?}")));
            }
            extent = extent.max(v[0].abs()).max(v[1].abs());
        }
    }
    if outlines.iter().all(|o| o.section.vertices.is_empty()) {
        return Err(fail("nothing to draw".into()));
    }
    let half = 1.1 * extent.max(1e-9);
    let origin = RGBColor(170, 170, 170);
    let mut panel = Panel::new(title)
        .x_axis("roll torque τ_x [N m]", (-half, half))
        .y_axis("pitch torque τ_y [N m]", (-half, half))
        .mark(Mark::rule(Axis::X, 0.0, origin))
        .mark(Mark::rule(Axis::Y, 0.0, origin));
    for (i, o) in outlines.iter().enumerate() {
        let c = outline_color(i);
        let mut ring: Vec<(f64, f64)> = o.section.vertices.iter().map(|v| (v[0], v[1])).collect();
        if let Some(first) = ring.first().copied() {
            ring.push(first);
        }
        panel = if o.filled {
            panel
                .mark(Mark::Fill {
                    points: ring.clone(),
                    color: c,
                    opacity: 0.2,
                })
                .mark(Mark::line(ring, c).label(o.label.as_str()))
        } else {
            panel.mark(Mark::dashed(ring, c).label(o.label.as_str()))
        };
    }
    svg((700, 700), None, (1, 1), &[panel]).map_err(|e| fail(e.0))
}
