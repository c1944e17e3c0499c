//! The paper's figure panels as SVG (`cotransport-plot`, as every figure of the workspace): the
//! 3-D path against the reference, the composite error, the parameter and vehicle-point estimates
//! against the truth, `V(t)` and each of its terms (log scale), and the actuator commands against
//! their limits. Events are marked by grey vertical lines; truths are dashed. Series are thinned
//! to at most [`MAX_POINTS`] points.

use cotransport_plot::plotters::prelude::*;
use cotransport_plot::{Axis, GREY, Mark, Panel, PlotError, color, legend, legend_key};

use super::columns::PARAMETERS;
use crate::error::SimError;
use crate::mission::{Outcome, Tick};
use crate::scenario::Scenario;

/// Largest number of points drawn per series.
pub const MAX_POINTS: usize = 800;

fn fail(e: impl std::fmt::Display) -> SimError {
    SimError::Invalid {
        field: "plot".into(),
        reason: e.to_string(),
    }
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

/// A titled figure of `size` px whose `grid` cells hold `panels`, row by row.
fn figure(
    size: (u32, u32),
    grid: (usize, usize),
    title: &str,
    panels: &[Panel],
) -> Result<String, SimError> {
    cotransport_plot::svg(size, Some(title), grid, panels).map_err(fail)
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
    cotransport_plot::svg_with((800, 700), Some(&title), (1, 1), |areas| {
        let mut chart = ChartBuilder::on(&areas[0])
            .margin(20)
            .build_cartesian_3d(range(0), range(2), range(1))
            .map_err(plot_fail)?;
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
            .map_err(plot_fail)?;
        chart
            .draw_series(DashedLineSeries::new(
                desired.iter().map(|p| (p.0, p.2, p.1)),
                6,
                4,
                ShapeStyle::from(&BLACK).stroke_width(1),
            ))
            .map_err(plot_fail)?
            .label("reference")
            .legend(legend_key(BLACK));
        let c = color(0);
        chart
            .draw_series(LineSeries::new(
                actual.iter().map(|p| (p.0, p.2, p.1)),
                ShapeStyle::from(&c).stroke_width(2),
            ))
            .map_err(plot_fail)?
            .label("P_s")
            .legend(legend_key(c));
        legend(&mut chart)
    })
    .map_err(fail)
}

fn plot_fail(e: impl std::fmt::Display) -> PlotError {
    PlotError(e.to_string())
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

    /// A panel over the whole run (t in s), the events as grey rules.
    fn panel(&self, caption: &str, y_desc: &str, lines: Vec<Mark>) -> Panel {
        Panel::new(caption)
            .x_axis("t [s]", (0.0, self.scenario.duration))
            .y_axis_desc(y_desc)
            .marks(self.events.iter().map(|t| Mark::rule(Axis::X, *t, GREY)))
            .marks(lines)
    }

    /// A solid line of `f` over the run.
    fn line(&self, label: impl Into<String>, color: RGBColor, f: impl Fn(&Tick) -> f64) -> Mark {
        Mark::line(series(self.ticks, f), color).label(label)
    }

    /// A dashed horizontal line at `y` over the whole run.
    fn level(&self, y: f64, color: RGBColor) -> Mark {
        Mark::dashed(vec![(0.0, y), (self.scenario.duration, y)], color)
    }
}

const XYZ: [&str; 3] = ["x", "y", "z"];

fn error_figure(c: &Context<'_>) -> Result<String, SimError> {
    let lines = |f: &dyn Fn(&Tick) -> nalgebra::Vector3<f64>| -> Vec<Mark> {
        (0..3)
            .map(|k| c.line(XYZ[k], color(k), |t| f(t)[k]))
            .collect()
    };
    let panels = [
        c.panel(
            "position error p − p_d",
            "m",
            lines(&|t| t.tracking.position_error),
        ),
        c.panel(
            "attitude error e_R",
            "1",
            lines(&|t| t.tracking.attitude_error),
        ),
    ];
    figure((900, 700), (2, 1), &c.title("composite error"), &panels)
}

fn estimates_figure(c: &Context<'_>) -> Result<String, SimError> {
    let title = c.title("parameter estimates (sum over living agents) against the truth");
    let panels: Vec<Panel> = PARAMETERS
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let sum = c.line("", color(0), |t| {
                t.agents
                    .iter()
                    .filter(|x| x.alive)
                    .map(|x| x.estimates.a[j])
                    .sum()
            });
            let truth = Mark::dashed(series(c.ticks, |t| t.truth[j]), BLACK);
            c.panel(p, "", vec![sum, truth])
        })
        .collect();
    figure((1400, 800), (2, 5), &title, &panels)
}

fn points_figure(c: &Context<'_>) -> Result<String, SimError> {
    let title = c.title("estimates d̂_i of each vehicle's centre of mass against the truth d_i");
    let panels: Vec<Panel> = (0..3)
        .map(|k| {
            let lines = (0..c.n)
                .flat_map(|i| {
                    [
                        c.line(format!("agent {i}"), color(i), |t| {
                            t.agents[i].estimates.d[k]
                        }),
                        c.level(c.outcome.points[i][k], color(i)),
                    ]
                })
                .collect();
            c.panel(&format!("d_{}", XYZ[k]), "m", lines)
        })
        .collect();
    figure((1400, 450), (1, 3), &title, &panels)
}

/// `V` and each of its terms on a log scale, each in its own panel: a term that dominates the
/// total (a large grasp term under a small `Γ_d`) no longer hides the others' decay.
fn lyapunov_figure(c: &Context<'_>) -> Result<String, SimError> {
    let log = |v: f64| v.max(1e-15).log10();
    type Term = (&'static str, fn(&Tick) -> f64);
    let terms: [Term; 4] = [
        ("V = kinetic + parameters + grasp", |t| t.lyapunov.value()),
        ("kinetic ½ sᵀ M s", |t| t.lyapunov.kinetic),
        ("parameters ½ ãᵀ (ΣΓ_a,i)⁻¹ ã", |t| {
            t.lyapunov.parameters
        }),
        ("grasp ½ Σ d̃_iᵀ Γ_d⁻¹ d̃_i", |t| t.lyapunov.grasp),
    ];
    let panels: Vec<Panel> = terms
        .iter()
        .enumerate()
        .map(|(k, (caption, f))| {
            c.panel(
                caption,
                "log10 J",
                vec![c.line("", color(k), |t| log(f(t)))],
            )
        })
        .collect();
    figure(
        (1200, 800),
        (2, 2),
        &c.title("Lyapunov function V and its terms (log10 J)"),
        &panels,
    )
}

fn commands_figure(c: &Context<'_>) -> Result<String, SimError> {
    let rows = c.n.div_ceil(2).max(1);
    let title = c.title("actuator commands as a fraction of their range (limits at 0 and 1)");
    let panels: Vec<Panel> = (0..c.n)
        .map(|i| {
            let (lo, hi) = &c.outcome.bounds[i];
            let mut lines: Vec<Mark> = (0..lo.len())
                .map(|j| {
                    c.line(format!("u{j}"), color(j), |t| {
                        (t.agents[i].commands[j] - lo[j]) / (hi[j] - lo[j])
                    })
                })
                .collect();
            lines.extend([c.level(0.0, BLACK), c.level(1.0, BLACK)]);
            c.panel(&format!("agent {i}"), "fraction", lines)
        })
        .collect();
    figure((1400, 300 * rows as u32 + 40), (rows, 2), &title, &panels)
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
