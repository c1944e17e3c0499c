//! `cotransport verify`: the proof-property checks on the paper's payload and random bodies.

use cotransport::alloc::presets;
use cotransport::control::{Agent, AgentOptions, Estimates, Feedback, Gains, Sharing};
use cotransport::model::{Gravity, ParamVector, Reference, RigidBody, paper};
use cotransport::verify::{
    ClosedLoop, DynamicsModel, LinearizationEvidence, Motion, PaperPrinted, Report, sample_bodies,
    sample_motions, verify, verify_model,
};
use nalgebra::{Rotation3, Vector3};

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
    /// The paper's team (four `hexarotor` bodies at the grasp points, default gains) linearized
    /// while holding a pose with exact estimates, under each law of MODEL.md §7.
    closed_loop: Vec<LawEvidence>,
}

/// One law's linearization.
#[derive(serde::Serialize)]
struct LawEvidence {
    /// `"equal"` or `"own-point"`.
    sharing: &'static str,
    /// `"p_s"` or `"own-point"`.
    feedback: &'static str,
    /// Whether it shows what the proof predicts.
    passed: bool,
    /// The eigenvalues.
    evidence: LinearizationEvidence,
}

/// The laws `verify` linearizes: the paper's, and agent-frame sharing with own-point feedback.
const LAWS: [(Sharing, Feedback); 2] = [
    (Sharing::Equal, Feedback::MeasurementPoint),
    (Sharing::OwnPoint, Feedback::OwnPoint),
];

/// Relative bound on the full loop's largest real part (difference noise; see
/// `tests/closed_loop_linearization.rs`).
const NEUTRAL_RTOL: f64 = 1e-6;

/// Linearizes the paper's team at a hold under one law: composite of the payload and four
/// `hexarotor` bodies, default gains (read about each agent's point under own-point sharing),
/// exact estimates (the equal split `a/n`, an equilibrium of every law).
fn paper_closed_loop(
    gravity: Gravity,
    sharing: Sharing,
    feedback: Feedback,
) -> Result<LinearizationEvidence, String> {
    let vehicle = presets::by_name("hexarotor").map_err(|e| e.to_string())?;
    let (composite, points) = presets::paper_team(&vehicle).map_err(|e| e.to_string())?;
    let body = RigidBody::new(&composite.params().map_err(|e| e.to_string())?, gravity);
    let agents = points
        .iter()
        .map(|d| {
            let base = Gains::default();
            let (gamma_a, a) = sharing.agent_start(&base.gamma_a, &ParamVector::zeros(), d);
            let gains = Gains {
                feedback,
                gamma_a,
                ..base
            };
            Agent::new(
                gains,
                gravity,
                Estimates { a, d: *d },
                AgentOptions::default(),
            )
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let rates = |a: &Agent,
                 s: &cotransport::model::BodyState,
                 o: &cotransport::control::LawOutput| a.rates(s, o);
    let loop_ = ClosedLoop {
        split: ClosedLoop::equal_split(&body, points.len()),
        body,
        points,
        agents,
        hold: Reference::hold(Vector3::zeros(), Rotation3::identity()),
        rates: &rates,
    };
    loop_.linearize().map_err(|e| e.to_string())
}

/// Whether the linearization shows what the proof predicts.
fn closed_loop_ok(e: &LinearizationEvidence) -> bool {
    let scale = e
        .predicted_tracking
        .iter()
        .fold(0.0f64, |a, b| a.max(b.abs()));
    e.tracking_max_real < 0.0
        && e.tracking_mismatch <= 1e-4
        && e.full_max_real <= NEUTRAL_RTOL * scale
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

    let closed_loop = LAWS
        .iter()
        .map(|(sharing, feedback)| {
            let evidence = paper_closed_loop(args.gravity, *sharing, *feedback)?;
            Ok(LawEvidence {
                sharing: sharing.name(),
                feedback: feedback.name(),
                passed: closed_loop_ok(&evidence),
                evidence,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let loop_ok = closed_loop.iter().all(|l| l.passed);
    let model_ok = paper_report.passed() && random_report.passed() && loop_ok;
    let printed_caught = printed_report.evidence.iter().all(|e| !e.passed);
    let out = VerifyOutput {
        passed: model_ok && printed_caught,
        model: vec![paper_report, random_report],
        paper_printed: printed_report,
        closed_loop,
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
