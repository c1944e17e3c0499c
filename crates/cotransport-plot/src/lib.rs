//! The one place cotransport's figures are drawn: SVG text from [`plotters`] (its SVG backend
//! only, so no fonts or system libraries are needed), with one look for every figure — the same
//! palette, fonts, margins, tick labels and legend box.
//!
//! A figure is a grid of [`Panel`]s, each a set of [`Mark`]s on shared axes:
//!
//! ```
//! use cotransport_plot::{Mark, Panel, color, svg};
//!
//! let panel = Panel::new("a line and its bound")
//!     .x_axis("t [s]", (0.0, 1.0))
//!     .y_axis_desc("m")
//!     .mark(Mark::line(vec![(0.0, 0.0), (1.0, 0.5)], color(0)).label("p"))
//!     .mark(Mark::dashed(vec![(0.0, 0.4), (1.0, 0.4)], color(1)));
//! let text = svg((640, 400), None, (1, 1), &[panel]).unwrap();
//! assert!(text.starts_with("<svg"));
//! ```
//!
//! A chart that is not a 2-D panel (the 3-D path of a mission) draws on the areas [`svg_with`]
//! hands out, with [`plotters`] re-exported and [`legend`] for the same legend box.

use std::fmt;

pub use plotters;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// Why a figure could not be drawn (the backend's message, or nothing finite to draw).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotError(pub String);

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlotError {}

fn fail(e: impl fmt::Display) -> PlotError {
    PlotError(e.to_string())
}

/// One drawing area of a figure (a cell of its grid).
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// The palette (matplotlib's "tab10" order without its last two), cycled by [`color`].
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Colour `i` of the palette, cycling.
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The grey of rules, event markers and error bars.
pub const GREY: RGBColor = RGBColor(150, 150, 150);

/// A direction of a [`Mark::Rule`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// A vertical rule at an x value.
    X,
    /// A horizontal rule at a y value.
    Y,
}

/// Something drawn in a panel, in the panel's data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Mark {
    /// A polyline, solid or dashed, with a legend entry when `label` is not empty.
    Line {
        /// Vertices, in order.
        points: Vec<(f64, f64)>,
        /// Stroke colour.
        color: RGBColor,
        /// Dashed (6 px on, 4 off) or solid.
        dashed: bool,
        /// Stroke width, px.
        width: u32,
        /// Legend text; empty for none.
        label: String,
    },
    /// A filled polygon (closed by the drawing).
    Fill {
        /// Vertices, in order.
        points: Vec<(f64, f64)>,
        /// Fill colour.
        color: RGBColor,
        /// Opacity in [0, 1].
        opacity: f64,
    },
    /// A filled rectangle between two corners (a histogram bar).
    Bar {
        /// One corner.
        from: (f64, f64),
        /// The opposite corner.
        to: (f64, f64),
        /// Fill colour.
        color: RGBColor,
        /// Opacity in [0, 1].
        opacity: f64,
    },
    /// A filled circle of `radius` px at a point.
    Dot {
        /// Centre.
        at: (f64, f64),
        /// Radius, px.
        radius: u32,
        /// Colour.
        color: RGBColor,
    },
    /// A line across the whole panel at one value of one axis (an event, a threshold, an axis
    /// through the origin); it does not widen the panel's automatic range.
    Rule {
        /// Vertical ([`Axis::X`]) or horizontal ([`Axis::Y`]).
        axis: Axis,
        /// Where, in that axis's units.
        at: f64,
        /// Colour.
        color: RGBColor,
        /// Stroke width, px.
        width: u32,
    },
}

impl Mark {
    /// A solid line, 2 px.
    pub fn line(points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self::Line {
            points,
            color,
            dashed: false,
            width: 2,
            label: String::new(),
        }
    }

    /// A dashed line, 1 px (a truth, a limit, a reference).
    pub fn dashed(points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self::Line {
            points,
            color,
            dashed: true,
            width: 1,
            label: String::new(),
        }
    }

    /// A rule across the panel, 1 px.
    pub fn rule(axis: Axis, at: f64, color: RGBColor) -> Self {
        Self::Rule {
            axis,
            at,
            color,
            width: 1,
        }
    }

