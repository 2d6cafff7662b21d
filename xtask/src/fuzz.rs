//! `cargo xtask fuzz [--seconds N] [TARGET…]`: the cargo-fuzz targets in `tests/fuzz`, each for
//! N seconds (60 by hand; `cargo xtask test` gives each a short run).
//!
//! cargo-fuzz is installed from crates.io into `target/tools` at a pinned version. It passes
//! `-Z` flags to rustc, which the machine's stable toolchain accepts with `RUSTC_BOOTSTRAP=1`
//! (no nightly can be fetched here). No sanitizer: the code reached is safe Rust (the crates
//! deny `unsafe_code`; the decoders under it are themselves fuzzed upstream), so a plain build
//! runs about twice as many inputs a second. Debug assertions are on, so an overflow is a crash.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context as _;

use crate::{cargo_command, run_command};

/// Every target, in `tests/fuzz/Cargo.toml`.
pub const TARGETS: [&str; 7] = [
    "protocol_binary",
    "protocol_json",
    "show_commands",
    "show_file",
    "take_reader",
    "recordings",
    "model_check",
];

const CARGO_FUZZ_VERSION: &str = "0.13.2";

/// What `cargo xtask test` gives each target.
pub const CI_SECONDS: u32 = 15;

/// Where the seeds are written (by `tests/fuzz/tests/inputs.rs` when `KEHASTUS_FUZZ_SEEDS`
/// names it).
pub fn seeds_dir(root: &Path) -> PathBuf {
    root.join("target/fuzz/seeds")
}

/// Builds the targets once, then fuzzes each of `targets` for `seconds`. `seeds_written`: the
/// workspace's test run has just written the seeds (so they need no build of their own).
pub fn run(root: &Path, seconds: u32, targets: &[&str], seeds_written: bool) -> anyhow::Result<()> {
    for name in targets {
        anyhow::ensure!(
            TARGETS.contains(name),
            "no fuzz target {name:?}; one of {TARGETS:?}"
        );
    }
    let cargo_fuzz = ensure_cargo_fuzz(root)?;
    let work = root.join("target/fuzz");
    if !seeds_written {
        // The seeds come from the test that checks them, so they follow the formats.
        run_command(
            cargo_command()
                .current_dir(root)
                .args([
                    "test",
                    "--package",
                    "fuzz",
                    "--test",
                    "inputs",
                    "--",
                    "every_seed_is_accepted_by_its_reader",
                ])
                .env("KEHASTUS_FUZZ_SEEDS", seeds_dir(root)),
        )?;
    }
    run_command(&mut cargo_fuzz_command(root, &cargo_fuzz, "build"))?;
    for name in targets {
        let corpus = work.join("corpus").join(name);
        std::fs::create_dir_all(&corpus)
            .with_context(|| format!("cannot create {}", corpus.display()))?;
        let mut command = cargo_fuzz_command(root, &cargo_fuzz, "run");
        command
            .arg(name)
            // New inputs go to the first folder; the seeds are read only.
            .arg(&corpus)
            .arg(seeds_dir(root).join(name))
            .arg("--")
            .arg(format!("-max_total_time={seconds}"))
            // A model may hold a 64-megapixel texture (256 MB decoded); anything beyond 2 GB
            // or 10 s for one input is a bug.
            .arg("-rss_limit_mb=2048")
            .arg("-timeout=10")
            .arg("-max_len=1048576")
            .arg("-print_final_stats=1");
        run_command(&mut command).with_context(|| {
            format!(
                "fuzz target {name} broke a property: its input is in tests/fuzz/artifacts/{name}/; \
                 fix the bug, then move the file to tests/fuzz/regressions/{name}/"
            )
        })?;
    }
    Ok(())
}

fn cargo_fuzz_command(root: &Path, cargo_fuzz: &Path, verb: &str) -> Command {
    let mut command = Command::new(cargo_fuzz);
    command
        .current_dir(root)
        .args([
            "fuzz",
            verb,
            "--fuzz-dir",
            "tests/fuzz",
            "--features",
            "libfuzzer",
            "--sanitizer",
            "none",
            "--debug-assertions",
        ])
        .env("RUSTC_BOOTSTRAP", "1");
    command
}

/// cargo-fuzz at its pinned version, built once into `target/tools`.
fn ensure_cargo_fuzz(root: &Path) -> anyhow::Result<PathBuf> {
    let tools = root.join("target/tools");
    let binary = tools.join("bin/cargo-fuzz");
    let installed = Command::new(&binary)
        .arg("--version")
        .output()
        .is_ok_and(|out| String::from_utf8_lossy(&out.stdout).contains(CARGO_FUZZ_VERSION));
    if !installed {
        run_command(cargo_command().args([
            "install",
            "--locked",
            "--version",
            CARGO_FUZZ_VERSION,
            "--root",
            &tools.to_string_lossy(),
            "cargo-fuzz",
        ]))?;
    }
    Ok(binary)
}
