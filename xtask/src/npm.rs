//! The JavaScript packages the pages serve (`www/package.json`, pinned by
//! `www/package-lock.json`): installed into `www/node_modules` from the npm registry by
//! `npm ci`, again only when the lock file changed. Nothing is fetched at run time.

use std::path::Path;
use std::process::Command;

use crate::{run_command, system};

/// Installs `www`'s packages if they are missing or older than the lock file.
pub fn ensure_packages(root: &Path) -> anyhow::Result<()> {
    let www = root.join("www");
    let lock = www.join("package-lock.json");
    let installed = www.join("node_modules").join(".package-lock.json");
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
    run_command(Command::new("npm").current_dir(&www).args([
        "ci",
        "--no-audit",
        "--no-fund",
        "--ignore-scripts",
    ]))
}
