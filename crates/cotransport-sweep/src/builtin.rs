//! Built-in sweeps, loadable by name like the built-in scenarios (`sweeps/*.toml`).

/// The names of the built-in sweeps.
pub const NAMES: [&str; 1] = ["paper-hexarotor-losses"];

const TEXTS: [&str; 1] = [include_str!("../sweeps/paper-hexarotor-losses.toml")];

/// The commented TOML of a built-in sweep.
pub fn text(name: &str) -> Option<&'static str> {
    NAMES.iter().position(|n| *n == name).map(|i| TEXTS[i])
}
