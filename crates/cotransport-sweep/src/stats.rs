//! Success rates per parameter value or bin, with Wilson score intervals.
//!
//! The rate of a group is `held / (runs − refused − uncarriable)`: a refused run never flew, nor
//! did one the team oracle found uncarriable (hover or reference test), so neither says
//! anything about holding the payload; a diverged run counts as lost.

use serde::Serialize;

use crate::param::{Grouping, Param};
use crate::row::{Metrics, Row, Status};
use crate::spec::Sweep;

/// Counts of rows by status: a folder's, a group's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Counts {
    /// Rows.
    pub runs: u64,
    /// Held.
    pub held: u64,
    /// Lost.
    pub lost: u64,
    /// Diverged.
    pub diverged: u64,
    /// Refused.
    pub refused: u64,
    /// Uncarriable (the team oracle's hover or reference test: not flown).
    pub uncarriable: u64,
}

impl Counts {
    /// The counts of `rows`.
    pub fn of<'a>(rows: impl IntoIterator<Item = &'a Row>) -> Self {
        let mut counts = Self::default();
        for r in rows {
            counts.runs += 1;
            *match r.status {
                Status::Held => &mut counts.held,
                Status::Lost => &mut counts.lost,
                Status::Diverged => &mut counts.diverged,
                Status::Refused => &mut counts.refused,
                Status::Uncarriable => &mut counts.uncarriable,
            } += 1;
        }
        counts
    }

    /// Runs the rate counts: all but the refused and the uncarriable.
    pub fn tried(&self) -> u64 {
        self.runs - self.refused - self.uncarriable
    }

    /// Runs that did not hold for a reason of their own (diverged or refused).
    pub fn errors(&self) -> u64 {
        self.diverged + self.refused
    }
}

/// The normal quantile of a two-sided 95 % interval, `Φ⁻¹(0.975)`.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval `[low, high]` of `k` successes in `n` trials at normal quantile
/// `z`: `(p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n)`. `[0, 1]` when `n = 0`.
pub fn wilson(k: u64, n: u64, z: f64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// One group of runs: a parameter value, or a bin of a drawn real.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    /// The value (or the bin as `[low, high)`; the last bin, which holds its top edge, as
    /// `[low, high]`), as text.
    pub value: String,
    /// For a bin, its bounds.
    pub bin: Option<[f64; 2]>,
    /// Its runs by status (in `summary.json` as the group's own keys `runs`, `held`, `lost`,
    /// `diverged`, `refused`, `uncarriable`; refused and uncarriable runs are not counted in
    /// the rate).
    #[serde(flatten)]
    pub counts: Counts,
    /// Of the finished runs, those with a feasible saturation verdict.
    pub feasible: u64,
    /// `held / (runs − refused − uncarriable)`; `None` if no run flew.
    pub rate: Option<f64>,
    /// `feasible / (runs − refused − uncarriable)`; `None` if no run flew.
    pub feasible_rate: Option<f64>,
    /// 95 % Wilson interval of the feasible rate.
    pub feasible_wilson95: [f64; 2],
    /// Finished runs in which an event happened (an agent lost, say), and of those the ones
    /// with a feasible verdict.
    pub with_event: [u64; 2],
    /// Ticks after the first second, summed over the finished runs, short by physics (the
    /// team oracle: no split could realise the team's total); `None` without the oracle.
    pub ticks_short_physics: Option<u64>,
    /// Ticks after the first second, summed over the finished runs, short because of the split
    /// (a split existed, an agent went short), and of those the ones more than 0.5 s after
    /// every event; `None` without the oracle.
    pub ticks_short_split: Option<[u64; 2]>,
    /// Largest relative shortfall of any agent after the first second, over the finished runs.
    pub worst_shortfall: f64,
    /// Largest `|p − p_d|` over the end phase of the runs with an event (the peak error after
    /// it), m; `None` if no run had one.
    pub peak_after_event_m: Option<f64>,
    /// 95 % Wilson interval of the rate.
    pub wilson95: [f64; 2],
}

/// The groups of one varied entry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Breakdown {
    /// The entry's column.
    pub parameter: String,
    /// Whether the groups are bins of a drawn real.
    pub binned: bool,
    /// The groups, in the order of the entry's values (or bins).
    pub groups: Vec<Group>,
}

