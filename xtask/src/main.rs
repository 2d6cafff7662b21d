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
//! - `cargo xtask bundle-deps`: check that the web bundles share one build of their common
//!   dependencies (also part of `test`).
//! - `cargo xtask setup`: only install what the build needs.

mod bundle_deps;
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
        "show" => show(&root, &rest),
        "test" => test::run_all(&root),
        "font" => font::run(&root),
        "bundle-deps" => bundle_deps::check(&root),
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
             fuzz [--seconds N] [target…], web [--dev], dist [--windows] [--linux], setup, windows, font, bundle-deps"
        ),
    }
}

/// The bridge as `cargo xtask show` builds and runs it: in release, without the film renderer
/// (wgpu and Vulkan: `kehastus render` is built with `--features film`), and with sensor nodes
/// only when the show uses them (Zenoh is 241 of the bridge's 430 crates and most of its build:
/// `--timings` put 800 of 2 200 crate-seconds in it, its ABI crate alone 346 s).
fn show_bridge(with_nodes: bool) -> Vec<&'static str> {
    let mut args = vec![
        "--release",
        "--package",
        "bridge",
        "--bin",
        "kehastus",
        "--no-default-features",
    ];
    if with_nodes {
        args.extend(["--features", "nodes"]);
    }
    args
}

/// Whether the bridge's arguments ask for sensor nodes: the fused nodes as the source
/// (`nodes`), or this PC as a node (`node`).
fn uses_nodes(args: &[String]) -> bool {
    args.iter().any(|arg| arg == "nodes" || arg == "node")
}

/// `cargo xtask show`: only what the show needs before it starts, each step said with why and
/// timed (a fresh machine builds for minutes), then the bridge.
///
/// The bridge builds beside the pages: cargo locks a build per profile folder, so the native
/// release build and the wasm ones do not wait for each other, and each leaves a core idle for
/// long stretches on a 2-core machine (a build's last crates, its link, wasm-opt, brotli).
fn show(root: &Path, args: &[String]) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let log_path = root.join("target").join("show-bridge-build.log");
    std::fs::create_dir_all(root.join("target"))?;
    let log = std::fs::File::create(&log_path)?;
    let with_nodes = uses_nodes(args);
    eprintln!(
        "xtask: [show] building the bridge (release, no film renderer, {}) beside the pages; its \
         log: {}",
        if with_nodes {
            "with sensor nodes"
        } else {
            "no sensor nodes: `cargo xtask show -- nodes` builds them"
        },
        log_path.display()
    );
    let mut build = cargo_command();
    build
        .current_dir(root)
        .arg("build")
        .args(show_bridge(with_nodes))
        .stdout(log.try_clone()?)
        .stderr(log);
    let mut bridge_build = build
        .spawn()
        .context("could not start cargo for the bridge")?;
    let pages = (|| {
        eprintln!("xtask: [show] the wasm toolchain, for the pages");
        let wasm = toolchain::ensure_wasm(root)?;
        eprintln!(
            "xtask: [show] the pages' bundles (those for browsers without wasm SIMD come with \
             cargo xtask web; wasm-opt, where it has not run yet, once the show serves)"
        );
        let sizes = web::build(
            root,
            &wasm,
            web::Profile::ReleaseOptimizedLater,
            web::Set::Show,
        )?;
        anyhow::Ok((wasm, sizes))
    })();
    eprintln!(
        "xtask: [show] pages {} after {:.1} s; waiting for the bridge's build",
        if pages.is_ok() { "ready" } else { "failed" },
        started.elapsed().as_secs_f64()
    );
    let built = bridge_build.wait()?;
    let (wasm, sizes) = pages?;
    if !built.success() {
        let log = std::fs::read_to_string(&log_path).unwrap_or_default();
        let lines: Vec<&str> = log.lines().collect();
        bail!(
            "the bridge's build failed ({built}); the end of {}:\n{}",
            log_path.display(),
            lines[lines.len().saturating_sub(40)..].join("\n")
        );
    }
    eprintln!(
        "xtask: [show] the bridge is built; {:.1} s from the start to the show",
        started.elapsed().as_secs_f64()
    );
    let mut cargo = cargo_command();
    cargo
        .current_dir(root)
        .arg("run")
        .args(show_bridge(with_nodes))
        // Built already: cargo has nothing to say but what the build's log says.
        .arg("--quiet")
        .arg("--")
        .args(args);
    eprintln!("xtask: running {cargo:?}");
    let mut bridge = cargo.spawn().context("could not start the bridge")?;
    if web::optimizing_left(&sizes) {
        optimize_beside_the_show(root, &wasm, &mut bridge);
    }
    let status = bridge.wait()?;
    if !status.success() {
        bail!("the bridge stopped ({status})");
    }
    Ok(())
}

