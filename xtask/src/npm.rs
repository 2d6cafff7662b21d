//! npm packages, each folder's pinned by its `package-lock.json` and installed into its
//! `node_modules` from the npm registry by `npm ci`, again only when the lock file changed:
//! what the pages serve (`www`: BlazePose) and the build's tools (`xtask/tools`: Binaryen's
//! wasm-opt). Nothing is fetched at run time.

use std::path::Path;
use std::process::Command;

use crate::{run_command, system};

/// Installs the packages of `dir` (a folder with a `package.json` and its lock file) if they
/// are missing or older than the lock file.
pub fn ensure_packages(dir: &Path) -> anyhow::Result<()> {
    let lock = dir.join("package-lock.json");
    let installed = dir.join("node_modules").join(".package-lock.json");
    let modified = |path: &Path| std::fs::metadata(path).and_then(|m| m.modified()).ok();
    let current = match (modified(&lock), modified(&installed)) {
        (Some(lock), Some(installed)) => installed >= lock,
        _ => false,
    };
    if current {
        return Ok(());
    }
    // Debian's npm, unless a Node.js with its own npm is installed already.
    let has_npm = Command::new("npm")
        .arg("--version")
        .output()
        .is_ok_and(|out| out.status.success());
    if !has_npm {
        system::apt_install(&["nodejs", "npm"])?;
    }
    run_command(Command::new("npm").current_dir(dir).args([
        "ci",
        "--no-audit",
        "--no-fund",
        "--ignore-scripts",
    ]))
}
