//! The check that the web bundles share one build of their common dependencies.
//!
//! Each bundle is the `web` crate built with its own features, one after the other, and cargo
//! builds a dependency again, with everything above it, whenever a bundle asks for it with other
//! features than the last. `web/Cargo.toml` asks every bundle for the union of those features; a
//! dependency update or a new dependency can break that silently (the builds only get slower),
//! so `cargo xtask test` compares the feature set of every crate the bundles share, as `cargo
//! tree` resolves it for the wasm target.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context as _, bail};

use crate::web::BUNDLES;

/// A crate (`name vX.Y.Z`, with `(proc-macro)` for the host's) and the features it is built with.
type Resolved = BTreeMap<String, String>;

/// What `cargo tree` resolves for the `web` crate with `features`.
fn resolve(root: &Path, features: &str) -> anyhow::Result<Resolved> {
    let output = crate::cargo_command()
        .current_dir(root)
        .args([
            "tree",
            "--target",
            "wasm32-unknown-unknown",
            "--package",
            "web",
            "--features",
            features,
            "--edges",
            "features,normal,build",
            "--format",
            "{p}|{f}",
            "--prefix",
            "none",
        ])
        .output()
        .context("could not start cargo tree")?;
    if !output.status.success() {
        bail!(
            "cargo tree --features {features} failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    Ok(parse(&String::from_utf8_lossy(&output.stdout)))
}

/// `cargo tree`'s lines (`name vX.Y.Z|feature,feature`) as crates and their features; the
/// lines that name a feature edge (no `|`) and the `web` crate itself are left out.
fn parse(tree: &str) -> Resolved {
    tree.lines()
        // `(*)`: a crate printed before; its features are the same.
        .filter_map(|line| line.trim_end().trim_end_matches(" (*)").split_once('|'))
        .map(|(package, features)| (package.trim().to_owned(), features.trim().to_owned()))
        .filter(|(package, _)| !package.starts_with("web v"))
        .collect()
}

/// The crates that bundles share but would build with different features: each with the
/// features each bundle asks for.
fn disagreements(bundles: &[(&str, Resolved)]) -> Vec<String> {
    let mut found = Vec::new();
    let Some((_, first)) = bundles.first() else {
        return found;
    };
    for package in first.keys() {
        let asked: Vec<(&str, &String)> = bundles
            .iter()
            .filter_map(|(name, resolved)| resolved.get(package).map(|f| (*name, f)))
            .collect();
        if asked.len() > 1 && asked.iter().any(|(_, f)| *f != asked[0].1) {
            let each: Vec<String> = asked
                .iter()
                .map(|(name, features)| format!("{name}: [{features}]"))
                .collect();
            found.push(format!("{package}: {}", each.join("; ")));
        }
    }
    found
}

/// Fails, naming each crate and the features each bundle asks for, where bundles built with the
/// same target features (with SIMD, or without) would build a shared dependency twice.
pub fn check(root: &Path) -> anyhow::Result<()> {
    for simd in [true, false] {
        let mut resolved = Vec::new();
        for bundle in BUNDLES.iter().filter(|b| b.simd == simd) {
            resolved.push((bundle.name, resolve(root, bundle.features)?));
        }
        let found = disagreements(&resolved);
        if !found.is_empty() {
            bail!(
                "the web bundles{} would build these shared dependencies once each: ask for the \
                 union of their features in web/Cargo.toml:\n  {}",
                if simd { "" } else { " without SIMD" },
                found.join("\n  ")
            );
        }
        let shared = resolved.first().map_or(0, |(_, first)| {
            first
                .keys()
                .filter(|p| resolved[1..].iter().all(|(_, r)| r.contains_key(*p)))
                .count()
        });
        eprintln!(
            "xtask: the {} bundles{} share one build of {shared} crates",
            resolved.len(),
            if simd { "" } else { " without SIMD" }
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_crate_asked_for_with_other_features_is_named_with_each_bundles_features() {
        let stage = parse(
            "syn v2.0.1 (proc-macro)|derive,full\nsyn feature \"full\"\nglam v0.30.0|std\n\
             web v0.1.0 (/w/web)|stage-webgl\nwgpu v30.0.0|webgl\n",
        );
        let operator = parse(
            "syn v2.0.1 (proc-macro)|derive\nglam v0.30.0|std (*)\nweb v0.1.0 (/w/web)|operator\n",
        );
        let found = disagreements(&[("stage", stage.clone()), ("operator", operator)]);
        assert_eq!(
            found,
            ["syn v2.0.1 (proc-macro): stage: [derive,full]; operator: [derive]"]
        );
        // The same features everywhere, and crates only one bundle has: nothing to say.
        assert!(disagreements(&[("stage", stage.clone()), ("again", stage)]).is_empty());
    }
}