/// wasm-opt on the bundles the show serves without it (the first show on a machine), while the
/// show runs: at the lowest priority, so the bridge and the pages keep the CPU; each page gets
/// the smaller bundle at its next load. A failure is said and the show goes on unoptimized.
fn optimize_beside_the_show(
    root: &Path,
    wasm: &toolchain::Toolchain,
    bridge: &mut std::process::Child,
) {
    // A moment for the bridge to fail at its start (a port in use), which ends the show.
    std::thread::sleep(std::time::Duration::from_secs(2));
    if !matches!(bridge.try_wait(), Ok(None)) {
        return;
    }
    let started = std::time::Instant::now();
    eprintln!(
        "xtask: [show] serving; now wasm-opt on the pages' bundles at low priority (smaller \
         downloads; a page gets them when it next loads)"
    );
    lower_own_priority();
    match web::build(root, wasm, web::Profile::Release, web::Set::Show) {
        Ok(sizes) => {
            let sizes: Vec<String> = sizes
                .iter()
                .map(|s| {
                    format!(
                        "{} {} B",
                        s.bundle.name,
                        s.brotli_bytes.unwrap_or(s.raw_bytes)
                    )
                })
                .collect();
            eprintln!(
                "xtask: [show] the pages' bundles are optimized ({:.1} s; with brotli: {})",
                started.elapsed().as_secs_f64(),
                sizes.join(", ")
            );
        }
        Err(err) => eprintln!(
            "xtask: [show] wasm-opt failed, the pages stay as they are (larger downloads): {err:#}"
        ),
    }
}

/// Lowers this process's scheduling priority (and so that of what it starts from now on) to
/// the lowest, where the system has `renice`.
fn lower_own_priority() {
    #[cfg(unix)]
    {
        let pid = std::process::id().to_string();
        let lowered = Command::new("renice")
            .args(["-n", "19", "-p", &pid])
            .stdout(std::process::Stdio::null())
            .status();
        if !lowered.is_ok_and(|s| s.success()) {
            eprintln!("xtask: could not lower wasm-opt's priority; it runs at the show's");
        }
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

/// What cargo tells the program it runs (`cargo xtask` is `cargo run -p xtask`) about that
/// program's package. Left in the environment of the cargo we start, they reach the build
/// scripts that watch them as if they had changed: ring's watches `CARGO_MANIFEST_DIR`, which
/// rebuilt ring, rustls, quinn, Zenoh and the bridge (3 minutes) whenever the bridge had last
/// been built by a cargo started from a shell.
const XTASK_PACKAGE_VARIABLES: [&str; 7] = [
    "CARGO_MANIFEST_DIR",
    "CARGO_MANIFEST_PATH",
    "CARGO_MANIFEST_LINKS",
    "CARGO_CRATE_NAME",
    "CARGO_BIN_NAME",
    "CARGO_PRIMARY_PACKAGE",
    "CARGO_RUSTC_CURRENT_DIR",
];

/// A cargo command as a person would start it from a shell: the cargo that runs us, without
/// what it told us about our own package (see [`XTASK_PACKAGE_VARIABLES`]).
fn cargo_command() -> Command {
    let mut command = Command::new(cargo());
    for variable in XTASK_PACKAGE_VARIABLES {
        command.env_remove(variable);
    }
    for (key, _) in std::env::vars() {
        if key.starts_with("CARGO_PKG_") {
            command.env_remove(key);
        }
    }
    command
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
    // So is disk: a cold run once filled the disk, and the log should say where it went (after
    // the steps that did something: `du` takes most of a second over a full target folder, and
    // a show with nothing to build must start in seconds).
    if start.elapsed() > std::time::Duration::from_secs(5) {
        report_disk();
    }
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
