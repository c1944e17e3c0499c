//! Mutated JSON requests and vehicle files fed to `cotransport allocate`: whatever the
//! bytes, the binary answers with exit 0 (allocated), 1 or 2 (refused, one line), never a panic.

use crate::common;

use std::io::Write;
use std::process::{Command, Stdio};

use cotransport::alloc::presets;
use proptest::prelude::*;

fn request() -> String {
    let vehicle = serde_json::to_value(presets::hexarotor()).unwrap();
    serde_json::json!({ "vehicle": vehicle, "wrench": [0.0, 0.0, 150.0, 1.0, -2.0, 0.5], "solver": "active-set" })
        .to_string()
}

fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("NaN".to_owned()),
        Just("1e999".to_owned()),
        Just("-1e308".to_owned()),
        Just("null".to_owned()),
        Just("\"x\"".to_owned()),
        Just("[]".to_owned()),
        Just("{}".to_owned()),
        Just("0".to_owned()),
        Just("-0.0".to_owned()),
        "[\\[\\]{}\",:a-z0-9.-]{0,6}",
    ]
}

proptest! {
    #![proptest_config(common::cases(200))]

    #[test]
    fn mutated_requests_never_panic(
        edits in proptest::collection::vec((any::<usize>(), 0usize..8, token()), 1..4)
    ) {
        let mut text = request();
        for (at, cut, token) in &edits {
            let mut i = at % (text.len() + 1);
            while !text.is_char_boundary(i) {
                i -= 1;
            }
            let mut j = (i + cut).min(text.len());
            while !text.is_char_boundary(j) {
                j += 1;
            }
            text.replace_range(i..j, token);
        }
        let mut child = Command::new(env!("CARGO_BIN_EXE_cotransport"))
            .args(["allocate", "--stdin", "--json"])
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all(text.as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        prop_assert!(!err.contains("panicked"), "{text}\n{err}");
        prop_assert!(matches!(out.status.code(), Some(0..=2)), "{text}\n{err}");
        if out.status.code() == Some(2) {
            prop_assert_eq!(err.trim_end().lines().count(), 1, "{}", err);
        }
    }
}
