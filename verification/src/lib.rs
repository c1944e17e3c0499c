//! Numerical checks of the properties the stability proof relies on (docs/model.md §2).
//!
//! | check | property | file |
//! |---|---|---|
//! | [`MassMatrixPositiveDefinite`] | `M(R)` symmetric positive definite (faer eigenvalues, Cholesky) | `mass_matrix.rs` |
//! | [`SkewSymmetry`] | `Ṁ − 2C` skew, with `Ṁ` from linearizing `M` along the motion | `skew.rs` |
//! | [`RegressorConsistency`] | `Y a = M ξ̇_r + C ξ_r + g` | `consistency.rs` |
//! | [`NewtonEulerConsistency`] | `M ξ̇ + C ξ + g` equals Newton–Euler about `P_s` | `consistency.rs` |
//!
//! Each check evaluates one sample ([`Check::evaluate`]) and [`gather`] reduces a sample into
//! serializable [`Evidence`]: the worst value and where it was found, the tolerance, further
//! figures. [`verify`] runs them all and [`Report::table`] prints the result. Property tests call
//! the per-sample functions with proptest inputs; the CLI draws samples with [`sample_motions`].
//! The checks examine any [`DynamicsModel`], so they can be shown to fail on the paper's printed
//! matrices ([`PaperPrinted`]). [`suite::run`] is everything `cotransport verify` runs, as one
//! serializable [`suite::Suite`].

pub mod closed_loop;
pub mod consistency;
pub mod evidence;
pub mod mass_matrix;
pub mod model_under_test;
pub mod motion;
pub mod skew;
pub mod suite;

use serde::Serialize;

pub use closed_loop::{ClosedLoop, LinearizationEvidence};
pub use consistency::{NewtonEulerConsistency, RegressorConsistency};
pub use evidence::{Bound, Case, Check, Evidence, gather};
pub use mass_matrix::MassMatrixPositiveDefinite;
pub use model_under_test::{DynamicsModel, PaperPrinted};
pub use motion::{DrawError, Motion, sample_bodies, sample_motions};
pub use skew::SkewSymmetry;

/// Every check, in report order.
pub fn all_checks() -> [&'static dyn Check; 4] {
    [
        &MassMatrixPositiveDefinite,
        &SkewSymmetry,
        &RegressorConsistency,
        &NewtonEulerConsistency,
    ]
}

/// The evidence of every check over one set of samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// What was checked ("paper payload, Earth gravity", …).
    pub title: String,
    /// One entry per check.
    pub evidence: Vec<Evidence>,
}

impl Report {
    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        self.evidence.iter().all(|e| e.passed)
    }

    /// The report as a text table, one row per check.
    pub fn table(&self) -> String {
        let mut t = comfy_table::Table::new();
        t.load_style(comfy_table::presets::UTF8_FULL_CONDENSED);
        t.set_header([
            "property",
            "statistic",
            "worst",
            "bound",
            "samples",
            "violations",
            "result",
            "other figures",
        ]);
        for e in &self.evidence {
            let bound = match e.bound {
                Bound::AtMost(x) => format!("≤ {x:.1e}"),
                Bound::Above(x) => format!("> {x}"),
            };
            let figures: Vec<String> = e
                .figures
                .iter()
                .map(|(k, v)| format!("{k}: {}", number(*v)))
                .collect();
            t.add_row([
                e.property.clone(),
                e.statistic.clone(),
                format!("{:.3e}", e.worst),
                bound,
                e.samples.to_string(),
                e.violations.to_string(),
                if e.passed { "pass" } else { "FAIL" }.to_owned(),
                figures.join("\n"),
            ]);
        }
        format!("{}\n{t}", self.title)
    }
}

/// A figure for the table: whole numbers (counts) as integers, others in scientific notation.
fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        format!("{v:.3e}")
    }
}

/// Runs every check over the cases (each a model and a motion).
pub fn verify<'a>(title: &str, cases: &[(&'a dyn DynamicsModel, &'a Motion)]) -> Report {
    Report {
        title: title.to_owned(),
        evidence: all_checks()
            .iter()
            .map(|c| gather(*c, cases.iter().copied()))
            .collect(),
    }
}

/// Runs every check for one model at every motion.
pub fn verify_model(title: &str, model: &dyn DynamicsModel, motions: &[Motion]) -> Report {
    let cases: Vec<(&dyn DynamicsModel, &Motion)> = motions.iter().map(|m| (model, m)).collect();
    verify(title, &cases)
}
