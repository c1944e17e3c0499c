//! Reference trajectories: pose, twist and twist derivative of `P_s`, all analytic.

use cotransport_model::Reference;
use cotransport_model::so3::exp;
use nalgebra::{Rotation3, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// A desired motion of the measurement point `P_s` with analytic derivatives.
pub trait Trajectory {
    /// The desired pose, twist and twist derivative at time `t` (s).
    fn reference(&self, t: f64) -> Reference;
}

/// Hold a fixed pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hold {
    /// Position, world frame, m.
    pub position: Vector3<f64>,
    /// Orientation (body to world).
    pub rotation: Rotation3<f64>,
}

impl Trajectory for Hold {
    fn reference(&self, _t: f64) -> Reference {
        Reference::hold(self.position, self.rotation)
    }
}

/// The paper's path `p_d = [A_x sin(ω_x t), A_y cos(ω_y t), z₀]` at a constant attitude.
///
/// docs/model.md §6 gives `A_x = A_y = 1 m`, `z₀ = 0`; the paper leaves `ω_x`, `ω_y` open.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lissajous {
    /// `[A_x, A_y]`, m.
    pub amplitude: [f64; 2],
    /// `[ω_x, ω_y]`, rad/s.
    pub frequency: [f64; 2],
    /// Height `z₀`, m.
    pub height: f64,
    /// The constant desired attitude.
    pub rotation: Rotation3<f64>,
}

impl Lissajous {
    /// Position, velocity and acceleration at `t`.
    fn path(&self, t: f64) -> [Vector3<f64>; 3] {
        let ([ax, ay], [wx, wy]) = (self.amplitude, self.frequency);
        let (sx, cx) = (wx * t).sin_cos();
        let (sy, cy) = (wy * t).sin_cos();
        [
            Vector3::new(ax * sx, ay * cy, self.height),
            Vector3::new(ax * wx * cx, -ay * wy * sy, 0.0),
            Vector3::new(-ax * wx * wx * sx, -ay * wy * wy * cy, 0.0),
        ]
    }
}

impl Trajectory for Lissajous {
    fn reference(&self, t: f64) -> Reference {
        let [p, v, a] = self.path(t);
        Reference {
            position: p,
            rotation: self.rotation,
            velocity: v,
            angular_velocity: Vector3::zeros(),
            acceleration: a,
            angular_acceleration: Vector3::zeros(),
        }
    }
}

/// The Lissajous path while the payload swings about a fixed world axis:
/// `R_d(t) = exp(θ(t) n) R₀` with `θ(t) = Θ sin(Ω t)`, so `ω_d = θ̇ n` and `ω̇_d = θ̈ n`.
/// Rotating the payload excites the inertia parameters, which a pure translation cannot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwingingLissajous {
    /// The translation, and `R₀` as its rotation.
    pub path: Lissajous,
    /// The swing axis `n`, world frame.
    pub axis: Unit<Vector3<f64>>,
    /// Swing amplitude `Θ`, rad.
    pub amplitude: f64,
    /// Swing frequency `Ω`, rad/s.
    pub frequency: f64,
}

impl Trajectory for SwingingLissajous {
    fn reference(&self, t: f64) -> Reference {
        let [p, v, a] = self.path.path(t);
        let (s, c) = (self.frequency * t).sin_cos();
        let n = self.axis.into_inner();
        let theta = self.amplitude * s;
        let theta_dot = self.amplitude * self.frequency * c;
        let theta_ddot = -self.amplitude * self.frequency * self.frequency * s;
        Reference {
            position: p,
            rotation: exp(&(n * theta)) * self.path.rotation,
            velocity: v,
            angular_velocity: n * theta_dot,
            acceleration: a,
            angular_acceleration: n * theta_ddot,
        }
    }
}

/// Bring a spinning body to rest: hold `position` while the attitude starts at `R₀` turning at
/// `ω₀` about the fixed world axis `n` and slows to rest over `duration` `T` with the quintic
/// profile `ω_d(t) = ω₀ φ(t/T) n`, `φ(x) = 1 − 10x³ + 15x⁴ − 6x⁵` (so `ω̇_d` is zero at both
/// ends: no jump in the demanded torque). `R_d = exp(θ n) R₀` with
/// `θ = ω₀ T (x − 5x⁴/2 + 3x⁵ − x⁶)`, which ends at `ω₀ T / 2` rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Detumble {
    /// Held position, world frame, m.
    pub position: Vector3<f64>,
    /// Attitude at `t = 0`.
    pub rotation: Rotation3<f64>,
    /// Spin axis `n`, world frame.
    pub axis: Unit<Vector3<f64>>,
    /// Initial spin rate `ω₀`, rad/s.
    pub rate: f64,
    /// Time to rest `T`, s (> 0).
    pub duration: f64,
}

