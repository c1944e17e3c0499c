//! Measurement noise against the adaptation, on the plant: the paper's tugs hold a pose in zero
//! gravity (no event) under motion-capture noise. Uncompensated, the team's mass estimate grows
//! at the closed-form rate of the noise's bias (crate `cotransport-control`, module `noise`):
//! `Σ_i Γ_m β 3 σ_v²` under equal sharing, where nothing restores it. Compensated, it stays.
//! With each agent's estimator the same closed form holds with `σ_v` the deviation of the part
//! of the filter's error the noise makes (`estimator::noise_deviations`; 3.0 mm/s of the
//! sensor's 5 here): the drift the filter leaves is the one that formula predicts, and the
//! compensation sized from it removes it.

use cotransport::control::MeasurementNoise;
use cotransport::sim::Scenario;
use cotransport::sim::mission::Mission;
use cotransport::sim::scenario::{EstimatorKind, InitialSpec, ReferenceSpec};

/// Seconds held.
const HOLD: f64 = 10.0;

fn held_under_noise(compensated: bool, estimator: EstimatorKind) -> (Scenario, f64) {
    let mut s = Scenario::builtin("paper-tug").unwrap();
    s.duration = HOLD;
    s.events.clear();
    s.reference = ReferenceSpec::Hold {
        position: [0.0; 3],
        attitude: [0.0; 3],
    };
    s.initial = InitialSpec {
        position: [0.0; 3],
        attitude: [0.0; 3],
        velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
    };
    s.noise.seed = 11;
    s.noise.position = 1e-3;
    s.noise.attitude = 0.5f64.to_radians();
    s.noise.velocity = 5e-3;
    s.noise.angular_velocity = 0.5f64.to_radians();
    s.controller.estimator = Some(estimator);
    if !compensated {
        s.controller.noise = Some(MeasurementNoise::default());
    }
    let outcome = Mission::new(&s).unwrap().run(&mut |_, _| {}).unwrap();
    let sum = |k: usize| -> f64 {
        outcome.ticks[k]
            .agents
            .iter()
            .map(|a| a.estimates.a[0])
            .sum()
    };
    let growth = sum(outcome.ticks.len() - 1) - sum(0);
    (s, growth)
}

#[test]
fn the_noise_bias_drives_the_mass_estimate_unless_compensated() {
    let (s, raw) = held_under_noise(false, EstimatorKind::None);
    let c = &s.controller;
    let predicted =
        s.agents.len() as f64 * c.gamma_a[0] * c.beta * 3.0 * s.noise.velocity.powi(2) * HOLD;
    assert!(
        (raw - predicted).abs() <= 0.15 * predicted,
        "uncompensated: Σ m̂ grew {raw:.4} kg, predicted {predicted:.4} kg"
    );
    let (_, compensated) = held_under_noise(true, EstimatorKind::None);
    assert!(
        compensated.abs() <= 0.1 * predicted,
        "compensated: Σ m̂ moved {compensated:.4} kg against {predicted:.4} kg uncompensated"
    );
    eprintln!(
        "Σ m̂ over {HOLD} s: uncompensated {raw:.4} kg (closed form {predicted:.4}), compensated {compensated:.5} kg"
    );
}

/// The same hold with each agent's filter: uncompensated, the mass estimate grows at the rate
/// the closed form gives for the filter's noise part (within 20 %: the filter's error is
/// correlated from tick to tick, so 10 s average fewer independent samples); compensated with
/// that part, it stays within a tenth of it.
#[test]
fn the_filtered_noise_drives_the_mass_estimate_as_its_noise_part_predicts() {
    let (s, raw) = held_under_noise(false, EstimatorKind::Kalman);
    let noise_part = held_under_noise(true, EstimatorKind::Kalman)
        .0
        .compensated_noise()
        .unwrap();
    assert!(noise_part.velocity < s.noise.velocity, "{noise_part:?}");
    let c = &s.controller;
    let predicted =
        s.agents.len() as f64 * c.gamma_a[0] * c.beta * 3.0 * noise_part.velocity.powi(2) * HOLD;
    assert!(
        (raw - predicted).abs() <= 0.2 * predicted,
        "uncompensated: Σ m̂ grew {raw:.5} kg, the noise part predicts {predicted:.5} kg"
    );
    let (_, compensated) = held_under_noise(true, EstimatorKind::Kalman);
    assert!(
        compensated.abs() <= 0.1 * predicted.max(1e-3),
        "compensated: Σ m̂ moved {compensated:.5} kg against {predicted:.5} kg uncompensated"
    );
}
