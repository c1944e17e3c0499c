//! Scenario files read and written: TOML parsed and validated, the controller keys a file left
//! out derived from its team by the tuning rule ([`crate::tuning`]), and written back with the
//! derived keys marked. The format itself is [`crate::scenario`]; this layer sits above both it
//! and the rule.

use crate::error::SimError;
use crate::scenario::{
    BOUND_KEYS, BUILTIN, DERIVED_KEYS, KEYS_EXAMPLE, Scenario, builtin_text, mark_derived,
};
use crate::tuning;

impl Scenario {
    /// Parses and validates TOML text. Errors name the field by its path in the file
    /// (`agents[2].grasp`, `vehicles.big.actuators[4].k_f`) and its line.
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        let line = |span: Option<std::ops::Range<usize>>| {
            span.map(|s| text[..s.start.min(text.len())].lines().count().max(1))
        };
        let de = toml::Deserializer::parse(text).map_err(|e| {
            let at = line(e.span()).map_or("scenario".to_owned(), |l| format!("line {l}"));
            SimError::invalid(at, e.message())
        })?;
        let scenario: Self = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let e = e.into_inner();
            let path = match path.as_str() {
                "." => path,
                _ => cotransport_alloc::request::with_unknown_key(path, e.message()),
            };
            let at = match (path.as_str(), line(e.span())) {
                (".", Some(l)) => format!("line {l}"),
                (".", None) => "scenario".to_owned(),
                (p, Some(l)) => format!("{p} (line {l})"),
                (p, None) => p.to_owned(),
            };
            SimError::invalid(at, e.message())
        })?;
        scenario.finish()
    }

    /// Validates a scenario just read, derives the controller keys it left out
    /// ([`crate::scenario::ControllerSpec::derived`]) and validates those.
    pub(crate) fn finish(mut self) -> Result<Self, SimError> {
        self.validate()?;
        if !self.controller.derived.is_empty() {
            self.derive_gains()?;
            self.check_controller()?;
        }
        Ok(self)
    }

    /// Puts the rule's numbers ([`tuning::derive`]) in the keys
    /// [`crate::scenario::ControllerSpec::derived`] lists.
    fn derive_gains(&mut self) -> Result<(), SimError> {
        let derived = &self.controller.derived;
        if derived.contains(&"mass_max") {
            self.controller.mass_max = tuning::mass_max(self)?;
        }
        if self.controller.derived.contains(&"grasp_error_max") {
            self.controller.grasp_error_max = tuning::grasp_error_max(self);
        }
        let bounds = BOUND_KEYS;
        if self.controller.derived.iter().all(|k| bounds.contains(k)) {
            return Ok(());
        }
        let d = tuning::derive(self)?;
        let c = &mut self.controller;
        for key in &c.derived {
            match *key {
                "beta" => c.beta = d.beta,
                "k" => c.k = d.k,
                "gamma_a" => c.gamma_a = d.gamma_a,
                "gamma_d" => c.gamma_d = d.gamma_d,
                "initial_a" => c.initial_a = d.initial_a,
                _ => {}
            }
        }
        // A filter the gains were designed with flies at the bandwidth they were designed for.
        if c.derived.contains(&"k")
            && c.estimator_bandwidth.is_none()
            && let Some(f) = d.filter
        {
            c.estimator_bandwidth = Some(f.bandwidth);
            c.derived.push("estimator_bandwidth");
        }
        Ok(())
    }

    /// This scenario with every derived key ([`DERIVED_KEYS`]) derived from its
    /// team, whatever the file gave: what `cotransport tune` prints.
    pub fn with_derived_gains(&self) -> Result<Self, SimError> {
        let mut s = self.clone();
        s.controller.derived = DERIVED_KEYS.to_vec();
        s.controller.estimator_bandwidth = None;
        s.derive_gains()?;
        s.check_controller()?;
        Ok(s)
    }

    /// A built-in scenario by name, or else a TOML file at that path.
    pub fn load(spec: &str) -> Result<Self, SimError> {
        if BUILTIN.iter().any(|(n, _)| *n == spec) {
            return Self::builtin(spec);
        }
        let path = std::path::Path::new(spec);
        if !path.exists() {
            let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
            return Err(SimError::invalid(
                "scenario",
                format!(
                    "{spec:?} is neither a built-in ({}) nor a file",
                    names.join(", ")
                ),
            ));
        }
        Self::from_file(path)
    }

    /// A scenario TOML file; errors read `PATH: <field> (line n): <why>`.
    pub fn from_file(path: &std::path::Path) -> Result<Self, SimError> {
        let spec = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| SimError::invalid(&spec, format!("cannot be read: {e}")))?;
        Self::from_toml(&text).map_err(|e| SimError::invalid(&spec, e.to_string()))
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Result<Self, SimError> {
        let text = builtin_text(name)?;
        Self::from_toml(text)
            .map_err(|e| SimError::invalid(format!("built-in {name}"), e.to_string()))
    }

    /// The scenario as TOML (comments are not kept; the built-ins' commented text is
    /// [`builtin_text`]).
    ///
    /// Derived controller keys are written with their numbers, each marked `# derived`, under a
    /// comment with the figures the rule used.
    pub fn to_toml(&self) -> Result<String, SimError> {
        let text =
            toml::to_string(self).map_err(|e| SimError::invalid("scenario", e.to_string()))?;
        if self.controller.derived.is_empty() {
            return Ok(text);
        }
        let by_rule = self
            .controller
            .derived
            .iter()
            .any(|k| !BOUND_KEYS.contains(k));
        let comment = if by_rule {
            tuning::derive(self)?.comment()
        } else {
            "# The estimates' bounds derived from the team (docs/tuning.md):\n".to_owned()
        };
        Ok(mark_derived(&text, &comment, &self.controller.derived))
    }

    /// Every key of the scenario format with what a file that leaves it out gets: the text of
    /// [`crate::scenario::KEYS_EXAMPLE`] (the keys no file may leave out) read, with every default filled in and
    /// the controller's gains derived, written back with each line marked `required`, `default`
    /// or `derived` (from the team, for this example's) and its unit. What `cotransport scenario
    /// keys` prints; it is itself a scenario file that flies.
    pub fn keys_reference() -> Result<String, SimError> {
        let required: Vec<String> = keyed_lines(KEYS_EXAMPLE)
            .into_iter()
            .map(|(path, _)| path)
            .collect();
        let text = Self::from_toml(KEYS_EXAMPLE)?.to_toml()?;
        let mut out = String::from(
            "# Every key of a scenario file and what a file that leaves it out gets (SI units):\n\
             # `required`: no default; `default`: the value shown; `derived`: derived from the\n\
             # team (docs/tuning.md), here for this example's three hexarotors. Also optional,\n\
             # with no value unless given: controller.noise (the noise the adaptation removes;\n\
             # default what the agents' state carries: the estimator's noise part, or the\n\
             # [noise] section's), controller.payload_mass_bound (kg; default the team's\n\
             # capacity), controller.estimator (\"kalman\" or \"none\"; default \"kalman\" where\n\
             # the sensor is noisy or measures the pose only), controller.estimator_bandwidth\n\
             # (rad/s; derived with the gains where they are, else 2 K_f / m_v), noise.measures (default \"pose-and-twist\", or\n\
             # \"pose\"), noise.rate (Hz; default the control rate), noise.latency (s; default\n\
             # 0), noise.per_agent (default false), events (agent loss, actuator stuck or lost,\n\
             # payload mass).\n",
        );
        for (path, line) in keyed_lines(&text) {
            if path.is_empty() {
                out.push_str(&line);
                out.push('\n');
                continue;
            }
            let (body, derived) = match line.strip_suffix("  # derived") {
                Some(b) => (b.to_owned(), true),
                None => (line.clone(), false),
            };
            let status = if required.contains(&path) {
                "required"
            } else if derived {
                "derived"
            } else {
                "default"
            };
            let unit = crate::scenario::units::field_unit(&path)
                .filter(|u| !u.is_empty())
                .map_or(String::new(), |u| format!(", {u}"));
            out.push_str(&format!("{body}  # {status}{unit}\n"));
        }
        Ok(out)
    }
}

