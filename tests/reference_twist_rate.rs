//! The controller's `ξ̇_r` (docs/model.md §3, with the attitude-error derivative
//! `ė_R = ½(tr(R_e)I − R_e)u`) is the time derivative of the reference twist `ξ_r` along the
//! motion. The body moves with a constant world twist (`R(t) = exp(tω)R₀`, `p(t) = p₀ + tv`) and
//! tracks the swinging Lissajous reference; a fourth-order central difference of `ξ_r(t)` must
//! match `ξ̇_r`. Flipping the sign of the attitude-error derivative must break the match.

use crate::common;

use cotransport::control::{Lissajous, SwingingLissajous, Trajectory};
use cotransport::model::dynamics::{angular, linear};
use cotransport::model::so3::exp;
use cotransport::model::strategies::{rotation, twist, unit_vector, vector3};
use cotransport::model::{BodyState, TrackingError};
use nalgebra::Vector6;
use proptest::prelude::*;

#[derive(Debug, Clone)]
struct Case {
    reference: SwingingLissajous,
    p0: nalgebra::Vector3<f64>,
    r0: nalgebra::Rotation3<f64>,
    xi: Vector6<f64>,
    beta: f64,
    t: f64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        (
            [0.0..2.0f64, 0.0..2.0],
            [0.0..2.0f64, 0.0..2.0],
            -1.0..1.0f64,
            rotation(),
        ),
        (unit_vector(), 0.0..1.5f64, 0.0..2.0f64),
        (
            vector3(2.0),
            rotation(),
            twist(3.0, 3.0),
            0.1..5.0f64,
            0.0..20.0f64,
        ),
    )
        .prop_map(
            |((amplitude, frequency, height, r_d0), (axis, swing, rate), (p0, r0, xi, beta, t))| {
                Case {
                    reference: SwingingLissajous {
                        path: Lissajous {
                            amplitude,
                            frequency,
                            height,
                            rotation: r_d0,
                        },
                        axis,
                        amplitude: swing,
                        frequency: rate,
                    },
                    p0,
                    r0,
                    xi,
                    beta,
                    t,
                }
            },
        )
}

fn state(c: &Case, t: f64) -> BodyState {
    BodyState {
        position: c.p0 + linear(&c.xi) * t,
        rotation: exp(&(angular(&c.xi) * t)) * c.r0,
        twist: c.xi,
    }
}

fn mismatch(c: &Case, flip_attitude_rate: bool) -> (f64, f64) {
    let xi_r = |t: f64| {
        TrackingError::new(&state(c, t), &c.reference.reference(t), c.beta).reference_twist
    };
    let h = 1e-3;
    let fd = (xi_r(c.t - 2.0 * h) - xi_r(c.t - h) * 8.0 + xi_r(c.t + h) * 8.0
        - xi_r(c.t + 2.0 * h))
        / (12.0 * h);
    let e = TrackingError::new(&state(c, c.t), &c.reference.reference(c.t), c.beta);
    let mut exact = e.reference_twist_rate;
    if flip_attitude_rate {
        // Remove the −β R_d ė_R term and add it back with the opposite sign.
        let rd = c.reference.reference(c.t).rotation;
        let (re, _) = cotransport::model::tracking::attitude_error(&rd, &state(c, c.t).rotation);
        let u = rd.inverse() * (angular(&c.xi) - c.reference.reference(c.t).angular_velocity);
        let term = rd * cotransport::model::tracking::attitude_error_rate(&re, &u) * c.beta;
        let mut w = angular(&exact);
        w += term * 2.0;
        exact.fixed_rows_mut::<3>(3).copy_from(&w);
    }
    ((fd - exact).norm(), exact.norm())
}

proptest! {
    #![proptest_config(common::cases(10_000))]

    #[test]
    fn reference_twist_rate_matches_the_derivative_along_the_motion(c in case()) {
        let (err, scale) = mismatch(&c, false);
        prop_assert!(err <= 1e-7 * (1.0 + scale), "error {err:e}, |ξ̇_r| {scale}");
    }
}

#[test]
fn a_flipped_attitude_error_rate_is_caught() {
    let mut runner = common::must_fail_runner(200);
    let result = runner.run(&case(), |c| {
        let (err, scale) = mismatch(&c, true);
        prop_assert!(err <= 1e-7 * (1.0 + scale));
        Ok(())
    });
    assert!(result.is_err(), "the flipped ė_R term went unnoticed");
}
