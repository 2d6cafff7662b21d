//! `kehastus --keep-running …`: the show in a child process, started again when it stops
//! without being asked to (a crash, a kill). For Windows' scheduled task, which starts a
//! program but does not restart one that dies; systemd restarts by itself.

use std::ffi::OsString;
use std::path::Path;
use std::time::Duration;

use crate::restart::Backoff;

/// How long a child that got the same Ctrl-C (a console's goes to both) has to stop by itself.
const OWN_STOP: Duration = Duration::from_secs(5);

/// The flag that asks for this, taken out of the child's arguments.
pub const FLAG: &str = "--keep-running";

/// Runs `exe args` until it exits cleanly or `stop`; restarts it after any other end.
///
/// # Errors
/// When the program cannot be started at all.
pub async fn supervise(
    exe: &Path,
    args: &[OsString],
    stop: impl Future<Output = ()>,
) -> std::io::Result<()> {
    tokio::pin!(stop);
    let mut backoff = Backoff::default();
    let mut args = args.to_vec();
    loop {
        let mut child = tokio::process::Command::new(exe)
            .args(&args)
            .kill_on_drop(true)
            .spawn()?;
        let started = tokio::time::Instant::now();
        let status = tokio::select! {
            status = child.wait() => status,
            () = &mut stop => {
                if tokio::time::timeout(OWN_STOP, child.wait()).await.is_err() {
                    child.kill().await.ok();
                }
                return Ok(());
            }
        };
        match status {
            Ok(status) if status.success() => return Ok(()),
            Ok(status) => tracing::warn!("the show stopped ({status}): starting it again"),
            Err(why) => tracing::warn!("the show is lost ({why}): starting it again"),
        }
        tokio::select! {
            () = tokio::time::sleep(backoff.after(started.elapsed())) => {}
            () = &mut stop => return Ok(()),
        }
        args = restart_args(&args);
    }
}

/// The arguments of a restarted show: the same, but opening no browser. The stage the first
/// start opened is still there and reconnects by itself; a crash must not add a window.
pub fn restart_args(args: &[OsString]) -> Vec<OsString> {
    let mut restarted: Vec<OsString> = args
        .iter()
        .filter(|arg| *arg != "--open-stage" && *arg != "--no-browser")
        .cloned()
        .collect();
    // Before any subcommand, where the bridge's own options go.
    restarted.insert(0, "--no-browser".into());
    restarted
}

/// This process's arguments (the program's name left out) without [`FLAG`].
pub fn child_args() -> Vec<OsString> {
    std::env::args_os()
        .skip(1)
        .filter(|arg| arg != FLAG)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_restarted_show_opens_no_second_browser() {
        let args: Vec<OsString> = ["--open-stage", "--port", "8420", "demo"]
            .map(OsString::from)
            .to_vec();
        let again = restart_args(&args);
        assert_eq!(
            again,
            ["--no-browser", "--port", "8420", "demo"].map(OsString::from)
        );
        assert_eq!(restart_args(&again), again, "the same after every restart");
    }
}
