//! ARCHITECTURE.md stays true: every crate under `crates/` is in its code map, and the code map
//! names no crate that does not exist.

use std::path::Path;

#[test]
fn every_crate_is_in_the_code_map() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let doc =
        std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md at the root");
    let mut crates = Vec::new();
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let entry = entry.unwrap();
        if entry.path().join("Cargo.toml").exists() {
            crates.push(entry.file_name().to_string_lossy().into_owned());
        }
    }
    assert!(crates.len() >= 5);
    for c in &crates {
        assert!(
            doc.contains(&format!("`crates/{c}`")),
            "ARCHITECTURE.md does not describe crates/{c}"
        );
    }
    // And nothing stale: every `crates/x` it names exists.
    for (i, _) in doc.match_indices("`crates/") {
        let rest = &doc[i + 8..];
        let name: String = rest
            .chars()
            .take_while(|c| *c != '`' && *c != '/')
            .collect();
        if name.is_empty() {
            continue; // `crates/` itself
        }
        assert!(
            crates.contains(&name),
            "ARCHITECTURE.md names crates/{name}, which does not exist"
        );
    }
}

/// The `piezogrip-*` crates in the `[dependencies]` table of a Cargo.toml (not dev- or
/// build-dependencies), by folder name (`piezogrip-lti` → `lti`; the binary `piezogrip` → `cli`).
fn normal_deps(manifest: &str) -> Vec<String> {
    let mut deps = Vec::new();
    let mut inside = false;
    for line in manifest.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            inside = l == "[dependencies]";
            continue;
        }
        if inside && let Some(rest) = l.strip_prefix("piezogrip-") {
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '_')
                .collect();
            deps.push(name);
        }
    }
    deps.sort();
    deps
}

#[test]
fn the_dependency_edges_in_the_map_are_the_real_ones() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let doc = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let start = doc
        .find("<!-- dependency-edges -->")
        .expect("ARCHITECTURE.md has a <!-- dependency-edges --> block");
    let block = &doc[start..];
    let open = block.find("```").unwrap();
    let body = &block[open + 3..];
    let body = &body[body.find('\n').unwrap() + 1..];
    let body = &body[..body.find("```").unwrap()];
    let mut documented = std::collections::BTreeMap::new();
    for line in body.lines().filter(|l| !l.trim().is_empty()) {
        let (from, to) = line
            .split_once('→')
            .unwrap_or_else(|| panic!("edge line without →: {line}"));
        let mut to: Vec<String> = to.split_whitespace().map(str::to_string).collect();
        to.sort();
        documented.insert(from.trim().to_string(), to);
    }
    let mut real = std::collections::BTreeMap::new();
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let path = entry.unwrap().path();
        let Ok(manifest) = std::fs::read_to_string(path.join("Cargo.toml")) else {
            continue;
        };
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        real.insert(name, normal_deps(&manifest));
    }
    assert_eq!(
        documented, real,
        "ARCHITECTURE.md's dependency edges differ from the Cargo.toml files"
    );
}
