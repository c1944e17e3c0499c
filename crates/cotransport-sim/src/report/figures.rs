//! The paper's figure panels as SVG (plotters, no fonts needed): the 3-D path against the
//! reference, the composite error, the parameter and vehicle-point estimates against the truth,
//! `V(t)` and each of its terms (log scale), and the actuator commands against their limits. Events are marked by grey vertical
//! lines; truths are dashed. Series are thinned to at most [`MAX_POINTS`] points.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::columns::PARAMETERS;
use crate::error::SimError;
use crate::mission::{Outcome, Tick};
use crate::scenario::Scenario;

/// Largest number of points drawn per series.
pub const MAX_POINTS: usize = 800;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn fail(e: impl std::fmt::Display) -> SimError {
    SimError::Invalid {
        field: "plot".into(),
        reason: e.to_string(),
    }
}

/// One line of a panel.
struct Line {
    label: String,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    dashed: bool,
}

fn color(i: usize) -> RGBColor {
    const COLORS: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
    ];
    COLORS[i % COLORS.len()]
}

fn thinned(ticks: &[Tick]) -> impl Iterator<Item = &Tick> {
    let step = ticks.len().div_ceil(MAX_POINTS).max(1);
    ticks
        .iter()
        .enumerate()
        .filter(move |(i, _)| i % step == 0 || *i + 1 == ticks.len())
        .map(|(_, t)| t)
}

fn series(ticks: &[Tick], f: impl Fn(&Tick) -> f64) -> Vec<(f64, f64)> {
    thinned(ticks).map(|t| (t.t, f(t))).collect()
}

/// The y range of the lines, padded, never empty.
fn y_range(lines: &[Line]) -> (f64, f64) {
    let (lo, hi) = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .filter(|y| y.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * (1.0 + lo.abs().max(hi.abs())));
    (lo - pad, hi + pad)
}

fn panel(
    area: &Area<'_>,
    title: &str,
    y_label: &str,
    duration: f64,
    events: &[f64],
    lines: &[Line],
) -> Result<(), SimError> {
    let (lo, hi) = y_range(lines);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..duration, lo..hi)
        .map_err(fail)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_label)
        .y_label_formatter(&|y| {
            // Enough decimals that neighbouring ticks differ on a nearly flat line.
            let digits = (2.0 - (hi - lo).log10().floor()).clamp(0.0, 12.0) as usize;
            format!("{y:.digits$}")
        })
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(fail)?;
    for &t in events {
        chart
            .draw_series(LineSeries::new(
                [(t, lo), (t, hi)],
                ShapeStyle::from(&RGBColor(150, 150, 150)).stroke_width(1),
            ))
            .map_err(fail)?;
    }
    for l in lines {
        let style = ShapeStyle::from(&l.color).stroke_width(if l.dashed { 1 } else { 2 });
        let drawn = if l.dashed {
            chart
                .draw_series(DashedLineSeries::new(l.points.iter().copied(), 6, 4, style))
                .map_err(fail)?
        } else {
            chart
                .draw_series(LineSeries::new(l.points.iter().copied(), style))
                .map_err(fail)?
        };
        if !l.label.is_empty() {
            let c = l.color;
            drawn
                .label(l.label.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c));
        }
    }
    if lines.iter().any(|l| !l.label.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()
            .map_err(fail)?;
    }
    Ok(())
}

fn figure(
    size: (u32, u32),
    grid: (usize, usize),
    title: &str,
    draw: &dyn Fn(&[Area<'_>]) -> Result<(), SimError>,
) -> Result<String, SimError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(fail)?;
        let areas = root.split_evenly(grid);
        draw(&areas)?;
        root.present().map_err(fail)?;
    }
    Ok(svg)
}

