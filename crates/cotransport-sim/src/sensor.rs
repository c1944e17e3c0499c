//! The agents' sensor (the scenario's `[noise]` section): samples of the payload's state at
//! `P_s` taken on the control ticks at the sensor's rate, each reaching the agents `latency`
//! later, with seeded Gaussian noise drawn once for the team (a broadcast) or for each agent on
//! its own.
//!
//! - **When.** The sensor's instants are `j / rate`; each is sampled at the first control tick
//!   at or after it (every tick at the control rate). A sample taken at tick `k` reaches the
//!   agents at tick `k + latency / T` and keeps the time it was taken at.
//! - **Before the first sample arrives** (a late sensor) each agent holds one sample of the
//!   initial state taken at `t = 0` and delivered at once: the sensor watched the payload at
//!   its initial state before the start.
//! - **Noise.** Per sample, in this order: position (m), attitude (a rotation vector applied on
//!   the left, rad), and for a sensor of the twist velocity (m/s) and angular velocity (rad/s),
//!   each three independent normal draws scaled by the section's deviation, from ChaCha8 seeded
//!   with `seed` (stream 0 for the broadcast, stream `i + 1` for agent `i`'s own sensor). A
//!   sensor without noise reports the true state to the bit.

use std::collections::VecDeque;

use cotransport_control::Measurement;
use cotransport_model::BodyState;
use cotransport_model::dynamics::stack;
use cotransport_model::so3::exp;
use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

use crate::scenario::{NoiseSpec, Scenario};

/// A sample on its way to the agents.
#[derive(Debug, Clone)]
struct Flight {
    /// The tick it arrives at.
    arrives: usize,
    /// When it was taken, s.
    taken: f64,
    /// One per agent (the same for every agent under a broadcast).
    samples: Vec<Measurement>,
}

/// The sensor of a mission (module docs).
#[derive(Debug, Clone)]
pub struct Sensor {
    spec: NoiseSpec,
    /// One generator for a broadcast, one per agent for their own sensors; none without noise.
    rngs: Vec<ChaCha8Rng>,
    period: f64,
    /// Sensor instants per control tick (`rate · T`), 1 at the control rate.
    per_tick: f64,
    delay: usize,
    in_flight: VecDeque<Flight>,
    spare: Vec<Vec<Measurement>>,
    latest: Flight,
}

impl Sensor {
    /// The sensor of `scenario`, for its agents.
    pub fn new(scenario: &Scenario) -> Self {
        let spec = scenario.noise;
        let agents = scenario.agents.len();
        let rngs = if !spec.is_on() {
            Vec::new()
        } else if spec.per_agent {
            (0..agents)
                .map(|i| {
                    let mut r = ChaCha8Rng::seed_from_u64(spec.seed);
                    r.set_stream(i as u64 + 1);
                    r
                })
                .collect()
        } else {
            vec![ChaCha8Rng::seed_from_u64(spec.seed)]
        };
        let delay = scenario.latency_ticks();
        let empty = Measurement::of(&scenario.initial_state(), spec.measures);
        Self {
            spec,
            rngs,
            period: scenario.control_period,
            per_tick: spec.rate.map_or(1.0, |r| r * scenario.control_period),
            delay,
            in_flight: VecDeque::with_capacity(delay + 1),
            spare: (0..delay + 1).map(|_| vec![empty; agents]).collect(),
            latest: Flight {
                arrives: 0,
                taken: 0.0,
                samples: vec![empty; agents],
            },
        }
    }

    /// Whether tick `k` samples: the first tick at or after a sensor instant.
    fn samples_at(&self, k: usize) -> bool {
        let count = |k: f64| (k * self.per_tick + 1e-9).floor();
        k == 0 || count(k as f64) > count(k as f64 - 1.0)
    }

    /// One sample of `truth` per agent into `out` (one draw copied to every agent under a
    /// broadcast).
    fn draw(&mut self, truth: &BodyState, out: &mut [Measurement]) {
        if self.rngs.is_empty() {
            out.fill(Measurement::of(truth, self.spec.measures));
            return;
        }
        let shared = self.rngs.len() == 1;
        for (o, rng) in out.iter_mut().zip(self.rngs.iter_mut()) {
            *o = sample(rng, truth, &self.spec);
        }
        if shared {
            let first = out[0];
            out[1..].fill(first);
        }
    }

    /// At tick `k` (time `k T`), the true state `truth`: takes a sample if the tick samples,
    /// and hands over the latest sample that has arrived. Returns whether a new one arrived
    /// this tick. Makes no heap allocation.
    pub fn tick(&mut self, k: usize, truth: &BodyState) -> bool {
        let t = k as f64 * self.period;
        let mut arrived = false;
        if k == 0 && self.delay > 0 {
            // The sample of the initial state the agents hold until the first one arrives.
            let mut held = std::mem::take(&mut self.latest.samples);
            self.draw(truth, &mut held);
            self.latest = Flight {
                arrives: 0,
                taken: 0.0,
                samples: held,
            };
            arrived = true;
        }
        if self.samples_at(k) {
            let mut samples = self
                .spare
                .pop()
                .unwrap_or_else(|| self.latest.samples.clone());
            self.draw(truth, &mut samples);
            self.in_flight.push_back(Flight {
                arrives: k + self.delay,
                taken: t,
                samples,
            });
        }
        while self.in_flight.front().is_some_and(|f| f.arrives <= k) {
            if let Some(f) = self.in_flight.pop_front() {
                let old = std::mem::replace(&mut self.latest, f);
                self.spare.push(old.samples);
                arrived = true;
            }
        }
        arrived
    }

