//! A control-allocation benchmark with an exact answer for every problem.
//!
//! The suite crosses three things:
//!
//! - **cases** ([`cases`]): each vehicle as it is, with actuator 0 lost and with it stuck
//!   (the allocation problem of the working actuators);
//! - **wrench classes** ([`wrenches`]): inside, on and just outside the attainable set's facets,
//!   far beyond it, and consecutive ticks recorded from a mission;
//! - **methods** ([`Contender`]): every built-in allocator (`cotransport_alloc::Method`), the
//!   peers wls-alloc and DAQP ([`peers`]), and any the caller adds.
//!
//! Each method solves each class's wrenches in order, one [`Allocator::solve_into`] after the
//! other (a warm-started method carries its state from one to the next, as it would tick after
//! tick), each solve timed on its own, in a second pass on a fresh allocator after an untimed
//! first (which warms the caches). Every answer is then scored against the problem's exact
//! minimizer ([`reference`](mod@reference): closed form, enumeration of all active sets, or a KKT certificate):
//! the objective gap, the wrench residual beyond the least possible, bound violations, failures.
//! [`Report`] holds one [`Row`] per case, class and method and writes the tables, the Markdown
//! summary and the Dolan–Moré performance profiles ([`output`]).
//!
//! ```no_run
//! use cotransport_alloc::{Allocator, ClippedPseudoInverse};
//! use cotransport_alloc_bench::{Contender, Suite, builtin_contenders};
//!
//! let mut methods = builtin_contenders();
//! // Your method: any `Allocator`, built from each case's problem (an `Err` skips the case).
//! methods.push(Contender::new("mine", |problem| {
//!     let a = ClippedPseudoInverse::new(problem).map_err(|e| e.to_string())?;
//!     Ok(Box::new(a) as Box<dyn Allocator>)
//! }));
//! let suite = Suite { wrenches: 100, ..Suite::default() };
//! let report = suite.run(&methods, &mut |_| {})?;
//! report.write(std::path::Path::new("alloc-bench"))?;
//! println!("{}", report.markdown());
//! # Ok::<(), cotransport_alloc_bench::BenchError>(())
//! ```

pub mod cases;
pub mod output;
pub mod peers;
pub mod reference;
pub mod wrenches;

use std::time::Instant;

use cotransport_alloc::{AllocError, AllocationProblem, Allocator, Method, Status, Vehicle};
use nalgebra::{DVector, Vector6};

pub use cases::{Case, Fault};
pub use reference::{How, LeastSquares, Reference};
pub use wrenches::Class;

