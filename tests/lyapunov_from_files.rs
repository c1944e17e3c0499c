//! An outside check needs only a run's files. `s` and every term of `V` are recomputed from
//! `trajectory.csv`, `scenario.toml` and `summary.json` (truth points, each agent's gains) with
//! docs/model.md's formulas to round-off; and for `V̇`: `scenario.toml` states the law (sharing, feedback,
//! `K`) and `trajectory.csv` carries `s`, the attitude, each agent's `d̂_i` and its `κ_i`, so the
//! proof's `V̇ = −Σ_alive (G_iᵀ s)ᵀ S_i K S_i (G_iᵀ s)` (`G_i = [I 0; (R d̂_i)× I]`,
//! `S_i = diag(I, √κ_i I)`, or `−n sᵀKs` for feedback about `P_s`) can be formed from them and
//! set against the slope of the file's own `V` column.
//!
//! On a tick where every wrench was realised and no event fell, the continuous-time identity
//! holds up to the zero-order hold of the control over `T_c` (and the Euler step of the
//! estimates): the slope `(V_{k+1} − V_k)/T_c` matches the trapezoid of the formula at both ends
//! to a few percent. The same files read with the wrong law (feedback about `P_s` for a run that
//! flew own-point feedback) miss by far more, so the check can fail.

use crate::common;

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
        // Margin-aware feedback: S K S with S = diag(I, √κ_i I), κ_i from the file.
        let root = t.get(row, &format!("a{i}_kappa")).sqrt();
        let sv = Vector6::new(1.0, 1.0, 1.0, root, root, root);
        let k = Matrix6::from_fn(|a, b| sv[a] * k[(a, b)] * sv[b]);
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

/// The default mission's files in a temporary folder (kept while the guard lives).
fn default_run() -> (tempfile::TempDir, std::path::PathBuf) {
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
    (tmp, dir)
}

