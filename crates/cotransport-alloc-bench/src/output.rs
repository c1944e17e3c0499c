//! What a run writes: the table (one row per case, class and method) as Parquet and CSV with its
//! column dictionary, the settings, a Markdown summary and the Dolan–Moré performance profiles.
//!
//! Two runs of the same suite on the same build write the same bytes in `results.csv` and
//! `results.parquet` apart from the three timing columns (`time_median_ns`, `time_p99_ns`,
//! `time_mean_ns`), and the same `suite.json` and `columns.json`; `summary.md` and
//! `profiles.svg` are made of timings and differ.
//!
//! **Performance profile** (Dolan & Moré 2002): for each problem `p` (a case, class and wrench)
//! and method `s`, the ratio `r_{p,s} = t_{p,s} / min_s t_{p,s}` of its solve time to the
//! fastest method's, taken as infinite when `s`'s answer is not exact; `ρ_s(τ)` is the fraction
//! of problems with `r_{p,s} ≤ τ`. `ρ_s(1)` is how often `s` is the fastest exact method,
//! `ρ_s(∞)` how often it is exact at all. Problems no method solves exactly are left out.

use std::fmt::Write as _;
use std::path::Path;

use cotransport_plot::{Mark, Panel, color, svg};
use cotransport_sweep::Table;
use cotransport_sweep::table::{Column, Data};

use crate::{BenchError, Class, How, Report, Row};

