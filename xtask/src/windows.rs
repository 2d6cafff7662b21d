//! The Windows bridge built for real (`x86_64-pc-windows-gnu`, linked by Debian's mingw-w64) with
//! what runs it under Wine in the tests: the `Kinect20.dll` double and a `bcryptprimitives.dll`
//! shim Wine 8 lacks. Films stay out (wgpu for Windows would cost minutes and test nothing of
//! ours that the Linux films do not); the node link is in. Not the show PC's build: that one is
//! a release build (issue 31's package, not yet built).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context as _;

use crate::{cargo_command, run_command, system};

/// The target the Windows bridge is linked for here.
pub const WINDOWS_GNU: &str = "x86_64-pc-windows-gnu";

/// Builds the Windows files into `target/windows-test` and names the folder: `kehastus.exe`
/// and `bcryptprimitives.dll` side by side, the double in `double/kinect20.dll`.
pub fn build_for_wine(root: &Path) -> anyhow::Result<PathBuf> {
    system::apt_install(&["gcc-mingw-w64-x86-64", "wine", "wine64"])?;
    crate::toolchain::ensure_target(WINDOWS_GNU)?;
    let build = |args: &[&str]| {
        run_command(
            cargo_command()
                .current_dir(root)
                .args(["build", "--target", WINDOWS_GNU, "--profile", "wine"])
                .args(args),
        )
    };
    build(&[
        "--package",
        "bridge",
        "--no-default-features",
        "--features",
        "nodes",
        "--bin",
        "kehastus",
    ])?;
    build(&["--package", "kinect20_double", "--lib"])?;
    // The `wine` profile: dependencies unoptimised (175 s cold here, against 383 s with the dev
    // profile's optimised dependencies), which a minute under Wine does not notice.
    let built = root.join("target").join(WINDOWS_GNU).join("wine");
    let dir = root.join("target").join("windows-test");
    std::fs::create_dir_all(dir.join("double"))
        .with_context(|| format!("creating {}", dir.display()))?;
    let copy = |from: &Path, to: &Path| {
        std::fs::copy(from, to)
            .with_context(|| format!("copying {} to {}", from.display(), to.display()))
    };
    copy(&built.join("kehastus.exe"), &dir.join("kehastus.exe"))?;
    copy(
        &built.join("kinect20.dll"),
        &dir.join("double").join("kinect20.dll"),
    )?;
    run_command(
        Command::new("x86_64-w64-mingw32-gcc")
            .args(["-O2", "-shared", "-o"])
            .arg(dir.join("bcryptprimitives.dll"))
            .arg(root.join("tests/doubles/bcryptprimitives.c"))
            .arg("-ladvapi32"),
    )?;
    eprintln!(
        "xtask: the Windows bridge and its Wine test files are in {}",
        dir.display()
    );
    Ok(dir)
}
