//! Cross toolchains: rustup's target where rustup can add it, otherwise Debian's `rustc-web`
//! with the standard library built from source (../shared/notes/toolchain.md). Two targets:
//! wasm32 for the pages, and Windows, where the Kinect v2 source is type-checked (never linked:
//! `cargo check` needs no MSVC).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context as _, bail};

/// How to compile for a target on this machine.
#[derive(Clone, Debug)]
pub enum Toolchain {
    /// rustup's own target for the active toolchain.
    Rustup {
        /// The target triple.
        target: &'static str,
    },
    /// Debian's rustc-web unpacked under `root`, driven by rustup's nightly cargo with build-std.
    Debian {
        /// The target triple.
        target: &'static str,
        /// The folder the Debian packages were unpacked into.
        root: PathBuf,
        /// rustup's `rust-lld`, the linker.
        linker: PathBuf,
    },
}

/// The pages' target.
pub const WASM: &str = "wasm32-unknown-unknown";
/// The Kinect v2 show PC's target.
pub const WINDOWS: &str = "x86_64-pc-windows-msvc";
const DEBIAN_PACKAGES: [&str; 5] = [
    "rustc-web",
    "libstd-rust-web-1.96",
    "libstd-rust-web-dev",
    "rust-web-src",
    "rust-web-llvm",
];

/// Makes sure a wasm32 toolchain exists and says which one. `KEHASTUS_WASM_TOOLCHAIN=debian`
/// forces the fallback (to test it on a machine where rustup works).
pub fn ensure_wasm(root: &Path) -> anyhow::Result<Toolchain> {
    ensure(root, WASM, "KEHASTUS_WASM_TOOLCHAIN")
}

/// The same for Windows (`KEHASTUS_WINDOWS_TOOLCHAIN=debian` forces the fallback).
pub fn ensure_windows(root: &Path) -> anyhow::Result<Toolchain> {
    ensure(root, WINDOWS, "KEHASTUS_WINDOWS_TOOLCHAIN")
}

fn ensure(root: &Path, target: &'static str, force_variable: &str) -> anyhow::Result<Toolchain> {
    let forced_debian = std::env::var(force_variable).is_ok_and(|v| v == "debian");
    if !forced_debian {
        if rustup_has_target(target) {
            return Ok(Toolchain::Rustup { target });
        }
        eprintln!("xtask: adding the {target} target with rustup");
        let added = Command::new("rustup")
            .args(["target", "add", target])
            .status()
            .is_ok_and(|s| s.success());
        if added && rustup_has_target(target) {
            return Ok(Toolchain::Rustup { target });
        }
        eprintln!("xtask: rustup could not add {target}; using Debian's rustc-web instead");
    }
    debian_toolchain(root, target)
}

/// Adds rustup's `target` if it is missing (no fallback: a target that must link needs rustup's
/// own standard library).
pub fn ensure_target(target: &str) -> anyhow::Result<()> {
    if rustup_has_target(target) {
        return Ok(());
    }
    eprintln!("xtask: adding the {target} target with rustup");
    crate::run_command(Command::new("rustup").args(["target", "add", target]))?;
    if !rustup_has_target(target) {
        bail!("rustup did not add {target}");
    }
    Ok(())
}

fn rustup_has_target(target: &str) -> bool {
    Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .is_ok_and(|out| {
            String::from_utf8_lossy(&out.stdout)
                .lines()
                .any(|l| l.trim() == target)
        })
}

fn debian_toolchain(root: &Path, target: &'static str) -> anyhow::Result<Toolchain> {
    let dir = root.join("target").join("wasm-toolchain");
    let unpacked = dir.join("root");
    let rustc = unpacked.join("usr/bin/rustc");
    if !rustc.is_file() {
        crate::system::apt_install(&["libllvm22"])?;
        let debs = dir.join("debs");
        std::fs::create_dir_all(&debs).with_context(|| format!("creating {}", debs.display()))?;
        crate::run_command(
            Command::new("apt-get")
                .current_dir(&debs)
                .arg("download")
                .args(DEBIAN_PACKAGES),
        )?;
        for entry in std::fs::read_dir(&debs)? {
            let path = entry?.path();
            if path.extension().is_some_and(|e| e == "deb") {
                crate::run_command(Command::new("dpkg").arg("-x").arg(&path).arg(&unpacked))?;
            }
        }
        if !rustc.is_file() {
            bail!("Debian's rustc-web did not unpack to {}", rustc.display());
        }
    }
    let sysroot = Command::new("rustc")
        .args(["--print", "sysroot"])
        .output()
        .context("could not ask rustup's rustc for its sysroot")?;
    let sysroot = PathBuf::from(String::from_utf8_lossy(&sysroot.stdout).trim());
    let linker = sysroot.join("lib/rustlib/x86_64-unknown-linux-gnu/bin/rust-lld");
    if !linker.is_file() {
        bail!("rustup's rust-lld is missing at {}", linker.display());
    }
    let nightly = Command::new("rustup")
        .args(["run", "nightly", "cargo", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !nightly {
        bail!(
            "the Debian fallback needs rustup's nightly cargo (rustup toolchain install nightly)"
        );
    }
    Ok(Toolchain::Debian {
        target,
        root: unpacked,
        linker,
    })
}

impl Toolchain {
    /// A `cargo` command that compiles for the target with this toolchain; `subcommand` is
    /// `build`, `check` or `clippy`.
    pub fn cargo(&self, subcommand: &str) -> Command {
        match self {
            Self::Rustup { target } => {
                let mut cargo = crate::cargo_command();
                cargo.args([subcommand, "--target", target]);
                cargo
            }
            Self::Debian {
                target,
                root,
                linker,
            } => {
                let mut cargo = Command::new("rustup");
                cargo
                    .args(["run", "nightly", "cargo", subcommand, "--target", target])
                    .arg("-Zbuild-std=std,panic_abort")
                    .env("LD_LIBRARY_PATH", root.join("usr/lib/x86_64-linux-gnu"))
                    .env("RUSTC", root.join("usr/bin/rustc"))
                    .env("RUSTC_BOOTSTRAP", "1")
                    .env("CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_LINKER", linker);
                cargo
            }
        }
    }

    /// Whether clippy can lint with this toolchain (Debian ships no clippy for rustc-web;
    /// there the code is only type-checked).
    pub fn has_clippy(&self) -> bool {
        matches!(self, Self::Rustup { .. })
    }
}
