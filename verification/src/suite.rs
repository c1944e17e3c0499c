//! The whole suite `cotransport verify` runs, as one call returning its evidence: the four
//! checks on the paper's payload and on random consistent bodies, the same checks on the paper's
//! printed `M` and `C` (each must report the violation), and the paper's team linearized at a
//! hold under each law of docs/model.md §7. The CLI prints it; the Python package returns it as a
//! dict.

use cotransport_alloc::presets;
use cotransport_control::{Agent, AgentOptions, Estimates, Feedback, Gains, Sharing};
use cotransport_model::{Gravity, ParamVector, Reference, RigidBody, paper};
use nalgebra::{Rotation3, Vector3};
use serde::Serialize;

use crate::{
    ClosedLoop, DynamicsModel, LinearizationEvidence, Motion, PaperPrinted, Report, sample_bodies,
    sample_motions, verify, verify_model,
};

/// What the suite samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteOptions {
    /// Random motions (orientation, twist, accelerations) per section (≥ 1). Default 1000.
    pub samples: usize,
    /// Random physically consistent bodies in the second section (≥ 1). Default 100.
    pub bodies: usize,
    /// Seed of the deterministic draw. Default 0.
    pub seed: u64,
    /// Gravity. Default Earth's.
    pub gravity: Gravity,
}

impl Default for SuiteOptions {
    fn default() -> Self {
        Self {
            samples: 1000,
            bodies: 100,
            seed: 0,
            gravity: Gravity::EARTH,
        }
    }
}

/// Largest number of samples or bodies the suite draws (the CLI's range).
pub const MAX_SAMPLES: usize = 10_000_000;

/// Why the suite could not run: one line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SuiteError(pub String);

/// Everything the suite found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Suite {
    /// Whether the model passed everywhere and the printed matrices failed every check.
    pub passed: bool,
    /// Sections that must pass.
    pub model: Vec<Report>,
    /// The paper's printed matrices: every check must report a violation.
    pub paper_printed: Report,
    /// The paper's team (four `hexarotor` bodies at the grasp points, default gains) linearized
    /// while holding a pose with exact estimates, under each law of docs/model.md §7.
    pub closed_loop: Vec<LawEvidence>,
}

impl Suite {
    /// Whether every property held on the model (both sections and every law's linearization).
    pub fn model_ok(&self) -> bool {
        self.model.iter().all(Report::passed) && self.closed_loop.iter().all(|l| l.passed)
    }

    /// Whether every check reported the violation of the paper's printed matrices.
    pub fn printed_caught(&self) -> bool {
        self.paper_printed.evidence.iter().all(|e| !e.passed)
    }
}

/// One law's linearization.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LawEvidence {
    /// `"equal"` or `"own-point"`.
    pub sharing: &'static str,
    /// `"p_s"` or `"own-point"`.
    pub feedback: &'static str,
    /// Whether it shows what the proof predicts.
    pub passed: bool,
    /// The eigenvalues.
    pub evidence: LinearizationEvidence,
}

/// The laws the suite linearizes: the paper's, and agent-frame sharing with own-point feedback.
pub const LAWS: [(Sharing, Feedback); 2] = [
    (Sharing::Equal, Feedback::MeasurementPoint),
    (Sharing::OwnPoint, Feedback::OwnPoint),
];

/// Relative bound on the full loop's largest real part (difference noise; see
/// `tests/closed_loop_linearization.rs`).
pub const NEUTRAL_RTOL: f64 = 1e-6;

/// Linearizes the paper's team at a hold under one law: composite of the payload and four
/// `hexarotor` bodies, default gains (read about each agent's point under own-point sharing),
/// exact estimates (the equal split `a/n`, an equilibrium of every law).
pub fn paper_closed_loop(
    gravity: Gravity,
    sharing: Sharing,
    feedback: Feedback,
) -> Result<LinearizationEvidence, SuiteError> {
    let err = |e: &dyn std::fmt::Display| SuiteError(e.to_string());
    let vehicle = presets::by_name("hexarotor").map_err(|e| err(&e))?;
    let (composite, points) = presets::paper_team(&vehicle).map_err(|e| err(&e))?;
    let body = RigidBody::new(&composite.params().map_err(|e| err(&e))?, gravity);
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
        .map_err(|e| err(&e))?;
    let rates = |a: &Agent,
                 s: &cotransport_model::BodyState,
                 r: &Reference,
                 o: &cotransport_control::LawOutput| a.rates(s, r, o);
    let loop_ = ClosedLoop {
        split: ClosedLoop::equal_split(&body, points.len()),
        body,
        points,
        agents,
        hold: Reference::hold(Vector3::zeros(), Rotation3::identity()),
        rates: &rates,
    };
    loop_.linearize().map_err(|e| err(&e))
}

/// Whether the linearization shows what the proof predicts.
pub fn closed_loop_ok(e: &LinearizationEvidence) -> bool {
    let scale = e
        .predicted_tracking
        .iter()
        .fold(0.0f64, |a, b| a.max(b.abs()));
    e.tracking_max_real < 0.0
        && e.tracking_mismatch <= 1e-4
        && e.full_max_real <= NEUTRAL_RTOL * scale
}

/// Runs the suite. Refuses sample or body counts outside `1..=`[`MAX_SAMPLES`], naming the
/// option.
pub fn run(options: &SuiteOptions) -> Result<Suite, SuiteError> {
    for (name, n) in [("samples", options.samples), ("bodies", options.bodies)] {
        if !(1..=MAX_SAMPLES).contains(&n) {
            return Err(SuiteError(format!(
                "{name}: must be in 1..={MAX_SAMPLES}, got {n}"
            )));
        }
    }
    let payload = paper::payload().map_err(|e| SuiteError(format!("paper payload: {e}")))?;
    let motions: Vec<Motion> =
        sample_motions(options.samples, options.seed).map_err(|e| SuiteError(e.to_string()))?;
    let body = RigidBody::new(&payload, options.gravity);
    let g = options.gravity.0;

    let paper_report = verify_model(
        &format!("paper payload (docs/model.md §6), g = {g} m/s²"),
        &body,
        &motions,
    );

    let bodies: Vec<RigidBody> = sample_bodies(options.bodies, options.seed.wrapping_add(1))
        .map_err(|e| SuiteError(e.to_string()))?
        .iter()
        .map(|b| RigidBody::new(b, options.gravity))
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
        "paper's printed M and C (docs/model.md Errata), paper payload: every check must FAIL",
        &printed,
        &motions,
    );

    let closed_loop = LAWS
        .iter()
        .map(|(sharing, feedback)| {
            let evidence = paper_closed_loop(options.gravity, *sharing, *feedback)?;
            Ok(LawEvidence {
                sharing: sharing.name(),
                feedback: feedback.name(),
                passed: closed_loop_ok(&evidence),
                evidence,
            })
        })
        .collect::<Result<Vec<_>, SuiteError>>()?;
    let mut suite = Suite {
        passed: false,
        model: vec![paper_report, random_report],
        paper_printed: printed_report,
        closed_loop,
    };
    suite.passed = suite.model_ok() && suite.printed_caught();
    Ok(suite)
}