/// Each line of a scenario's TOML with the field path of its key (`controller.k`,
/// `agents.grasp`), or an empty path for section headers, comments and blank lines.
fn keyed_lines(text: &str) -> Vec<(String, String)> {
    let mut section = String::new();
    text.lines()
        .map(|line| {
            let t = line.trim();
            if let Some(name) = t.strip_prefix("[[").and_then(|r| r.strip_suffix("]]")) {
                section = name.to_owned();
                return (String::new(), line.to_owned());
            }
            if let Some(name) = t.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
                section = name.to_owned();
                return (String::new(), line.to_owned());
            }
            if t.is_empty() || t.starts_with('#') || !t.contains('=') {
                return (String::new(), line.to_owned());
            }
            let key = t.split('=').next().unwrap_or("").trim();
            let path = if section.is_empty() {
                key.to_owned()
            } else {
                format!("{section}.{key}")
            };
            (path, line.to_owned())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference is a scenario that flies; every line is marked; and each default it shows
    /// is the one applied: the file with its `default` lines removed reads as the same
    /// scenario.
    #[test]
    fn the_keys_reference_shows_the_defaults_applied() {
        let text = Scenario::keys_reference().unwrap();
        let full = Scenario::from_toml(&text).unwrap();
        for (path, line) in keyed_lines(&text) {
            if !path.is_empty() {
                assert!(
                    ["# required", "# default", "# derived"]
                        .iter()
                        .any(|m| line.contains(m)),
                    "{line}"
                );
            }
        }
        for key in [
            "controller.sharing",
            "controller.feedback",
            "allocation.method",
            "noise.seed",
        ] {
            assert!(
                keyed_lines(&text)
                    .iter()
                    .any(|(p, l)| p == key && l.contains("# default")),
                "{key}"
            );
        }
        assert!(
            text.contains("sharing = \"own-point\"  # default"),
            "{text}"
        );
        assert!(
            text.contains("feedback = \"margin-aware\"  # default"),
            "{text}"
        );
        let without_defaults: String = text
            .lines()
            .filter(|l| !l.contains("# default"))
            .map(|l| format!("{l}\n"))
            .collect();
        let again = Scenario::from_toml(&without_defaults).unwrap();
        let mut full = full;
        // The derived keys are numbers in one, left to the rule in the other.
        full.controller.derived = again.controller.derived.clone();
        assert_eq!(again.to_toml().unwrap(), full.to_toml().unwrap());
    }
}