fn path_figure(scenario: &Scenario, outcome: &Outcome) -> Result<String, SimError> {
    let ticks = &outcome.ticks;
    let actual: Vec<(f64, f64, f64)> = thinned(ticks)
        .map(|t| (t.state.position.x, t.state.position.y, t.state.position.z))
        .collect();
    let desired: Vec<(f64, f64, f64)> = thinned(ticks)
        .map(|t| {
            let p = t.reference.position;
            (p.x, p.y, p.z)
        })
        .collect();
    let bounds = |k: usize| {
        actual
            .iter()
            .chain(&desired)
            .map(|p| [p.0, p.1, p.2][k])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    // One scale on all three axes, so the path is not distorted.
    let span = (0..3)
        .map(|k| {
            let (lo, hi) = bounds(k);
            hi - lo
        })
        .fold(0.1, f64::max)
        * 1.1;
    let range = |k: usize| {
        let (lo, hi) = bounds(k);
        let mid = 0.5 * (lo + hi);
        (mid - 0.5 * span)..(mid + 0.5 * span)
    };
    let title = format!("{}: path of P_s against the reference", scenario.name);
    figure((800, 700), (1, 1), &title, &|areas| {
        let mut chart = ChartBuilder::on(&areas[0])
            .margin(20)
            .build_cartesian_3d(range(0), range(2), range(1))
            .map_err(fail)?;
        chart.with_projection(|mut p| {
            p.pitch = 0.5;
            p.yaw = 0.6;
            p.scale = 0.8;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .x_formatter(&|x| format!("x {x:.2}"))
            .y_formatter(&|z| format!("z {z:.2}"))
            .z_formatter(&|y| format!("y {y:.2}"))
            .draw()
            .map_err(fail)?;
        chart
            .draw_series(DashedLineSeries::new(
                desired.iter().map(|p| (p.0, p.2, p.1)),
                6,
                4,
                ShapeStyle::from(&BLACK).stroke_width(1),
            ))
            .map_err(fail)?
            .label("reference")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK));
        let c = color(0);
        chart
            .draw_series(LineSeries::new(
                actual.iter().map(|p| (p.0, p.2, p.1)),
                ShapeStyle::from(&c).stroke_width(2),
            ))
            .map_err(fail)?
            .label("P_s")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(fail)?;
        Ok(())
    })
}

/// What every time-series figure shares.
struct Context<'a> {
    scenario: &'a Scenario,
    outcome: &'a Outcome,
    ticks: &'a [Tick],
    /// Event times, s.
    events: Vec<f64>,
    /// Agents.
    n: usize,
}

impl Context<'_> {
    fn title(&self, what: &str) -> String {
        format!("{}: {what}", self.scenario.name)
    }

    fn panel(
        &self,
        area: &Area<'_>,
        title: &str,
        y_label: &str,
        lines: &[Line],
    ) -> Result<(), SimError> {
        panel(
            area,
            title,
            y_label,
            self.scenario.duration,
            &self.events,
            lines,
        )
    }

    fn line(&self, label: impl Into<String>, color: RGBColor, f: impl Fn(&Tick) -> f64) -> Line {
        Line {
            label: label.into(),
            points: series(self.ticks, f),
            color,
            dashed: false,
        }
    }

    /// A dashed horizontal line at `y` over the whole run.
    fn level(&self, y: f64, color: RGBColor) -> Line {
        Line {
            label: String::new(),
            points: vec![(0.0, y), (self.scenario.duration, y)],
            color,
            dashed: true,
        }
    }
}

const XYZ: [&str; 3] = ["x", "y", "z"];

fn error_figure(c: &Context<'_>) -> Result<String, SimError> {
    let lines = |f: &dyn Fn(&Tick) -> nalgebra::Vector3<f64>| -> Vec<Line> {
        (0..3)
            .map(|k| c.line(XYZ[k], color(k), |t| f(t)[k]))
            .collect()
    };
    figure((900, 700), (2, 1), &c.title("composite error"), &|a| {
        c.panel(
            &a[0],
            "position error p − p_d",
            "m",
            &lines(&|t| t.tracking.position_error),
        )?;
        c.panel(
            &a[1],
            "attitude error e_R",
            "1",
            &lines(&|t| t.tracking.attitude_error),
        )
    })
}

fn estimates_figure(c: &Context<'_>) -> Result<String, SimError> {
    let title = c.title("parameter estimates (sum over living agents) against the truth");
    figure((1400, 800), (2, 5), &title, &|a| {
        for (j, p) in PARAMETERS.iter().enumerate() {
            let sum = c.line("", color(0), |t| {
                t.agents
                    .iter()
                    .filter(|x| x.alive)
                    .map(|x| x.estimates.a[j])
                    .sum()
            });
            let truth = Line {
                dashed: true,
                ..c.line("", BLACK, |t| t.truth[j])
            };
            c.panel(&a[j], p, "", &[sum, truth])?;
        }
        Ok(())
    })
}

