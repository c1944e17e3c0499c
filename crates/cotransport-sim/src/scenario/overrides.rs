//! Changing a scenario field by field, by the field's path in the scenario file:
//! `duration`, `events[0].agent`, `controller.k[3]`, `vehicles.big.actuators[4].k_f`.
//!
//! The scenario is written out as a TOML tree, each path's value is put in place, and the tree
//! is read back through the same deserializer and [`Scenario::validate`] a file goes through, so
//! an override is refused exactly as the same edit to the file would be, with the same one-line
//! message naming the field. A path must lead to a place the scenario has: every step but the
//! last must exist (an index within its list), and a last step that does not exist yet is added
//! only to a table, where the deserializer then refuses a name the scenario does not know.

use crate::error::SimError;
use crate::scenario::Scenario;

/// One step of a field path: a table key or a list index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// `name` or `.name`.
    Key(String),
    /// `[n]`.
    Index(usize),
}

/// Splits a field path (`events[0].agent`) into its steps; refuses an empty path, an empty key,
/// an unclosed bracket or an index that is not a whole number. Keys may hold letters, digits,
/// `_` and `-` (the names of `[vehicles]` entries).
pub fn parse_path(path: &str) -> Result<Vec<Step>, SimError> {
    let bad = |why: &str| SimError::invalid(display(path), format!("not a field path: {why}"));
    let mut steps = Vec::new();
    let mut rest = path;
    let mut first = true;
    while !rest.is_empty() {
        if let Some(tail) = rest.strip_prefix('[') {
            let Some(end) = tail.find(']') else {
                return Err(bad("a `[` is not closed"));
            };
            let index = tail[..end]
                .parse::<usize>()
                .map_err(|_| bad(&format!("`[{}]` is not an index", &tail[..end])))?;
            steps.push(Step::Index(index));
            rest = &tail[end + 1..];
        } else {
            let tail = if first {
                rest
            } else {
                rest.strip_prefix('.')
                    .ok_or_else(|| bad("steps are joined by `.` or `[n]`"))?
            };
            let end = tail.find(['.', '[']).unwrap_or(tail.len());
            let key = &tail[..end];
            if key.is_empty() {
                return Err(bad("an empty name"));
            }
            if let Some(c) = key
                .chars()
                .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
            {
                return Err(bad(&format!("{c:?} in a name")));
            }
            steps.push(Step::Key(key.to_owned()));
            rest = &tail[end..];
        }
        first = false;
    }
    if steps.is_empty() {
        return Err(bad("it is empty"));
    }
    Ok(steps)
}

/// A path for messages: the empty path reads `(empty path)`.
fn display(path: &str) -> String {
    if path.is_empty() {
        "(empty path)".to_owned()
    } else {
        path.to_owned()
    }
}

