//! Browsers the bridge starts: the user's default one on the stage when a package starts (as a
//! double-click should), and a kiosk window on the projector (`kehastus open-stage`).

pub mod find;
pub mod kiosk;

use std::process::{Command, Stdio};

/// A program to open pages with instead of the system's default browser (given the address
/// as its one argument): for a show PC whose default browser is not the one to use, and for
/// the tests.
pub const BROWSER_VARIABLE: &str = "KEHASTUS_BROWSER";

/// Opens `url` in the default browser, without waiting for it.
///
/// # Errors
/// When the opener cannot be started (it is not installed).
pub fn open_default(url: &str) -> std::io::Result<()> {
    let mut command = match std::env::var_os(BROWSER_VARIABLE) {
        Some(program) => Command::new(program),
        None => default_opener(),
    };
    command
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map(|_child| ())
}

#[cfg(windows)]
fn default_opener() -> Command {
    // ShellExecute's own handler: no console window, and no `cmd` parsing of `&` in the URL.
    let mut command = Command::new("rundll32");
    command.arg("url.dll,FileProtocolHandler");
    command
}

#[cfg(target_os = "macos")]
fn default_opener() -> Command {
    Command::new("open")
}

#[cfg(not(any(windows, target_os = "macos")))]
fn default_opener() -> Command {
    Command::new("xdg-open")
}
