//! The sweep file (TOML) and the resolved [`Sweep`]: which scenario, what varies, how many runs,
//! and what counts as holding the payload.
//!
//! Every run's scenario is a pure function of the sweep and the run's index
//! ([`Sweep::overrides`]); nothing depends on the order runs execute in, on `--jobs` or on
//! `--shard`.

use std::path::Path;

use cotransport_sim::Scenario;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, Normal, Uniform};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::SweepError;
use crate::param::{Grouping, Param, ParamColumn, ParamType, param, values_type};
use crate::random::{self, RandomMissions};

/// The sweep file as written (comments aside). `deny_unknown_fields` at every level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Name (default output folder `runs/sweep-<name>`).
    pub name: String,
    /// What the sweep asks, in words.
    #[serde(default)]
    pub description: String,
    /// The base scenario: a built-in name (`paper-hexarotor`) or a scenario file, relative to
    /// the sweep file's folder.
    pub base: String,
    /// Seed of the random draws.
    #[serde(default)]
    pub seed: u64,
    /// Random draws per grid point (default 1). Runs = (product of the grid sizes) × draws.
    #[serde(default = "one")]
    pub draws: usize,
    /// The criterion for "held".
    #[serde(default)]
    pub held: Held,
    /// What varies, applied to the base scenario in this order.
    #[serde(default)]
    pub vary: Vec<Vary>,
    /// Whether each run computes the team oracle (the scenario's `analysis.oracle`, docs/model.md
    /// §8) and so the table's columns of ticks short by physics and by the split. Default
    /// false: the oracle costs a joint solve per tick. A `vary` entry may still set
    /// `analysis.oracle`.
    #[serde(default)]
    pub oracle: bool,
    /// Random missions: when given, each run draws its whole mission by these rules
    /// ([`crate::random`]) on top of `base` (which then gives the duration, physics step, law
    /// and allocator), and the `vary` entries apply to the drawn mission.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random: Option<RandomMissions>,
}

fn one() -> usize {
    1
}

/// When a run counts as having held the payload: it finished (no refusal, no divergence), at
/// the end of the mission `|p − p_d| ≤ position` and `|e_R| ≤ attitude`, and, if `feasible`,
/// the summary's saturation verdict is feasible (every wrench realised after the start's first
/// second, apart from an event's transient within 1 %).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Held {
    /// Largest final `|p − p_d|`, m (default 0.01).
    pub position: f64,
    /// Largest final `|e_R|`, rad (default 0.01).
    pub attitude: f64,
    /// Whether the saturation verdict must be feasible (default true).
    pub feasible: bool,
}

impl Default for Held {
    fn default() -> Self {
        Self {
            position: 0.01,
            attitude: 0.01,
            feasible: true,
        }
    }
}

/// How a [`Vary`] entry chooses its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// Every value of `values` (a grid axis).
    Grid,
    /// Labelled sets of overrides, each a grid point (`cases`).
    Cases,
    /// A draw uniform in `[low, high)`.
    Uniform,
    /// A draw from a normal distribution (`mean`, `sd`).
    Normal,
    /// A draw uniform among `values`.
    Choice,
}

impl Kind {
    /// Whether this kind is a grid axis (multiplies the run count) rather than a draw.
    pub fn is_grid(self) -> bool {
        matches!(self, Self::Grid | Self::Cases)
    }
}

/// One labelled set of overrides of a `cases` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// The value shown in the entry's column.
    pub label: String,
    /// Scenario field path → value (`"events[0].agent" = 1`, `events = []`).
    pub set: toml::Table,
}

/// One thing that varies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    /// Column name (default: the path).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The scenario field path (`events[0].at`, `controller.k[3]`); not for `cases`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    /// How the value is chosen.
    pub kind: Kind,
    /// `grid`, `choice`: the values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<toml::Value>>,
    /// `uniform`: lower bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub low: Option<f64>,
    /// `uniform`: upper bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub high: Option<f64>,
    /// `normal`: mean.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// `normal`: standard deviation, > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sd: Option<f64>,
    /// `cases`: the labelled override sets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cases: Option<Vec<Case>>,
    /// `uniform`, `normal`: bins of the success table (default 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bins: Option<usize>,
}

