//! Built-in sweeps, loadable by name like the built-in scenarios (`sweeps/*.toml`).

/// The names of the built-in sweeps.
pub const NAMES: [&str; 2] = ["paper-hexarotor-losses", "random-missions"];

const TEXTS: [&str; 2] = [
    include_str!("../sweeps/paper-hexarotor-losses.toml"),
    include_str!("../sweeps/random-missions.toml"),
];

/// The commented TOML of a built-in sweep.
pub fn text(name: &str) -> Option<&'static str> {
    NAMES.iter().position(|n| *n == name).map(|i| TEXTS[i])
}