#[test]
fn v_dot_from_the_files_matches_the_v_column() {
    let (_tmp, dir) = default_run();
    let (scenario, _) = read(&dir);
    assert_eq!(
        scenario["controller"]["feedback"].as_str(),
        Some("margin-aware")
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

/// `R` from the quaternion columns `<prefix>q_w` … `<prefix>q_z`.
fn attitude(t: &Table, row: &[f64], prefix: &str) -> Matrix3<f64> {
    let c = |s: &str| t.get(row, &format!("{prefix}q_{s}"));
    UnitQuaternion::from_quaternion(Quaternion::new(c("w"), c("x"), c("y"), c("z")))
        .to_rotation_matrix()
        .into_inner()
}

fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The 10-vector of columns `<prefix>m` … `<prefix>J_zz`.
fn params(t: &Table, row: &[f64], prefix: &str) -> nalgebra::SVector<f64, 10> {
    let names = [
        "m", "h_x", "h_y", "h_z", "J_xx", "J_xy", "J_xz", "J_yy", "J_yz", "J_zz",
    ];
    nalgebra::SVector::<f64, 10>::from_iterator(
        names.iter().map(|n| t.get(row, &format!("{prefix}{n}"))),
    )
}

fn rows_of(value: &serde_json::Value) -> Vec<Vec<f64>> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

/// The bar: `s`, `ξ_r` and every term of `V` recomputed from `trajectory.csv`,
/// `scenario.toml` and `summary.json` with docs/model.md's formulas and the data dictionary alone
/// (nothing from the library), against the file's own columns. Two deliberate misreadings —
/// the grasp point taken for the vehicle's point, equal-share gains for own-point sharing —
/// are told apart.
#[test]
fn s_and_v_recomputed_from_the_files_alone() {
    let (_tmp, dir) = default_run();
    let (scenario, t) = read(&dir);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let beta = scenario["controller"]["beta"].as_float().unwrap();
    let agents = scenario["agents"].as_array().unwrap().len();
    let points: Vec<Vector3<f64>> = rows_of(&summary["truth"]["points"])
        .iter()
        .map(|p| Vector3::from_column_slice(p))
        .collect();
    let grasps: Vec<Vector3<f64>> = rows_of(&summary["truth"]["grasps"])
        .iter()
        .map(|p| Vector3::from_column_slice(p))
        .collect();
    let gains: Vec<(nalgebra::SMatrix<f64, 10, 10>, Matrix3<f64>)> = summary["gains"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| {
            let a = rows_of(&g["gamma_a"]);
            let d = rows_of(&g["gamma_d"]);
            (
                nalgebra::SMatrix::<f64, 10, 10>::from_fn(|r, c| a[r][c]),
                Matrix3::from_fn(|r, c| d[r][c]),
            )
        })
        .collect();
    let equal_share = {
        let d: Vec<f64> = scenario["controller"]["gamma_a"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect();
        nalgebra::SMatrix::<f64, 10, 10>::from_diagonal(&nalgebra::SVector::from_column_slice(&d))
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()));
    let (mut worst, mut wrong_point, mut wrong_gain) = (0.0_f64, 0.0_f64, 0.0_f64);
    for row in &t.rows {
        // ξ_r and s (docs/model.md §3).
        let r = attitude(&t, row, "");
        let rd = attitude(&t, row, "ref_");
        let re = rd.transpose() * r;
        let pa = (re - re.transpose()) * 0.5;
        let e_r = Vector3::new(pa[(2, 1)], pa[(0, 2)], pa[(1, 0)]);
        let e_p = t.vec3(row, "p_") - t.vec3(row, "ref_p_");
        let xi_r_v = t.vec3(row, "ref_v_") - beta * e_p;
        let xi_r_w = t.vec3(row, "ref_w_") - beta * (rd * e_r);
        let s = Vector6::from_iterator(
            (t.vec3(row, "v_") - xi_r_v)
                .iter()
                .chain((t.vec3(row, "w_") - xi_r_w).iter())
                .copied(),
        );
        for (k, c) in ["s_v_x", "s_v_y", "s_v_z", "s_w_x", "s_w_y", "s_w_z"]
            .iter()
            .enumerate()
        {
            assert!(close(s[k], t.get(row, c)), "{c} at t = {}", t.get(row, "t"));
        }
        // V's kinetic term with the true M(R) = T M_b Tᵀ (docs/model.md §2).
        let a = params(&t, row, "true_");
        let h = Vector3::new(a[1], a[2], a[3]);
        let j = Matrix3::new(a[4], a[5], a[6], a[5], a[7], a[8], a[6], a[8], a[9]);
        let mut mb = Matrix6::zeros();
        mb.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * a[0]));
        mb.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hat(&h)));
        mb.fixed_view_mut::<3, 3>(3, 0).copy_from(&hat(&h));
        mb.fixed_view_mut::<3, 3>(3, 3).copy_from(&j);
        let mut tr = Matrix6::zeros();
        tr.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        tr.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
        let kinetic = 0.5 * s.dot(&(tr * mb * tr.transpose() * s));
        // The parameter and grasp terms over the agents alive.
        let alive: Vec<usize> = (0..agents)
            .filter(|i| t.get(row, &format!("a{i}_alive")) > 0.5)
            .collect();
        let mut sum = -a;
        let (mut gain, mut equal) = (
            nalgebra::SMatrix::<f64, 10, 10>::zeros(),
            nalgebra::SMatrix::<f64, 10, 10>::zeros(),
        );
        let (mut grasp, mut grasp_wrong) = (0.0, 0.0);
        for &i in &alive {
            sum += params(&t, row, &format!("a{i}_"));
            gain += gains[i].0;
            equal += equal_share;
            let d_hat = t.vec3(row, &format!("a{i}_d_"));
            let inv = gains[i].1.try_inverse().unwrap();
            let d = points[i] - d_hat;
            grasp += 0.5 * d.dot(&(inv * d));
            let d = grasps[i] - d_hat;
            grasp_wrong += 0.5 * d.dot(&(inv * d));
        }
        let parameters = 0.5 * sum.dot(&(gain.try_inverse().unwrap() * sum));
        let parameters_wrong = 0.5 * sum.dot(&(equal.try_inverse().unwrap() * sum));
        for (name, ours) in [
            ("V_kinetic", kinetic),
            ("V_parameters", parameters),
            ("V_grasp", grasp),
            ("V", kinetic + parameters + grasp),
        ] {
            let theirs = t.get(row, name);
            worst = worst.max((ours - theirs).abs() / (1.0 + theirs.abs()));
            assert!(
                close(ours, theirs),
                "{name} at t = {}: {ours} vs {theirs}",
                t.get(row, "t")
            );
        }
        let rel = |x: f64, y: f64| (x - y).abs() / (1.0 + y.abs());
        wrong_point = wrong_point.max(rel(grasp_wrong, t.get(row, "V_grasp")));
        wrong_gain = wrong_gain.max(rel(parameters_wrong, t.get(row, "V_parameters")));
    }
    eprintln!(
        "{} rows: worst relative mismatch {worst:.1e}; grasp point for the vehicle's point \
         {wrong_point:.1e}, equal-share gains {wrong_gain:.1e}",
        t.rows.len()
    );
    assert!(wrong_point > 1e-3 && wrong_gain > 1e-3);
    // The realised flags count what saturation.json counts.
    let short = t
        .rows
        .iter()
        .filter(|row| {
            (0..agents).any(|i| {
                t.get(row, &format!("a{i}_alive")) > 0.5
                    && t.get(row, &format!("a{i}_wrench_realised")) < 0.5
            })
        })
        .count();
    let saturation: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("saturation.json")).unwrap())
            .unwrap();
    assert_eq!(
        short as u64,
        saturation["unrealised_ticks"][0].as_u64().unwrap()
    );
}
