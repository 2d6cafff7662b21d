//! `cargo xtask font`: makes the dashboard's font (`web/fonts/`) again from egui's Ubuntu Light
//! with `web/fonts/subset_font.py` (fontTools, pinned in `tests/python/requirements.txt`). The
//! integration test `font_subset` makes it the same way and fails unless the bytes match.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context as _;

/// Writes `web/fonts/UbuntuLight-derivative-Kehastus.ttf`.
pub fn run(root: &Path) -> anyhow::Result<()> {
    crate::python::ensure_venv(root)?;
    let source = ubuntu_light(root)?;
    let fonts = root.join("web").join("fonts");
    crate::run_command(
        Command::new(root.join("target/tools/python/bin/python"))
            .arg(fonts.join("subset_font.py"))
            .arg(&source)
            .arg(fonts.join("UbuntuLight-derivative-Kehastus.ttf")),
    )
}

/// egui's Ubuntu Light in cargo's copy of the `epaint_default_fonts` that Cargo.lock names.
fn ubuntu_light(root: &Path) -> anyhow::Result<PathBuf> {
    crate::run_command(
        crate::cargo_command()
            .current_dir(root)
            .args(["fetch", "--quiet"]),
    )?;
    let lock = std::fs::read_to_string(root.join("Cargo.lock"))?;
    let version = lock
        .split("[[package]]")
        .find_map(|package| {
            let mut lines = package.lines().map(str::trim);
            lines
                .any(|l| l == "name = \"epaint_default_fonts\"")
                .then(|| lines.find_map(|l| l.strip_prefix("version = \"")?.strip_suffix('"')))
                .flatten()
        })
        .context("Cargo.lock has no epaint_default_fonts")?;
    let cargo_home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|home| PathBuf::from(home).join(".cargo")))
        .context("neither CARGO_HOME nor HOME is set")?;
    let registry = cargo_home.join("registry").join("src");
    for entry in
        std::fs::read_dir(&registry).with_context(|| format!("reading {}", registry.display()))?
    {
        let font = entry?
            .path()
            .join(format!("epaint_default_fonts-{version}"))
            .join("fonts")
            .join("Ubuntu-Light.ttf");
        if font.is_file() {
            return Ok(font);
        }
    }
    anyhow::bail!(
        "no epaint_default_fonts-{version}/fonts/Ubuntu-Light.ttf under {}",
        registry.display()
    )
}