/// Why the suite was refused or could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BenchError {
    /// A field has a bad value.
    #[error("{field}: {reason}")]
    Invalid {
        /// What was refused, e.g. `cases[hexarotor/lost-0]` or `wrenches`.
        field: String,
        /// Why.
        reason: String,
    },
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> BenchError {
    BenchError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Builds a method's allocator for one case's problem; an `Err` marks the method as not
/// applicable to that case, with the reason in the report.
pub type Build = dyn Fn(AllocationProblem) -> Result<Box<dyn Allocator>, String> + Sync;

/// A method in the suite: its name in the tables and how to build it.
pub struct Contender {
    /// The name in tables (`active-set`, `wls-alloc`, a user's).
    pub name: String,
    /// The factory.
    pub build: Box<Build>,
}

impl Contender {
    /// A method from its name and factory.
    pub fn new(
        name: impl Into<String>,
        build: impl Fn(AllocationProblem) -> Result<Box<dyn Allocator>, String> + Sync + 'static,
    ) -> Self {
        Self {
            name: name.into(),
            build: Box::new(build),
        }
    }
}

impl std::fmt::Debug for Contender {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Contender")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

fn boxed<A: Allocator + 'static>(a: Result<A, AllocError>) -> Result<Box<dyn Allocator>, String> {
    a.map(|a| Box::new(a) as Box<dyn Allocator>)
        .map_err(|e| e.to_string())
}

/// Every built-in method (by [`Method::ALL`]'s names), then `wls-alloc`, then `daqp` when this
/// build has DAQP (`bash scripts/setup-daqp.sh`).
pub fn builtin_contenders() -> Vec<Contender> {
    let mut out: Vec<Contender> = Method::ALL
        .into_iter()
        .map(|m| {
            Contender::new(m.name(), move |p| {
                m.build(p)
                    .map(|a| a as Box<dyn Allocator>)
                    .map_err(|e| e.to_string())
            })
        })
        .collect();
    out.push(Contender::new("wls-alloc", |p| {
        boxed(peers::WlsAlloc::new(p))
    }));
    if cotransport_daqp::AVAILABLE {
        out.push(Contender::new("daqp", |p| {
            boxed(peers::DaqpAllocator::new(p))
        }));
    }
    out
}

/// The suite's settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Suite {
    /// Seed of every drawn wrench.
    pub seed: u64,
    /// Wrenches per case and class.
    pub wrenches: usize,
    /// The vehicles; each gives three cases ([`cases::cases_of`]).
    #[serde(serialize_with = "vehicle_names")]
    pub vehicles: Vec<Vehicle>,
    /// The wrench classes.
    #[serde(serialize_with = "class_names")]
    pub classes: Vec<Class>,
    /// An answer counts as exact when `J − J* ≤ gap_rtol · J* + J's round-off` and no command
    /// leaves its range by more than `bound_rtol` of the range.
    pub gap_rtol: f64,
    /// See [`Self::gap_rtol`].
    pub bound_rtol: f64,
}

fn vehicle_names<S: serde::Serializer>(v: &[Vehicle], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter().map(|v| v.name.as_str()))
}

fn class_names<S: serde::Serializer>(v: &[Class], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter().map(|c| c.name()))
}

/// The fully actuated presets, and the octorotor: `hexarotor`, `hexarotor-wide`, `octorotor`,
/// `space-tug`, `space-tug-12`.
pub fn preset_vehicles() -> Vec<Vehicle> {
    cotransport_alloc::presets::NAMES
        .iter()
        .filter_map(|n| cotransport_alloc::presets::by_name(n).ok())
        .filter(|v| v.effectiveness().is_ok())
        .collect()
}

impl Default for Suite {
    /// Seed 1, 1000 wrenches per case and class, every preset, every class, `gap_rtol` 1e-9,
    /// `bound_rtol` 1e-9.
    fn default() -> Self {
        Self {
            seed: 1,
            wrenches: 1000,
            vehicles: preset_vehicles(),
            classes: Class::ALL.to_vec(),
            gap_rtol: 1e-9,
            bound_rtol: 1e-9,
        }
    }
}

/// One method's answer to one problem, scored.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// `J(u)`.
    pub objective: f64,
    /// `J(u) − J*`; NaN without a reference.
    pub gap: f64,
    /// `(J(u) − J*) / J*`; NaN without a reference.
    pub gap_rel: f64,
    /// `‖W_w(B u − w)‖ − ‖W_w(B u* − w)‖`: wrench left unrealised beyond the least possible
    /// (weighted: N and N m with the default unit weights); NaN without a reference.
    pub residual_excess: f64,
    /// Largest distance of a command outside its range, fraction of the range.
    pub violation: f64,
    /// The method fell back, or returned a non-finite command.
    pub failed: bool,
    /// Within the suite's tolerances of the reference ([`Suite::gap_rtol`]).
    pub exact: bool,
    /// The solve's wall time, ns (one `Instant` pair around `solve_into`).
    pub time_ns: f64,
    /// The method's iterations.
    pub iterations: u32,
}

