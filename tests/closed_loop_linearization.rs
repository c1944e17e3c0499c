//! Linearized at its equilibrium (holding a pose, exact estimates, `s = 0`), the closed loop of
//! true composite plus decentralized adaptive agents has strictly stable tracking-error modes —
//! exactly `−β` (six times) and the eigenvalues of `−n M⁻¹K` — and no unstable mode at all; the
//! parameter directions the equilibrium cannot see are neutral. The Jacobian is a central
//! difference of the real vector field and the eigenvalues come from faer. A flipped sign in the
//! adaptation law creates an unstable mode and must be caught.

use crate::common;

use common::team::{Mode, TeamCase, team, team_in};
use cotransport::control::Agent;
use cotransport::model::strategies::param_vector;
use cotransport::model::{ParamVector, Reference};
use cotransport::verify::ClosedLoop;
use cotransport::verify::closed_loop::Rates;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// The Jacobian's central difference (step 1e-6) is accurate to about 1e-9 relative; eigenvalues
/// of the non-normal full loop amplify that, so a real part up to 1e-6 times the spectral scale
/// counts as neutral rather than unstable.
const NEUTRAL_RTOL: f64 = 1e-6;

/// The tracking block is `[[−βI, I], [0, −nM⁻¹K]]` in error coordinates: when an eigenvalue of
/// `−nM⁻¹K` comes close to `−β` the block is nearly defective and an `O(δ)` error in the
/// difference Jacobian (about 1e-10 relative) moves its eigenvalues by up to `O(√δ)`, so the
/// match is checked to 1e-4 of the spectral scale. (With `1e-6` a case with eigenvalues at
/// `−0.1` and `−0.0995` failed at `1.3e-6`.)
const MATCH_RTOL: f64 = 1e-4;

fn check(case: &TeamCase, rates: &Rates) -> Result<(), TestCaseError> {
    check_evidence(&closed_loop(case, rates))
}

fn check_evidence(l: &ClosedLoop<'_>) -> Result<(), TestCaseError> {
    let e = l
        .linearize()
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let scale = e
        .predicted_tracking
        .iter()
        .fold(0.0f64, |a, b| a.max(b.abs()));
    prop_assert!(e.tracking_max_real < 0.0, "tracking mode not stable: {e:?}");
    prop_assert!(
        e.tracking_mismatch <= MATCH_RTOL,
        "tracking modes differ from −β, −nM⁻¹K: {e:?}"
    );
    prop_assert!(
        e.estimate_block <= 1e-9,
        "estimate rates depend on estimates at rest: {e:?}"
    );
    prop_assert!(
        e.full_max_real <= NEUTRAL_RTOL * scale,
        "unstable mode: max Re λ = {}",
        e.full_max_real
    );
    Ok(())
}

fn closed_loop<'a>(case: &TeamCase, rates: &'a Rates) -> ClosedLoop<'a> {
    ClosedLoop {
        split: ClosedLoop::equal_split(&case.body, case.agents.len()),
        body: case.body,
        points: case.points.clone(),
        agents: case.agents.clone(),
        hold: Reference::hold(case.reference.position, case.reference.rotation),
        rates,
    }
}

proptest! {
    #![proptest_config(common::cases(10_000))]

    #[test]
    fn equilibrium_tracking_modes_are_strictly_stable(case in team(false, false)) {
        check(&case, &Agent::rates)?;
    }
}

/// The team's case with its equilibrium split moved off `a/n`: `a/n + o_i − mean(o)`, still
/// adding up to `a` (own-point sharing settles on such splits).
fn uneven_split(case: &TeamCase, offsets: &[ParamVector]) -> Vec<ParamVector> {
    let n = case.agents.len();
    let mean = offsets[..n].iter().sum::<ParamVector>() / n as f64;
    (0..n)
        .map(|i| case.body.parameter_vector() / n as f64 + offsets[i] - mean)
        .collect()
}

