//! Imports flow one way inside each crate: no module reaches, through `crate::` or `super::`
//! paths, a module that reaches it back, directly or around a longer circle. A reader can then
//! read any module knowing only what is beneath it. Test code (`#[cfg(test)]` onwards) is left
//! out: a module's tests may use anything.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each module of the crate whose sources are under `src`, by path (`scenario::validate`), and
/// its file.
fn modules(src: &Path) -> BTreeMap<String, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(src).unwrap().with_extension("");
                let mut parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if matches!(
                    parts.last().map(String::as_str),
                    Some("mod" | "lib" | "main")
                ) {
                    parts.pop();
                }
                out.insert(parts.join("::"), path);
            }
        }
    }
    out
}

/// Identifiers (`[a-z_][a-z0-9_]*`) at the start of `s`.
fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The modules of `mods` that the source `text` of module `me` names.
fn references(me: &str, text: &str, mods: &BTreeMap<String, PathBuf>) -> BTreeSet<String> {
    let code: String = text
        .split("#[cfg(test)]")
        .next()
        .unwrap_or("")
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let mut refs = BTreeSet::new();
    let mut add = |first: &str, second: &str| {
        // An item of the crate root (`crate::Vehicle`) names no module.
        if first.is_empty() {
            return;
        }
        let nested = format!("{first}::{second}");
        if !second.is_empty() && mods.contains_key(&nested) {
            refs.insert(nested);
        } else if mods.contains_key(first) {
            refs.insert(first.to_owned());
        }
    };
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + 7..];
        if let Some(group) = rest.strip_prefix('{') {
            for item in group.split('}').next().unwrap_or("").split(',') {
                let item = item.trim();
                let first = ident(item);
                let second = item.strip_prefix(first).and_then(|r| r.strip_prefix("::"));
                add(first, second.map_or("", ident));
            }
        } else {
            let first = ident(rest);
            let second = rest[first.len()..].strip_prefix("::").map_or("", ident);
            add(first, second);
        }
    }
    let parent = me.rsplit_once("::").map_or("", |(p, _)| p);
    for (i, _) in code.match_indices("super::") {
        let name = ident(&code[i + 7..]);
        let sibling = if parent.is_empty() {
            name.to_owned()
        } else {
            format!("{parent}::{name}")
        };
        if mods.contains_key(&sibling) {
            refs.insert(sibling);
        } else if mods.contains_key(parent) {
            refs.insert(parent.to_owned());
        }
    }
    // A module's own parents hold it; naming them is not a circle through it.
    refs.retain(|r| r != me && !me.starts_with(&format!("{r}::")));
    refs
}

/// The circles of the import graph `edges`: its strongly connected components of two or more
/// modules (Tarjan).
fn circles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        next: usize,
        found: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a str) {
        s.index.insert(v, s.next);
        s.low.insert(v, s.next);
        s.next += 1;
        s.stack.push(v);
        for w in &s.edges[v] {
            let w = w.as_str();
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                s.low.entry(v).and_modify(|l| *l = (*l).min(lw));
            } else if s.stack.contains(&w) {
                let iw = s.index[w];
                s.low.entry(v).and_modify(|l| *l = (*l).min(iw));
            }
        }
        if s.low[v] == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                component.push(w.to_owned());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort();
                s.found.push(component);
            }
        }
    }
    let mut s = State {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        next: 0,
        found: Vec::new(),
    };
    for v in edges.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.found
}

fn import_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mods = modules(src);
    mods.iter()
        .map(|(m, path)| {
            let text = std::fs::read_to_string(path).unwrap();
            (m.clone(), references(m, &text, &mods))
        })
        .collect()
}

#[test]
fn no_module_imports_a_module_that_imports_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut sources = vec![root.join("src"), root.join("verification/src")];
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let src = entry.unwrap().path().join("src");
        if src.is_dir() {
            sources.push(src);
        }
    }
    assert!(sources.len() >= 10, "{sources:?}");
    let mut found = Vec::new();
    for src in &sources {
        for circle in circles(&import_graph(src)) {
            found.push(format!("{}: {}", src.display(), circle.join(" ↔ ")));
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

/// The check finds a pair that import each other, a circle of three, and a `super::` pair,
/// and passes a chain that flows one way.
#[test]
fn a_circle_of_imports_is_caught() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir(src.join("room")).unwrap();
    for (file, text) in [
        ("lib.rs", "mod a; mod b; mod c; mod d; mod room;"),
        ("a.rs", "use crate::b::Thing;"),
        ("b.rs", "use crate::{a, d::Other};"),
        ("c.rs", "pub fn f() { crate::d::g() }"),
        (
            "d.rs",
            "// crate::a is only mentioned\n#[cfg(test)]\nmod tests { use crate::c; }",
        ),
        ("room/mod.rs", "mod x; mod y;"),
        ("room/x.rs", "use super::y::Y;"),
        ("room/y.rs", "use super::x::X;"),
    ] {
        std::fs::write(src.join(file), text).unwrap();
    }
    let found = circles(&import_graph(src));
    assert_eq!(
        found,
        vec![
            vec!["a".to_owned(), "b".to_owned()],
            vec!["room::x".to_owned(), "room::y".to_owned()],
        ],
        "{found:?}"
    );
    // Add d → c (with c → d) and a circle of three through the room.
    std::fs::write(src.join("d.rs"), "use crate::c;").unwrap();
    std::fs::write(src.join("room/y.rs"), "use crate::a;").unwrap();
    std::fs::write(src.join("b.rs"), "use crate::room::x;").unwrap();
    let found = circles(&import_graph(src));
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(
        found.contains(&vec!["c".to_owned(), "d".to_owned()]),
        "{found:?}"
    );
    assert!(
        found.contains(&vec![
            "a".to_owned(),
            "b".to_owned(),
            "room::x".to_owned(),
            "room::y".to_owned()
        ]),
        "{found:?}"
    );
}