/// One case, class and method: the suite's table row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The case's name.
    pub case: String,
    /// The vehicle's name.
    pub vehicle: String,
    /// The fault's label.
    pub fault: String,
    /// Working actuators.
    pub actuators: usize,
    /// Rank of their effectiveness.
    pub rank: usize,
    /// The class.
    pub class: Class,
    /// Where the wrenches came from: `drawn`, or the mission's name.
    pub source: String,
    /// The method's name.
    pub method: String,
    /// Why the method was not run (it refused the case); empty when it ran.
    pub refused: String,
    /// The scores, one per wrench (empty when refused).
    pub scores: Vec<Score>,
    /// How each wrench's reference was found (`None`: no reference).
    pub references: Vec<Option<How>>,
}

impl Row {
    /// Wrenches with a reference.
    pub fn referenced(&self) -> usize {
        self.references.iter().flatten().count()
    }
    /// Exact answers.
    pub fn exact(&self) -> usize {
        self.scores.iter().filter(|s| s.exact).count()
    }
    /// Failed solves.
    pub fn failed(&self) -> usize {
        self.scores.iter().filter(|s| s.failed).count()
    }
    /// The `q`-quantile (nearest rank) of the solve times, ns; NaN when refused.
    pub fn time_quantile(&self, q: f64) -> f64 {
        quantile(self.scores.iter().map(|s| s.time_ns).collect(), q)
    }
    /// The `q`-quantile of the relative objective gaps over referenced wrenches.
    pub fn gap_quantile(&self, q: f64) -> f64 {
        quantile(
            self.scores
                .iter()
                .map(|s| s.gap_rel)
                .filter(|g| !g.is_nan())
                .collect(),
            q,
        )
    }
    /// Largest of a score's figure over the referenced wrenches (NaN when none).
    pub fn max_of(&self, f: impl Fn(&Score) -> f64) -> f64 {
        self.scores
            .iter()
            .map(f)
            .filter(|v| !v.is_nan())
            .fold(f64::NAN, f64::max)
    }
}

/// Nearest-rank quantile; NaN for no values.
pub fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[i]
}

/// A run of the suite.
#[derive(Debug, Clone)]
pub struct Report {
    /// The settings it ran with.
    pub suite: Suite,
    /// The methods' names, in column order.
    pub methods: Vec<String>,
    /// One row per case, class and method, in that order.
    pub rows: Vec<Row>,
    /// What could not be run, one line each (a class without its mission's ticks).
    pub notes: Vec<String>,
    /// Median of an empty `Instant` pair on this machine during the run, ns: the clock's part of
    /// every solve time.
    pub clock_ns: f64,
    /// Wall time of the whole run, s.
    pub wall_s: f64,
}

/// A mission's name and the wrenches recorded from it.
type Recorded = (String, Vec<Vector6<f64>>);

/// The answers of one method to one class's wrenches.
struct Answers {
    commands: Vec<DVector<f64>>,
    failed: Vec<bool>,
    times: Vec<f64>,
    iterations: Vec<u32>,
}

fn run_method(allocator: &mut dyn Allocator, wrenches: &[Vector6<f64>]) -> Answers {
    let k = allocator.problem().len();
    let mut out = Answers {
        commands: Vec::with_capacity(wrenches.len()),
        failed: Vec::with_capacity(wrenches.len()),
        times: Vec::with_capacity(wrenches.len()),
        iterations: Vec::with_capacity(wrenches.len()),
    };
    let mut u = DVector::zeros(k);
    for w in wrenches {
        let t0 = Instant::now();
        let (status, iterations) = allocator.solve_into(w, &mut u);
        let dt = t0.elapsed();
        out.times.push(dt.as_secs_f64() * 1e9);
        out.failed.push(
            matches!(status, Status::FellBack(_))
                || u.len() != k
                || u.iter().any(|v| !v.is_finite()),
        );
        out.iterations.push(iterations);
        out.commands.push(u.clone());
    }
    out
}