proptest! {
    #![proptest_config(common::cases(10_000))]

    /// Own-point sharing, own-point feedback, or both (docs/model.md §7), at an uneven split: the
    /// tracking modes are `−β` and `eig(−M⁻¹ Σ D_i)` with `D_i = G_i K_i G_iᵀ` for own-point
    /// feedback, strictly stable, and no mode is unstable.
    #[test]
    fn agent_frame_modes_are_strictly_stable(
        case in prop_oneof![Just(Mode::ALL[1]), Just(Mode::ALL[2]), Just(Mode::ALL[3])]
            .prop_flat_map(|m| team_in(m, false, false)),
        offsets in proptest::collection::vec(param_vector(), 12),
    ) {
        let mut l = closed_loop(&case, &Agent::rates);
        l.split = uneven_split(&case, &offsets);
        check_evidence(&l)?;
    }
}

proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 300, ..Default::default() })]

    /// The reduction used above loses nothing: the full Jacobian's spectrum (faer, all
    /// `12 + 13n` eigenvalues) is the reduced one plus zeros.
    #[test]
    fn reduced_spectrum_matches_the_full_one(case in team(false, false)) {
        let l = closed_loop(&case, &Agent::rates);
        let e = l.linearize().unwrap();
        let full = l.full_spectrum().unwrap();
        let scale = full.iter().fold(0.0f64, |a, z| a.max(z.0.hypot(z.1)));
        let full_max = full.iter().map(|z| z.0).fold(f64::NEG_INFINITY, f64::max);
        prop_assert!((full_max.max(0.0) - e.full_max_real).abs() <= NEUTRAL_RTOL * scale);
        // every reduced eigenvalue appears in the full spectrum
        for (re, im) in &e.reduced_spectrum {
            let nearest = full.iter().map(|z| (z.0 - re).hypot(z.1 - im)).fold(f64::INFINITY, f64::min);
            prop_assert!(nearest <= 1e-5 * scale, "({re}, {im}) missing; nearest {nearest}");
        }
        let zeros = full.iter().filter(|z| z.0.hypot(z.1) <= 1e-5 * scale).count();
        prop_assert!(zeros + 24 >= e.dimension, "{zeros} zeros of {}", e.dimension);
    }
}

#[test]
fn a_flipped_adaptation_sign_creates_an_unstable_mode() {
    let mut runner = common::must_fail_runner(200);
    match runner.run(&team(false, false), |case| {
        // Only cases under gravity couple the estimates to the motion at rest.
        if case.body.gravity.0 == 0.0 {
            return Ok(());
        }
        check(&case, &common::team::flipped_rates(true, true))
    }) {
        Err(proptest::test_runner::TestError::Fail(reason, _)) => {
            assert!(reason.message().contains("unstable mode"), "{reason}");
        }
        other => panic!("the flipped law was not caught: {other:?}"),
    }
}

/// Own-point feedback whose prediction forgets the lever (`Σ K_i` instead of `Σ G_i K_i G_iᵀ`)
/// does not match the linearized loop: the prediction check can fail.
#[test]
fn own_point_tracking_modes_are_not_those_of_k_alone() {
    let mut runner = common::must_fail_runner(200);
    match runner.run(&team_in(Mode::ALL[1], false, false), |case| {
        let mut paper_gains = case.clone();
        for a in &mut paper_gains.agents {
            let mut g = *a.gains();
            g.feedback = cotransport::control::Feedback::MeasurementPoint;
            *a = Agent::new(g, case.body.gravity, *a.estimates(), Default::default()).unwrap();
        }
        // the loop flies own-point feedback; the prediction is formed for `−K s` about P_s
        let e = closed_loop(&case, &Agent::rates).linearize().unwrap();
        let wrong = closed_loop(&paper_gains, &Agent::rates)
            .linearize()
            .unwrap();
        let mismatch = e
            .tracking
            .iter()
            .zip(&wrong.predicted_tracking)
            .map(|((re, im), p)| (re - p).hypot(*im))
            .fold(0.0f64, f64::max)
            / wrong
                .predicted_tracking
                .iter()
                .fold(0.0f64, |a, b| a.max(b.abs()));
        prop_assert!(
            mismatch <= MATCH_RTOL,
            "tracking modes differ from the prediction: {mismatch}"
        );
        Ok(())
    }) {
        Err(proptest::test_runner::TestError::Fail(reason, _)) => {
            assert!(reason.message().contains("differ"), "{reason}");
        }
        other => panic!("the wrong prediction was not caught: {other:?}"),
    }
}
