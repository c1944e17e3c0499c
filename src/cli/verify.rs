//! `cotransport verify`: the proof-property checks on the paper's payload and random bodies.

use cotransport::model::Gravity;
use cotransport::verify::suite::{self, LawEvidence, SuiteOptions};

/// Options of `cotransport verify`.
#[derive(clap::Args)]
pub struct VerifyArgs {
    /// Number of random motions (orientation, twist, accelerations) per section.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub samples: u32,
    /// Number of random physically consistent bodies in the second section.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub bodies: u32,
    /// Seed of the deterministic sample draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Gravity: earth, moon, mars, zero, or a magnitude in m/s².
    #[arg(long, default_value = "earth", allow_negative_numbers = true)]
    pub gravity: Gravity,
    /// Print the evidence as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

fn closed_loop_table(law: &LawEvidence) -> String {
    let (e, ok) = (&law.evidence, law.passed);
    let mut t = comfy_table::Table::new();
    t.load_style(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(["figure", "value", "must be"]);
    let range = |v: &[f64]| {
        format!(
            "{:.4} … {:.4}",
            v.first().copied().unwrap_or(f64::NAN),
            v.last().copied().unwrap_or(f64::NAN)
        )
    };
    let re: Vec<f64> = e.tracking.iter().map(|z| z.0).collect();
    t.add_row([
        "state dimension (12 + 13n)".to_owned(),
        e.dimension.to_string(),
        String::new(),
    ]);
    t.add_row([
        "tracking eigenvalues, real parts (1/s)".to_owned(),
        range(&re),
        "< 0".to_owned(),
    ]);
    t.add_row([
        "predicted: −β ×6 and eig(−M⁻¹ Σ D_i) (1/s)".to_owned(),
        range(&e.predicted_tracking),
        String::new(),
    ]);
    t.add_row([
        "tracking mismatch (relative)".to_owned(),
        format!("{:.2e}", e.tracking_mismatch),
        "≤ 1e-4".to_owned(),
    ]);
    t.add_row([
        "full loop, largest real part (1/s)".to_owned(),
        format!("{:.2e}", e.full_max_real),
        "≤ 0 (neutral)".to_owned(),
    ]);
    t.add_row([
        "estimate-on-estimate block (relative)".to_owned(),
        format!("{:.2e}", e.estimate_block),
        "≈ 0".to_owned(),
    ]);
    format!(
        "closed loop at a hold: paper team of 4 hexarotor, default gains, exact estimates, \
         sharing {}, feedback {}: {}\n{t}",
        law.sharing,
        law.feedback,
        if ok { "pass" } else { "FAIL" }
    )
}

/// Runs the checks; `Ok(true)` when the model passes and the printed matrices are caught.
pub fn run(args: &VerifyArgs) -> Result<bool, String> {
    let out = suite::run(&SuiteOptions {
        samples: args.samples as usize,
        bodies: args.bodies as usize,
        seed: args.seed,
        gravity: args.gravity,
    })
    .map_err(|e| e.to_string())?;
    let (model_ok, printed_caught) = (out.model_ok(), out.printed_caught());
    if args.json {
        let text = serde_json::to_string_pretty(&out).map_err(|e| format!("json: {e}"))?;
        super::emit(&text)?;
    } else {
        let mut text = String::new();
        for r in &out.model {
            text.push_str(&format!("{}\n\n", r.table()));
        }
        text.push_str(&format!("{}\n\n", out.paper_printed.table()));
        for law in &out.closed_loop {
            text.push_str(&format!("{}\n\n", closed_loop_table(law)));
        }
        text.push_str(&format!(
            "model: {}; paper's printed M and C: {}",
            if model_ok {
                "every property holds"
            } else {
                "PROPERTY VIOLATED"
            },
            if printed_caught {
                "every check reports the violation, as it must"
            } else {
                "SOME CHECK MISSED THE VIOLATION"
            }
        ));
        super::emit(&text)?;
    }
    Ok(out.passed)
}
