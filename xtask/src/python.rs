//! The Python packages the tests read our outputs with (`tests/python/requirements.txt`,
//! pinned): a venv in `target/tools/python`, made again only when the requirements change.

use std::path::Path;
use std::process::Command;

use anyhow::Context as _;

use crate::{run_command, system};

/// Makes the venv and installs the requirements, unless they are installed already.
pub fn ensure_venv(root: &Path) -> anyhow::Result<()> {
    let requirements = root.join("tests").join("python").join("requirements.txt");
    let wanted = std::fs::read_to_string(&requirements)
        .with_context(|| format!("reading {}", requirements.display()))?;
    let venv = root.join("target").join("tools").join("python");
    let record = venv.join("kehastus-requirements.txt");
    if std::fs::read_to_string(&record).is_ok_and(|installed| installed == wanted) {
        return Ok(());
    }
    // Debian's Python needs its venv module as a package; another Python has it.
    let has_venv = Command::new("python3")
        .args(["-m", "venv", "--help"])
        .output()
        .is_ok_and(|out| out.status.success());
    if !has_venv {
        system::apt_install(&["python3-venv"])?;
    }
    if venv.exists() {
        std::fs::remove_dir_all(&venv)?;
    }
    run_command(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    run_command(
        Command::new(venv.join("bin").join("pip"))
            .args(["install", "--quiet", "--disable-pip-version-check", "-r"])
            .arg(&requirements),
    )?;
    std::fs::write(&record, wanted)?;
    Ok(())
}