impl Vary {
    /// The column name: `name`, else the path.
    pub fn column(&self) -> String {
        self.name
            .clone()
            .or_else(|| self.path.clone())
            .unwrap_or_default()
    }
}

/// The code the runs were made with: the package version and, when built from a git checkout,
/// its commit (with a digest of uncommitted changes). Part of the sweep's hash, so shards made
/// by different builds are refused when merged.
pub const CODE_VERSION: &str = env!("COTRANSPORT_CODE_VERSION");

/// What the canonical text holds: the sweep file and the base scenario it resolved to, so the
/// hash changes when a base scenario file does.
#[derive(Serialize, Deserialize)]
struct Canonical {
    sweep: SweepFile,
    base_scenario: Scenario,
    /// The base's controller keys derived from its team (they stay derived under overrides).
    #[serde(default)]
    base_derived: Vec<String>,
    /// [`CODE_VERSION`].
    code: String,
}

/// A validated sweep: the file, its base scenario, and the canonical text and hash.
#[derive(Debug, Clone)]
pub struct Sweep {
    file: SweepFile,
    base: Scenario,
    canonical: String,
    hash: String,
    columns: Vec<ParamColumn>,
    grid: Vec<usize>,
}

/// Names a field of entry `i` of `vary`.
fn at(i: usize, field: &str) -> String {
    format!("vary[{i}].{field}")
}

impl Sweep {
    /// Parses a sweep file; a relative `base` file is read from the current folder.
    pub fn from_toml(text: &str) -> Result<Self, SweepError> {
        Self::from_toml_in(text, Path::new("."))
    }

    /// Parses a sweep file whose relative `base` file lives in `dir`.
    pub fn from_toml_in(text: &str, dir: &Path) -> Result<Self, SweepError> {
        let file = parse_file(text)?;
        let base = if cotransport_sim::scenario::builtin_text(&file.base).is_ok() {
            Scenario::builtin(&file.base)?
        } else {
            let path = dir.join(&file.base);
            if !path.exists() {
                return Err(SweepError::invalid(
                    "base",
                    format!(
                        "{:?} is neither a built-in scenario nor a file ({} does not exist)",
                        file.base,
                        path.display()
                    ),
                ));
            }
            Scenario::load(&path.to_string_lossy())
                .map_err(|e| SweepError::invalid("base", e.to_string()))?
        };
        Self::new(file, base)
    }

