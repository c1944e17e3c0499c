//! The paper's figure panels as SVG (plotters, no fonts needed): the 3-D path against the
//! reference, the composite error, the parameter and grasp-point estimates against the truth,
//! `V(t)`, and the actuator commands against their limits. Events are marked by grey vertical
//! lines; truths are dashed. Series are thinned to at most [`MAX_POINTS`] points.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::summary::PARAMETERS;
use crate::SimError;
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
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..duration, lo..hi)
        .map_err(fail)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_label)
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

/// Every figure: file name and SVG text.
pub fn figures(
    scenario: &Scenario,
    outcome: &Outcome,
) -> Result<Vec<(&'static str, String)>, SimError> {
    let ticks = &outcome.ticks;
    let d = scenario.duration;
    let events: Vec<f64> = outcome.events.iter().map(|e| e.0).collect();
    let name = &scenario.name;
    let n = ticks.first().map_or(0, |t| t.agents.len());
    let xyz = ["x", "y", "z"];

    let error = || {
        figure(
            (900, 700),
            (2, 1),
            &format!("{name}: composite error"),
            &|a| {
                let lines = |f: &dyn Fn(&Tick) -> nalgebra::Vector3<f64>| -> Vec<Line> {
                    (0..3)
                        .map(|k| Line {
                            label: xyz[k].into(),
                            points: series(ticks, |t| f(t)[k]),
                            color: color(k),
                            dashed: false,
                        })
                        .collect()
                };
                panel(
                    &a[0],
                    "position error p − p_d",
                    "m",
                    d,
                    &events,
                    &lines(&|t| t.tracking.position_error),
                )?;
                panel(
                    &a[1],
                    "attitude error e_R",
                    "rad",
                    d,
                    &events,
                    &lines(&|t| t.tracking.attitude_error),
                )
            },
        )
    };

    let estimates = || {
        figure(
            (1400, 800),
            (2, 5),
            &format!("{name}: parameter estimates (sum over living agents) against the truth"),
            &|a| {
                for (j, p) in PARAMETERS.iter().enumerate() {
                    let est = series(ticks, |t| {
                        t.agents
                            .iter()
                            .filter(|x| x.alive)
                            .map(|x| x.estimates.a[j])
                            .sum()
                    });
                    let truth = series(ticks, |t| t.truth[j]);
                    panel(
                        &a[j],
                        p,
                        "",
                        d,
                        &events,
                        &[
                            Line {
                                label: String::new(),
                                points: est,
                                color: color(0),
                                dashed: false,
                            },
                            Line {
                                label: String::new(),
                                points: truth,
                                color: BLACK,
                                dashed: true,
                            },
                        ],
                    )?;
                }
                Ok(())
            },
        )
    };

    let grasp = || {
        figure(
            (1400, 450),
            (1, 3),
            &format!("{name}: grasp-point estimates d̂_i against the truth d_i"),
            &|a| {
                for k in 0..3 {
                    let mut lines = Vec::new();
                    for i in 0..n {
                        lines.push(Line {
                            label: format!("agent {i}"),
                            points: series(ticks, |t| t.agents[i].estimates.d[k]),
                            color: color(i),
                            dashed: false,
                        });
                        let truth = outcome.points[i][k];
                        lines.push(Line {
                            label: String::new(),
                            points: vec![(0.0, truth), (d, truth)],
                            color: color(i),
                            dashed: true,
                        });
                    }
                    panel(&a[k], &format!("d_{}", xyz[k]), "m", d, &events, &lines)?;
                }
                Ok(())
            },
        )
    };

    let lyapunov = || {
        figure(
            (900, 700),
            (2, 1),
            &format!("{name}: Lyapunov function"),
            &|a| {
                let v = Line {
                    label: "V".into(),
                    points: series(ticks, |t| t.lyapunov.value()),
                    color: color(0),
                    dashed: false,
                };
                panel(&a[0], "V(t)", "J", d, &events, &[v])?;
                let k = Line {
                    label: "log10 ½ sᵀMs".into(),
                    points: series(ticks, |t| t.lyapunov.kinetic.max(1e-15).log10()),
                    color: color(1),
                    dashed: false,
                };
                panel(&a[1], "kinetic term", "log10 J", d, &events, &[k])
            },
        )
    };

    let rows = n.div_ceil(2).max(1);
    let commands = || {
        figure(
            (1400, 300 * rows as u32 + 40),
            (rows, 2),
            &format!("{name}: actuator commands as a fraction of their range (limits at 0 and 1)"),
            &|a| {
                for (i, area) in a.iter().enumerate().take(n) {
                    let (lo, hi) = &outcome.bounds[i];
                    let mut lines: Vec<Line> = (0..lo.len())
                        .map(|j| Line {
                            label: format!("u{j}"),
                            points: series(ticks, |t| {
                                (t.agents[i].commands[j] - lo[j]) / (hi[j] - lo[j])
                            }),
                            color: color(j),
                            dashed: false,
                        })
                        .collect();
                    for limit in [0.0, 1.0] {
                        lines.push(Line {
                            label: String::new(),
                            points: vec![(0.0, limit), (d, limit)],
                            color: BLACK,
                            dashed: true,
                        });
                    }
                    panel(area, &format!("agent {i}"), "fraction", d, &events, &lines)?;
                }
                Ok(())
            },
        )
    };

    type Job<'a> = (
        &'static str,
        Box<dyn Fn() -> Result<String, SimError> + Sync + 'a>,
    );
    let jobs: Vec<Job<'_>> = vec![
        ("path.svg", Box::new(|| path_figure(scenario, outcome))),
        ("error.svg", Box::new(error)),
        ("estimates.svg", Box::new(estimates)),
        ("grasp.svg", Box::new(grasp)),
        ("lyapunov.svg", Box::new(lyapunov)),
        ("commands.svg", Box::new(commands)),
    ];
    // Two threads (the machine's two cores), each drawing every other figure.
    let render = |parity: usize| -> Vec<(usize, &'static str, Result<String, SimError>)> {
        jobs.iter()
            .enumerate()
            .filter(|(i, _)| i % 2 == parity)
            .map(|(i, (name, job))| (i, *name, job()))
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