    /// The same line with a legend entry (other marks are unchanged).
    pub fn label(mut self, text: impl Into<String>) -> Self {
        if let Self::Line { label, .. } = &mut self {
            *label = text.into();
        }
        self
    }

    /// The same line or rule with another stroke width, px (other marks are unchanged).
    pub fn width(mut self, px: u32) -> Self {
        if let Self::Line { width, .. } | Self::Rule { width, .. } = &mut self {
            *width = px;
        }
        self
    }

    /// The points that set an automatic range (rules set none).
    fn extent(&self) -> Vec<(f64, f64)> {
        match self {
            Self::Line { points, .. } | Self::Fill { points, .. } => points.clone(),
            Self::Bar { from, to, .. } => vec![*from, *to],
            Self::Dot { at, .. } => vec![*at],
            Self::Rule { .. } => Vec::new(),
        }
    }
}

/// One chart: a caption, two axes and its marks. An axis without a range takes the marks'
/// range, padded by 5 % ([`padded_range`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Text above the chart; empty for none.
    pub caption: String,
    /// The x axis's description (quantity and unit).
    pub x_desc: String,
    /// The y axis's description.
    pub y_desc: String,
    /// The x range; `None`: the marks'.
    pub x: Option<(f64, f64)>,
    /// The y range; `None`: the marks'.
    pub y: Option<(f64, f64)>,
    /// Categorical x labels: label `i` under `x = i`, no other x ticks.
    pub x_labels: Option<Vec<String>>,
    /// What is drawn, in order (later marks on top).
    pub marks: Vec<Mark>,
}

impl Panel {
    /// An empty panel with `caption` above it.
    pub fn new(caption: impl Into<String>) -> Self {
        Self {
            caption: caption.into(),
            ..Self::default()
        }
    }

    /// The x axis's description and range.
    pub fn x_axis(mut self, desc: impl Into<String>, range: (f64, f64)) -> Self {
        self.x_desc = desc.into();
        self.x = Some(range);
        self
    }

    /// The y axis's description and range.
    pub fn y_axis(mut self, desc: impl Into<String>, range: (f64, f64)) -> Self {
        self.y_desc = desc.into();
        self.y = Some(range);
        self
    }

    /// The y axis's description; its range from the marks.
    pub fn y_axis_desc(mut self, desc: impl Into<String>) -> Self {
        self.y_desc = desc.into();
        self
    }

    /// Categorical x labels, label `i` under `x = i`, and the range that shows them all.
    pub fn categories(mut self, desc: impl Into<String>, labels: Vec<String>) -> Self {
        let n = labels.len().max(1) as f64;
        self.x_desc = desc.into();
        self.x = Some((-0.5, n - 0.5));
        self.x_labels = Some(labels);
        self
    }

    /// One more mark.
    pub fn mark(mut self, mark: Mark) -> Self {
        self.marks.push(mark);
        self
    }

    /// More marks.
    pub fn marks(mut self, marks: impl IntoIterator<Item = Mark>) -> Self {
        self.marks.extend(marks);
        self
    }

    fn range(&self, given: Option<(f64, f64)>, pick: fn((f64, f64)) -> f64) -> (f64, f64) {
        given.unwrap_or_else(|| padded_range(self.marks.iter().flat_map(|m| m.extent()).map(pick)))
    }
}

/// The range of the finite values, padded by 5 % of its width (at least a relative 1e-9, so a
/// constant is drawn mid-panel); `(-1, 1)` if there is no finite value.
pub fn padded_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * (1.0 + lo.abs().max(hi.abs())));
    (lo - pad, hi + pad)
}

/// Decimals that tell neighbouring ticks apart on an axis spanning `width`.
fn decimals(width: f64) -> usize {
    (2.0 - width.log10().floor()).clamp(0.0, 12.0) as usize
}

/// A legend entry's key: a 16 px line in `color`.
pub fn legend_key(color: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new([(x, y), (x + 16, y)], color)
}