fn points_figure(c: &Context<'_>) -> Result<String, SimError> {
    let title = c.title("estimates d̂_i of each vehicle's centre of mass against the truth d_i");
    figure((1400, 450), (1, 3), &title, &|a| {
        for k in 0..3 {
            let mut lines = Vec::new();
            for i in 0..c.n {
                lines.push(c.line(format!("agent {i}"), color(i), |t| {
                    t.agents[i].estimates.d[k]
                }));
                lines.push(c.level(c.outcome.points[i][k], color(i)));
            }
            c.panel(&a[k], &format!("d_{}", XYZ[k]), "m", &lines)?;
        }
        Ok(())
    })
}

/// `V` and each of its terms on a log scale, each in its own panel: a term that dominates the
/// total (a large grasp term under a small `Γ_d`) no longer hides the others' decay.
fn lyapunov_figure(c: &Context<'_>) -> Result<String, SimError> {
    let log = |v: f64| v.max(1e-15).log10();
    figure(
        (1200, 800),
        (2, 2),
        &c.title("Lyapunov function V and its terms (log10 J)"),
        &|a| {
            c.panel(
                &a[0],
                "V = kinetic + parameters + grasp",
                "log10 J",
                &[c.line("", color(0), |t| log(t.lyapunov.value()))],
            )?;
            c.panel(
                &a[1],
                "kinetic ½ sᵀ M s",
                "log10 J",
                &[c.line("", color(1), |t| log(t.lyapunov.kinetic))],
            )?;
            c.panel(
                &a[2],
                "parameters ½ ãᵀ (ΣΓ_a,i)⁻¹ ã",
                "log10 J",
                &[c.line("", color(2), |t| log(t.lyapunov.parameters))],
            )?;
            c.panel(
                &a[3],
                "grasp ½ Σ d̃_iᵀ Γ_d⁻¹ d̃_i",
                "log10 J",
                &[c.line("", color(3), |t| log(t.lyapunov.grasp))],
            )
        },
    )
}

fn commands_figure(c: &Context<'_>) -> Result<String, SimError> {
    let rows = c.n.div_ceil(2).max(1);
    let title = c.title("actuator commands as a fraction of their range (limits at 0 and 1)");
    figure((1400, 300 * rows as u32 + 40), (rows, 2), &title, &|a| {
        for (i, area) in a.iter().enumerate().take(c.n) {
            let (lo, hi) = &c.outcome.bounds[i];
            let mut lines: Vec<Line> = (0..lo.len())
                .map(|j| {
                    c.line(format!("u{j}"), color(j), |t| {
                        (t.agents[i].commands[j] - lo[j]) / (hi[j] - lo[j])
                    })
                })
                .collect();
            lines.extend([c.level(0.0, BLACK), c.level(1.0, BLACK)]);
            c.panel(area, &format!("agent {i}"), "fraction", &lines)?;
        }
        Ok(())
    })
}

/// Every figure: file name and SVG text, drawn on two threads (the machine's two cores).
pub fn figures(
    scenario: &Scenario,
    outcome: &Outcome,
) -> Result<Vec<(&'static str, String)>, SimError> {
    let c = Context {
        scenario,
        outcome,
        ticks: &outcome.ticks,
        events: outcome.events.iter().map(|e| e.0).collect(),
        n: outcome.ticks.first().map_or(0, |t| t.agents.len()),
    };
    type Draw = fn(&Context<'_>) -> Result<String, SimError>;
    let jobs: [(&'static str, Draw); 6] = [
        ("path.svg", |c| path_figure(c.scenario, c.outcome)),
        ("error.svg", error_figure),
        ("estimates.svg", estimates_figure),
        ("grasp.svg", points_figure),
        ("lyapunov.svg", lyapunov_figure),
        ("commands.svg", commands_figure),
    ];
    let render = |parity: usize| -> Vec<(usize, &'static str, Result<String, SimError>)> {
        jobs.iter()
            .enumerate()
            .filter(|(i, _)| i % 2 == parity)
            .map(|(i, (name, draw))| (i, *name, draw(&c)))
            .collect()
    };
    let (mut done, other) = std::thread::scope(|scope| {
        let other = scope.spawn(|| render(1));
        (render(0), other.join())
    });
    done.extend(other.map_err(|_| fail("a plotting thread panicked"))?);
    done.sort_by_key(|(i, _, _)| *i);
    done.into_iter()
        .map(|(_, name, svg)| svg.map(|svg| (name, svg)))
        .collect()
}