fn group(value: String, bin: Option<[f64; 2]>, rows: &[&Row]) -> Group {
    let counts = Counts::of(rows.iter().copied());
    let (held, tried) = (counts.held, counts.tried());
    let feasible = rows
        .iter()
        .filter(|r| r.metrics.as_ref().is_some_and(|m| m.feasible))
        .count() as u64;
    let metrics: Vec<&Metrics> = rows.iter().filter_map(|r| r.metrics.as_ref()).collect();
    let evented: Vec<&&Metrics> = metrics.iter().filter(|m| m.phases > 1).collect();
    let oracle = !metrics.is_empty() && metrics.iter().all(|m| m.ticks_short_split.is_some());
    let sum = |f: fn(&Metrics) -> Option<u64>| metrics.iter().filter_map(|m| f(m)).sum::<u64>();
    Group {
        with_event: [
            evented.len() as u64,
            evented.iter().filter(|m| m.feasible).count() as u64,
        ],
        ticks_short_physics: oracle.then(|| sum(|m| m.ticks_short_physics)),
        ticks_short_split: oracle.then(|| {
            [
                sum(|m| m.ticks_short_split),
                sum(|m| m.ticks_short_split_late),
            ]
        }),
        worst_shortfall: metrics
            .iter()
            .map(|m| m.worst_shortfall)
            .fold(0.0, f64::max),
        peak_after_event_m: evented
            .iter()
            .map(|m| m.end_position_max_m)
            .reduce(f64::max),
        value,
        bin,
        counts,
        feasible,
        rate: (tried > 0).then(|| held as f64 / tried as f64),
        feasible_rate: (tried > 0).then(|| feasible as f64 / tried as f64),
        feasible_wilson95: wilson(feasible, tried, Z95),
        wilson95: wilson(held, tried, Z95),
    }
}

/// A bin edge as text: shortest round-trip form, at most 6 significant figures.
fn short(x: f64) -> String {
    let r = format!("{x:.6e}").parse::<f64>().unwrap_or(x);
    ryu::Buffer::new()
        .format(r)
        .trim_end_matches(".0")
        .to_owned()
}

/// The whole sweep as one group, then per parameter column (those not grouped left out).
pub fn breakdowns(sweep: &Sweep, rows: &[Row]) -> (Group, Vec<Breakdown>) {
    let all: Vec<&Row> = rows.iter().collect();
    let total = group("all".into(), None, &all);
    let mut out = Vec::new();
    for (k, column) in sweep.columns().iter().enumerate() {
        let param = |r: &Row| r.parameters.get(k).cloned();
        let groups = match &column.grouping {
            Grouping::None => continue,
            Grouping::Bins { range, bins } => {
                let xs: Vec<f64> = rows.iter().filter_map(|r| param(r)?.as_f64()).collect();
                let (lo, hi) = match range {
                    Some([lo, hi]) => (*lo, *hi),
                    None => xs
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                            (a.min(*x), b.max(*x))
                        }),
                };
                let bins = *bins;
                if !(lo.is_finite() && hi.is_finite()) {
                    Vec::new()
                } else {
                    // Equal edges merged: draws that are all equal make one bin `[x, x]`.
                    let mut edges: Vec<f64> = (0..bins)
                        .map(|b| lo + (hi - lo) * b as f64 / bins as f64)
                        .chain([hi])
                        .collect();
                    edges.dedup();
                    if edges.len() == 1 {
                        edges.push(hi);
                    }
                    let n = edges.len() - 1;
                    (0..n)
                        .map(|b| {
                            let (a, z) = (edges[b], edges[b + 1]);
                            // Bins are half-open but for the last, which holds its top edge.
                            let last = b + 1 == n;
                            let members: Vec<&Row> = rows
                                .iter()
                                .filter(|r| {
                                    param(r)
                                        .and_then(|p| p.as_f64())
                                        .is_some_and(|x| x >= a && (x < z || (last && x <= z)))
                                })
                                .collect();
                            let label = if last {
                                format!("[{}, {}]", short(a), short(z))
                            } else {
                                format!("[{}, {})", short(a), short(z))
                            };
                            group(label, Some([a, z]), &members)
                        })
                        .collect()
                }
            }
            // Every declared value, in its order, whether or not a run drew it (as every case
            // is listed): a value no run drew shows 0 runs.
            Grouping::Values(values) => values
                .iter()
                .map(|value| {
                    let members: Vec<&Row> = rows
                        .iter()
                        .filter(|r| param(r).as_ref() == Some(value))
                        .collect();
                    group(value.text(), None, &members)
                })
                .collect(),
        };
        out.push(Breakdown {
            parameter: column.name.clone(),
            binned: matches!(column.grouping, Grouping::Bins { .. }),
            groups,
        });
    }
    (total, out)
}