    /// The latest sample that has arrived at agent `agent`.
    pub fn latest(&self, agent: usize) -> &Measurement {
        &self.latest.samples[agent]
    }

    /// When the latest sample was taken, s.
    pub fn taken(&self) -> f64 {
        self.latest.taken
    }
}

/// One noisy sample of `truth` (module docs: the order of the draws).
fn sample(rng: &mut ChaCha8Rng, truth: &BodyState, spec: &NoiseSpec) -> Measurement {
    let mut normal = |sigma: f64| -> Vector3<f64> {
        Vector3::from_fn(|_, _| {
            let z: f64 = StandardNormal.sample(rng);
            z * sigma
        })
    };
    let dp = normal(spec.position);
    let dr = normal(spec.attitude);
    let twist = spec.measures.twist().then(|| {
        let dv = normal(spec.velocity);
        let dw = normal(spec.angular_velocity);
        truth.twist + stack(&dv, &dw)
    });
    Measurement {
        position: truth.position + dp,
        rotation: exp(&dr) * truth.rotation,
        twist,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cotransport_control::Measures;
    use nalgebra::Vector6;

    fn scenario(edit: impl FnOnce(&mut Scenario)) -> Scenario {
        let mut s = Scenario::builtin("paper-hexarotor").unwrap();
        edit(&mut s);
        s
    }

    fn state(k: usize) -> BodyState {
        let mut s = BodyState {
            position: Vector3::new(k as f64, 0.0, 0.0),
            rotation: nalgebra::Rotation3::identity(),
            twist: Vector6::zeros(),
        };
        s.twist[0] = k as f64;
        s
    }

    /// The ticks a sensor's samples arrive at and the times they were taken.
    fn arrivals(s: &Scenario, ticks: usize) -> Vec<(usize, f64)> {
        let mut sensor = Sensor::new(s);
        let mut out = Vec::new();
        for k in 0..ticks {
            if sensor.tick(k, &state(k)) {
                out.push((k, sensor.taken()));
            }
        }
        out
    }

    #[test]
    fn at_the_control_rate_every_tick_reads_the_truth_to_the_bit() {
        let s = scenario(|_| {});
        let mut sensor = Sensor::new(&s);
        for k in 0..5 {
            assert!(sensor.tick(k, &state(k)));
            for i in 0..s.agents.len() {
                assert_eq!(
                    *sensor.latest(i),
                    Measurement::of(&state(k), Measures::PoseAndTwist)
                );
            }
        }
    }

    /// A third of the control rate samples every third tick; 30 Hz on 100 Hz ticks at the
    /// first tick at or after each instant (0, 4, 7, 10, 14, ...: instants 0, 3.33, 6.67, 10).
    #[test]
    fn a_slow_sensor_samples_at_the_first_tick_after_each_instant() {
        let third = scenario(|s| s.noise.rate = Some(100.0 / 3.0));
        let got: Vec<usize> = arrivals(&third, 10).into_iter().map(|(k, _)| k).collect();
        assert_eq!(got, [0, 3, 6, 9]);
        let thirty = scenario(|s| s.noise.rate = Some(30.0));
        let got: Vec<usize> = arrivals(&thirty, 15).into_iter().map(|(k, _)| k).collect();
        assert_eq!(got, [0, 4, 7, 10, 14]);
    }

    /// Each sample arrives `latency` later with the time it was taken; until the first does, the
    /// agents hold a sample of the initial state taken at 0.
    #[test]
    fn a_late_sample_keeps_the_time_it_was_taken() {
        let late = scenario(|s| s.noise.latency = 0.03);
        let mut sensor = Sensor::new(&late);
        let mut seen = Vec::new();
        for k in 0..6 {
            let arrived = sensor.tick(k, &state(k));
            seen.push((arrived, sensor.taken(), sensor.latest(0).position.x));
        }
        let t = |k: usize| k as f64 * 0.01;
        assert_eq!(
            seen,
            [
                (true, 0.0, 0.0),
                (false, 0.0, 0.0),
                (false, 0.0, 0.0),
                (true, t(0), 0.0),
                (true, t(1), 1.0),
                (true, t(2), 2.0),
            ]
        );
    }

    /// One broadcast: every agent reads the same noisy sample. Own sensors: each agent its own
    /// draw, and agent 0's is not the broadcast's.
    #[test]
    fn a_broadcast_is_shared_and_own_sensors_are_not() {
        let noisy = |per_agent| {
            scenario(|s| {
                s.noise.position = 1e-3;
                s.noise.velocity = 5e-3;
                s.noise.seed = 3;
                s.noise.per_agent = per_agent;
            })
        };
        let mut shared = Sensor::new(&noisy(false));
        let mut own = Sensor::new(&noisy(true));
        shared.tick(0, &state(0));
        own.tick(0, &state(0));
        let n = noisy(false).agents.len();
        for i in 1..n {
            assert_eq!(shared.latest(i), shared.latest(0));
            assert_ne!(own.latest(i).position, own.latest(0).position);
        }
        assert_ne!(own.latest(0).position, shared.latest(0).position);
        assert_ne!(shared.latest(0).position, state(0).position);
    }

    #[test]
    fn a_pose_sensor_reports_no_twist() {
        let pose = scenario(|s| s.noise.measures = Measures::Pose);
        let mut sensor = Sensor::new(&pose);
        sensor.tick(0, &state(3));
        assert_eq!(sensor.latest(0).twist, None);
        assert_eq!(sensor.latest(0).position, state(3).position);
    }
}
