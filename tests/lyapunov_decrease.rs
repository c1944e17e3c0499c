//! The proof's central claim (docs/model.md §4): with every agent's wrench realised exactly, the
//! Lyapunov function `V = ½sᵀMs + ½Σãᵀ Γ_a⁻¹ ã + ½Σd̃ᵀ Γ_d⁻¹ d̃` decreases as `V̇ = −sᵀ(Σ K_i)s`
//! (`−n sᵀKs` for identical gains), and with realisation errors `Δw_i` it changes by
//! `sᵀ Σ Δw_i` more. Here `V̇` is computed from the physics — the true composite's forward
//! dynamics under the wrenches the agents actually put on it at their true points — and compared
//! with that prediction over random teams of 1 to 12 agents, random bodies, grasp points,
//! estimates, gains, states and references. After losses, `V` is re-based on the survivors.
//!
//! The same holds under each choice of docs/model.md §7 — own-point sharing (`Γ_{a,i} = T(d_i⁰) Γ_θ
//! T(d_i⁰)ᵀ`) and own-point feedback (`−G_i K G_iᵀ s`, then `V̇ = −Σ (G_iᵀ s)ᵀ K_i (G_iᵀ s)`) —
//! with the prediction formed here from `G_i` built from each agent's `d̂_i`, not by the library.
//!
//! Margin-aware feedback (each agent's torque damping `K_τ` scaled by its own `κ_i ∈ [κ_min, 1]`,
//! `S_i K_i S_i` with `S_i = diag(I, √κ_i I)`) keeps `V̇ = −Σ (G_iᵀ s)ᵀ S_i K_i S_i (G_iᵀ s) ≤ 0`
//! at any `κ_i`: `K` does not enter `V`.
//!
//! Each property is also run with a deliberately broken input and must then fail: a sign flipped
//! in the adaptation law, an agent adapting with a sign flipped in `T` while its declared gain
//! is right, a prediction whose `G_i` uses the true `d_i` where the law uses `d̂_i`, and a
//! margin-aware prediction formed without `κ`.

use crate::common;

use common::team::{Mode, TeamCase, team, team_in};
use cotransport::control::{Agent, EstimateRates, Feedback, LawOutput, lyapunov_rate};
use cotransport::model::{BodyState, Reference, TrackingError, point_shift};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

type Rates = dyn Fn(&Agent, &BodyState, &Reference, &LawOutput) -> EstimateRates;

/// Relative tolerance on `V̇` against its prediction, relative to the sum of the magnitudes of
/// the terms of `V̇`: they pass through a Cholesky solve of `M` (condition number up to about
/// 1e5 for the sampled bodies) and of each `Γ`.
const RTOL: f64 = 1e-8;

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
        let s = TrackingError::new(&case.state, &case.reference, case.agents[0].gains().beta).s;
        let n = case.agents.len() as f64;
        let v = lyapunov_rate(&case.body, &case.state, &case.reference, &case.members(),
            &vec![Vector6::zeros(); case.agents.len()], &Agent::rates).unwrap();
        let expected = -n * s.dot(&(case.agents[0].gains().k * s));
        prop_assert!((v.predicted - expected).abs() <= 1e-12 * expected.abs().max(1e-300));
        check(&case, false, &Agent::rates)?;
    }

    /// Per-agent gains: `V̇ = −sᵀ(Σ K_i)s ≤ 0`.
    #[test]
    fn exact_realisation_decreases_v_with_per_agent_gains(case in team(false, false)) {
        check(&case, false, &Agent::rates)?;
    }

    /// Realisation errors: `V̇ = −sᵀ(Σ K_i)s + sᵀ Σ Δw_i`.
    #[test]
    fn realisation_errors_enter_as_s_dot_delta_w(case in team(false, false)) {
        check(&case, true, &Agent::rates)?;
    }

    /// After losses (dead agents apply nothing; their mass stays), `V` re-based on the survivors
    /// still decreases as `−sᵀ(Σ_alive K_i)s`.
    #[test]
    fn survivors_rebased_v_decreases(case in team(false, true)) {
        check(&case, false, &Agent::rates)?;
    }
}

/// Relative tolerance of the mode properties (the bar), against the same scale.
const MODE_RTOL: f64 = 1e-9;

/// `G = [I 0; (r×) I]`, built here, apart from the library's.
fn g_matrix(r: &Vector3<f64>) -> Matrix6<f64> {
    let mut g = Matrix6::identity();
    let hat = Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0);
    g.fixed_view_mut::<3, 3>(3, 0).copy_from(&hat);
    g
}

