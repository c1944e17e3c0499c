//! `cotransport verify`: the proof-property checks on the paper's payload and random bodies.

use cotransport::model::{Gravity, RigidBody, paper};
use cotransport::verify::{
    DynamicsModel, Motion, PaperPrinted, Report, sample_bodies, sample_motions, verify,
    verify_model,
};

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

#[derive(serde::Serialize)]
struct VerifyOutput {
    /// Whether the model passed everywhere and the printed matrices failed every check.
    passed: bool,
    /// Sections that must pass.
    model: Vec<Report>,
    /// The paper's printed matrices: every check must report a violation.
    paper_printed: Report,
}

/// Runs the checks; `Ok(true)` when the model passes and the printed matrices are caught.
pub fn run(args: &VerifyArgs) -> Result<bool, String> {
    let payload = paper::payload().map_err(|e| format!("paper payload: {e}"))?;
    let motions: Vec<Motion> =
        sample_motions(args.samples as usize, args.seed).map_err(|e| e.to_string())?;
    let body = RigidBody::new(&payload, args.gravity);
    let g = args.gravity.0;

    let paper_report = verify_model(
        &format!("paper payload (MODEL.md §6), g = {g} m/s²"),
        &body,
        &motions,
    );

    let bodies: Vec<RigidBody> = sample_bodies(args.bodies as usize, args.seed.wrapping_add(1))
        .map_err(|e| e.to_string())?
        .iter()
        .map(|b| RigidBody::new(b, args.gravity))
        .collect();
    let cases: Vec<(&dyn DynamicsModel, &Motion)> = motions
        .iter()
        .enumerate()
        .map(|(i, m)| (&bodies[i % bodies.len()] as &dyn DynamicsModel, m))
        .collect();
    let random_report = verify(
        &format!("{} random consistent bodies, g = {g} m/s²", bodies.len()),
        &cases,
    );

    let printed = PaperPrinted::new(body);
    let printed_report = verify_model(
        "paper's printed M and C (MODEL.md Errata), paper payload: every check must FAIL",
        &printed,
        &motions,
    );

    let model_ok = paper_report.passed() && random_report.passed();
    let printed_caught = printed_report.evidence.iter().all(|e| !e.passed);
    let out = VerifyOutput {
        passed: model_ok && printed_caught,
        model: vec![paper_report, random_report],
        paper_printed: printed_report,
    };
    if args.json {
        let text = serde_json::to_string_pretty(&out).map_err(|e| format!("json: {e}"))?;
        super::emit(&text)?;
    } else {
        let mut text = String::new();
        for r in &out.model {
            text.push_str(&format!("{}\n\n", r.table()));
        }
        text.push_str(&format!("{}\n\n", out.paper_printed.table()));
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
