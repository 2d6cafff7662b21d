//! `kehastus service install|uninstall`: the show starts with the machine's user session, so a
//! show PC comes back with the show after a power cut. A systemd user service (and an XDG
//! autostart entry for the kiosk stage) on Linux, scheduled tasks at log-on on Windows.
//!
//! What is written is pure text ([`systemd`], [`task_xml`]), checked by other programs' parsers
//! in the tests; registering it is the platform's own tool (`systemctl`, `schtasks`).

pub mod keep_running;
pub mod systemd;
pub mod task_xml;

#[cfg(not(windows))]
mod linux;
#[cfg(windows)]
mod windows;

use std::path::PathBuf;

#[cfg(not(windows))]
pub use linux::{install, uninstall};
#[cfg(windows)]
pub use windows::{install, uninstall};

/// What starts with the session.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServicePlan {
    /// This program, absolute.
    pub exe: PathBuf,
    /// The folder it starts in (the show's data folder's parent).
    pub working_dir: PathBuf,
    /// The bridge's arguments: the options it was given, paths made absolute.
    pub bridge_args: Vec<String>,
    /// `open-stage`'s arguments, when the kiosk stage starts too.
    pub stage_args: Option<Vec<String>>,
}

/// What an install or uninstall did.
#[derive(Clone, Debug, Default)]
pub struct ServiceReport {
    /// Files written or removed.
    pub files: Vec<PathBuf>,
    /// What the operator should know or do next, one sentence each.
    pub notes: Vec<String>,
}

/// Why the service could not be installed or removed.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// A file could not be written or removed.
    #[error("cannot write {path}: {source}")]
    File {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The platform's tool refused or is missing.
    #[error("{command} failed: {why}{}", hint.as_ref().map(|h| format!(". {h}")).unwrap_or_default())]
    Tool {
        /// The command line.
        command: String,
        /// What it said.
        why: String,
        /// What to do about it.
        hint: Option<String>,
    },
    /// No place to install to (no home folder).
    #[error("{0}")]
    Nowhere(String),
}

/// Writes `text` to `path` whole or not at all (beside it, then renamed).
fn write_file(path: &std::path::Path, bytes: &[u8]) -> Result<(), ServiceError> {
    let file_error = |source| ServiceError::File {
        path: path.to_owned(),
        source,
    };
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(file_error)?;
    }
    let partial = path.with_extension("partial");
    std::fs::write(&partial, bytes).map_err(file_error)?;
    std::fs::rename(&partial, path).map_err(file_error)
}

/// Removes `path`; `Ok(false)` when it was not there.
fn remove_file(path: &std::path::Path) -> Result<bool, ServiceError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(true),
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(source) => Err(ServiceError::File {
            path: path.to_owned(),
            source,
        }),
    }
}

/// Runs a platform tool, its failure worded with `hint`.
fn run_tool(
    program: &str,
    args: &[&std::ffi::OsStr],
    hint: Option<&str>,
) -> Result<String, ServiceError> {
    let command = std::iter::once(program.to_owned())
        .chain(args.iter().map(|a| a.to_string_lossy().into_owned()))
        .collect::<Vec<_>>()
        .join(" ");
    let output = std::process::Command::new(program)
        .args(args)
        .stdin(std::process::Stdio::null())
        .output()
        .map_err(|why| ServiceError::Tool {
            command: command.clone(),
            why: why.to_string(),
            hint: hint.map(str::to_owned),
        })?;
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
    .trim()
    .to_owned();
    if output.status.success() {
        Ok(said)
    } else {
        Err(ServiceError::Tool {
            command,
            why: if said.is_empty() {
                output.status.to_string()
            } else {
                said
            },
            hint: hint.map(str::to_owned),
        })
    }
}
