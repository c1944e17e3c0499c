//! The instantaneous motions the checks are evaluated at, and deterministic draws of them.
//!
//! The draws use the same proptest strategies as the property tests, from a seeded ChaCha
//! generator, so `cotransport verify` and `cargo test` sample the same distribution and a given
//! seed always gives the same samples.

use cotransport_model::InertialParams;
use cotransport_model::strategies::{inertial_params, rotation, twist};
use nalgebra::{Rotation3, Vector6};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use serde::Serialize;

/// One instant: the pose and twist of the body, its acceleration, and a reference twist with its
/// rate (the arguments of `M`, `C`, `g` and the regressor).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Motion {
    /// Orientation `R` (body to world).
    pub rotation: Rotation3<f64>,
    /// World twist `ξ = [v; ω]` at `P_s`, m/s and rad/s.
    pub twist: Vector6<f64>,
    /// `ξ̇`, m/s² and rad/s².
    pub twist_rate: Vector6<f64>,
    /// A reference twist `ξ_r`, m/s and rad/s.
    pub reference_twist: Vector6<f64>,
    /// Its rate `ξ̇_r`, m/s² and rad/s².
    pub reference_twist_rate: Vector6<f64>,
}

/// Motions with any orientation, twists within 5 m/s and 5 rad/s, rates within 20 m/s² and
/// 20 rad/s².
pub fn motion() -> impl Strategy<Value = Motion> + Clone {
    (
        rotation(),
        twist(5.0, 5.0),
        twist(20.0, 20.0),
        twist(5.0, 5.0),
        twist(20.0, 20.0),
    )
        .prop_map(
            |(rotation, twist, twist_rate, reference_twist, reference_twist_rate)| Motion {
                rotation,
                twist,
                twist_rate,
                reference_twist,
                reference_twist_rate,
            },
        )
}

/// Why a deterministic draw failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("could not draw a sample: {0}")]
pub struct DrawError(String);

fn runner(seed: u64) -> TestRunner {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &key),
    )
}

fn draw<S: Strategy>(strategy: &S, count: usize, seed: u64) -> Result<Vec<S::Value>, DrawError> {
    let mut runner = runner(seed);
    (0..count)
        .map(|_| {
            strategy
                .new_tree(&mut runner)
                .map(|tree| tree.current())
                .map_err(|e| DrawError(e.to_string()))
        })
        .collect()
}

/// `count` motions drawn from [`motion`] with the given seed.
pub fn sample_motions(count: usize, seed: u64) -> Result<Vec<Motion>, DrawError> {
    draw(&motion(), count, seed)
}

/// `count` physically consistent bodies drawn from the model crate's `inertial_params` strategy.
pub fn sample_bodies(count: usize, seed: u64) -> Result<Vec<InertialParams>, DrawError> {
    draw(&inertial_params(), count, seed)
}
