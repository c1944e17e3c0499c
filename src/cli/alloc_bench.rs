//! `cotransport alloc-bench`: the allocation benchmark suite (`cotransport-alloc-bench`) on the
//! presets and the user's vehicle files, its files written into one folder and its summary
//! printed.

use std::path::PathBuf;

use cotransport::alloc::request::load_vehicle;
use cotransport::alloc_bench::{Class, Suite, builtin_contenders, preset_vehicles};
use indicatif::{ProgressBar, ProgressStyle};

/// Options of `cotransport alloc-bench`.
#[derive(clap::Args)]
pub struct AllocBenchArgs {
    /// Folder for results.parquet, results.csv, columns.json, suite.json, summary.md and
    /// profiles.svg (created if missing).
    #[arg(long, default_value = "alloc-bench")]
    out: PathBuf,
    /// Seed of the drawn wrenches.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Wrenches per case and class (ticks: consecutive control ticks).
    #[arg(long, default_value_t = 1000)]
    wrenches: usize,
    /// A vehicle preset or a vehicle JSON file (the shape `cotransport allocate` reads) to add
    /// to the suite, with its actuator 0 lost and stuck; repeatable.
    #[arg(long = "vehicle", value_name = "NAME|FILE")]
    vehicles: Vec<String>,
    /// Leave the presets out: rate only the `--vehicle`s.
    #[arg(long)]
    no_presets: bool,
    /// Only these methods (comma-separated; default: every one: active-set, the other built-in
    /// methods, wls-alloc, daqp when built).
    #[arg(long, value_delimiter = ',')]
    methods: Option<Vec<String>>,
    /// Only these wrench classes (comma-separated: interior, facet, outside, far, ticks).
    #[arg(long, value_delimiter = ',')]
    classes: Option<Vec<String>>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs the suite; `Ok(true)` when it ran.
pub fn run(args: &AllocBenchArgs) -> Result<bool, String> {
    let mut vehicles = if args.no_presets {
        Vec::new()
    } else {
        preset_vehicles()
    };
    for (i, spec) in args.vehicles.iter().enumerate() {
        let v = load_vehicle(spec).map_err(|e| format!("--vehicle[{i}] {spec}: {e}"))?;
        if vehicles.iter().any(|w| w.name == v.name) {
            return Err(format!(
                "--vehicle[{i}] {spec}: a vehicle named {:?} is already in the suite",
                v.name
            ));
        }
        vehicles.push(v);
    }
    let classes = match &args.classes {
        None => Class::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|n| {
                Class::ALL
                    .into_iter()
                    .find(|c| c.name() == n)
                    .ok_or_else(|| {
                        format!(
                            "--classes: unknown class {n:?} (one of interior, facet, outside, far, ticks)"
                        )
                    })
            })
            .collect::<Result<_, _>>()?,
    };
    let mut contenders = builtin_contenders();
    if let Some(names) = &args.methods {
        for n in names {
            if !contenders.iter().any(|c| &c.name == n) {
                let known: Vec<&str> = contenders.iter().map(|c| c.name.as_str()).collect();
                return Err(format!(
                    "--methods: unknown method {n:?} (one of {})",
                    known.join(", ")
                ));
            }
        }
        contenders.retain(|c| names.contains(&c.name));
    }
    let suite = Suite {
        seed: args.seed,
        wrenches: args.wrenches,
        vehicles,
        classes,
        ..Suite::default()
    };
    suite.validate().map_err(|e| e.to_string())?;
    let cases = suite.cases().map_err(|e| e.to_string())?.len();
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(cases as u64);
        b.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} cases {msg}")
                .map_err(|e| e.to_string())?,
        );
        b
    };
    let report = suite
        .run(&contenders, &mut |name| {
            bar.inc(1);
            bar.set_message(name.to_owned());
        })
        .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    report.write(&args.out).map_err(|e| e.to_string())?;
    super::emit(&report.markdown())?;
    super::emit(&format!("written to {}", args.out.display()))?;
    Ok(true)
}
