//! The decentralized adaptive controller of cooperative transport (docs/model.md §3–4).
//!
//! - [`mod@reference`]: trajectories with analytic derivatives ([`Hold`], the paper's [`Lissajous`],
//!   and [`SwingingLissajous`], which also rotates the payload);
//! - [`gains`]: one agent's gains, with units and typical ranges, and where its damping acts
//!   ([`Feedback`]);
//! - [`sharing`]: how the team's parameters are split among the agents ([`Sharing`]);
//! - [`law`]: the stateless law ([`control_law`]), its damping forms and the adaptation rates
//!   ([`adaptation_rates`]);
//! - [`agent`]: the [`Agent`] that holds its estimates and integrates them, with their bounds;
//! - [`noise`]: the bias measurement noise puts into the adaptation rates, and its removal
//!   ([`MeasurementNoise`]);
//! - [`centralized`]: the centralized baseline that needs communication ([`Centralized`]);
//! - [`mod@lyapunov`]: `V` and `V̇` along the true dynamics, for reports and tests.

pub mod agent;
pub mod centralized;
pub mod estimator;
pub mod gains;
pub mod law;
pub mod lyapunov;
pub mod noise;
pub mod reference;
pub mod sharing;

pub use agent::{Agent, AgentOptions, EstimateBounds};
pub use centralized::Centralized;
pub use estimator::{
    Estimator, Measurement, Measures, ProcessNoise, SensorNoise, noise_deviations, rate_lag,
};
pub use gains::{Feedback, Gains, Matrix10};
pub use law::{
    EstimateRates, Estimates, LawOutput, adaptation_rates, control_law, damping_matrix,
    damping_wrench, point_to_reference,
};
pub use lyapunov::{
    Lyapunov, LyapunovRate, TeamMember, TeamMetric, lyapunov, lyapunov_rate, wrench_on_body,
};
pub use noise::MeasurementNoise;
pub use reference::{Hold, Lissajous, SwingingLissajous, Trajectory};
pub use sharing::Sharing;

/// Why a controller input or setting was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A number is NaN or infinite.
    #[error("{field} is not finite ({value})")]
    NonFinite {
        /// Which input.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A quantity that must be positive is not.
    #[error("{field} must be positive, got {value}")]
    NotPositive {
        /// Which setting.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A quantity outside its range.
    #[error("{field} must be in {range}, got {value}")]
    OutOfRange {
        /// Which setting.
        field: &'static str,
        /// The range, in interval notation.
        range: &'static str,
        /// The value found.
        value: f64,
    },
    /// A quantity that must be non-negative is not.
    #[error("{field} must be finite and >= 0, got {value}")]
    Negative {
        /// Which setting.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A gain matrix is not symmetric.
    #[error("{field} is not symmetric")]
    NotSymmetric {
        /// Which gain.
        field: &'static str,
    },
    /// A matrix that must be positive definite is not.
    #[error("{field} is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        field: &'static str,
    },
    /// A team with no living agent.
    #[error("the team has no living agent")]
    EmptyTeam,
    /// Living agents with different `β` do not share one composite error.
    #[error("agents of one team must share beta")]
    MixedBeta,
    /// `V`'s metric ([`lyapunov::TeamMetric`]) was formed for another living set (or team
    /// size); it does not compare the agents' gains.
    #[error("team: not the living set the metric was formed for")]
    OtherTeam,
    /// A list of the wrong length.
    #[error("{field} has {found} entries, expected {expected}")]
    Length {
        /// Which list.
        field: &'static str,
        /// Entries expected.
        expected: usize,
        /// Entries found.
        found: usize,
    },
}