impl Trajectory for Detumble {
    fn reference(&self, t: f64) -> Reference {
        let x = (t / self.duration).clamp(0.0, 1.0);
        let (x2, x3) = (x * x, x * x * x);
        let phi = 1.0 - 10.0 * x3 + 15.0 * x3 * x - 6.0 * x3 * x2;
        let phi_dot = if t > 0.0 && t < self.duration {
            (-30.0 * x2 + 60.0 * x3 - 30.0 * x2 * x2) / self.duration
        } else {
            0.0
        };
        let big_phi = x - 2.5 * x2 * x2 + 3.0 * x3 * x2 - x3 * x3;
        let n = self.axis.into_inner();
        Reference {
            position: self.position,
            rotation: exp(&(n * (self.rate * self.duration * big_phi))) * self.rotation,
            velocity: Vector3::zeros(),
            angular_velocity: n * (self.rate * phi),
            acceleration: Vector3::zeros(),
            angular_acceleration: n * (self.rate * phi_dot),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cotransport_model::so3::{hat, log};
    use cotransport_model::strategies::{rotation, unit_vector, vector3};
    use proptest::prelude::*;

    fn swinging() -> impl Strategy<Value = SwingingLissajous> {
        (
            [0.0..2.0f64, 0.0..2.0],
            [0.0..2.0f64, 0.0..2.0],
            -1.0..1.0f64,
            rotation(),
            unit_vector(),
            0.0..1.0f64,
            0.0..2.0f64,
        )
            .prop_map(
                |(amplitude, frequency, height, rotation, axis, swing, rate)| SwingingLissajous {
                    path: Lissajous {
                        amplitude,
                        frequency,
                        height,
                        rotation,
                    },
                    axis,
                    amplitude: swing,
                    frequency: rate,
                },
            )
    }

    fn detumble() -> impl Strategy<Value = Detumble> {
        (
            vector3(3.0),
            rotation(),
            unit_vector(),
            -1.0..1.0f64,
            1.0..60.0f64,
        )
            .prop_map(|(position, rotation, axis, rate, duration)| Detumble {
                position,
                rotation,
                axis,
                rate,
                duration,
            })
    }

    /// Velocities are the derivatives of the pose and accelerations those of the velocities.
    fn check_derivatives(traj: &dyn Trajectory, t: f64) -> Result<(), TestCaseError> {
        let h = 1e-4;
        let (a, b, r) = (
            traj.reference(t - h),
            traj.reference(t + h),
            traj.reference(t),
        );
        let tol = 1e-6;
        prop_assert!(((b.position - a.position) / (2.0 * h) - r.velocity).norm() <= tol);
        prop_assert!(((b.velocity - a.velocity) / (2.0 * h) - r.acceleration).norm() <= tol);
        prop_assert!(
            ((b.angular_velocity - a.angular_velocity) / (2.0 * h) - r.angular_acceleration).norm()
                <= tol
        );
        // Ṙ_d = (ω_d×) R_d
        let rdot = (b.rotation.matrix() - a.rotation.matrix()) / (2.0 * h);
        prop_assert!((rdot - hat(&r.angular_velocity) * r.rotation.matrix()).norm() <= tol);
        Ok(())
    }

    proptest! {
        #[test]
        fn swinging_derivatives_are_consistent(traj in swinging(), t in 0.0..20.0f64) {
            check_derivatives(&traj, t)?;
        }

        /// Includes times past the end, where the body must be at rest.
        #[test]
        fn detumble_derivatives_are_consistent(traj in detumble(), x in 0.0..1.5f64) {
            check_derivatives(&traj, x * traj.duration)?;
            if x > 1.0 {
                prop_assert_eq!(traj.reference(x * traj.duration).angular_velocity, Vector3::zeros());
            }
        }

        /// Hold does not move; the plain Lissajous keeps its attitude.
        #[test]
        fn hold_and_lissajous_attitudes(p in vector3(3.0), r in rotation(), t in 0.0..20.0f64) {
            let hold = Hold { position: p, rotation: r }.reference(t);
            prop_assert_eq!(hold, Reference::hold(p, r));
            let l = Lissajous { amplitude: [1.0, 1.0], frequency: [0.5, 0.25], height: 0.0, rotation: r };
            prop_assert!(log(&(l.reference(t).rotation.inverse() * r)).norm() == 0.0);
        }
    }

    #[test]
    fn paper_path_at_zero() {
        let l = Lissajous {
            amplitude: [1.0, 1.0],
            frequency: [0.5, 0.5],
            height: 0.0,
            rotation: Rotation3::identity(),
        };
        assert_eq!(l.reference(0.0).position, Vector3::new(0.0, 1.0, 0.0));
    }
}
