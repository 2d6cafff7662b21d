//! `cargo xtask test`: everything CI checks, in the order that fails fastest.

use std::path::Path;

use anyhow::bail;

use crate::{bundle_deps, cargo_command, fuzz, run_command, system, toolchain, web};

/// Crates that must never reach `shared` (it is built for both sides and stays platform-free).
const DENIED_IN_SHARED: [&str; 5] = ["tokio", "wgpu", "egui", "axum", "web-sys"];

/// Runs every check and test.
pub fn run_all(root: &Path) -> anyhow::Result<()> {
    // Headless Chromium for the page tests (Debian's: it carries SwiftShader for WebGPU/WebGL2).
    // Chromium for the pages; lavapipe (a CPU Vulkan) for the offscreen render test; ffmpeg for
    // a film's video (and ffprobe, which reads it back).
    // systemd-analyze and desktop-file-validate check what `kehastus service install` writes.
    system::apt_install(&[
        "chromium",
        "mesa-vulkan-drivers",
        "ffmpeg",
        "systemd",
        "desktop-file-utils",
    ])?;
    let wasm = toolchain::ensure_wasm(root)?;

    run_command(
        cargo_command()
            .current_dir(root)
            .args(["fmt", "--all", "--", "--check"]),
    )?;
    run_command(cargo_command().current_dir(root).args([
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]))?;
    let mut all_web_features: Vec<&str> = web::BUNDLES
        .iter()
        .flat_map(|b| b.features.split(','))
        .collect();
    all_web_features.sort_unstable();
    all_web_features.dedup();
    let all_web_features = all_web_features.join(",");
    let lint = if wasm.has_clippy() { "clippy" } else { "check" };
    let mut wasm_lint = wasm.cargo(lint);
    wasm_lint
        .current_dir(root)
        .args(["--package", "web", "--features", &all_web_features]);
    if wasm.has_clippy() {
        wasm_lint.args(["--", "-D", "warnings"]);
    }
    run_command(&mut wasm_lint)?;
    bundle_deps::check(root)?;
    // The Kinect v2 source is Windows only: linted for Windows, so it cannot rot (a check
    // needs no Windows linker or SDK).
    let windows = toolchain::ensure_windows(root)?;
    let windows_lint = if windows.has_clippy() {
        "clippy"
    } else {
        "check"
    };
    let mut windows_check = windows.cargo(windows_lint);
    // Without films (their renderer is the same wgpu code the native tests build): checking
    // wgpu for Windows would cost minutes and check nothing of ours.
    windows_check
        .current_dir(root)
        .args(["--package", "bridge", "--no-default-features"]);
    if windows.has_clippy() {
        windows_check.args(["--", "-D", "warnings"]);
    }
    run_command(&mut windows_check)?;
    check_shared_dependencies(root)?;

    web::build_all(root, &wasm, web::Profile::Release)?;
    ensure_test_tools(root)?;
    // The Kinect v2 path run under Wine (tests/integration/kinect2_wine.rs).
    let windows_dir = crate::windows::build_for_wine(root)?;

    // The show PC packages, made of the binaries the tests build (a release build of each
    // would add minutes and test nothing the packages' own test does not):
    // tests/integration/dist.rs unpacks them and serves the stage from each.
    run_command(
        cargo_command()
            .current_dir(root)
            .args(["test", "--workspace", "--no-run"]),
    )?;
    let packages = crate::dist::test_packages(root, &windows_dir)?;
    let dist_dir = packages
        .first()
        .and_then(|p| p.parent())
        .map(Path::to_path_buf)
        .unwrap_or_default();

    run_command(
        cargo_command()
            .current_dir(root)
            .args(["test", "--workspace"])
            .env("KEHASTUS_DIST_DIR", &dist_dir)
            // The page tests must run here, not skip: the bundles and Chromium are in place.
            .env("KEHASTUS_REQUIRE_BROWSER", "1")
            .env("KEHASTUS_REQUIRE_GPU", "1")
            .env("KEHASTUS_REQUIRE_WINE", "1")
            .env("KEHASTUS_WINDOWS_DIR", &windows_dir)
            // The fuzz crate's seed test writes the seeds as it checks them: no second build.
            .env("KEHASTUS_FUZZ_SEEDS", fuzz::seeds_dir(root)),
    )?;
    // Short runs here; longer ones by hand (`cargo xtask fuzz`), reported in the closing notes.
    fuzz::run(root, fuzz::CI_SECONDS, &fuzz::TARGETS, true)?;
    Ok(())
}

/// The peers some tests compare with (three-vrm) and the decoders they read our outputs with
/// (python-osc), from the npm registry and PyPI.
pub fn ensure_test_tools(root: &Path) -> anyhow::Result<()> {
    crate::npm::ensure_packages(&root.join("tests").join("node"))?;
    crate::python::ensure_venv(root)
}

fn check_shared_dependencies(root: &Path) -> anyhow::Result<()> {
    let output = cargo_command()
        .current_dir(root)
        .args([
            "tree",
            "--package",
            "shared",
            "--edges",
            "normal",
            "--prefix",
            "none",
        ])
        .output()?;
    let tree = String::from_utf8_lossy(&output.stdout);
    let leaked: Vec<&str> = tree
        .lines()
        .filter_map(|line| line.split_whitespace().next())
        .filter(|name| DENIED_IN_SHARED.contains(name))
        .collect();
    if !output.status.success() || !leaked.is_empty() {
        bail!("shared must stay platform-free, but depends on: {leaked:?}");
    }
    eprintln!("xtask: shared depends on no platform crate");
    Ok(())
}
