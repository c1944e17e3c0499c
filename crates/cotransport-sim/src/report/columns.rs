//! The trajectory's columns and their data dictionary: for each column the quantity, unit, frame
//! and point, written beside the data as `trajectory.columns.json` (and as a table in
//! `docs/outputs.md`).
//!
//! One private function, `visit`, walks a tick's record in column order and hands each group of
//! columns to a sink with its description: the header, the dictionary and every row come from
//! that one walk, so names, descriptions and numbers cannot drift apart.
//!
//! Conventions: `P_s` is the payload's shared measurement point, the origin of the payload frame
//! B; "world" is the inertial frame W (z up); a row at time `t` holds the state, reference,
//! errors, `V` and estimates at `t` (before that tick's update), and the commands and wrenches
//! held over `[t, t + T_c)`.

use cotransport_alloc::saturation::{AXES, REALISED_RTOL};
use nalgebra::UnitQuaternion;
use serde::Serialize;

use crate::error::SimError;
use crate::mission::{Outcome, Tick};

/// Names of the entries of the 10-vector `a`.
pub const PARAMETERS: [&str; 10] = [
    "m", "h_x", "h_y", "h_z", "J_xx", "J_xy", "J_xz", "J_yy", "J_yz", "J_zz",
];

/// What one column holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Column {
    /// The header's name.
    pub name: String,
    /// What it is, in words and the symbols of docs/model.md.
    pub quantity: String,
    /// SI unit; `1` for a dimensionless number or a 0/1 flag.
    pub unit: String,
    /// The frame its components are in, or `-` for a scalar.
    pub frame: String,
    /// The point it is taken at or about, or `-` where none applies.
    pub point: String,
}

/// How the names of a group's columns end.
#[derive(Clone, Copy)]
enum Parts {
    /// One column, named by the stem alone.
    One,
    /// `_x`, `_y`, `_z`.
    Xyz,
    /// `_w`, `_x`, `_y`, `_z`.
    Quaternion,
    /// `_v_x` … `_w_z`.
    Twist,
    /// `_f_x` … `_tau_z`.
    Wrench,
    /// `_m`, `_h_x` … `_J_zz`: the 10-vector's entries.
    Parameters,
    /// `_u0`, `_u1`, …: one per actuator.
    Actuators,
}

impl Parts {
    fn suffixes(self, n: usize) -> Vec<String> {
        let fixed: &[&str] = match self {
            Self::One => &[""],
            Self::Xyz => &["_x", "_y", "_z"],
            Self::Quaternion => &["_w", "_x", "_y", "_z"],
            Self::Twist => &["_v_x", "_v_y", "_v_z", "_w_x", "_w_y", "_w_z"],
            Self::Wrench => return AXES.iter().map(|a| format!("_{a}")).collect(),
            Self::Parameters => return PARAMETERS.iter().map(|p| format!("_{p}")).collect(),
            Self::Actuators => return (0..n).map(|j| format!("_u{j}")).collect(),
        };
        fixed.iter().map(|s| (*s).to_owned()).collect()
    }
}

/// Units of a group: one for all its columns, or one each.
#[derive(Clone, Copy)]
enum Units<'a> {
    All(&'static str),
    /// `[N, N, N, N m, N m, N m]`.
    Wrench,
    /// `[m/s ×3, rad/s ×3]`.
    Twist,
    /// `[kg, kg m ×3, kg m² ×6]`.
    Parameters,
    Each(&'a [&'static str]),
}

impl Units<'_> {
    fn of(self, k: usize) -> &'static str {
        match self {
            Self::All(u) => u,
            Self::Wrench => ["N", "N m"][k / 3],
            Self::Twist => ["m/s", "rad/s"][k / 3],
            Self::Parameters => match k {
                0 => "kg",
                1..=3 => "kg m",
                _ => "kg m²",
            },
            Self::Each(u) => u[k],
        }
    }
}

/// One group of columns as [`visit`] hands it over. Names are `a<i>_<stem><suffix>` for an
/// agent's group and `<stem><suffix>` otherwise; `{i}` in the descriptions reads the agent's
/// index.
struct Group<'a> {
    agent: Option<usize>,
    stem: &'static str,
    parts: Parts,
    quantity: &'static str,
    units: Units<'a>,
    frame: &'static str,
    point: &'static str,
}

