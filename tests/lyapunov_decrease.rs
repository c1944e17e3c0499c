//! The proof's central claim (MODEL.md §4): with every agent's wrench realised exactly, the
//! Lyapunov function `V = ½sᵀMs + ½Σãᵀ Γ_a⁻¹ ã + ½Σd̃ᵀ Γ_d⁻¹ d̃` decreases as `V̇ = −sᵀ(Σ K_i)s`
//! (`−n sᵀKs` for identical gains), and with realisation errors `Δw_i` it changes by
//! `sᵀ Σ Δw_i` more. Here `V̇` is computed from the physics — the true composite's forward
//! dynamics under the wrenches the agents actually put on it at their true points — and compared
//! with that prediction over random teams of 1 to 12 agents, random bodies, grasp points,
//! estimates, gains, states and references. After losses, `V` is re-based on the survivors.
//!
//! Each property is also run with a deliberately broken adaptation law (a sign flipped) and must
//! then fail.

mod common;

use common::team::{TeamCase, team};
use cotransport::control::{Agent, EstimateRates, LawOutput, lyapunov_rate};
use cotransport::model::BodyState;
use nalgebra::Vector6;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

type Rates = dyn Fn(&Agent, &BodyState, &LawOutput) -> EstimateRates;

/// Relative tolerance on `V̇` against its prediction, relative to the sum of the magnitudes of
/// the terms of `V̇`: they pass through a Cholesky solve of `M` (condition number up to about
/// 1e5 for the sampled bodies) and of each `Γ`.
const RTOL: f64 = 1e-8;

fn real_law(agent: &Agent, state: &BodyState, out: &LawOutput) -> EstimateRates {
    agent.rates(state, out)
}

fn flipped_a(agent: &Agent, state: &BodyState, out: &LawOutput) -> EstimateRates {
    let mut r = agent.rates(state, out);
    r.a = -r.a;
    r
}

fn flipped_d(agent: &Agent, state: &BodyState, out: &LawOutput) -> EstimateRates {
    let mut r = agent.rates(state, out);
    r.d = -r.d;
    r
}

/// `V̇ = prediction` (and `≤ 0` when the prediction is exact realisation).
fn check(case: &TeamCase, with_errors: bool, rates: &Rates) -> Result<(), TestCaseError> {
    let zeros = vec![Vector6::zeros(); case.agents.len()];
    let errors = if with_errors { &case.errors } else { &zeros };
    let v = lyapunov_rate(
        &case.body,
        &case.state,
        &case.reference,
        &case.members(),
        errors,
        rates,
    )
    .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let tol = RTOL * (v.scale + v.predicted.abs());
    prop_assert!(
        (v.actual - v.predicted).abs() <= tol,
        "V̇ {} predicted {} (scale {})",
        v.actual,
        v.predicted,
        v.scale
    );
    if !with_errors {
        prop_assert!(v.predicted <= 0.0);
        prop_assert!(v.actual <= tol);
    }
    Ok(())
}

proptest! {
    #![proptest_config(common::cases(10_000))]

    /// Identical gains: `V̇ = −n sᵀKs ≤ 0`.
    #[test]
    fn exact_realisation_gives_minus_n_s_k_s(case in team(true, false)) {
        let s = cotransport::model::TrackingError::new(&case.state, &case.reference, case.agents[0].gains().beta).s;
        let n = case.agents.len() as f64;
        let v = lyapunov_rate(&case.body, &case.state, &case.reference, &case.members(),
            &vec![Vector6::zeros(); case.agents.len()], &real_law).unwrap();
        let expected = -n * s.dot(&(case.agents[0].gains().k * s));
        prop_assert!((v.predicted - expected).abs() <= 1e-12 * expected.abs().max(1e-300));
        check(&case, false, &real_law)?;
    }

    /// Per-agent gains: `V̇ = −sᵀ(Σ K_i)s ≤ 0`.
    #[test]
    fn exact_realisation_decreases_v_with_per_agent_gains(case in team(false, false)) {
        check(&case, false, &real_law)?;
    }

    /// Realisation errors: `V̇ = −sᵀ(Σ K_i)s + sᵀ Σ Δw_i`.
    #[test]
    fn realisation_errors_enter_as_s_dot_delta_w(case in team(false, false)) {
        check(&case, true, &real_law)?;
    }

    /// After losses (dead agents apply nothing; their mass stays), `V` re-based on the survivors
    /// still decreases as `−sᵀ(Σ_alive K_i)s`.
    #[test]
    fn survivors_rebased_v_decreases(case in team(false, true)) {
        check(&case, false, &real_law)?;
    }
}

/// Runs a property over a few hundred cases with a broken law and expects a failure.
fn must_fail(same_gains: bool, rates: &Rates) {
    let mut runner = common::must_fail_runner(500);
    let result = runner.run(&team(same_gains, false), |case| check(&case, false, rates));
    match result {
        Err(proptest::test_runner::TestError::Fail(reason, _)) => {
            assert!(
                reason.message().contains("V̇"),
                "failed for another reason: {reason}"
            );
        }
        other => panic!("the broken law was not caught: {other:?}"),
    }
}

#[test]
fn a_flipped_parameter_adaptation_sign_is_caught() {
    must_fail(true, &flipped_a);
}

#[test]
fn a_flipped_grasp_adaptation_sign_is_caught() {
    must_fail(false, &flipped_d);
}
