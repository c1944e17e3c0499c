//! Random and mutated scenario text fed to the parser, the validator and, when accepted, a short
//! run with every output written: nothing may panic, every refusal is one line naming
//! a field. Mutations of the built-ins: lines deleted, duplicated or swapped, numbers replaced by
//! extreme values (NaN, ±inf, ±1e308, 1e-308, 0, −0, huge integers), garbage inserted, text
//! truncated. `PROPTEST_CASES` raises the case count (docs/verification.md gives a long run).

use crate::common;

use cotransport::sim::Scenario;
use cotransport::sim::scenario::BUILTIN;
use proptest::prelude::*;

#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    ReplaceNumber(usize, String),
    Insert(usize, String),
    Truncate(usize),
}

fn extreme() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just("-inf".to_owned()),
        Just("1e308".to_owned()),
        Just("-1e308".to_owned()),
        Just("1e-308".to_owned()),
        Just("0.0".to_owned()),
        Just("-0.0".to_owned()),
        Just("0".to_owned()),
        Just("9223372036854775807".to_owned()),
        Just("-1".to_owned()),
        Just("\"text\"".to_owned()),
        Just("[]".to_owned()),
        (-1e6..1e6f64).prop_map(|v| format!("{v:?}")),
        (0u64..1000).prop_map(|v| v.to_string()),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        4 => (any::<usize>(), extreme()).prop_map(|(i, v)| Mutation::ReplaceNumber(i, v)),
        1 => (any::<usize>(), "[\\[\\]={}\",.a-z0-9 \n-]{0,12}").prop_map(|(i, s)| Mutation::Insert(i, s)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
}

/// Byte spans of the numbers in `text` (a digit, or a sign or point before one, then number
/// characters).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || ((b[i] == b'-' || b[i] == b'.') && b.get(i + 1).is_some_and(|c| c.is_ascii_digit()));
        if starts && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || b"eE.+-_".contains(&b[j])) {
                j += 1;
            }
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    if lines.is_empty() {
        lines.push("");
    }
    let n = lines.len();
    match m {
        Mutation::DeleteLine(i) => {
            lines.remove(i % n);
            lines.join("\n")
        }
        Mutation::DuplicateLine(i) => {
            let l = lines[i % n];
            lines.insert(i % n, l);
            lines.join("\n")
        }
        Mutation::SwapLines(a, b) => {
            lines.swap(a % n, b % n);
            lines.join("\n")
        }
        Mutation::ReplaceNumber(i, v) => {
            let spans = numbers(text);
            if spans.is_empty() {
                return text.to_owned();
            }
            let (s, e) = spans[i % spans.len()];
            format!("{}{v}{}", &text[..s], &text[e..])
        }
        Mutation::Insert(i, s) => {
            let at = floor_char(text, i % (text.len() + 1));
            format!("{}{s}{}", &text[..at], &text[at..])
        }
        Mutation::Truncate(i) => text[..floor_char(text, i % (text.len() + 1))].to_owned(),
    }
}

fn floor_char(text: &str, mut i: usize) -> usize {
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

proptest! {
    #![proptest_config(common::cases(300))]

    #[test]
    fn mutated_scenarios_never_panic(
        base in 0..BUILTIN.len(),
        mutations in proptest::collection::vec(mutation(), 1..4),
    ) {
        let mut text = BUILTIN[base].1.to_owned();
        for m in &mutations {
            text = apply(&text, m);
        }
        match Scenario::from_toml(&text) {
            Err(e) => {
                let line = e.to_string();
                prop_assert!(!line.contains('\n') && !line.is_empty(), "{line:?}");
            }
            Ok(mut s) => {
                // Short runs keep the search broad; the folder gets every output.
                s.duration = s.duration.min(0.2).max(s.control_period);
                s.events.retain(|e| e.at <= s.duration);
                if s.validate().is_ok() {
                    let dir = tempfile::tempdir().unwrap();
                    if let Err(e) = cotransport::sim::run(&s, Some(dir.path()), &mut |_, _| {}) {
                        prop_assert!(!e.to_string().contains('\n'));
                    }
                }
            }
        }
    }
}

#[test]
fn the_number_finder_finds_numbers() {
    let spans = numbers("a = 1.5\nb = [-2e-3, 7]\nname_2 = 3\nx = .5");
    let found: Vec<&str> = spans
        .iter()
        .map(|&(s, e)| &"a = 1.5\nb = [-2e-3, 7]\nname_2 = 3\nx = .5"[s..e])
        .collect();
    assert_eq!(found, ["1.5", "-2e-3", "7", "3", ".5"]);
}