fn col(name: &str, unit: &str, description: &str, data: Data) -> Column {
    Column {
        name: name.to_owned(),
        unit: unit.to_owned(),
        description: description.to_owned(),
        nullable: matches!(&data, Data::Float(v) if v.iter().any(Option::is_none)),
        data,
    }
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The names of the columns that hold timings (the only ones that differ between two runs).
pub const TIMING_COLUMNS: [&str; 3] = ["time_median_ns", "time_p99_ns", "time_mean_ns"];

fn fnv(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

impl Report {
    /// The settings and method list as JSON (`suite.json`).
    pub fn suite_json(&self) -> String {
        let classes: Vec<serde_json::Value> = self
            .suite
            .classes
            .iter()
            .map(|c| serde_json::json!({"name": c.name(), "description": c.description()}))
            .collect();
        let value = serde_json::json!({
            "suite": self.suite,
            "classes": classes,
            "methods": self.methods,
            "faults": "each vehicle as it is, with actuator 0 lost (held at zero) and with actuator 0 stuck at the middle of its range; the faulted actuator's wrench is taken off every desired wrench",
            "wrench_units": "N and N m, vehicle frame, about the vehicle's centre of mass",
            "objective": "J(u) = |W_w (B u - w)|^2 + eps |W_u (u - u_pref)|^2, default weights (dimensionless)",
            "reference": format!(
                "closed form when the unconstrained minimizer is in the box; else all 3^k active sets for k <= {}; else a method's bound pattern solved again and certified by its KKT conditions to {} round-off units",
                crate::reference::ENUMERATE_MAX,
                crate::reference::KKT_UNITS
            ),
            "exact": "J - J* <= gap_rtol J* + J's round-off and no command outside its range by more than bound_rtol of the range",
        });
        serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"
    }

    /// The table: one row per case, class and method.
    pub fn table(&self) -> Table {
        let rows = &self.rows;
        let text = |f: fn(&Row) -> String| Data::Text(rows.iter().map(|r| Some(f(r))).collect());
        let int =
            |f: &dyn Fn(&Row) -> usize| Data::Int(rows.iter().map(|r| Some(f(r) as i64)).collect());
        let float =
            |f: &dyn Fn(&Row) -> f64| Data::Float(rows.iter().map(|r| finite(f(r))).collect());
        let count =
            |how: How| move |r: &Row| r.references.iter().filter(|h| **h == Some(how)).count();
        let ran = |r: &Row| r.refused.is_empty();
        let columns = vec![
            col(
                "case",
                "",
                "the vehicle and its fault (vehicle, vehicle/lost-j, vehicle/stuck-j)",
                text(|r| r.case.clone()),
            ),
            col(
                "vehicle",
                "",
                "the vehicle's name",
                text(|r| r.vehicle.clone()),
            ),
            col(
                "fault",
                "",
                "none, lost-j (actuator j held at zero), stuck-j (held at the middle of its range)",
                text(|r| r.fault.clone()),
            ),
            col(
                "actuators",
                "1",
                "working actuators (the problem's variables)",
                int(&|r| r.actuators),
            ),
            col(
                "rank",
                "1",
                "rank of the working actuators' effectiveness matrix",
                int(&|r| r.rank),
            ),
            col(
                "class",
                "",
                "where the wrenches lie: interior, facet, outside, far, ticks (suite.json)",
                text(|r| r.class.name().to_owned()),
            ),
            col(
                "source",
                "",
                "drawn, or the mission the ticks were recorded from",
                text(|r| r.source.clone()),
            ),
            col(
                "method",
                "",
                "the allocation method",
                text(|r| r.method.clone()),
            ),
            col(
                "refused",
                "",
                "why the method did not run on this case (empty when it ran)",
                text(|r| r.refused.clone()),
            ),
            col(
                "wrenches",
                "1",
                "problems in the row",
                int(&|r| r.references.len()),
            ),
            col(
                "closed_form",
                "1",
                "problems whose reference is the unconstrained minimizer, in the box",
                int(&count(How::ClosedForm)),
            ),
            col(
                "enumerated",
                "1",
                "problems whose reference is the best of all 3^k active sets",
                int(&count(How::Enumerated)),
            ),
            col(
                "certified",
                "1",
                "problems whose reference is a KKT-certified bound pattern",
                int(&count(How::Certified)),
            ),
            col(
                "exact",
                "1",
                "answers within gap_rtol of the reference and inside the bounds",
                int(&|r| r.exact()),
            ),
            col(
                "failed",
                "1",
                "solves that fell back or returned a non-finite command",
                int(&|r| r.failed()),
            ),
            col(
                "gap_rel_median",
                "1",
                "median of (J - J*) / J* over referenced problems",
                float(&|r| r.gap_quantile(0.5)),
            ),
            col(
                "gap_rel_max",
                "1",
                "largest (J - J*) / J*",
                float(&|r| r.max_of(|s| s.gap_rel)),
            ),
            col(
                "residual_excess_max",
                "N|N m",
                "largest |W_w (B u - w)| - |W_w (B u* - w)|: wrench left unrealised beyond the least possible (unit axis weights: N and N m together)",
                float(&|r| r.max_of(|s| s.residual_excess)),
            ),
            col(
                "violation_max",
                "1",
                "largest distance of a command outside its range, fraction of the range",
                float(&|r| r.max_of(|s| s.violation)),
            ),
            col(
                "iterations_mean",
                "1",
                "mean of the method's iterations per solve",
                float(&|r| {
                    if ran(r) {
                        r.scores
                            .iter()
                            .map(|s| f64::from(s.iterations))
                            .sum::<f64>()
                            / r.scores.len().max(1) as f64
                    } else {
                        f64::NAN
                    }
                }),
            ),
            col(
                "time_median_ns",
                "ns",
                "median wall time of one solve (an Instant pair around solve_into; the clock's own part is in summary.md)",
                float(&|r| r.time_quantile(0.5)),
            ),
            col(
                "time_p99_ns",
                "ns",
                "99th percentile (nearest rank) of the solve times",
                float(&|r| r.time_quantile(0.99)),
            ),
            col(
                "time_mean_ns",
                "ns",
                "mean solve time",
                float(&|r| {
                    if ran(r) {
                        r.scores.iter().map(|s| s.time_ns).sum::<f64>()
                            / r.scores.len().max(1) as f64
                    } else {
                        f64::NAN
                    }
                }),
            ),
        ];
        Table {
            columns,
            runs: (0..rows.len() as u64).collect(),
            hash: format!("{:016x}", fnv(&self.suite_json())),
        }
    }

    /// The rows of one method, case and class.
    fn find(&self, case: &str, class: Class, method: &str) -> Option<&Row> {
        self.rows
            .iter()
            .find(|r| r.case == case && r.class == class && r.method == method)
    }

    /// The case names in order.
    fn case_names(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for r in &self.rows {
            if !out.contains(&r.case.as_str()) {
                out.push(&r.case);
            }
        }
        out
    }

    /// The Markdown summary: exactness per method and class, median and p99 solve times per
    /// case and class, and ours over each peer.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let suite = &self.suite;
        let cases = self.case_names();
        let _ = writeln!(
            s,
            "# Allocation benchmark\n\nSeed {}, {} wrenches per case and class, {} cases, {} methods; {:.1} s wall. Times are one `Instant` pair around each solve, whose clock costs {:.0} ns here (included). Exact: `J − J* ≤ {:e} J* + J's round-off`, commands within {:e} of their range.\n",
            suite.seed,
            suite.wrenches,
            cases.len(),
            self.methods.len(),
            self.wall_s,
            self.clock_ns,
            suite.gap_rtol,
            suite.bound_rtol
        );
        let _ = writeln!(s, "## Exact answers (share of referenced problems)\n");
        let _ = write!(s, "| method |");
        for c in &suite.classes {
            let _ = write!(s, " {} |", c.name());
        }
        let _ = writeln!(
            s,
            " all | failed | worst gap (J − J*)/J* | worst bound violation |"
        );
        let _ = writeln!(
            s,
            "|---|{}---|---|---|---|",
            "---|".repeat(suite.classes.len())
        );
        for m in &self.methods {
            let rows: Vec<&Row> = self.rows.iter().filter(|r| &r.method == m).collect();
            let share = |rs: &[&&Row]| {
                let (e, n) = rs.iter().fold((0, 0), |(e, n), r| {
                    (
                        e + r.exact(),
                        n + if r.refused.is_empty() {
                            r.referenced()
                        } else {
                            0
                        },
                    )
                });
                if n == 0 {
                    "—".to_owned()
                } else {
                    format!("{:.1} %", 100.0 * e as f64 / n as f64)
                }
            };
            let _ = write!(s, "| {m} |");
            for c in &suite.classes {
                let rs: Vec<&&Row> = rows.iter().filter(|r| r.class == *c).collect();
                let _ = write!(s, " {} |", share(&rs));
            }
            let all: Vec<&&Row> = rows.iter().collect();
            let failed: usize = rows.iter().map(|r| r.failed()).sum();
            let gap = rows
                .iter()
                .map(|r| r.max_of(|x| x.gap_rel))
                .fold(f64::NAN, f64::max);
            let viol = rows
                .iter()
                .map(|r| r.max_of(|x| x.violation))
                .fold(f64::NAN, f64::max);
            let _ = writeln!(s, " {} | {failed} | {gap:.2e} | {viol:.2e} |", share(&all));
        }
        let refused: Vec<String> = self
            .rows
            .iter()
            .filter(|r| !r.refused.is_empty() && r.class == suite.classes[0])
            .map(|r| format!("- {} on {}: {}", r.method, r.case, r.refused))
            .collect();
        if !refused.is_empty() || !self.notes.is_empty() {
            let _ = writeln!(s, "\nNot run:\n");
            for line in refused.iter().chain(&self.notes) {
                let line = if line.starts_with("- ") {
                    line.clone()
                } else {
                    format!("- {line}")
                };
                let _ = writeln!(s, "{line}");
            }
        }
        for (title, q) in [("Median", 0.5), ("99th percentile of the", 0.99)] {
            let _ = writeln!(s, "\n## {title} solve time (ns)\n");
            let _ = write!(s, "| case | class |");
            for m in &self.methods {
                let _ = write!(s, " {m} |");
            }
            let _ = writeln!(s, "\n|---|---|{}", "---|".repeat(self.methods.len()));
            for case in &cases {
                for &class in &suite.classes {
                    if self.find(case, class, &self.methods[0]).is_none() {
                        continue;
                    }
                    let _ = write!(s, "| {case} | {} |", class.name());
                    for m in &self.methods {
                        let t = self
                            .find(case, class, m)
                            .map_or(f64::NAN, |r| r.time_quantile(q));
                        let _ = if t.is_finite() {
                            write!(s, " {t:.0} |")
                        } else {
                            write!(s, " — |")
                        };
                    }
                    let _ = writeln!(s);
                }
            }
        }
        let ours = "active-set";
        let peers: Vec<&String> = self.methods.iter().filter(|m| *m != ours).collect();
        if self.methods.iter().any(|m| m == ours) && !peers.is_empty() {
            let _ = writeln!(
                s,
                "\n## Each method's median time over the active set's (above 1: the active set is faster)\n"
            );
            let _ = write!(s, "| case | class |");
            for m in &peers {
                let _ = write!(s, " {m} |");
            }
            let _ = writeln!(s, "\n|---|---|{}", "---|".repeat(peers.len()));
            for case in &cases {
                for &class in &suite.classes {
                    let Some(base) = self.find(case, class, ours) else {
                        continue;
                    };
                    let t0 = base.time_quantile(0.5);
                    let _ = write!(s, "| {case} | {} |", class.name());
                    for m in &peers {
                        let t = self
                            .find(case, class, m)
                            .map_or(f64::NAN, |r| r.time_quantile(0.5));
                        let _ = if t.is_finite() {
                            write!(s, " {:.2}× |", t / t0)
                        } else {
                            write!(s, " — |")
                        };
                    }
                    let _ = writeln!(s);
                }
            }
        }
        s
    }

    /// `ρ_s(τ)` at `taus` for every method, over the problems of `classes` (module docs).
    pub fn profile(&self, classes: &[Class], taus: &[f64]) -> Vec<(String, Vec<f64>)> {
        // Per problem (case, class, wrench): each method's time if exact, else ∞.
        let mut problems: Vec<Vec<f64>> = Vec::new();
        for case in self.case_names() {
            for &class in classes {
                let rows: Vec<Option<&Row>> = self
                    .methods
                    .iter()
                    .map(|m| self.find(case, class, m))
                    .collect();
                let Some(n) = rows.iter().flatten().map(|r| r.references.len()).max() else {
                    continue;
                };
                for p in 0..n {
                    problems.push(
                        rows.iter()
                            .map(|r| {
                                r.and_then(|r| r.scores.get(p))
                                    .filter(|s| s.exact)
                                    .map_or(f64::INFINITY, |s| s.time_ns)
                            })
                            .collect(),
                    );
                }
            }
        }
        problems.retain(|t| t.iter().any(|v| v.is_finite()));
        let best: Vec<f64> = problems
            .iter()
            .map(|t| t.iter().copied().fold(f64::INFINITY, f64::min))
            .collect();
        self.methods
            .iter()
            .enumerate()
            .map(|(s, m)| {
                let ratios: Vec<f64> = problems.iter().zip(&best).map(|(t, b)| t[s] / b).collect();
                let n = ratios.len().max(1) as f64;
                let rho = taus
                    .iter()
                    .map(|tau| ratios.iter().filter(|r| **r <= *tau).count() as f64 / n)
                    .collect();
                (m.clone(), rho)
            })
            .collect()
    }

    /// The performance profiles as SVG: one panel per class and one over every problem.
    pub fn profiles_svg(&self) -> Result<String, BenchError> {
        let taus: Vec<f64> = (0..=120).map(|i| 2f64.powf(f64::from(i) / 10.0)).collect();
        let mut groups: Vec<(String, Vec<Class>)> = self
            .suite
            .classes
            .iter()
            .map(|c| (c.name().to_owned(), vec![*c]))
            .collect();
        groups.push(("every class".to_owned(), self.suite.classes.clone()));
        let panels: Vec<Panel> = groups
            .iter()
            .map(|(name, classes)| {
                let mut panel = Panel::new(format!(
                    "{name}: share of problems solved exactly within τ × the fastest"
                ))
                .x_axis(
                    "log₂ τ (solve time over the fastest exact method's)",
                    (0.0, 12.0),
                )
                .y_axis("ρ(τ)", (0.0, 1.0));
                for (i, (m, rho)) in self.profile(classes, &taus).into_iter().enumerate() {
                    let points = taus.iter().zip(&rho).map(|(t, r)| (t.log2(), *r)).collect();
                    panel = panel.mark(Mark::line(points, color(i)).label(m));
                }
                panel
            })
            .collect();
        let cols = 3;
        let rows = panels.len().div_ceil(cols);
        svg(
            (1500, 450 * rows as u32),
            Some(&format!(
                "Performance profiles (Dolan–Moré) of the allocation methods, seed {}, {} wrenches per case and class",
                self.suite.seed, self.suite.wrenches
            )),
            (rows, cols),
            &panels,
        )
        .map_err(|e| BenchError::Invalid {
            field: "profiles.svg".into(),
            reason: e.0,
        })
    }

    /// Writes `results.parquet`, `results.csv`, `columns.json`, `suite.json`, `summary.md` and
    /// `profiles.svg` into `dir` (created if missing), each file whole or not at all.
    pub fn write(&self, dir: &Path) -> Result<(), BenchError> {
        let fail = |what: &str, e: String| BenchError::Invalid {
            field: what.to_owned(),
            reason: e,
        };
        std::fs::create_dir_all(dir)
            .map_err(|e| fail(&dir.display().to_string(), e.to_string()))?;
        let table = self.table();
        let parquet = table
            .to_parquet()
            .map_err(|e| fail("results.parquet", e.to_string()))?;
        let csv = table
            .to_csv()
            .map_err(|e| fail("results.csv", e.to_string()))?;
        let svg = self.profiles_svg()?;
        for (name, bytes) in [
            ("results.parquet", parquet),
            ("results.csv", csv),
            ("columns.json", table.dictionary_json().into_bytes()),
            ("suite.json", self.suite_json().into_bytes()),
            ("summary.md", self.markdown().into_bytes()),
            ("profiles.svg", svg.into_bytes()),
        ] {
            cotransport_alloc::files::write_atomic(&dir.join(name), &bytes)
                .map_err(|e| fail(name, e.to_string()))?;
        }
        Ok(())
    }
}