/// A group of an agent's columns in the world frame, as a row of a table: stem, parts,
/// quantity, unit, point, values.
type WorldGroup<'v> = (
    &'static str,
    Parts,
    &'static str,
    &'static str,
    &'static str,
    &'v [f64],
);

/// Walks one tick in column order, handing each group and its values to `sink`.
/// `command_units[i]` gives agent `i`'s actuators' command units.
fn visit(tick: &Tick, command_units: &[Vec<&'static str>], sink: &mut dyn FnMut(Group, &[f64])) {
    let quat = |r: &nalgebra::Rotation3<f64>| {
        let q = UnitQuaternion::from_rotation_matrix(r);
        [q.w, q.i, q.j, q.k]
    };
    let (s, r, e, v) = (&tick.state, &tick.reference, &tick.tracking, &tick.lyapunov);
    let g = |stem, parts, quantity, units, frame, point| Group {
        agent: None,
        stem,
        parts,
        quantity,
        units: Units::All(units),
        frame,
        point,
    };
    use Parts::*;
    sink(
        g("t", One, "time of the tick's start k T_c", "s", "-", "-"),
        &[tick.t],
    );
    sink(
        g("p", Xyz, "position p of P_s", "m", "world", "P_s"),
        s.position.as_slice(),
    );
    sink(
        g(
            "q",
            Quaternion,
            "attitude R (payload frame to world) as a unit quaternion",
            "1",
            "world",
            "-",
        ),
        &quat(&s.rotation),
    );
    sink(
        g("v", Xyz, "velocity v = ṗ of P_s", "m/s", "world", "P_s"),
        &s.twist.as_slice()[..3],
    );
    sink(
        g("w", Xyz, "angular velocity ω", "rad/s", "world", "-"),
        &s.twist.as_slice()[3..],
    );
    sink(
        g("ref_p", Xyz, "reference position p_d", "m", "world", "P_s"),
        r.position.as_slice(),
    );
    sink(
        g(
            "ref_q",
            Quaternion,
            "reference attitude R_d as a unit quaternion",
            "1",
            "world",
            "-",
        ),
        &quat(&r.rotation),
    );
    sink(
        g(
            "ref_v",
            Xyz,
            "reference velocity ṗ_d",
            "m/s",
            "world",
            "P_s",
        ),
        r.velocity.as_slice(),
    );
    sink(
        g(
            "ref_w",
            Xyz,
            "reference angular velocity ω_d",
            "rad/s",
            "world",
            "-",
        ),
        r.angular_velocity.as_slice(),
    );
    sink(
        g(
            "ref_a",
            Xyz,
            "reference acceleration p̈_d",
            "m/s²",
            "world",
            "P_s",
        ),
        r.acceleration.as_slice(),
    );
    sink(
        g(
            "ref_alpha",
            Xyz,
            "reference angular acceleration ω̇_d",
            "rad/s²",
            "world",
            "-",
        ),
        r.angular_acceleration.as_slice(),
    );
    sink(
        g("e_p", Xyz, "position error p − p_d", "m", "world", "P_s"),
        e.position_error.as_slice(),
    );
    sink(
        g(
            "e_r",
            Xyz,
            "attitude error e_R = vee(Pa(R_dᵀ R)), |e_R| = sin of the error angle",
            "1",
            "reference (R_d)",
            "-",
        ),
        e.attitude_error.as_slice(),
    );
    sink(
        g(
            "rotation_metric",
            One,
            "the paper's rotation metric tr(R_dᵀ R) − 3 (0 aligned, −4 half a turn)",
            "1",
            "-",
            "-",
        ),
        &[e.rotation_metric],
    );
    sink(
        Group {
            units: Units::Twist,
            ..g(
                "s",
                Twist,
                "composite error s = ξ − ξ_r, ξ_r = [ṗ_d − β(p − p_d); ω_d − β R_d e_R]",
                "",
                "world",
                "P_s",
            )
        },
        e.s.as_slice(),
    );
    sink(
        g(
            "V",
            One,
            "Lyapunov function V = V_kinetic + V_parameters + V_grasp on the true state",
            "J",
            "-",
            "-",
        ),
        &[v.value()],
    );
    sink(
        g(
            "V_kinetic",
            One,
            "½ sᵀ M(R) s with the true composite's M",
            "J",
            "-",
            "P_s",
        ),
        &[v.kinetic],
    );
    sink(
        g(
            "V_parameters",
            One,
            "½ ãᵀ (Σ_alive Γ_a,i)⁻¹ ã, ã = Σ_alive â_i − a",
            "J",
            "-",
            "-",
        ),
        &[v.parameters],
    );
    sink(
        g(
            "V_grasp",
            One,
            "½ Σ_alive d̃_iᵀ Γ_d⁻¹ d̃_i, d̃_i = d̂_i − d_i (d_i: summary.json truth.points)",
            "J",
            "-",
            "-",
        ),
        &[v.grasp],
    );
    sink(
        Group {
            units: Units::Parameters,
            ..g(
                "true",
                Parameters,
                "the true composite's 10-vector a = [m, m c, J about P_s] (payload, every \
                 vehicle alive or dead; changes at a payload-mass event)",
                "",
                "payload",
                "P_s",
            )
        },
        tick.truth.as_slice(),
    );
    for (i, a) in tick.agents.iter().enumerate() {
        let g = |stem, parts, quantity, units, frame, point| Group {
            agent: Some(i),
            stem,
            parts,
            quantity,
            units,
            frame,
            point,
        };
        sink(
            g(
                "alive",
                One,
                "agent {i} alive (1) or dead (0)",
                Units::All("1"),
                "-",
                "-",
            ),
            &[if a.alive { 1.0 } else { 0.0 }],
        );
        sink(
            g(
                "",
                Parameters,
                "agent {i}'s estimate â_i of its share of a (own-point sharing: of a share \
                 whose sum over the team is a)",
                Units::Parameters,
                "payload",
                "P_s",
            ),
            a.estimates.a.as_slice(),
        );
        sink(
            g(
                "d",
                Xyz,
                "agent {i}'s estimate d̂_i of its vehicle's centre of mass relative to P_s",
                Units::All("m"),
                "payload",
                "P_s",
            ),
            a.estimates.d.as_slice(),
        );
        sink(
            g(
                "desired",
                Wrench,
                "the wrench agent {i} asked for, [f_i; τ_i]; turned into vehicle {i}'s frame \
                 with the measured attitude for allocation",
                Units::Wrench,
                "world",
                "vehicle {i}'s centre of mass",
            ),
            a.desired.as_slice(),
        );
        sink(
            g(
                "realised",
                Wrench,
                "the wrench vehicle {i}'s actuators produced, mean over the tick, turned into \
                 the world frame with the true attitude at the tick's start",
                Units::Wrench,
                "world",
                "vehicle {i}'s centre of mass",
            ),
            a.realised.as_slice(),
        );
        sink(
            g(
                "shortfall",
                One,
                "|w_U − B u| / max(|w_U|, 1) of the commands held over the tick (vehicle \
                 frame, N and N m together; 0 when dead)",
                Units::All("1"),
                "vehicle {i}",
                "vehicle {i}'s centre of mass",
            ),
            &[a.shortfall],
        );
        sink(
            g(
                "kappa",
                One,
                "the fraction κ_i of K's torque block agent {i}'s damping used, S K S with \
                 S = diag(I, √κ_i I) (1 but under margin-aware feedback, where its own \
                 allocator chose it)",
                Units::All("1"),
                "-",
                "-",
            ),
            &[a.kappa],
        );
        if let Some(seen) = &a.perceived {
            let st = &seen.state;
            let q = quat(&st.rotation);
            let dev = &seen.deviations;
            let groups: [WorldGroup; 8] = [
                (
                    "est_p",
                    Xyz,
                    "agent {i}'s estimate of the position of P_s: its filter's prediction at t, \
                     the state its law read",
                    "m",
                    "P_s",
                    st.position.as_slice(),
                ),
                (
                    "est_q",
                    Quaternion,
                    "agent {i}'s estimate of the attitude R (payload frame to world) as a unit \
                     quaternion: its filter's prediction at t",
                    "1",
                    "-",
                    &q,
                ),
                (
                    "est_v",
                    Xyz,
                    "agent {i}'s estimate of the velocity of P_s: its filter's at t",
                    "m/s",
                    "P_s",
                    &st.twist.as_slice()[..3],
                ),
                (
                    "est_w",
                    Xyz,
                    "agent {i}'s estimate of the angular velocity ω: its filter's at t",
                    "rad/s",
                    "-",
                    &st.twist.as_slice()[3..],
                ),
                (
                    "est_sd_p",
                    One,
                    "agent {i}'s filter: standard deviation of its position error per axis (the \
                     same on every axis), from its covariance at its last sample",
                    "m",
                    "P_s",
                    &dev[..1],
                ),
                (
                    "est_sd_v",
                    One,
                    "agent {i}'s filter: standard deviation of its velocity error per axis (the \
                     same on every axis), at its last sample",
                    "m/s",
                    "P_s",
                    &dev[1..2],
                ),
                (
                    "est_sd_theta",
                    Xyz,
                    "agent {i}'s filter: standard deviation of its attitude error δθ \
                     (R = exp(δθ) R̂, a rotation vector) per axis, at its last sample",
                    "rad",
                    "-",
                    &dev[2..5],
                ),
                (
                    "est_sd_w",
                    Xyz,
                    "agent {i}'s filter: standard deviation of its angular velocity error per \
                     axis, at its last sample",
                    "rad/s",
                    "-",
                    &dev[5..8],
                ),
            ];
            for (stem, parts, quantity, unit, point, values) in groups {
                sink(
                    g(stem, parts, quantity, Units::All(unit), "world", point),
                    values,
                );
            }
        }
        let realised = if a.alive && a.shortfall <= REALISED_RTOL {
            1.0
        } else {
            0.0
        };
        sink(
            g(
                "wrench_realised",
                One,
                "1 if agent {i} was alive and its wrench was realised (shortfall ≤ the \
                 saturation report's tolerance): the test saturation.json counts",
                Units::All("1"),
                "-",
                "-",
            ),
            &[realised],
        );
        sink(
            g(
                "",
                Actuators,
                "agent {i}'s allocated command for actuator j (rotor: squared speed ω²; \
                 thruster: thrust; reaction wheel: torque), held over the tick",
                Units::Each(&command_units[i]),
                "-",
                "-",
            ),
            a.commands.as_slice(),
        );
    }
    sink(
        Group {
            units: Units::Wrench,
            ..g(
                "total_body",
                Wrench,
                "the total actuator wrench on the body, mean over the tick (gravity not \
                 included). Constant over the tick without actuator lag, so a replay that \
                 holds it over [t, t + T_c) is exact",
                "",
                "payload",
                "P_s",
            )
        },
        tick.total_body.as_slice(),
    );
    if let Some(team) = &tick.team {
        sink(
            g(
                "team_shortfall",
                One,
                "the team oracle: the least |W* − W(u)| / max(|W*|, 1) over every split u of \
                 the living actuators, W* = Σ_alive G(R d_i) w_i the agents' desired wrenches \
                 moved to P_s (N and N m together); above the saturation report's tolerance the \
                 tick was short by physics, not by the split",
                "1",
                "-",
                "P_s",
            ),
            &[team.shortfall],
        );
        sink(
            g(
                "team_short",
                One,
                "1 if no split of the living actuators could realise the team's total demand \
                 (team_shortfall above the saturation report's tolerance), else 0",
                "1",
                "-",
                "-",
            ),
            &[if team.short { 1.0 } else { 0.0 }],
        );
    }
}

/// The columns of ticks shaped like `tick`, with their descriptions.
pub fn columns(tick: &Tick, command_units: &[Vec<&'static str>]) -> Vec<Column> {
    let mut out = Vec::new();
    visit(tick, command_units, &mut |g, values| {
        let prefix = g.agent.map_or(String::new(), |i| format!("a{i}_"));
        let fill = |s: &str| match g.agent {
            Some(i) => s.replace("{i}", &i.to_string()),
            None => s.to_owned(),
        };
        let stem = if g.stem.is_empty() { "" } else { g.stem };
        for (k, suffix) in g.parts.suffixes(values.len()).iter().enumerate() {
            // A group named by its suffix alone (`a0_m`, `a0_u3`) drops the joining `_`.
            let suffix = if stem.is_empty() {
                suffix.trim_start_matches('_')
            } else {
                suffix
            };
            out.push(Column {
                name: format!("{prefix}{stem}{suffix}"),
                quantity: fill(g.quantity),
                unit: g.units.of(k).to_owned(),
                frame: fill(g.frame),
                point: fill(g.point),
            });
        }
    });
    out
}

/// Appends `tick`'s values in column order to `row` (cleared first).
pub fn row(tick: &Tick, command_units: &[Vec<&'static str>], row: &mut Vec<f64>) {
    row.clear();
    visit(tick, command_units, &mut |_, values| {
        row.extend_from_slice(values)
    });
}

/// A whole trajectory as numbers: one vector per column, in column order.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The columns and their descriptions.
    pub columns: Vec<Column>,
    /// `values[c][k]`: column `c` at tick `k`.
    pub values: Vec<Vec<f64>>,
}

/// The trajectory of `outcome` as a [`Table`]; refuses an outcome without ticks.
pub fn table(outcome: &Outcome) -> Result<Table, SimError> {
    let Some(first) = outcome.ticks.first() else {
        return Err(SimError::invalid("trajectory", "no ticks"));
    };
    let columns = columns(first, &outcome.command_units);
    let mut values = vec![Vec::with_capacity(outcome.ticks.len()); columns.len()];
    let mut r = Vec::with_capacity(columns.len());
    for tick in &outcome.ticks {
        row(tick, &outcome.command_units, &mut r);
        if r.len() != columns.len() {
            return Err(SimError::invalid(
                "trajectory",
                format!(
                    "the tick at t = {} s has {} values for {} columns",
                    tick.t,
                    r.len(),
                    columns.len()
                ),
            ));
        }
        for (c, x) in values.iter_mut().zip(&r) {
            c.push(*x);
        }
    }
    Ok(Table { columns, values })
}

/// The data dictionary as JSON: the conventions, then every column.
pub fn dictionary_json(columns: &[Column]) -> String {
    #[derive(Serialize)]
    struct Dictionary<'a> {
        file: &'static str,
        conventions: &'static str,
        columns: &'a [Column],
    }
    let d = Dictionary {
        file: "trajectory.csv",
        conventions: CONVENTIONS,
        columns,
    };
    serde_json::to_string_pretty(&d).unwrap_or_default() + "\n"
}

/// The data dictionary as a Markdown table (the one in `docs/outputs.md`).
pub fn dictionary_markdown(columns: &[Column]) -> String {
    let mut s =
        String::from("| column | quantity | unit | frame | point |\n|---|---|---|---|---|\n");
    for c in columns {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            c.name,
            c.quantity.replace('|', "\\|"),
            c.unit,
            c.frame,
            c.point
        ));
    }
    s
}

