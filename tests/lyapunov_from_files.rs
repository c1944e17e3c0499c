//! An outside check needs only a run's files: `scenario.toml` states the law (sharing, feedback,
//! `K`) and `trajectory.csv` carries `s`, the attitude and each agent's `d̂_i`, so the proof's
//! `V̇ = −Σ_alive (G_iᵀ s)ᵀ K (G_iᵀ s)` (`G_i = [I 0; (R d̂_i)× I]`, or `−n sᵀKs` for feedback
//! about `P_s`) can be formed from them and set against the slope of the file's own `V` column.
//!
//! On a tick where every wrench was realised and no event fell, the continuous-time identity
//! holds up to the zero-order hold of the control over `T_c` (and the Euler step of the
//! estimates): the slope `(V_{k+1} − V_k)/T_c` matches the trapezoid of the formula at both ends
//! to a few percent. The same files read with the wrong law (feedback about `P_s` for a run that
//! flew own-point feedback) miss by far more, so the check can fail.

mod common;

use nalgebra::{Matrix3, Matrix6, Quaternion, UnitQuaternion, Vector3, Vector6};

/// The run's rows as numbers, and the column index by name.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
    fn get(&self, row: &[f64], name: &str) -> f64 {
        row[self.col(name)]
    }
    fn vec3(&self, row: &[f64], prefix: &str) -> Vector3<f64> {
        Vector3::new(
            self.get(row, &format!("{prefix}x")),
            self.get(row, &format!("{prefix}y")),
            self.get(row, &format!("{prefix}z")),
        )
    }
}

fn read(dir: &std::path::Path) -> (toml::Table, Table) {
    let scenario: toml::Table = std::fs::read_to_string(dir.join("scenario.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (scenario, Table { header, rows })
}

/// `V̇` of the proof at one row, with the damping acting at each agent's `d̂_i` (`own_point`) or
/// about `P_s`.
fn proof_rate(t: &Table, row: &[f64], k: &Matrix6<f64>, agents: usize, own_point: bool) -> f64 {
    let s = Vector6::from_iterator(
        ["s_v_x", "s_v_y", "s_v_z", "s_w_x", "s_w_y", "s_w_z"].map(|c| t.get(row, c)),
    );
    let q = UnitQuaternion::from_quaternion(Quaternion::new(
        t.get(row, "q_w"),
        t.get(row, "q_x"),
        t.get(row, "q_y"),
        t.get(row, "q_z"),
    ));
    let mut total = 0.0;
    for i in 0..agents {
        if t.get(row, &format!("a{i}_alive")) < 0.5 {
            continue;
        }
        let mut g = Matrix6::identity();
        if own_point {
            let r = q * t.vec3(row, &format!("a{i}_d_"));
            let hat = Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0);
            g.fixed_view_mut::<3, 3>(3, 0).copy_from(&hat);
        }
        let x = g.transpose() * s;
        total -= x.dot(&(k * x));
    }
    total
}

/// Median of `|slope − formula| / |formula|` over the realised, event-free ticks after the
/// first second.
fn median_mismatch(dir: &std::path::Path, own_point: bool) -> (f64, usize) {
    let (scenario, t) = read(dir);
    let c = scenario["controller"].as_table().unwrap();
    let k: Vec<f64> = c["k"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect();
    let k = Matrix6::from_diagonal(&Vector6::from_column_slice(&k));
    let period = scenario["control_period"].as_float().unwrap();
    let events: Vec<f64> = scenario
        .get("events")
        .and_then(|e| e.as_array())
        .map(|e| e.iter().map(|e| e["at"].as_float().unwrap()).collect())
        .unwrap_or_default();
    let agents = scenario["agents"].as_array().unwrap().len();
    let mut errors: Vec<f64> = t
        .rows
        .windows(2)
        .filter(|w| {
            let (a, b) = (t.get(&w[0], "t"), t.get(&w[1], "t"));
            a >= 1.0 && !events.iter().any(|e| *e > a - 1e-9 && *e <= b + 1e-9)
        })
        .filter_map(|w| {
            let slope = (t.get(&w[1], "V") - t.get(&w[0], "V")) / period;
            let f = 0.5
                * (proof_rate(&t, &w[0], &k, agents, own_point)
                    + proof_rate(&t, &w[1], &k, agents, own_point));
            // only where V̇ is well above the round-off of V's difference
            (f.abs() > 1e-4).then(|| (slope - f).abs() / f.abs())
        })
        .collect();
    errors.sort_by(f64::total_cmp);
    (errors[errors.len() / 2], errors.len())
}

#[test]
fn v_dot_from_the_files_matches_the_v_column() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let out = common::cotransport(
        &[
            "run",
            "paper-hexarotor",
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ],
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (scenario, _) = read(&dir);
    assert_eq!(
        scenario["controller"]["feedback"].as_str(),
        Some("own-point")
    );
    assert_eq!(
        scenario["controller"]["sharing"].as_str(),
        Some("own-point")
    );
    let (right, n) = median_mismatch(&dir, true);
    let (wrong, _) = median_mismatch(&dir, false);
    eprintln!(
        "{n} ticks: median mismatch {right:.2e} with the run's law, {wrong:.2e} with −n sᵀKs"
    );
    assert!(n > 150, "{n} ticks compared");
    assert!(right < 0.05, "median mismatch {right}");
    assert!(
        wrong > 5.0 * right,
        "the wrong law is not told apart: {wrong} against {right}"
    );
}
