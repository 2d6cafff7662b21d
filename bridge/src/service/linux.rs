//! Installing on Linux: the unit and the autostart entry written, then `systemctl --user`.

use std::ffi::OsStr;
use std::path::PathBuf;

use super::{ServiceError, ServicePlan, ServiceReport, remove_file, run_tool, systemd, write_file};

const SYSTEMCTL_HINT: &str = "Run it in the show user's desktop session, or give --write-only \
                              to write the files and enable them later";

fn config_home() -> Result<PathBuf, ServiceError> {
    if let Some(dir) = std::env::var_os("XDG_CONFIG_HOME").filter(|d| !d.is_empty()) {
        return Ok(PathBuf::from(dir));
    }
    std::env::var_os("HOME")
        .filter(|d| !d.is_empty())
        .map(|home| PathBuf::from(home).join(".config"))
        .ok_or_else(|| ServiceError::Nowhere("neither XDG_CONFIG_HOME nor HOME is set".to_owned()))
}

fn systemctl(args: &[&str]) -> Result<String, ServiceError> {
    let args: Vec<&OsStr> = std::iter::once("--user")
        .chain(args.iter().copied())
        .map(OsStr::new)
        .collect();
    run_tool("systemctl", &args, Some(SYSTEMCTL_HINT))
}

/// Writes the unit (and the stage's autostart entry, or removes an old one), then enables and
/// (re)starts the unit unless `write_only`.
///
/// # Errors
/// A file that cannot be written, or `systemctl` failing (the files stay written).
pub fn install(plan: &ServicePlan, write_only: bool) -> Result<ServiceReport, ServiceError> {
    let (unit_path, autostart_path) = systemd::paths(&config_home()?);
    let mut report = ServiceReport::default();
    write_file(&unit_path, systemd::unit_text(plan).as_bytes())?;
    report.files.push(unit_path);
    match systemd::autostart_text(plan) {
        Some(entry) => {
            write_file(&autostart_path, entry.as_bytes())?;
            report.files.push(autostart_path);
            report.notes.push(
                "The stage opens in kiosk mode when the desktop starts (its autostart entry)."
                    .to_owned(),
            );
        }
        None => {
            if remove_file(&autostart_path)? {
                report.files.push(autostart_path);
            }
        }
    }
    if write_only {
        report.notes.push(format!(
            "Written only: `systemctl --user enable --now {}` starts it.",
            systemd::UNIT_NAME
        ));
        return Ok(report);
    }
    systemctl(&["daemon-reload"])?;
    systemctl(&["enable", systemd::UNIT_NAME])?;
    systemctl(&["restart", systemd::UNIT_NAME])?;
    report.notes.push(format!(
        "The bridge runs now and starts with this user's session; `journalctl --user -u {}` shows its log.",
        systemd::UNIT_NAME
    ));
    report.notes.push(
        "To start it at boot before anyone logs on: `loginctl enable-linger` (once, as this user)."
            .to_owned(),
    );
    Ok(report)
}

/// Stops and disables the unit (unless `write_only`), removes both files.
///
/// # Errors
/// A file that cannot be removed, or `systemctl` failing.
pub fn uninstall(write_only: bool) -> Result<ServiceReport, ServiceError> {
    let (unit_path, autostart_path) = systemd::paths(&config_home()?);
    let mut report = ServiceReport::default();
    if !write_only && unit_path.is_file() {
        systemctl(&["disable", "--now", systemd::UNIT_NAME])?;
    }
    for path in [unit_path, autostart_path] {
        if remove_file(&path)? {
            report.files.push(path);
        }
    }
    if !write_only {
        systemctl(&["daemon-reload"])?;
    }
    if report.files.is_empty() {
        report.notes.push("Nothing was installed.".to_owned());
    }
    Ok(report)
}
