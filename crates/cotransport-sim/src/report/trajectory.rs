//! The trajectory CSV: one row per control tick, the columns of [`super::columns`].

use cotransport_alloc::saturation::AXES;
use nalgebra::UnitQuaternion;

use super::summary::PARAMETERS;
use crate::SimError;
use crate::mission::{Outcome, Tick};

pub(crate) fn csv_error(e: impl std::fmt::Display) -> SimError {
    SimError::Invalid {
        field: "trajectory.csv".into(),
        reason: e.to_string(),
    }
}

/// The trajectory CSV, built row by row (so it can be formatted while the mission runs): one
/// row per control tick; columns in the header; units SI, angles rad, attitude as a unit
/// quaternion `q_w, q_x, q_y, q_z`; agent columns prefixed `a<i>_`; the last twelve columns are
/// the total realised wrench on the body about `P_s` in the world frame, then in the payload
/// frame. Numbers are written in their shortest round-trip form (ryu).
pub struct TrajectoryCsv {
    header: Vec<String>,
    bytes: Vec<u8>,
    row: Vec<f64>,
    buf: ryu::Buffer,
}

impl TrajectoryCsv {
    /// A writer for ticks shaped like `first` (its agents and their actuator counts), room
    /// reserved for `ticks` rows.
    pub fn new(first: &Tick, ticks: usize) -> Result<Self, SimError> {
        let mut header: Vec<String> = Vec::new();
        let xyz = |p: &str, header: &mut Vec<String>| {
            for c in ["x", "y", "z"] {
                header.push(format!("{p}_{c}"));
            }
        };
        header.push("t".into());
        xyz("p", &mut header);
        header.extend(["q_w", "q_x", "q_y", "q_z"].map(String::from));
        xyz("v", &mut header);
        xyz("w", &mut header);
        xyz("ref_p", &mut header);
        header.extend(["ref_q_w", "ref_q_x", "ref_q_y", "ref_q_z"].map(String::from));
        xyz("ref_v", &mut header);
        xyz("ref_w", &mut header);
        xyz("e_p", &mut header);
        xyz("e_r", &mut header);
        header.push("rotation_metric".into());
        for c in ["v_x", "v_y", "v_z", "w_x", "w_y", "w_z"] {
            header.push(format!("s_{c}"));
        }
        header.extend(["V", "V_kinetic", "V_parameters", "V_grasp"].map(String::from));
        for (i, a) in first.agents.iter().enumerate() {
            header.push(format!("a{i}_alive"));
            for p in PARAMETERS {
                header.push(format!("a{i}_{p}"));
            }
            xyz(&format!("a{i}_d"), &mut header);
            for kind in ["desired", "realised"] {
                for axis in AXES {
                    header.push(format!("a{i}_{kind}_{axis}"));
                }
            }
            for j in 0..a.commands.len() {
                header.push(format!("a{i}_u{j}"));
            }
        }
        for frame in ["world", "body"] {
            for axis in AXES {
                header.push(format!("total_{frame}_{axis}"));
            }
        }
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&header).map_err(csv_error)?;
        // The rows hold only finite numbers, which never need quoting: they go straight into
        // the buffer (csv's per-field quoting scan doubled the cost).
        let mut bytes = w.into_inner().map_err(csv_error)?;
        bytes.reserve(ticks * header.len() * 20);
        Ok(Self {
            row: Vec::with_capacity(header.len()),
            header,
            bytes,
            buf: ryu::Buffer::new(),
        })
    }

    /// Appends one tick's row; refuses a non-finite value or a tick of another shape.
    pub fn push(&mut self, tick: &Tick) -> Result<(), SimError> {
        let row = &mut self.row;
        row.clear();
        let quat = |r: &nalgebra::Rotation3<f64>| {
            let q = UnitQuaternion::from_rotation_matrix(r);
            [q.w, q.i, q.j, q.k]
        };
        let s = &tick.state;
        let r = &tick.reference;
        let e = &tick.tracking;
        row.push(tick.t);
        row.extend(s.position.iter());
        row.extend(quat(&s.rotation));
        row.extend(s.twist.iter());
        row.extend(r.position.iter());
        row.extend(quat(&r.rotation));
        row.extend(r.velocity.iter());
        row.extend(r.angular_velocity.iter());
        row.extend(e.position_error.iter());
        row.extend(e.attitude_error.iter());
        row.push(e.rotation_metric);
        row.extend(e.s.iter());
        let v = &tick.lyapunov;
        row.extend([v.value(), v.kinetic, v.parameters, v.grasp]);
        for a in &tick.agents {
            row.push(if a.alive { 1.0 } else { 0.0 });
            row.extend(a.estimates.a.iter());
            row.extend(a.estimates.d.iter());
            row.extend(a.desired.iter());
            row.extend(a.realised.iter());
            row.extend(a.commands.iter());
        }
        row.extend(tick.total_world.iter());
        row.extend(tick.total_body.iter());
        if row.len() != self.header.len() {
            return Err(csv_error(format!(
                "row at t = {} has {} fields for {} columns",
                tick.t,
                row.len(),
                self.header.len()
            )));
        }
        for (j, x) in row.iter().enumerate() {
            if !x.is_finite() {
                return Err(csv_error(format!(
                    "{} is {x} at t = {}",
                    self.header[j], tick.t
                )));
            }
            if j > 0 {
                self.bytes.push(b',');
            }
            self.bytes
                .extend_from_slice(self.buf.format_finite(*x).as_bytes());
        }
        self.bytes.push(b'\n');
        Ok(())
    }

    /// The CSV text.
    pub fn finish(self) -> Vec<u8> {
        self.bytes
    }
}

/// The whole trajectory CSV of `outcome` (see [`TrajectoryCsv`]).
pub fn trajectory_csv(outcome: &Outcome) -> Result<Vec<u8>, SimError> {
    let Some(first) = outcome.ticks.first() else {
        return Err(csv_error("no ticks to write"));
    };
    let mut csv = TrajectoryCsv::new(first, outcome.ticks.len())?;
    for tick in &outcome.ticks {
        csv.push(tick)?;
    }
    Ok(csv.finish())
}