/// What every row shares, stated once in the dictionary.
pub const CONVENTIONS: &str = "One row per control tick k, t = k T_c. The state, reference, \
errors, V, the truth and the estimates are those at t (estimates before the tick's update); \
commands and wrenches are held over [t, t + T_c). P_s is the payload's shared measurement point \
and the origin of the payload frame B; world is the inertial frame, z up, gravity along −z. \
Quaternions are (w, x, y, z), payload to world. A vehicle's centre of mass relative to P_s (the \
truth d_i) is in summary.json, truth.points. Numbers are in shortest round-trip form.";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Mission, Scenario};

    #[test]
    fn names_are_unique_and_every_column_is_described() {
        let mut s = Scenario::builtin("paper-hexarotor").unwrap();
        s.duration = 0.05;
        s.events.clear();
        let out = Mission::new(&s).unwrap().run(&mut |_, _| {}).unwrap();
        let t = table(&out).unwrap();
        let mut names: Vec<&str> = t.columns.iter().map(|c| c.name.as_str()).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "duplicate column names");
        for c in &t.columns {
            assert!(!c.unit.is_empty() && !c.quantity.is_empty(), "{c:?}");
            assert!(
                !c.quantity.contains("{i}") && !c.point.contains("{i}"),
                "{c:?}"
            );
        }
        assert!(t.values.iter().all(|c| c.len() == out.ticks.len()));
        let unit = |name: &str| {
            t.columns
                .iter()
                .find(|c| c.name == name)
                .map(|c| c.unit.clone())
        };
        assert_eq!(unit("a0_u0").as_deref(), Some("rad²/s²"));
        assert_eq!(unit("a3_J_zz").as_deref(), Some("kg m²"));
        assert_eq!(unit("a1_desired_tau_y").as_deref(), Some("N m"));
        assert_eq!(unit("s_w_z").as_deref(), Some("rad/s"));
        assert_eq!(unit("true_h_x").as_deref(), Some("kg m"));
    }
}