/// The path of the first `n` steps, for messages.
fn prefix(steps: &[Step]) -> String {
    let mut s = String::new();
    for step in steps {
        match step {
            Step::Key(k) if s.is_empty() => s.push_str(k),
            Step::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// "a float", "an array", for messages.
fn kind(value: &toml::Value) -> String {
    let name = value.type_str();
    let article = if name.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {name}")
}

/// Puts `value` at `steps` in `tree`.
fn set(tree: &mut toml::Value, steps: &[Step], value: toml::Value) -> Result<(), SimError> {
    let mut here = tree;
    for (n, step) in steps.iter().enumerate() {
        let last = n + 1 == steps.len();
        let at = || prefix(&steps[..n]);
        here = match (step, here) {
            (Step::Key(k), toml::Value::Table(t)) => {
                if last {
                    t.insert(k.clone(), value);
                    return Ok(());
                }
                t.get_mut(k).ok_or_else(|| {
                    SimError::invalid(
                        prefix(&steps[..=n]),
                        if n == 0 {
                            "the scenario has no such field".to_owned()
                        } else {
                            format!("{} has no field {k:?}", at())
                        },
                    )
                })?
            }
            (Step::Index(i), toml::Value::Array(a)) => {
                let len = a.len();
                let slot = a.get_mut(*i).ok_or_else(|| {
                    SimError::invalid(
                        prefix(&steps[..=n]),
                        format!(
                            "{} has {len} {}, no [{i}]",
                            at(),
                            if len == 1 { "entry" } else { "entries" }
                        ),
                    )
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            (Step::Key(k), other) => {
                return Err(SimError::invalid(
                    prefix(&steps[..=n]),
                    format!("{} is {}, not a table with {k:?}", at(), kind(other)),
                ));
            }
            (Step::Index(i), other) => {
                return Err(SimError::invalid(
                    prefix(&steps[..=n]),
                    format!("{} is {}, not a list with [{i}]", at(), kind(other)),
                ));
            }
        };
    }
    Ok(())
}

impl Scenario {
    /// This scenario with each `(path, value)` put in place, in order, then read back and
    /// validated as a file would be. Errors name the field by its path:
    /// `events[0].agent: no agent 7 (the team has 4)`.
    pub fn with_overrides<'a>(
        &self,
        overrides: impl IntoIterator<Item = (&'a str, toml::Value)>,
    ) -> Result<Self, SimError> {
        let mut tree = toml::Value::try_from(self)
            .map_err(|e| SimError::invalid("scenario", e.to_string()))?;
        // The keys the file left out stay out, so they are derived again for the changed team
        // unless an override sets them.
        if let Some(controller) = tree.get_mut("controller").and_then(|c| c.as_table_mut()) {
            for key in &self.controller.derived {
                controller.remove(*key);
            }
        }
        for (path, value) in overrides {
            set(&mut tree, &parse_path(path)?, value)?;
        }
        let scenario: Self = serde_path_to_error::deserialize(tree).map_err(|e| {
            let path = e.path().to_string();
            let field = if path == "." { "scenario".into() } else { path };
            SimError::invalid(field, e.into_inner().to_string())
        })?;
        scenario.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{DEFAULT, EventKind};

    fn base() -> Scenario {
        Scenario::builtin(DEFAULT).unwrap()
    }

    fn refusal(path: &str, value: toml::Value) -> String {
        base()
            .with_overrides([(path, value)])
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn paths_split_into_keys_and_indices() {
        assert_eq!(
            parse_path("vehicles.big-1.actuators[4].k_f").unwrap(),
            vec![
                Step::Key("vehicles".into()),
                Step::Key("big-1".into()),
                Step::Key("actuators".into()),
                Step::Index(4),
                Step::Key("k_f".into()),
            ]
        );
        assert_eq!(
            parse_path("controller.k[3]").unwrap(),
            vec![
                Step::Key("controller".into()),
                Step::Key("k".into()),
                Step::Index(3)
            ]
        );
        for bad in [
            "", "a..b", "a[", "a[x]", "a[-1]", ".a", "a b", "a]b", "a[0]b",
        ] {
            assert!(parse_path(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn an_override_changes_exactly_its_field() {
        let s = base();
        let changed = s
            .with_overrides([
                ("events[0].agent", toml::Value::Integer(2)),
                ("duration", toml::Value::Integer(12)),
                ("controller.k[3]", toml::Value::Float(99.0)),
            ])
            .unwrap();
        let mut expected = s.clone();
        expected.duration = 12.0;
        expected.controller.k[3] = 99.0;
        expected.events[0].kind = EventKind::AgentLoss { agent: 2 };
        assert_eq!(changed, expected);
        // No overrides: the same scenario.
        assert_eq!(s.with_overrides([]).unwrap(), s);
    }

    #[test]
    fn refusals_name_the_field() {
        let e = refusal("events[0].agent", toml::Value::Integer(7));
        assert!(e.starts_with("events[0].agent: no agent 7"), "{e}");
        let e = refusal("events[5].agent", toml::Value::Integer(1));
        assert!(
            e.starts_with("events[5]: events has 1 entry, no [5]"),
            "{e}"
        );
        let e = refusal("durration", toml::Value::Float(1.0));
        assert!(e.contains("durration"), "{e}");
        let e = refusal("controller.kk", toml::Value::Float(1.0));
        assert!(e.contains("kk"), "{e}");
        let e = refusal("duration", toml::Value::String("long".into()));
        assert!(e.starts_with("duration:"), "{e}");
        let e = refusal("duration", toml::Value::Float(-1.0));
        assert!(e.starts_with("duration:"), "{e}");
        let e = refusal("duration.x", toml::Value::Float(1.0));
        assert!(e.starts_with("duration.x: duration is a float"), "{e}");
        let e = refusal("agents.x", toml::Value::Float(1.0));
        assert!(e.starts_with("agents.x: agents is an array"), "{e}");
        let e = refusal("nope.x", toml::Value::Float(1.0));
        assert!(e.starts_with("nope: the scenario has no such field"), "{e}");
        let e = refusal("controller.k[1]", toml::Value::Float(f64::NAN));
        assert!(e.starts_with("controller.k[1]:"), "{e}");
    }
}