/// The success table as Markdown: one section per varied entry.
pub fn markdown(sweep: &Sweep, total: &Group, breakdowns: &[Breakdown]) -> String {
    let rate = |r: Option<f64>, w: [f64; 2]| {
        r.map_or("–".to_owned(), |r| {
            format!(
                "{:.1} % [{:.1}, {:.1}]",
                100.0 * r,
                100.0 * w[0],
                100.0 * w[1]
            )
        })
    };
    let pct = |g: &Group| rate(g.rate, g.wilson95);
    let fpct = |g: &Group| rate(g.feasible_rate, g.feasible_wilson95);
    let h = &sweep.file().held;
    let mut s = format!(
        "# {}\n\n{}\n\nheld: finished with final |p − p_d| ≤ {} m and |e_R| ≤ {} rad{}. Rate: \
         held / (runs − refused − uncarriable), 95 % Wilson interval in brackets; \
         uncarriable: not flown, the team oracle says no split of the living actuators can hold \
         the composite still or realise the wrench the reference itself needs at some instant. \
         Feasible: every wrench realised after the first second (an \
         event's transient within 1 % for 2 s), rate over the same runs.\n\n\
         {} runs: {} held, {} lost, {} diverged, {} refused, {} uncarriable; held rate {}; \
         feasible rate {}\n",
        sweep.name(),
        sweep.file().description,
        h.position,
        h.attitude,
        if h.feasible {
            " and a feasible saturation verdict"
        } else {
            ""
        },
        total.counts.runs,
        total.counts.held,
        total.counts.lost,
        total.counts.diverged,
        total.counts.refused,
        total.counts.uncarriable,
        pct(total),
        fpct(total)
    );
    for b in breakdowns {
        s.push_str(&causes_markdown(b));
    }
    for b in breakdowns {
        s.push_str(&format!(
            "\n| {} | runs | held | lost | diverged | refused | uncarriable | feasible | held rate [95 % CI] | feasible rate [95 % CI] |\n|---|---|---|---|---|---|---|---|---|---|\n",
            b.parameter
        ));
        for g in &b.groups {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                g.value,
                g.counts.runs,
                g.counts.held,
                g.counts.lost,
                g.counts.diverged,
                g.counts.refused,
                g.counts.uncarriable,
                g.feasible,
                pct(g),
                fpct(g)
            ));
        }
    }
    s
}

/// Why runs with an event went short, per value of one entry, as Markdown (empty without the
/// team oracle): feasible runs of those with an event, ticks after the first second short by
/// physics and because of the split (and of those, more than 0.5 s after every event), the
/// worst shortfall, and the peak `|p − p_d|` after the event.
fn causes_markdown(b: &Breakdown) -> String {
    if b.groups
        .iter()
        .any(|g| g.ticks_short_split.is_none() && g.counts.runs > g.counts.refused)
    {
        return String::new();
    }
    let mut s = format!(
        "\n| {} | runs with an event | feasible | ticks short by physics | ticks short by the split (> 0.5 s after the event) | worst shortfall | peak \\|p − p_d\\| after the event [m] |\n|---|---|---|---|---|---|---|\n",
        b.parameter
    );
    for g in &b.groups {
        let [split, late] = g.ticks_short_split.unwrap_or([0, 0]);
        s.push_str(&format!(
            "| {} | {} | {} | {} | {split} ({late}) | {:.2} % | {} |\n",
            g.value,
            g.with_event[0],
            g.with_event[1],
            g.ticks_short_physics.unwrap_or(0),
            100.0 * g.worst_shortfall,
            g.peak_after_event_m
                .map_or("–".to_owned(), |p| format!("{p:.4}")),
        ));
    }
    s
}

