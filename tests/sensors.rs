//! Sensors as users have them, on the plant: each agent's own estimator flies the default
//! mission (agent 0 lost at 10 s) on a pose-only motion-capture sensor of its own, and on a
//! slow, late sensor of pose and twist, ending within the held criterion (1 cm, 10 mrad) of
//! the reference; the same pose-only mission with a filter too slow for the loop (5 rad/s) is
//! caught: the lag destabilizes it. Noiseless, the mission reads the truth to the bit whatever
//! the estimator setting says it would do with noise.

use cotransport::control::Measures;
use cotransport::sim::Scenario;
use cotransport::sim::mission::Mission;
use cotransport::sim::scenario::EstimatorKind;

/// The final position and attitude errors (m, rad) of each phase.
fn finals(s: &Scenario) -> Vec<(f64, f64)> {
    let outcome = Mission::new(s).unwrap().run(&mut |_, _| {}).unwrap();
    let summary = cotransport::sim::report::summarise(s, "rigid", &outcome);
    summary
        .phases
        .iter()
        .map(|p| (p.position_final, p.attitude_final))
        .collect()
}

fn held(f: &[(f64, f64)]) -> bool {
    f.iter().all(|&(p, a)| p <= 0.01 && a <= 0.01)
}

/// Motion capture of good quality (0.2 mm, 0.05°), the pose only, each agent its own.
fn pose_only() -> Scenario {
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    s.noise.seed = 5;
    s.noise.position = 2e-4;
    s.noise.attitude = 0.05f64.to_radians();
    s.noise.measures = Measures::Pose;
    s.noise.per_agent = true;
    s
}

#[test]
fn own_pose_sensors_hold_the_default_mission() {
    let s = pose_only();
    assert_eq!(s.estimator(), EstimatorKind::Kalman);
    let f = finals(&s);
    assert!(held(&f), "{f:?}");
}

#[test]
fn a_filter_too_slow_for_the_loop_is_caught() {
    let mut s = pose_only();
    s.controller.estimator_bandwidth = Some(5.0);
    let f = finals(&s);
    assert!(!held(&f), "{f:?}");
}

/// Motion capture's noise on pose and twist, sampled at 50 Hz (half the control rate) and
/// 10 ms late, each agent its own sensor.
#[test]
fn slow_late_sensors_hold_the_default_mission() {
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    s.noise.seed = 5;
    s.noise.position = 1e-3;
    s.noise.attitude = 0.5f64.to_radians();
    s.noise.velocity = 5e-3;
    s.noise.angular_velocity = 0.5f64.to_radians();
    s.noise.rate = Some(50.0);
    s.noise.latency = 0.01;
    s.noise.per_agent = true;
    let f = finals(&s);
    assert!(held(&f), "{f:?}");
}

/// Without noise the estimator is off and the agents read the truth: the mission is the same
/// tick for tick as with `estimator = "none"` written out.
#[test]
fn noiseless_missions_read_the_truth() {
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    assert_eq!(s.estimator(), EstimatorKind::None);
    let mut none = s.clone();
    none.controller.estimator = Some(EstimatorKind::None);
    let run = |s: &Scenario| Mission::new(s).unwrap().run(&mut |_, _| {}).unwrap().ticks;
    assert_eq!(run(&s)[..500], run(&none)[..500]);
}

/// The trajectory's estimate columns hold what each agent's filter handed its law and how sure
/// the filter was: on the pose-only mission (before the loss) the estimates' errors against
/// the truth columns have the size the deviation columns state (their ratio's root mean square
/// between 0.2 and 2: the filter's covariance also counts the process noise it assumes), and a
/// mission without an estimator writes none of them.
#[test]
fn the_estimate_columns_state_the_filters_error() {
    use cotransport::sim::report::columns::table;
    let mut s = pose_only();
    s.noise.position = 1e-3;
    s.noise.attitude = 0.2f64.to_radians();
    s.duration = 4.0;
    s.events.clear();
    let out = Mission::new(&s).unwrap().run(&mut |_, _| {}).unwrap();
    let t = table(&out).unwrap();
    let col = |name: &str| {
        let k = t.columns.iter().position(|c| c.name == name);
        &t.values[k.unwrap_or_else(|| panic!("no column {name}"))]
    };
    let settled = out.ticks.iter().position(|k| k.t >= 1.0).unwrap();
    for agent in 0..s.agents.len() {
        for (truth, estimate, deviation) in [
            ("p_x", "est_p_x", "est_sd_p"),
            ("v_y", "est_v_y", "est_sd_v"),
            ("w_z", "est_w_z", "est_sd_w_z"),
        ] {
            let (x, e, d) = (
                col(truth),
                col(&format!("a{agent}_{estimate}")),
                col(&format!("a{agent}_{deviation}")),
            );
            let n = (x.len() - settled) as f64;
            let ratio = ((settled..x.len())
                .map(|k| ((e[k] - x[k]) / d[k]).powi(2))
                .sum::<f64>()
                / n)
                .sqrt();
            assert!(
                (0.2..2.0).contains(&ratio),
                "agent {agent} {estimate}: RMS error / deviation {ratio}"
            );
        }
    }
    let quiet = Scenario::builtin("paper-hexarotor").unwrap();
    let mut short = quiet.clone();
    short.duration = 0.05;
    short.events.clear();
    let out = Mission::new(&short).unwrap().run(&mut |_, _| {}).unwrap();
    let names = table(&out).unwrap().columns;
    assert!(!names.iter().any(|c| c.name.contains("_est_")));
}