/// The median of an empty `Instant` pair, ns.
fn clock_overhead() -> f64 {
    let times: Vec<f64> = (0..10_000)
        .map(|_| {
            let t0 = Instant::now();
            std::hint::black_box(());
            t0.elapsed().as_secs_f64() * 1e9
        })
        .collect();
    quantile(times, 0.5)
}

impl Suite {
    /// Checks the settings: at least one wrench, vehicle and class, tolerances finite and `>= 0`.
    pub fn validate(&self) -> Result<(), BenchError> {
        if self.wrenches == 0 {
            return Err(invalid("wrenches", "must be at least 1"));
        }
        if self.vehicles.is_empty() {
            return Err(invalid("vehicles", "must name at least one vehicle"));
        }
        if self.classes.is_empty() {
            return Err(invalid("classes", "must name at least one class"));
        }
        for (name, v) in [("gap_rtol", self.gap_rtol), ("bound_rtol", self.bound_rtol)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(name, format!("must be finite and >= 0, got {v}")));
            }
        }
        Ok(())
    }

    /// Every case of the suite, in order.
    pub fn cases(&self) -> Result<Vec<Case>, BenchError> {
        let mut out = Vec::new();
        for v in &self.vehicles {
            out.extend(cases::cases_of(v)?);
        }
        Ok(out)
    }

    /// Runs every method on every case and class (module docs); `progress` is told each case's
    /// name as it starts. Refused when a setting is bad, a method list is empty or names one
    /// twice, or a case cannot be set up.
    pub fn run(
        &self,
        contenders: &[Contender],
        progress: &mut dyn FnMut(&str),
    ) -> Result<Report, BenchError> {
        self.validate()?;
        if contenders.is_empty() {
            return Err(invalid("methods", "must name at least one method"));
        }
        for (i, c) in contenders.iter().enumerate() {
            if contenders[..i].iter().any(|d| d.name == c.name) {
                return Err(invalid("methods", format!("names {:?} twice", c.name)));
            }
        }
        let start = Instant::now();
        let clock_ns = clock_overhead();
        let cases = self.cases()?;
        let mut rows = Vec::new();
        let mut notes = Vec::new();
        // Each vehicle's mission ticks, recorded once for its three cases.
        let mut ticks: Vec<(String, Result<Recorded, BenchError>)> = Vec::new();
        for case in &cases {
            progress(&case.name);
            let ls = LeastSquares::new(&case.problem);
            for &class in &self.classes {
                let (source, wrenches) = if class == Class::Ticks {
                    let name = &case.vehicle.name;
                    if !ticks.iter().any(|(n, _)| n == name) {
                        ticks.push((
                            name.clone(),
                            wrenches::record_ticks(&case.vehicle, self.wrenches),
                        ));
                    }
                    match &ticks.iter().find(|(n, _)| n == name).expect("recorded").1 {
                        Ok((mission, w)) => (
                            mission.clone(),
                            w.iter().map(|w| w - case.fixed_wrench).collect(),
                        ),
                        Err(e) => {
                            notes.push(format!("{}: no ticks: {e}", case.name));
                            continue;
                        }
                    }
                } else {
                    (
                        "drawn".to_owned(),
                        wrenches::draw(case, class, self.wrenches, self.seed),
                    )
                };
                let answers: Vec<Result<Answers, String>> = contenders
                    .iter()
                    .map(|c| {
                        let build = || {
                            let a = (c.build)(case.problem.clone())?;
                            if a.problem().len() != case.problem.len() {
                                return Err(format!(
                                    "built an allocator for {} actuators, not {}",
                                    a.problem().len(),
                                    case.problem.len()
                                ));
                            }
                            Ok(a)
                        };
                        // A first pass on an allocator of its own warms the caches and the
                        // branch predictors, so that the method timed first in a row is not
                        // the one that pays for the previous row; the second, on a fresh
                        // allocator, gives the answers and the times.
                        run_method(build()?.as_mut(), &wrenches);
                        Ok(run_method(build()?.as_mut(), &wrenches))
                    })
                    .collect();
                let references = references(&ls, &wrenches, &answers);
                for (c, a) in contenders.iter().zip(&answers) {
                    rows.push(self.row(
                        case,
                        class,
                        &source,
                        &c.name,
                        &ls,
                        &wrenches,
                        a,
                        &references,
                    ));
                }
            }
        }
        Ok(Report {
            suite: self.clone(),
            methods: contenders.iter().map(|c| c.name.clone()).collect(),
            rows,
            notes,
            clock_ns,
            wall_s: start.elapsed().as_secs_f64(),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn row(
        &self,
        case: &Case,
        class: Class,
        source: &str,
        method: &str,
        ls: &LeastSquares,
        wrenches: &[Vector6<f64>],
        answers: &Result<Answers, String>,
        references: &[Option<Reference>],
    ) -> Row {
        let (refused, scores) = match answers {
            Err(reason) => (reason.clone(), Vec::new()),
            Ok(a) => (
                String::new(),
                (0..wrenches.len())
                    .map(|n| self.score(ls, &wrenches[n], a, n, references[n].as_ref()))
                    .collect(),
            ),
        };
        Row {
            case: case.name.clone(),
            vehicle: case.vehicle.name.clone(),
            fault: case.fault.label(),
            actuators: case.problem.len(),
            rank: case.rank(),
            class,
            source: source.to_owned(),
            method: method.to_owned(),
            refused,
            scores,
            references: references
                .iter()
                .map(|r| r.as_ref().map(|r| r.how))
                .collect(),
        }
    }

    fn score(
        &self,
        ls: &LeastSquares,
        w: &Vector6<f64>,
        a: &Answers,
        n: usize,
        reference: Option<&Reference>,
    ) -> Score {
        let u = &a.commands[n];
        let objective = if u.len() == ls.len() && u.iter().all(|v| v.is_finite()) {
            ls.objective(u, w)
        } else {
            f64::NAN
        };
        let violation = if u.len() == ls.len() {
            ls.violation(u)
        } else {
            f64::INFINITY
        };
        let (gap, gap_rel, residual_excess, exact) = match reference {
            Some(r) if objective.is_finite() => {
                let gap = objective - r.objective;
                let rel = if r.objective > 0.0 {
                    gap / r.objective
                } else {
                    gap
                };
                let excess = ls.residual(u, w) - r.residual;
                let tol = self.gap_rtol * r.objective + ls.objective_roundoff(&r.commands, w);
                let exact = !a.failed[n] && gap <= tol && violation <= self.bound_rtol;
                (gap, rel, excess, exact)
            }
            _ => (f64::NAN, f64::NAN, f64::NAN, false),
        };
        Score {
            objective,
            gap,
            gap_rel,
            residual_excess,
            violation,
            failed: a.failed[n],
            exact,
            time_ns: a.times[n],
            iterations: a.iterations[n],
        }
    }
}

/// The reference of every wrench, on both cores (enumeration is the suite's heaviest part).
fn references(
    ls: &LeastSquares,
    wrenches: &[Vector6<f64>],
    answers: &[Result<Answers, String>],
) -> Vec<Option<Reference>> {
    let one = |n: usize| {
        let candidates: Vec<&DVector<f64>> = answers
            .iter()
            .filter_map(|a| a.as_ref().ok())
            .filter(|a| !a.failed[n])
            .map(|a| &a.commands[n])
            .collect();
        ls.solve(&wrenches[n], &candidates)
    };
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(8);
    let chunk = wrenches.len().div_ceil(threads).max(1);
    let indices: Vec<usize> = (0..wrenches.len()).collect();
    std::thread::scope(|s| {
        let handles: Vec<_> = indices
            .chunks(chunk)
            .map(|c| s.spawn(|| c.iter().map(|&n| one(n)).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
}