    /// A built-in sweep by name ([`crate::builtin::NAMES`]) or a sweep file at that path.
    pub fn load(spec: &str) -> Result<Self, SweepError> {
        if let Some(text) = crate::builtin::text(spec) {
            return Self::from_toml(text);
        }
        let path = Path::new(spec);
        if !path.exists() {
            return Err(SweepError::invalid(
                "sweep",
                format!(
                    "{spec:?} is neither a built-in sweep ({}) nor a file",
                    crate::builtin::NAMES.join(", ")
                ),
            ));
        }
        let text = std::fs::read_to_string(path).map_err(|e| SweepError::io(path, "read", e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml_in(&text, dir).map_err(|e| SweepError::invalid(spec, e.to_string()))
    }

    /// Rebuilds a sweep from its [`Sweep::canonical`] text (as `sweep.json` keeps it), without
    /// reading the base scenario from disk again.
    pub fn from_canonical(text: &str) -> Result<Self, SweepError> {
        let c: Canonical =
            toml::from_str(text).map_err(|e| SweepError::invalid("canonical", e.message()))?;
        if c.code != CODE_VERSION {
            return Err(SweepError::invalid(
                "canonical",
                format!(
                    "made by another build ({}; this one is {CODE_VERSION})",
                    c.code
                ),
            ));
        }
        let mut base = c.base_scenario;
        base.validate()?;
        base.controller.derived = cotransport_sim::scenario::DERIVED_KEYS
            .iter()
            .copied()
            .filter(|k| c.base_derived.iter().any(|d| d == k))
            .collect();
        Self::new(c.sweep, base)
    }

    /// Validates `file` against `base`: distributions, paths (run 0's overrides and every grid
    /// value applied as a dry run), names.
    pub fn new(file: SweepFile, base: Scenario) -> Result<Self, SweepError> {
        if file.name.is_empty() {
            return Err(SweepError::invalid("name", "must not be empty"));
        }
        if file.draws == 0 {
            return Err(SweepError::invalid("draws", "must be at least 1"));
        }
        let h = &file.held;
        if !(h.position.is_finite() && h.position > 0.0) {
            return Err(SweepError::invalid(
                "held.position",
                format!("must be a positive distance in m, got {}", h.position),
            ));
        }
        if !(h.attitude.is_finite() && h.attitude > 0.0) {
            return Err(SweepError::invalid(
                "held.attitude",
                format!("must be a positive angle in rad, got {}", h.attitude),
            ));
        }
        let mut columns: Vec<ParamColumn> = Vec::new();
        if let Some(rules) = &file.random {
            random::check(rules, &base)?;
            columns.extend(random::columns(rules));
        }
        let mut grid = Vec::new();
        for (i, v) in file.vary.iter().enumerate() {
            let ty = check_entry(i, v)?;
            if v.kind.is_grid() {
                grid.push(match v.kind {
                    Kind::Cases => v.cases.as_ref().map_or(0, Vec::len),
                    _ => v.values.as_ref().map_or(0, Vec::len),
                });
            }
            let column = v.column();
            if FIXED_COLUMNS.contains(&column.as_str()) || columns.iter().any(|c| c.name == column)
            {
                return Err(SweepError::invalid(
                    at(i, "name"),
                    format!("column {column:?} is already taken; give the entry another name"),
                ));
            }
            columns.push(vary_column(i, v, ty, column));
        }
        let runs = grid
            .iter()
            .try_fold(file.draws, |n, g| n.checked_mul(*g))
            .filter(|n| *n <= MAX_RUNS)
            .ok_or_else(|| {
                SweepError::invalid("draws", format!("more than {MAX_RUNS} runs in all"))
            })?;
        debug_assert!(runs >= 1);
        let canonical = toml::to_string(&Canonical {
            sweep: file.clone(),
            base_scenario: base.clone(),
            base_derived: base
                .controller
                .derived
                .iter()
                .map(|k| (*k).to_owned())
                .collect(),
            code: CODE_VERSION.to_owned(),
        })
        .map_err(|e| SweepError::invalid("sweep", e.to_string()))?;
        let digest = Sha256::digest(canonical.as_bytes());
        let hash = format!(
            "sha256:{}",
            digest
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect::<String>()
        );
        let sweep = Self {
            file,
            base,
            canonical,
            hash,
            columns,
            grid,
        };
        sweep.dry_check()?;
        Ok(sweep)
    }

    /// The dry checks before anything runs: run 0's overrides together, then every grid and
    /// choice value, every case, and each draw's `low` / `mean`, each in place of its entry's
    /// value among run 0's. A failure names the entry (and value) that causes it: the entry after
    /// the longest prefix of the overrides that is accepted — so a typo in one entry's path is
    /// blamed on that entry even when a later entry's run-0 value (a case that sets
    /// `events = []`, say) hides it from run 0 and another value reveals it.
    fn dry_check(&self) -> Result<(), SweepError> {
        let (_, run0) = self.entry_overrides(0)?;
        let apply = |entries: &[Overrides]| {
            self.base
                .with_overrides(
                    entries
                        .iter()
                        .flatten()
                        .map(|(p, v)| (p.as_str(), v.clone())),
                )
                .map(|_| ())
        };
        // Entry `j`'s run-0 value, as a field of the sweep file.
        let run0_field = |j: usize| {
            let v = &self.file.vary[j];
            match v.kind {
                Kind::Grid => at(j, "values[0]"),
                Kind::Cases => at(j, "cases[0].set"),
                Kind::Choice => {
                    let drawn = run0[j].first().map(|(_, x)| x);
                    let k = v.values.iter().flatten().position(|x| Some(x) == drawn);
                    at(j, &format!("values[{}]", k.unwrap_or(0)))
                }
                // A draw: no one value of the file to name.
                Kind::Uniform | Kind::Normal => format!("vary[{j}]"),
            }
        };
        // Applies `entries` (entry `trial.0`'s being the value `trial.1` names); on a refusal,
        // blames the entry after the longest prefix that passes (a shorter prefix may fail for
        // want of a later entry: an event moved into a run that an earlier entry shortened).
        let check = |entries: &[Overrides], trial: Option<(usize, &str)>| {
            let Err(all) = apply(entries) else {
                return Ok(());
            };
            let culprit = (0..entries.len())
                .rev()
                .find(|j| apply(&entries[..*j]).is_ok())
                .unwrap_or(0);
            let e = apply(&entries[..culprit + 1]).err().unwrap_or(all);
            Err(match trial {
                Some((i, field)) if i == culprit => SweepError::invalid(field, e.to_string()),
                Some((_, field)) => SweepError::invalid(
                    run0_field(culprit),
                    format!(
                        "{e} (run 0's overrides with {field}, applied in order as a dry check)"
                    ),
                ),
                None => SweepError::invalid(
                    run0_field(culprit),
                    format!("{e} (run 0's overrides, applied in order as a dry check)"),
                ),
            })
        };
        check(&run0, None)?;
        for (i, v) in self.file.vary.iter().enumerate() {
            let path = v.path.clone().unwrap_or_default();
            let mut trials: Vec<(String, Overrides)> = Vec::new();
            match v.kind {
                Kind::Grid | Kind::Choice => {
                    for (k, value) in v.values.iter().flatten().enumerate() {
                        trials.push((
                            at(i, &format!("values[{k}]")),
                            vec![(path.clone(), value.clone())],
                        ));
                    }
                }
                Kind::Cases => {
                    for (k, case) in v.cases.iter().flatten().enumerate() {
                        let set = case
                            .set
                            .iter()
                            .map(|(p, x)| (p.clone(), x.clone()))
                            .collect();
                        trials.push((at(i, &format!("cases[{k}].set")), set));
                    }
                }
                Kind::Uniform => trials.push((
                    at(i, "low"),
                    vec![(path.clone(), toml::Value::Float(v.low.unwrap_or(0.0)))],
                )),
                Kind::Normal => trials.push((
                    at(i, "mean"),
                    vec![(path.clone(), toml::Value::Float(v.mean.unwrap_or(0.0)))],
                )),
            }
            for (field, overrides) in trials {
                let mut entries = run0.clone();
                entries[i] = overrides;
                check(&entries, Some((i, &field)))?;
            }
        }
        Ok(())
    }

    /// The sweep file.
    pub fn file(&self) -> &SweepFile {
        &self.file
    }

    /// The base scenario.
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// The sweep's name.
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// The canonical text: the sweep file and its base scenario re-serialised as TOML, so
    /// comments, spacing and key order do not change it.
    pub fn canonical(&self) -> &str {
        &self.canonical
    }

    /// `sha256:<hex>` of [`Sweep::canonical`].
    pub fn hash(&self) -> &str {
        &self.hash
    }

    /// Number of runs: (product of the grid sizes) × draws.
    pub fn len(&self) -> usize {
        self.grid.iter().product::<usize>() * self.file.draws
    }

    /// Never true (a sweep has at least one run); for clippy's `len_without_is_empty`.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The parameter columns: a random mission's ([`crate::random::columns`]), then one per
    /// `vary` entry in order.
    pub fn columns(&self) -> &[ParamColumn] {
        &self.columns
    }

    /// The type of each parameter column.
    pub fn param_types(&self) -> Vec<ParamType> {
        self.columns.iter().map(|c| c.ty).collect()
    }

    /// The parameter column names.
    pub fn param_columns(&self) -> Vec<String> {
        self.columns.iter().map(|c| c.name.clone()).collect()
    }

    /// How many parameter columns come before the `vary` entries' (a random mission's).
    fn drawn_columns(&self) -> usize {
        self.columns.len() - self.file.vary.len()
    }

    /// Run `index`'s grid point and draw. Runs are numbered with the draw fastest, then the
    /// grid entries, the last-listed fastest: `index = grid_point × draws + draw`.
    fn split(&self, index: usize) -> (Vec<usize>, usize) {
        let draw = index % self.file.draws;
        let mut g = index / self.file.draws;
        let mut point = vec![0; self.grid.len()];
        for (slot, size) in point.iter_mut().zip(&self.grid).rev() {
            *slot = g % size;
            g /= size;
        }
        (point, draw)
    }

    /// Run `index`'s parameters (one per `vary` entry, as the table's columns hold them) and its
    /// overrides in the order they apply. The random draws come from ChaCha8 seeded with the
    /// sweep's seed on stream `draw = index mod draws`: every grid point sees the same draws
    /// (common random numbers, so grid points are compared on the same loss times, say), and
    /// nothing depends on other runs.
    pub fn overrides(&self, index: usize) -> Result<(Vec<Param>, Overrides), SweepError> {
        let (params, entries) = self.entry_overrides(index)?;
        Ok((params, entries.into_iter().flatten().collect()))
    }

    /// [`Sweep::overrides`] grouped by `vary` entry.
    fn entry_overrides(&self, index: usize) -> Result<(Vec<Param>, Vec<Overrides>), SweepError> {
        if index >= self.len() {
            return Err(SweepError::invalid(
                "run",
                format!("no run {index} (the sweep has {})", self.len()),
            ));
        }
        let (point, draw) = self.split(index);
        let mut rng = ChaCha8Rng::seed_from_u64(self.file.seed);
        rng.set_stream(draw as u64);
        let mut params = Vec::with_capacity(self.file.vary.len());
        let mut entries = Vec::with_capacity(self.file.vary.len());
        let mut g = point.iter();
        let types = &self.columns[self.drawn_columns()..];
        for (i, (v, t)) in self
            .file
            .vary
            .iter()
            .zip(types.iter().map(|c| &c.ty))
            .enumerate()
        {
            let path = || v.path.clone().unwrap_or_default();
            let bad = |f: &str, e: String| SweepError::invalid(at(i, f), e);
            let mut overrides = Vec::new();
            match v.kind {
                Kind::Grid => {
                    let k = *g.next().unwrap_or(&0);
                    let value = v.values.as_deref().unwrap_or_default()[k].clone();
                    params.push(param(&value, *t));
                    overrides.push((path(), value));
                }
                Kind::Cases => {
                    let k = *g.next().unwrap_or(&0);
                    let case = &v.cases.as_deref().unwrap_or_default()[k];
                    params.push(Param::Text(case.label.clone()));
                    overrides.extend(case.set.iter().map(|(p, x)| (p.clone(), x.clone())));
                }
                Kind::Uniform => {
                    let (lo, hi) = (v.low.unwrap_or(0.0), v.high.unwrap_or(1.0));
                    let d = Uniform::new(lo, hi).map_err(|e| bad("low", e.to_string()))?;
                    let x: f64 = d.sample(&mut rng);
                    params.push(Param::Float(x));
                    overrides.push((path(), toml::Value::Float(x)));
                }
                Kind::Normal => {
                    let d = Normal::new(v.mean.unwrap_or(0.0), v.sd.unwrap_or(1.0))
                        .map_err(|e| bad("sd", e.to_string()))?;
                    let x: f64 = d.sample(&mut rng);
                    params.push(Param::Float(x));
                    overrides.push((path(), toml::Value::Float(x)));
                }
                Kind::Choice => {
                    let values = v.values.as_deref().unwrap_or_default();
                    let d =
                        Uniform::new(0, values.len()).map_err(|e| bad("values", e.to_string()))?;
                    let value = values[d.sample(&mut rng)].clone();
                    params.push(param(&value, *t));
                    overrides.push((path(), value));
                }
            }
            entries.push(overrides);
        }
        Ok((params, entries))
    }

    /// Run `index`'s parameters, one per column ([`Sweep::columns`]): its random mission's, then
    /// its `vary` entries'.
    pub fn parameters(&self, index: usize) -> Result<Vec<Param>, SweepError> {
        let (drawn, _) = self.mission(index)?;
        let (params, _) = self.overrides(index)?;
        Ok(drawn.into_iter().chain(params).collect())
    }

    /// Run `index`'s random mission (its column values and scenario), or the base with none.
    /// Its draws come from ChaCha8 on the sweep's seed, stream `2⁶³ + draw`: apart from the
    /// `vary` entries' (stream `draw`), and the same for every grid point.
    fn mission(&self, index: usize) -> Result<(Vec<Param>, Scenario), SweepError> {
        let Some(rules) = &self.file.random else {
            return Ok((Vec::new(), self.base.clone()));
        };
        let (_, draw) = self.split(index);
        let mut rng = ChaCha8Rng::seed_from_u64(self.file.seed);
        rng.set_stream((1 << 63) | draw as u64);
        let (scenario, params) = random::draw(rules, &self.base, &mut rng)?;
        Ok((params, scenario))
    }

    /// Run `index`'s scenario: the base (or its random mission) with the run's overrides applied
    /// in `vary` order, then validated as a scenario file would be, and the controller keys it
    /// leaves out derived from its team. Its name is `<sweep name>#<index>`.
    pub fn scenario(&self, index: usize) -> Result<Scenario, SweepError> {
        let (_, overrides) = self.overrides(index)?;
        let (_, base) = self.mission(index)?;
        self.finish_scenario(index, base, &overrides)
    }

    /// Run `index`'s parameters ([`Sweep::parameters`]) and scenario ([`Sweep::scenario`]) from
    /// one draw of its random mission. The parameters come even when the scenario is refused
    /// (an override it cannot take): the error is the second member's.
    pub fn parameters_and_scenario(
        &self,
        index: usize,
    ) -> Result<(Vec<Param>, Result<Scenario, SweepError>), SweepError> {
        let (params, overrides) = self.overrides(index)?;
        let (drawn, base) = self.mission(index)?;
        let scenario = self.finish_scenario(index, base, &overrides);
        Ok((drawn.into_iter().chain(params).collect(), scenario))
    }

    /// `base` with the run's overrides applied, validated, its derived keys derived, and named
    /// `<sweep name>#<index>`.
    fn finish_scenario(
        &self,
        index: usize,
        mut base: Scenario,
        overrides: &Overrides,
    ) -> Result<Scenario, SweepError> {
        base.analysis.oracle = self.file.oracle;
        let mut s = base.with_overrides(overrides.iter().map(|(p, v)| (p.as_str(), v.clone())))?;
        s.name = format!("{}#{index}", self.file.name);
        Ok(s)
    }
}

/// Overrides: field path → value, in the order they apply.
pub type Overrides = Vec<(String, toml::Value)>;

/// The table's columns besides the parameters ([`crate::table::Table`]), and the two keys a
/// row adds in the journal and `timing.csv` (`parameters`, `wall_s`): a `vary` entry cannot take
/// these names. A test of the table checks that it writes exactly these.
pub const FIXED_COLUMNS: [&str; 34] = [
    "run",
    "status",
    "held",
    "error",
    "feasible",
    "phases",
    "ticks",
    "ticks_short_total",
    "ticks_short",
    "worst_shortfall",
    "worst_force_n",
    "worst_torque_nm",
    "ticks_short_physics",
    "ticks_short_split",
    "ticks_short_split_late",
    "worst_team_shortfall",
    "start_position_rms_m",
    "start_position_final_m",
    "start_attitude_rms_rad",
    "start_attitude_final_rad",
    "end_from_s",
    "end_position_rms_m",
    "end_position_final_m",
    "end_attitude_rms_rad",
    "end_attitude_final_rad",
    "end_position_max_late_m",
    "end_position_max_m",
    "end_position_max_after_2s_m",
    "end_settle_s",
    "mass_sum_kg",
    "mass_error_kg",
    "final_v_j",
    "wall_s",
    "parameters",
];

/// Most runs a sweep may have.
pub const MAX_RUNS: usize = 100_000_000;

/// The column of `vary` entry `i`.
fn vary_column(i: usize, v: &Vary, ty: ParamType, name: String) -> ParamColumn {
    let what = match v.kind {
        Kind::Grid => "grid value of",
        Kind::Choice => "value drawn (choice) of",
        Kind::Uniform => "value drawn (uniform) of",
        Kind::Normal => "value drawn (normal) of",
        Kind::Cases => "label of the case of",
    };
    let field = match v.kind {
        Kind::Cases => format!("vary[{i}] ({name})"),
        _ => format!("scenario field {}", v.path.as_deref().unwrap_or_default()),
    };
    // The varied field's unit; a case's column holds its label.
    let unit = match v.kind {
        Kind::Cases => "",
        _ => v
            .path
            .as_deref()
            .and_then(cotransport_sim::scenario::units::field_unit)
            .unwrap_or(""),
    };
    let grouping = match v.kind {
        Kind::Cases => Grouping::Values(
            v.cases
                .iter()
                .flatten()
                .map(|c| Param::Text(c.label.clone()))
                .collect(),
        ),
        Kind::Grid | Kind::Choice => {
            // Every value of the file, in its order, once each.
            let mut values: Vec<Param> = Vec::new();
            for p in v.values.iter().flatten().map(|x| param(x, ty)) {
                if !values.contains(&p) {
                    values.push(p);
                }
            }
            Grouping::Values(values)
        }
        Kind::Uniform => Grouping::Bins {
            range: Some([v.low.unwrap_or(0.0), v.high.unwrap_or(1.0)]),
            bins: v.bins.unwrap_or(5),
        },
        Kind::Normal => Grouping::Bins {
            range: None,
            bins: v.bins.unwrap_or(5),
        },
    };
    ParamColumn {
        name,
        ty,
        unit: unit.to_owned(),
        description: format!("parameter: {what} {field}"),
        grouping,
        grid: v.kind.is_grid(),
    }
}

/// Parses the sweep file's TOML, naming the field (and line) of a bad key or value.
fn parse_file(text: &str) -> Result<SweepFile, SweepError> {
    let line = |span: Option<std::ops::Range<usize>>| {
        span.map(|s| text[..s.start.min(text.len())].lines().count().max(1))
    };
    let de = toml::Deserializer::parse(text).map_err(|e| {
        let at = line(e.span()).map_or("sweep".to_owned(), |l| format!("line {l}"));
        SweepError::invalid(at, e.message())
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let e = e.into_inner();
        let at = match (path.as_str(), line(e.span())) {
            (".", Some(l)) => format!("line {l}"),
            (".", None) => "sweep".to_owned(),
            (p, Some(l)) => format!("{p} (line {l})"),
            (p, None) => p.to_owned(),
        };
        SweepError::invalid(at, e.message())
    })
}

/// Checks entry `i` of `vary` (its fields for its kind, its distribution), and returns its
/// column type. Its values are tried on the scenario by [`Sweep::dry_check`].
fn check_entry(i: usize, v: &Vary) -> Result<ParamType, SweepError> {
    let name = match v.kind {
        Kind::Grid => "a grid",
        Kind::Cases => "a cases entry",
        Kind::Uniform => "a uniform draw",
        Kind::Normal => "a normal draw",
        Kind::Choice => "a choice",
    };
    let allowed: &[&str] = match v.kind {
        Kind::Grid | Kind::Choice => &["path", "values"],
        Kind::Cases => &["cases"],
        Kind::Uniform => &["path", "low", "high", "bins"],
        Kind::Normal => &["path", "mean", "sd", "bins"],
    };
    let present = [
        ("path", v.path.is_some()),
        ("values", v.values.is_some()),
        ("low", v.low.is_some()),
        ("high", v.high.is_some()),
        ("mean", v.mean.is_some()),
        ("sd", v.sd.is_some()),
        ("cases", v.cases.is_some()),
        ("bins", v.bins.is_some()),
    ];
    for (field, here) in present {
        if here && !allowed.contains(&field) {
            return Err(SweepError::invalid(
                at(i, field),
                format!("not a field of {name} (it takes {})", allowed.join(", ")),
            ));
        }
        if !here && allowed.contains(&field) && field != "bins" {
            return Err(SweepError::invalid(
                at(i, field),
                format!("missing: {name} needs {}", allowed.join(", ")),
            ));
        }
    }
    if let Some(name) = &v.name
        && name.is_empty()
    {
        return Err(SweepError::invalid(at(i, "name"), "must not be empty"));
    }
    if v.kind == Kind::Cases && v.name.is_none() {
        return Err(SweepError::invalid(
            at(i, "name"),
            "missing: a cases entry needs a name for its column",
        ));
    }
    if let Some(b) = v.bins
        && b == 0
    {
        return Err(SweepError::invalid(at(i, "bins"), "must be at least 1"));
    }
    match v.kind {
        Kind::Grid | Kind::Choice => {
            let values = v.values.as_deref().unwrap_or_default();
            if values.is_empty() {
                return Err(SweepError::invalid(at(i, "values"), "must not be empty"));
            }
            Ok(values_type(values))
        }
        Kind::Cases => {
            let cases = v.cases.as_deref().unwrap_or_default();
            if cases.is_empty() {
                return Err(SweepError::invalid(at(i, "cases"), "must not be empty"));
            }
            for (k, case) in cases.iter().enumerate() {
                if case.set.is_empty() {
                    return Err(SweepError::invalid(
                        at(i, &format!("cases[{k}].set")),
                        "must set at least one field",
                    ));
                }
                if cases[..k].iter().any(|c| c.label == case.label) {
                    return Err(SweepError::invalid(
                        at(i, &format!("cases[{k}].label")),
                        format!("{:?} is used twice", case.label),
                    ));
                }
            }
            Ok(ParamType::Text)
        }
        Kind::Uniform => {
            let (lo, hi) = (v.low.unwrap_or(0.0), v.high.unwrap_or(0.0));
            if !lo.is_finite() {
                return Err(SweepError::invalid(at(i, "low"), "must be finite"));
            }
            if !(hi.is_finite() && lo < hi) {
                return Err(SweepError::invalid(
                    at(i, "low"),
                    format!("needs low < high (both finite), got [{lo}, {hi}]"),
                ));
            }
            Ok(ParamType::Float)
        }
        Kind::Normal => {
            let (mean, sd) = (v.mean.unwrap_or(0.0), v.sd.unwrap_or(0.0));
            if !mean.is_finite() {
                return Err(SweepError::invalid(at(i, "mean"), "must be finite"));
            }
            if !(sd.is_finite() && sd > 0.0) {
                return Err(SweepError::invalid(
                    at(i, "sd"),
                    format!("must be a positive finite standard deviation, got {sd}"),
                ));
            }
            Ok(ParamType::Float)
        }
    }
}
