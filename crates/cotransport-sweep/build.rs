//! Sets `COTRANSPORT_CODE_VERSION`: the package version and, in a git checkout, the commit and a
//! digest of the uncommitted changes to the workspace's sources, so a sweep's hash names the
//! code its runs were made with (`spec::CODE_VERSION`).

use std::path::Path;
use std::process::Command;

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// FNV-1a, 64 bits: enough to tell two sets of local changes apart.
fn digest(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn main() {
    let version = std::env::var("CARGO_PKG_VERSION").unwrap_or_default();
    let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    // The workspace root, two levels up, when this is the workspace's copy of the crate.
    let root = Path::new(&manifest).join("../..");
    let mut code = format!("cotransport {version}");
    if root.join(".git").exists() {
        for watched in [
            "crates",
            "src",
            "Cargo.toml",
            "Cargo.lock",
            ".git/HEAD",
            ".git/index",
        ] {
            let path = root.join(watched);
            if path.exists() {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
        if let Some(commit) = git(&root, &["rev-parse", "--short=12", "HEAD"]) {
            code.push_str(&format!(" commit {}", commit.trim()));
            let changes = git(
                &root,
                &[
                    "diff",
                    "HEAD",
                    "--",
                    "crates",
                    "src",
                    "Cargo.toml",
                    "Cargo.lock",
                ],
            )
            .unwrap_or_default();
            if !changes.is_empty() {
                code.push_str(&format!(" with changes {:016x}", digest(&changes)));
            }
        }
    } else {
        println!("cargo:rerun-if-changed=build.rs");
    }
    println!("cargo:rustc-env=COTRANSPORT_CODE_VERSION={code}");
}