/// Draws the legend box of the labelled series of `chart` (any coordinate system).
pub fn legend<'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, CT>,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 11))
        .draw()
        .map_err(fail)
}

type Chart2<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_mark(
    chart: &mut Chart2<'_, '_>,
    mark: &Mark,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<(), PlotError> {
    match mark {
        Mark::Line {
            points,
            color,
            dashed,
            width,
            label,
        } => {
            let style = ShapeStyle::from(color).stroke_width(*width);
            let drawn = if *dashed {
                chart
                    .draw_series(DashedLineSeries::new(points.iter().copied(), 6, 4, style))
                    .map_err(fail)?
            } else {
                chart
                    .draw_series(LineSeries::new(points.iter().copied(), style))
                    .map_err(fail)?
            };
            if !label.is_empty() {
                drawn.label(label.as_str()).legend(legend_key(*color));
            }
        }
        Mark::Fill {
            points,
            color,
            opacity,
        } => {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    points.clone(),
                    color.mix(*opacity),
                )))
                .map_err(fail)?;
        }
        Mark::Bar {
            from,
            to,
            color,
            opacity,
        } => {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [*from, *to],
                    color.mix(*opacity).filled(),
                )))
                .map_err(fail)?;
        }
        Mark::Dot { at, radius, color } => {
            chart
                .draw_series(std::iter::once(Circle::new(*at, *radius, color.filled())))
                .map_err(fail)?;
        }
        Mark::Rule {
            axis,
            at,
            color,
            width,
        } => {
            let ends = match axis {
                Axis::X => [(*at, y.0), (*at, y.1)],
                Axis::Y => [(x.0, *at), (x.1, *at)],
            };
            chart
                .draw_series(LineSeries::new(
                    ends,
                    ShapeStyle::from(color).stroke_width(*width),
                ))
                .map_err(fail)?;
        }
    }
    Ok(())
}

