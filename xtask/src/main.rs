//! `cargo xtask`: the project's build tool.
//!
//! - `cargo xtask show [ARGS…]`: set up, build the pages, run the bridge on the demo performers.
//! - `cargo xtask test`: set up (system packages, wasm toolchain) and run every check and test.
//! - `cargo xtask web [--dev]`: build the web bundles into `www/pkg` (and install `www`'s npm
//!   packages).
//! - `cargo xtask fuzz [--seconds N] [TARGET…]`: run the fuzz targets (all by default, 60 s each).
//! - `cargo xtask dist [--windows] [--linux]`: the show PC packages in `target/dist`
//!   (`--test-binaries`: CI's, of the tests' binaries, in `target/dist-test`).
//! - `cargo xtask font`: make the dashboard's font (`web/fonts/`) again.
//! - `cargo xtask setup`: only install what the build needs.

mod dist;
mod font;
mod fuzz;
mod npm;
mod python;
mod system;
mod test;
mod toolchain;
mod web;
mod windows;

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context as _, bail};

fn main() {
    if let Err(err) = run() {
        eprintln!("xtask: {err:#}");
        std::process::exit(1);
    }
}

fn run() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let command = args.next().unwrap_or_default();
    let rest: Vec<String> = args.collect();
    let root = workspace_root()?;
    match command.as_str() {
        "setup" => {
            toolchain::ensure_wasm(&root)?;
            test::ensure_test_tools(&root)
        }
        "web" => {
            let wasm = toolchain::ensure_wasm(&root)?;
            let profile = if rest.iter().any(|a| a == "--dev") {
                web::Profile::Dev
            } else {
                web::Profile::Release
            };
            web::build_all(&root, &wasm, profile)?;
            Ok(())
        }
        "show" => {
            let wasm = toolchain::ensure_wasm(&root)?;
            web::build_all(&root, &wasm, web::Profile::Release)?;
            let mut cargo = Command::new(cargo());
            cargo
                .current_dir(&root)
                .args([
                    "run",
                    "--release",
                    "--package",
                    "bridge",
                    "--bin",
                    "kehastus",
                    "--",
                ])
                .args(&rest);
            run_command(&mut cargo)
        }
        "test" => test::run_all(&root),
        "font" => font::run(&root),
        "dist" => dist::run(&root, &rest).map(|_| ()),
        // The Windows bridge and the Wine test's files alone, to run that test by hand:
        // `KEHASTUS_WINDOWS_DIR=target/windows-test cargo test -p integration_tests kinect2_wine`.
        "windows" => windows::build_for_wine(&root).map(|_| ()),
        "fuzz" => {
            let mut seconds = 60;
            let mut targets: Vec<&str> = Vec::new();
            let mut args = rest.iter();
            while let Some(arg) = args.next() {
                if arg == "--seconds" {
                    seconds = args
                        .next()
                        .and_then(|s| s.parse().ok())
                        .context("--seconds takes a whole number of seconds")?;
                } else {
                    targets.push(arg);
                }
            }
            if targets.is_empty() {
                targets = fuzz::TARGETS.to_vec();
            }
            fuzz::run(&root, seconds, &targets, false)
        }
        _ => bail!(
            "unknown command {command:?}; one of: show [bridge args], test, \
             fuzz [--seconds N] [target…], web [--dev], dist [--windows] [--linux], setup, windows, font"
        ),
    }
}

/// The workspace root: the parent of this crate's folder.
fn workspace_root() -> anyhow::Result<PathBuf> {
    let manifest_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest_dir
        .parent()
        .map(Path::to_path_buf)
        .context("xtask is not inside a workspace")
}

/// The cargo that runs us (so `cargo +toolchain xtask` stays on that toolchain).
fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned())
}

/// Runs a command, failing with its command line if it fails.
fn run_command(command: &mut Command) -> anyhow::Result<()> {
    let line = format!("{command:?}");
    eprintln!("xtask: running {line}");
    let start = std::time::Instant::now();
    let status = command
        .status()
        .with_context(|| format!("could not start {line}"))?;
    // Build times are part of what CI must keep small: print them.
    eprintln!("xtask: took {:.1} s: {line}", start.elapsed().as_secs_f64());
    // So is disk: a cold run once filled the disk, and the log should say where it went.
    report_disk();
    if !status.success() {
        bail!("{line} failed ({status})");
    }
    Ok(())
}

/// Prints how much `target/` holds and how much the disk has left, by `du` and `df` (best
/// effort: a report, not a check).
fn report_disk() {
    let Ok(root) = workspace_root() else {
        return;
    };
    let held = number_printed(Command::new("du").arg("-sk").arg(root.join("target")), 0, 0);
    let free = number_printed(Command::new("df").arg("-Pk").arg(&root), 1, 3);
    let gigabytes = |kilobytes: Option<u64>| {
        kilobytes.map_or_else(|| "?".to_owned(), |k| format!("{:.1}", k as f64 / 1e6))
    };
    eprintln!(
        "xtask: target/ holds {} GB; {} GB free",
        gigabytes(held),
        gigabytes(free)
    );
}

/// The number in column `column` of line `line` of what `command` prints.
fn number_printed(command: &mut Command, line: usize, column: usize) -> Option<u64> {
    let output = command.stderr(std::process::Stdio::null()).output().ok()?;
    let text = String::from_utf8_lossy(&output.stdout).into_owned();
    text.lines()
        .nth(line)?
        .split_whitespace()
        .nth(column)?
        .parse()
        .ok()
}
