//! Evidence: what a check measured over a sample, not a bare pass/fail.

use std::collections::BTreeMap;

use cotransport_model::ParamVector;
use serde::Serialize;

use crate::model_under_test::DynamicsModel;
use crate::motion::Motion;

/// What a check's statistic must satisfy at every sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// The statistic must be at most this (the worst sample is the largest).
    AtMost(f64),
    /// The statistic must be strictly greater than this (the worst sample is the smallest).
    Above(f64),
}

impl Bound {
    /// Whether `value` satisfies the bound (NaN never does).
    pub fn holds(self, value: f64) -> bool {
        match self {
            Self::AtMost(t) => value <= t,
            Self::Above(t) => value > t,
        }
    }

    /// Whether `value` is worse than `than` for this bound (NaN is worse than any number).
    fn worse(self, value: f64, than: f64) -> bool {
        if value.is_nan() {
            return !than.is_nan();
        }
        match self {
            Self::AtMost(_) => value > than,
            Self::Above(_) => value < than,
        }
    }
}

/// How a named figure is reduced over the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduce {
    /// Keep the smallest value.
    Min,
    /// Keep the largest value.
    Max,
    /// Add the values up (for counts).
    Sum,
}

/// A named figure one sample contributes to the evidence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figure {
    /// Its name in the report.
    pub name: &'static str,
    /// Its value at this sample.
    pub value: f64,
    /// How it is reduced over the samples.
    pub reduce: Reduce,
}

/// What a check finds at one sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The check's statistic (see [`Check::statistic`]).
    pub value: f64,
    /// Whether the sample satisfies the property: the bound on `value` and any further condition.
    pub ok: bool,
    /// Further figures for the report.
    pub figures: Vec<Figure>,
}

/// One numerical check of a property the stability proof relies on.
pub trait Check {
    /// A short identifier.
    fn name(&self) -> &'static str;
    /// The property, in words.
    fn property(&self) -> &'static str;
    /// What [`Outcome::value`] measures.
    fn statistic(&self) -> &'static str;
    /// The bound the statistic must satisfy.
    fn bound(&self) -> Bound;
    /// Evaluates the property for `model` at `motion`.
    fn evaluate(&self, model: &dyn DynamicsModel, motion: &Motion) -> Outcome;
}

/// The sample at which a check found its worst value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// The model's name.
    pub model: String,
    /// The body's 10-vector `a`.
    pub parameters: ParamVector,
    /// The motion.
    pub motion: Motion,
}

/// The evidence for one property over a sample of bodies and motions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evidence {
    /// The check's identifier.
    pub check: String,
    /// The property, in words.
    pub property: String,
    /// What `worst` measures.
    pub statistic: String,
    /// The bound it must satisfy.
    pub bound: Bound,
    /// The worst value of the statistic over the sample.
    pub worst: f64,
    /// How many samples were evaluated.
    pub samples: usize,
    /// How many samples violated the property.
    pub violations: usize,
    /// Whether every sample satisfied it (and there was at least one).
    pub passed: bool,
    /// Further figures, reduced over the sample.
    pub figures: BTreeMap<String, f64>,
    /// Where the worst value was found.
    pub worst_case: Option<Case>,
}

/// Runs `check` over every (model, motion) pair and gathers the evidence.
pub fn gather<'a>(
    check: &dyn Check,
    cases: impl IntoIterator<Item = (&'a dyn DynamicsModel, &'a Motion)>,
) -> Evidence {
    let bound = check.bound();
    let mut evidence = Evidence {
        check: check.name().to_owned(),
        property: check.property().to_owned(),
        statistic: check.statistic().to_owned(),
        bound,
        worst: f64::NAN,
        samples: 0,
        violations: 0,
        passed: false,
        figures: BTreeMap::new(),
        worst_case: None,
    };
    let mut reducers: BTreeMap<&'static str, Reduce> = BTreeMap::new();
    for (model, motion) in cases {
        let out = check.evaluate(model, motion);
        if evidence.samples == 0 || bound.worse(out.value, evidence.worst) {
            evidence.worst = out.value;
            evidence.worst_case = Some(Case {
                model: model.name().to_owned(),
                parameters: model.parameters(),
                motion: *motion,
            });
        }
        evidence.samples += 1;
        evidence.violations += usize::from(!out.ok);
        for f in out.figures {
            let reduce = *reducers.entry(f.name).or_insert(f.reduce);
            evidence
                .figures
                .entry(f.name.to_owned())
                .and_modify(|acc| {
                    *acc = match reduce {
                        Reduce::Min => nan_min(*acc, f.value),
                        Reduce::Max => nan_max(*acc, f.value),
                        Reduce::Sum => *acc + f.value,
                    }
                })
                .or_insert(f.value);
        }
    }
    evidence.passed = evidence.samples > 0 && evidence.violations == 0;
    evidence
}

/// The minimum, with NaN winning (so a NaN is never hidden).
fn nan_min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

/// The maximum, with NaN winning.
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::sample_motions;
    use cotransport_model::{Gravity, RigidBody, paper};

    /// A check whose statistic is read from the motion's first twist entry, to test the
    /// reduction itself.
    struct FirstTwist(Bound);

    impl Check for FirstTwist {
        fn name(&self) -> &'static str {
            "first_twist"
        }
        fn property(&self) -> &'static str {
            "test"
        }
        fn statistic(&self) -> &'static str {
            "ξ[0]"
        }
        fn bound(&self) -> Bound {
            self.0
        }
        fn evaluate(&self, _: &dyn DynamicsModel, m: &Motion) -> Outcome {
            Outcome {
                value: m.twist[0],
                ok: self.0.holds(m.twist[0]),
                figures: vec![Figure {
                    name: "count",
                    value: 1.0,
                    reduce: Reduce::Sum,
                }],
            }
        }
    }

    fn body() -> RigidBody {
        RigidBody::new(&paper::payload().unwrap(), Gravity::EARTH)
    }

    #[test]
    fn worst_case_and_violations_follow_the_bound() {
        let mut motions = sample_motions(10, 1).unwrap();
        for (i, m) in motions.iter_mut().enumerate() {
            m.twist[0] = i as f64;
        }
        let b = body();
        let cases = || motions.iter().map(|m| (&b as &dyn DynamicsModel, m));
        let e = gather(&FirstTwist(Bound::AtMost(6.5)), cases());
        assert_eq!((e.worst, e.violations, e.passed), (9.0, 3, false));
        assert_eq!(e.figures["count"], 10.0);
        assert_eq!(e.worst_case.unwrap().motion.twist[0], 9.0);
        let e = gather(&FirstTwist(Bound::Above(-1.0)), cases());
        assert_eq!((e.worst, e.violations, e.passed), (0.0, 0, true));
    }

    #[test]
    fn a_nan_is_the_worst_value_and_a_violation() {
        let mut motions = sample_motions(5, 2).unwrap();
        for m in &mut motions {
            m.twist[0] = 0.0;
        }
        motions[2].twist[0] = f64::NAN;
        let b = body();
        let e = gather(
            &FirstTwist(Bound::AtMost(1.0)),
            motions.iter().map(|m| (&b as &dyn DynamicsModel, m)),
        );
        assert!(e.worst.is_nan());
        assert_eq!(e.violations, 1);
        assert!(!e.passed);
    }

    #[test]
    fn no_samples_is_not_a_pass() {
        let e = gather(&FirstTwist(Bound::AtMost(1.0)), std::iter::empty());
        assert!(!e.passed);
        assert_eq!(e.samples, 0);
    }
}
