//! The user docs stand alone: the README, the guides in `docs/` and the crates' READMEs cite
//! nothing a clone does not contain. No reference to a design file outside the repository, and
//! every relative link resolves to a file of the repository.

use std::path::{Path, PathBuf};

/// The user docs: the README, `docs/*.md`, and each crate's README.
fn user_docs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut docs = vec![root.join("README.md"), root.join("verification/README.md")];
    for dir in ["docs", "crates"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "md") {
                docs.push(path);
            } else if path.join("README.md").is_file() {
                docs.push(path.join("README.md"));
            }
        }
    }
    docs.sort();
    docs
}

/// What in `text` points outside the repository: the team's design files, or a relative link
/// (from `dir`) whose file does not exist. One line per finding.
fn outside(text: &str, dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for (n, line) in text.lines().enumerate() {
        for needle in ["MODEL.md", "../shared", "shared/design"] {
            if line.contains(needle) {
                found.push(format!("line {}: names {needle}", n + 1));
            }
        }
        let mut rest = line;
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let Some(end) = rest.find(')') else { break };
            let target = &rest[..end];
            let file = target.split('#').next().unwrap_or("");
            let external = target.contains("://") || target.starts_with("mailto:");
            if !external && !file.is_empty() && !dir.join(file).exists() {
                found.push(format!("line {}: link {target} resolves to no file", n + 1));
            }
        }
    }
    found
}

#[test]
fn the_user_docs_cite_nothing_outside_the_repository() {
    let docs = user_docs();
    assert!(docs.len() > 10, "{docs:?}");
    let mut findings = Vec::new();
    for path in &docs {
        let text = std::fs::read_to_string(path).unwrap();
        for f in outside(&text, path.parent().unwrap()) {
            findings.push(format!("{}: {f}", path.display()));
        }
    }
    assert!(findings.is_empty(), "{}", findings.join("\n"));
}

/// The check finds a design file named, a link to a missing guide and a path out of the
/// repository; a link to an existing guide and an external address pass.
#[test]
fn a_reference_outside_the_repository_is_caught() {
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    let bad = "See the team's MODEL.md.\nThe [guide](nowhere.md#x).\nIn ../shared/design.";
    assert_eq!(outside(bad, &docs).len(), 4, "{:?}", outside(bad, &docs));
    let good = "The [model](model.md#errata), [Keep a Changelog](https://keepachangelog.com/).";
    assert!(outside(good, &docs).is_empty());
}