/// Draws `panel` on `area`: caption, axes with their descriptions, the marks in order, and a
/// legend box if any line is labelled. Y tick labels carry enough decimals that neighbouring
/// ticks differ, even on a nearly flat line.
pub fn draw_panel(area: &Area<'_>, panel: &Panel) -> Result<(), PlotError> {
    let x = panel.range(panel.x, |p| p.0);
    let y = panel.range(panel.y, |p| p.1);
    for (name, (lo, hi)) in [("x", x), ("y", y)] {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(PlotError(format!(
                "{}: the {name} range [{lo}, {hi}] is empty or not finite",
                panel.caption
            )));
        }
    }
    let mut builder = ChartBuilder::on(area);
    if !panel.caption.is_empty() {
        builder.caption(panel.caption.as_str(), ("sans-serif", 16));
    }
    let mut chart = builder
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(80)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(fail)?;
    let y_digits = decimals(y.1 - y.0);
    let y_format = move |v: &f64| format!("{v:.y_digits$}");
    let categorical = |v: &f64| {
        let i = v.round();
        match &panel.x_labels {
            Some(labels) if (v - i).abs() < 1e-6 && i >= 0.0 => {
                labels.get(i as usize).cloned().unwrap_or_default()
            }
            _ => String::new(),
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(panel.x_desc.as_str())
        .y_desc(panel.y_desc.as_str())
        .y_label_formatter(&y_format)
        .light_line_style(WHITE.mix(0.0));
    if let Some(labels) = &panel.x_labels {
        mesh.x_labels(labels.len().max(1))
            .x_label_formatter(&categorical);
    }
    mesh.draw().map_err(fail)?;
    for m in &panel.marks {
        draw_mark(&mut chart, m, x, y)?;
    }
    if panel
        .marks
        .iter()
        .any(|m| matches!(m, Mark::Line { label, .. } if !label.is_empty()))
    {
        legend(&mut chart)?;
    }
    Ok(())
}

/// A figure of `size` px with an optional title, its area split into a `grid` of (rows,
/// columns) cells handed to `draw` row by row; returns the SVG text.
pub fn svg_with(
    size: (u32, u32),
    title: Option<&str>,
    grid: (usize, usize),
    draw: impl FnOnce(&[Area<'_>]) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let root = match title {
            Some(t) => root.titled(t, ("sans-serif", 20)).map_err(fail)?,
            None => root,
        };
        let areas = root.split_evenly(grid);
        draw(&areas)?;
        root.present().map_err(fail)?;
    }
    Ok(text)
}

/// A figure of `size` px with an optional title and `panels` on a `grid` of (rows, columns),
/// row by row (fewer panels than cells leave the last cells blank); returns the SVG text.
pub fn svg(
    size: (u32, u32),
    title: Option<&str>,
    grid: (usize, usize),
    panels: &[Panel],
) -> Result<String, PlotError> {
    if panels.len() > grid.0 * grid.1 {
        return Err(PlotError(format!(
            "{} panels do not fit a {}×{} grid",
            panels.len(),
            grid.0,
            grid.1
        )));
    }
    svg_with(size, title, grid, |areas| {
        panels
            .iter()
            .zip(areas)
            .try_for_each(|(p, a)| draw_panel(a, p))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_is_drawn_mid_panel_and_nothing_finite_gets_a_unit_range() {
        let (lo, hi) = padded_range([3.0, 3.0]);
        assert!(lo < 3.0 && hi > 3.0 && (lo + hi - 6.0).abs() < 1e-12);
        assert_eq!(padded_range([f64::NAN]), (-1.0, 1.0));
        let (lo, hi) = padded_range([0.0, 10.0, f64::INFINITY]);
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
    }

    #[test]
    fn tick_labels_keep_neighbours_apart() {
        assert_eq!(decimals(100.0), 0);
        assert_eq!(decimals(1.0), 2);
        assert_eq!(decimals(0.003), 5);
    }

    /// The legend's background (white at 0.8), the one element drawn at that opacity.
    const LEGEND_BOX: &str = "opacity=\"0.8\" fill=\"#FFFFFF\"";

    #[test]
    fn labelled_lines_get_a_legend_and_every_label_is_written() {
        let p = Panel::new("caption here")
            .x_axis("t [s]", (0.0, 1.0))
            .y_axis_desc("m")
            .mark(Mark::line(vec![(0.0, 0.0), (1.0, 1.0)], color(0)).label("first"))
            .mark(Mark::dashed(vec![(0.0, 1.0), (1.0, 0.0)], color(1)).label("second"))
            .mark(Mark::rule(Axis::X, 0.5, GREY));
        let text = svg((400, 300), Some("title here"), (1, 1), &[p]).unwrap();
        for s in ["title here", "caption here", "t [s]", "first", "second"] {
            assert!(text.contains(s), "{s} missing");
        }
        assert!(text.contains(LEGEND_BOX), "no legend box");
        let unlabelled = Panel::new("")
            .x_axis("", (0.0, 1.0))
            .mark(Mark::line(vec![(0.0, 0.0), (1.0, 1.0)], color(0)));
        let text = svg((400, 300), None, (1, 1), &[unlabelled]).unwrap();
        assert!(!text.contains(LEGEND_BOX), "a legend box without labels");
    }

    #[test]
    fn categories_label_their_positions_only() {
        let p = Panel::new("")
            .categories("case", vec!["alpha".into(), "beta".into()])
            .y_axis("rate", (0.0, 1.0))
            .mark(Mark::Dot {
                at: (1.0, 0.5),
                radius: 4,
                color: color(0),
            });
        let text = svg((400, 300), None, (1, 1), &[p]).unwrap();
        assert!(text.contains("alpha") && text.contains("beta"), "{text}");
    }

    #[test]
    fn bad_ranges_and_overfull_grids_are_refused() {
        let p = Panel::new("flat").x_axis("", (1.0, 1.0));
        let e = svg((400, 300), None, (1, 1), &[p]).unwrap_err();
        assert!(e.0.contains("flat: the x range"), "{e}");
        let e = svg(
            (400, 300),
            None,
            (1, 1),
            &[Panel::new("a"), Panel::new("b")],
        )
        .unwrap_err();
        assert!(e.0.contains("do not fit"), "{e}");
    }
}