/// The proof's `V̇` for exact realisation, formed here: `−Σ_alive (G_iᵀ s)ᵀ K_i (G_iᵀ s)` with
/// `G_i` built from `points[i]` for own-point feedback (`S_i K_i S_i` in place of `K_i` under
/// margin-aware feedback when `scaled`), `−Σ_alive sᵀ K_i s` about `P_s`.
fn proof_rate(case: &TeamCase, points: &[Vector3<f64>], scaled: bool) -> f64 {
    let beta = case.agents[0].gains().beta;
    let s = TrackingError::new(&case.state, &case.reference, beta).s;
    let mut total = 0.0;
    for ((agent, alive), d) in case.agents.iter().zip(&case.alive).zip(points) {
        if !alive {
            continue;
        }
        let k = match case.mode.feedback {
            // S K S, S = diag(I, √κ I): the torque block scaled by κ, formed here.
            Feedback::MarginAware if scaled => {
                let root = agent.kappa().sqrt();
                let sv = Vector6::new(1.0, 1.0, 1.0, root, root, root);
                Matrix6::from_fn(|i, j| sv[i] * agent.gains().k[(i, j)] * sv[j])
            }
            _ => agent.gains().k,
        };
        let at_point = match case.mode.feedback {
            Feedback::MeasurementPoint => s,
            Feedback::OwnPoint | Feedback::MarginAware => {
                g_matrix(&(case.state.rotation * d)).transpose() * s
            }
        };
        total -= at_point.dot(&(k * at_point));
    }
    total
}

/// The estimates each agent holds (`d̂_i`).
fn estimated_points(case: &TeamCase) -> Vec<Vector3<f64>> {
    case.agents.iter().map(|a| a.estimates().d).collect()
}

/// `V̇` from the physics equals the proof's rate formed from `points`, and is `≤ 0`.
fn check_mode(
    case: &TeamCase,
    rates: &dyn Fn(&Agent, &BodyState, &Reference, &LawOutput) -> EstimateRates,
    points: &[Vector3<f64>],
    scaled: bool,
) -> Result<(), TestCaseError> {
    let v = lyapunov_rate(
        &case.body,
        &case.state,
        &case.reference,
        &case.members(),
        &vec![Vector6::zeros(); case.agents.len()],
        rates,
    )
    .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let expected = proof_rate(case, points, scaled);
    let tol = MODE_RTOL * (v.scale + expected.abs());
    prop_assert!(
        (v.actual - expected).abs() <= tol,
        "V̇ {} against the proof's {} (scale {})",
        v.actual,
        expected,
        v.scale
    );
    prop_assert!(
        (v.predicted - expected).abs() <= tol,
        "library prediction {} against {}",
        v.predicted,
        expected
    );
    prop_assert!(expected <= 0.0 && v.actual <= tol);
    Ok(())
}

proptest! {
    #![proptest_config(common::cases(10_000))]

    /// Equal shares, own-point feedback: `V̇ = −Σ (G_iᵀ s)ᵀ K_i (G_iᵀ s) ≤ 0`.
    #[test]
    fn own_point_feedback_gives_minus_sum_g_s_k_g_s(case in team_in(Mode::ALL[1], false, true)) {
        check_mode(&case, &Agent::rates, &estimated_points(&case), true)?;
    }

    /// Own-point shares (`Γ_{a,i} = T Γ_θ Tᵀ`), `−K s` about `P_s`: `V̇ = −Σ sᵀ K_i s ≤ 0`.
    #[test]
    fn own_point_sharing_gives_minus_sum_s_k_s(case in team_in(Mode::ALL[2], false, true)) {
        check_mode(&case, &Agent::rates, &estimated_points(&case), true)?;
    }

    /// Own-point shares and own-point feedback (the default hexarotor mission's law).
    #[test]
    fn own_point_sharing_and_feedback_decrease_v(case in team_in(Mode::ALL[3], false, true)) {
        check_mode(&case, &Agent::rates, &estimated_points(&case), true)?;
    }

    /// Own-point shares with margin-aware feedback: each agent's torque damping scaled by its
    /// own `κ_i ∈ [κ_min, 1]` (drawn per agent), `V̇ = −Σ (G_iᵀ s)ᵀ S_i K_i S_i (G_iᵀ s) ≤ 0`
    /// with `S_i = diag(I, √κ_i I)` formed here.
    #[test]
    fn margin_aware_feedback_decreases_v_at_any_kappa(case in team_in(Mode::MARGIN_AWARE, false, true)) {
        check_mode(&case, &Agent::rates, &estimated_points(&case), true)?;
    }

    /// The paper's law through the same check (identical gains: `−n sᵀKs`).
    #[test]
    fn paper_law_gives_minus_n_s_k_s_to_the_same_bar(case in team_in(Mode::PAPER, true, false)) {
        check_mode(&case, &Agent::rates, &estimated_points(&case), true)?;
    }
}

/// An agent that adapts with `T(−d⁰)` (a sign flipped in `T`) while its declared gain, the one
/// `V` is built from, is `T(d⁰) Γ_θ T(d⁰)ᵀ`.
fn flipped_t_rates(
    case: &TeamCase,
) -> impl Fn(&Agent, &BodyState, &Reference, &LawOutput) -> EstimateRates + '_ {
    move |agent: &Agent, state: &BodyState, reference: &Reference, out: &LawOutput| {
        let i = case
            .agents
            .iter()
            .position(|a| std::ptr::eq(a, agent))
            .expect("an agent of the case");
        let t = point_shift(&-case.nominal[i]);
        let gamma = t * case.gamma_theta[i] * t.transpose();
        let mut r = agent.rates(state, reference, out);
        r.a = -(gamma * (out.regressor.transpose() * out.tracking.s));
        r
    }
}