/// Held rate of every combination of the grid entries' values (the grid points), as Markdown
/// rows `| value | value | … | runs | held | rate [CI] |`; empty when nothing is a grid.
pub fn grid_markdown(sweep: &Sweep, rows: &[Row]) -> String {
    let grid: Vec<(usize, String)> = sweep
        .columns()
        .iter()
        .enumerate()
        .filter(|(_, c)| c.grid)
        .map(|(k, c)| (k, c.name.clone()))
        .collect();
    if grid.len() < 2 {
        return String::new();
    }
    let mut s = String::from("\n|");
    for (_, n) in &grid {
        s.push_str(&format!(" {n} |"));
    }
    s.push_str(" runs | held | diverged | feasible | held rate [95 % CI] |\n|");
    s.push_str(&"---|".repeat(grid.len() + 5));
    s.push('\n');
    let mut points: Vec<Vec<Param>> = Vec::new();
    for r in rows {
        let key: Vec<Param> = grid.iter().map(|(k, _)| r.parameters[*k].clone()).collect();
        if !points.contains(&key) {
            points.push(key);
        }
    }
    for key in points {
        let members: Vec<&Row> = rows
            .iter()
            .filter(|r| {
                grid.iter()
                    .zip(&key)
                    .all(|((k, _), p)| r.parameters[*k] == *p)
            })
            .collect();
        let g = group(String::new(), None, &members);
        s.push('|');
        for p in &key {
            s.push_str(&format!(" {} |", p.text()));
        }
        s.push_str(&format!(
            " {} | {} | {} | {} | {} |\n",
            g.counts.runs,
            g.counts.held,
            g.counts.diverged,
            g.feasible,
            g.rate.map_or("–".to_owned(), |r| format!(
                "{:.1} % [{:.1}, {:.1}]",
                100.0 * r,
                100.0 * g.wilson95[0],
                100.0 * g.wilson95[1]
            ))
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::row::Status;

    #[test]
    fn wilson_matches_the_closed_form() {
        // k = 0: [0, z²/(n + z²)].
        let [lo, hi] = wilson(0, 10, Z95);
        assert_eq!(lo, 0.0);
        let z2 = Z95 * Z95;
        assert!((hi - z2 / (10.0 + z2)).abs() < 1e-15, "{hi}");
        // k = n: [n/(n + z²), 1].
        let [lo, hi] = wilson(20, 20, Z95);
        assert!((lo - 20.0 / (20.0 + z2)).abs() < 1e-15, "{lo}");
        assert_eq!(hi, 1.0);
        // The other arrangement of the formula: (2k + z² ∓ z √(z² + 4k(n − k)/n)) / 2(n + z²).
        for (k, n) in [(5u64, 10u64), (1, 3), (37, 50), (999, 1000)] {
            let (kf, nf) = (k as f64, n as f64);
            let root = Z95 * (z2 + 4.0 * kf * (nf - kf) / nf).sqrt();
            let lo = (2.0 * kf + z2 - root) / (2.0 * (nf + z2));
            let hi = (2.0 * kf + z2 + root) / (2.0 * (nf + z2));
            let w = wilson(k, n, Z95);
            assert!(
                (w[0] - lo).abs() < 1e-14 && (w[1] - hi).abs() < 1e-14,
                "{k}/{n}: {w:?}"
            );
        }
        // A published value: 5 of 10 at 95 %: [0.2366, 0.7634].
        let w = wilson(5, 10, Z95);
        assert!(
            (w[0] - 0.236_593).abs() < 1e-6 && (w[1] - 0.763_407).abs() < 1e-6,
            "{w:?}"
        );
        assert_eq!(wilson(0, 0, Z95), [0.0, 1.0]);
    }

    /// A refused row of run `run` with `parameters` (the grouping reads nothing else).
    fn row(run: u64, parameters: Vec<Param>) -> Row {
        Row {
            run,
            parameters,
            status: Status::Refused,
            metrics: None,
            error: Some("test".into()),
            wall_s: 0.0,
        }
    }

    /// The first entry's groups as (label, runs).
    fn groups(sw: &Sweep, rows: &[Row]) -> Vec<(String, u64)> {
        let (_, b) = breakdowns(sw, rows);
        b[0].groups
            .iter()
            .map(|g| (g.value.clone(), g.counts.runs))
            .collect()
    }

    fn sweep(vary: &str) -> Sweep {
        Sweep::from_toml(&format!(
            "name = \"t\"\nbase = \"paper-hexarotor\"\ndraws = 3\n{vary}"
        ))
        .unwrap()
    }

    #[test]
    fn equal_draws_make_one_closed_bin_and_the_last_bin_is_closed() {
        let sw =
            sweep("[[vary]]\npath = \"events[0].at\"\nkind = \"normal\"\nmean = 5.0\nsd = 1.0");
        let rows: Vec<Row> = (0..3).map(|i| row(i, vec![Param::Float(4.5)])).collect();
        let labels = groups(&sw, &rows);
        assert_eq!(labels, [("[4.5, 4.5]".into(), 3)]);
        let rows = vec![
            row(0, vec![Param::Float(1.0)]),
            row(1, vec![Param::Float(2.0)]),
            row(2, vec![Param::Float(3.0)]),
        ];
        let labels = groups(&sw, &rows);
        assert_eq!(labels.len(), 5);
        assert_eq!(labels[0], ("[1, 1.4)".into(), 1));
        assert_eq!(
            labels[4],
            ("[2.6, 3]".into(), 1),
            "the top edge is in the closed last bin"
        );
        assert_eq!(labels.iter().map(|l| l.1).sum::<u64>(), 3);
    }

    #[test]
    fn every_declared_value_is_listed_whether_or_not_a_run_drew_it() {
        let sw =
            sweep("[[vary]]\npath = \"events[0].agent\"\nkind = \"choice\"\nvalues = [2, 0, 1]");
        let rows = vec![row(0, vec![Param::Int(1)]), row(1, vec![Param::Int(1)])];
        let listed = groups(&sw, &rows);
        assert_eq!(listed, [("2".into(), 0), ("0".into(), 0), ("1".into(), 2)]);
    }
}