/// Runs `property` over a few hundred cases of `teams` and expects a failure naming `V̇`.
fn expect_failure(
    teams: impl Strategy<Value = TeamCase>,
    property: &dyn Fn(&TeamCase) -> Result<(), TestCaseError>,
) {
    let mut runner = common::must_fail_runner(500);
    match runner.run(&teams, |case| property(&case)) {
        Err(proptest::test_runner::TestError::Fail(reason, _)) => {
            assert!(
                reason.message().contains("V̇"),
                "failed for another reason: {reason}"
            );
        }
        other => panic!("the broken input was not caught: {other:?}"),
    }
}

/// [`expect_failure`] over teams of `mode` with per-agent gains.
fn must_fail_in(mode: Mode, property: &dyn Fn(&TeamCase) -> Result<(), TestCaseError>) {
    expect_failure(team_in(mode, false, false), property);
}

#[test]
fn a_sign_flipped_in_t_is_caught() {
    must_fail_in(Mode::ALL[3], &|case| {
        check_mode(case, &flipped_t_rates(case), &estimated_points(case), true)
    });
}

#[test]
fn g_built_from_the_true_points_is_caught() {
    must_fail_in(Mode::ALL[1], &|case| {
        check_mode(case, &Agent::rates, &case.points, true)
    });
}

/// The margin-aware check sees `κ`: a prediction formed with the unscaled `K` must fail.
#[test]
fn margin_aware_damping_formed_without_kappa_is_caught() {
    must_fail_in(Mode::MARGIN_AWARE, &|case| {
        check_mode(case, &Agent::rates, &estimated_points(case), false)
    });
}

#[test]
fn a_flipped_grasp_adaptation_sign_is_caught_under_own_point_modes() {
    must_fail_in(Mode::ALL[3], &|case| {
        check_mode(
            case,
            &common::team::flipped_rates(false, true),
            &estimated_points(case),
            true,
        )
    });
}

/// The parameter term of `V` is the least over the splits of `a`: never above docs/model.md §4's
/// `½ Σ (â_i − a/n)ᵀ Γ_{a,i}⁻¹ (â_i − a/n)` nor any other split, and equal to it when the gains
/// and estimates are equal (the paper's case).
#[test]
fn v_parameter_term_is_the_least_over_splits() {
    use cotransport::control::lyapunov;
    let mut runner = proptest::test_runner::TestRunner::new(common::cases(2_000));
    let strategy = (
        prop_oneof![Just(Mode::PAPER), Just(Mode::ALL[3])]
            .prop_flat_map(|m| team_in(m, false, false)),
        proptest::collection::vec(cotransport::model::strategies::param_vector(), 12),
    );
    runner
        .run(&strategy, |(case, offsets)| {
            let v = lyapunov(&case.body, &case.state, &case.reference, &case.members())
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let n = case.agents.len();
            let a = case.body.parameter_vector();
            // a split a/n + o_i − mean(o): sums to a
            let mean: cotransport::model::ParamVector =
                offsets[..n].iter().sum::<cotransport::model::ParamVector>() / n as f64;
            for shift in [0.0, 1.0] {
                let mut term = 0.0;
                for (i, agent) in case.agents.iter().enumerate() {
                    let share = a / n as f64 + (offsets[i] - mean) * shift;
                    let e = agent.estimates().a - share;
                    term += 0.5 * e.dot(&agent.gains().gamma_a.cholesky().unwrap().solve(&e));
                }
                prop_assert!(
                    v.parameters <= term * (1.0 + 1e-9) + 1e-12,
                    "{} above the split's {}",
                    v.parameters,
                    term
                );
            }
            Ok(())
        })
        .unwrap();
    // equal gains and estimates: the same number as docs/model.md §4's form
    let mut runner = proptest::test_runner::TestRunner::new(common::cases(500));
    runner
        .run(&team(true, false), |mut case| {
            let first = *case.agents[0].estimates();
            for a in &mut case.agents {
                a.set_estimates(first).unwrap();
            }
            let v = lyapunov(&case.body, &case.state, &case.reference, &case.members()).unwrap();
            let n = case.agents.len() as f64;
            let e = first.a - case.body.parameter_vector() / n;
            let paper =
                0.5 * n * e.dot(&case.agents[0].gains().gamma_a.cholesky().unwrap().solve(&e));
            prop_assert!(
                (v.parameters - paper).abs() <= 1e-9 * paper.max(1e-12),
                "{} against {}",
                v.parameters,
                paper
            );
            Ok(())
        })
        .unwrap();
}

/// Runs the paper-law property over a few hundred cases with a broken law and expects a failure.
fn must_fail(same_gains: bool, rates: &Rates) {
    expect_failure(team(same_gains, false), &|case| check(case, false, rates));
}

#[test]
fn a_flipped_parameter_adaptation_sign_is_caught() {
    must_fail(true, &common::team::flipped_rates(true, false));
}

#[test]
fn a_flipped_grasp_adaptation_sign_is_caught() {
    must_fail(false, &common::team::flipped_rates(false, true));
}
