//! A disk that fills during a show, for real: the bridge runs on a 512 KiB tmpfs mounted in a
//! mount namespace of its own (`unshare`, no root needed), recording from its start. The take
//! fills the disk; then a command cannot be saved; then the bridge is killed with `kill -9`
//! and started again on the full disk; then space comes back. Through all of it: the stage
//! keeps its frames, every dashboard is told, the take keeps every whole frame it said it kept,
//! what was confirmed is what comes back, and the restart comes up.
//!
//! The test reaches the files in the namespace through `/proc/<pid>/root`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::{Output, api_state, client_from, command, lowest_rate_during, watcher};
use shared::Role;
use shared::show::{Command, ShowState};

/// Inside the namespace: mount the small disk with 64 KiB of it taken by an old file (which
/// the operator deletes at the end to make room), run a recording bridge until it is killed, then
/// a second one on the full disk, then wait to be killed (the namespace lives while this does).
const SCRIPT: &str = r#"
set -u
mount -t tmpfs -o size=512k kehastus-full "$DISK" || exit 97
head -c 65536 /dev/zero > "$DISK/old-take" || exit 98
"$BIN" --bind 127.0.0.1 --port 0 --data "$DISK/show" --record "$DISK/show/takes/full.take" &
echo $! > "$OUT/pid-1"
wait
"$BIN" --bind 127.0.0.1 --port 0 --data "$DISK/show" &
echo $! > "$OUT/pid-2"
wait
"#;

/// Waits up to 30 s for `check` on the show to hold.
async fn show_until(
    port: u16,
    what: &str,
    check: impl Fn(&ShowState) -> bool,
) -> anyhow::Result<ShowState> {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let show = api_state(port).await?;
        if check(&show) {
            return Ok(show);
        }
        anyhow::ensure!(Instant::now() < deadline, "never {what}: {show:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn pid_file(path: &Path) -> anyhow::Result<u32> {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        if let Ok(text) = std::fs::read_to_string(path)
            && let Ok(pid) = text.trim().parse()
        {
            return Ok(pid);
        }
        anyhow::ensure!(
            Instant::now() < deadline,
            "{} never written",
            path.display()
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// When the test ends, passed or not: kills whatever bridges the script started (they are not
/// the test's children, so nothing else would, and one left running would hold its output
/// open), then removes the test's folder (after: the pid files are in it).
struct Cleanup<'a>(&'a Path);

impl Drop for Cleanup<'_> {
    fn drop(&mut self) {
        for name in ["pid-1", "pid-2"] {
            if let Ok(pid) = std::fs::read_to_string(self.0.join(name)) {
                std::process::Command::new("kill")
                    .args(["-9", pid.trim()])
                    .stderr(Stdio::null())
                    .status()
                    .ok();
            }
        }
        std::fs::remove_dir_all(self.0).ok();
    }
}

/// Writes zeros into `path` until the disk is full; the bytes written.
fn fill(path: &Path) -> u64 {
    use std::io::Write as _;
    let Ok(mut file) = std::fs::File::create(path) else {
        return 0;
    };
    let chunk = [0u8; 4096];
    let mut written = 0;
    while let Ok(n) = file.write(&chunk) {
        if n == 0 {
            break;
        }
        written += n as u64;
    }
    file.sync_all().ok();
    written
}

#[tokio::test]
async fn a_full_disk_stops_the_take_cleanly_and_is_said_and_a_restart_comes_up()
-> anyhow::Result<()> {
    let out = common::temp_dir("disk-full");
    let disk = out.join("disk");
    std::fs::create_dir_all(&disk)?;
    let _cleanup = Cleanup(&out);
    let mut script = tokio::process::Command::new("unshare")
        .args([
            "--user",
            "--map-root-user",
            "--mount",
            "--kill-child",
            "sh",
            "-c",
            SCRIPT,
        ])
        .env("BIN", env!("CARGO_BIN_EXE_kehastus"))
        .env("DISK", &disk)
        .env("OUT", &out)
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        // Never the test's own stderr: a bridge that outlived the test would hold it open.
        .stderr(Stdio::null())
        .kill_on_drop(true)
        .spawn()?;
    let script_pid = script
        .id()
        .ok_or_else(|| anyhow::anyhow!("unshare has no pid"))?;
    let mut output = Output::read(&mut script)?;
    let first = output.next_start().await?;
    // The namespace's view of the small disk.
    let inside = |relative: &str| -> PathBuf {
        PathBuf::from(format!("/proc/{script_pid}/root"))
            .join(disk.strip_prefix("/").unwrap_or(&disk))
            .join(relative)
    };

    // 1. The take fills the disk: the recording stops, every dashboard says why and what the
    //    take keeps, and the stage never stops.
    let mut stage = watcher(first.port).await?;
    let stopped = async {
        show_until(first.port, "stopped recording", |s| {
            s.recording_failed.is_some()
        })
        .await
    };
    let mut failed = None;
    let rate = lowest_rate_during(&mut stage, async {
        failed = Some(stopped.await);
    })
    .await;
    let show = failed.ok_or_else(|| anyhow::anyhow!("never stopped"))??;
    let reason = show.recording_failed.clone().unwrap_or_default();
    assert!(show.recording.is_none(), "{show:?}");
    assert!(
        reason.contains("No space left on device") && reason.contains("the take keeps"),
        "{reason}"
    );
    let kept: usize = reason
        .split("keeps ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .ok_or_else(|| anyhow::anyhow!("no frame count in {reason:?}"))?;
    let take = bridge::take::read(&inside("show/takes/full.take"))?;
    assert_eq!(
        take.frames.len(),
        kept,
        "the take holds what the dashboard was told"
    );
    assert_eq!(
        take.truncated_tail_bytes, 0,
        "cut back to its last whole frame"
    );
    assert!(kept > 30, "only {kept} frames fitted");

    // 2. The rest of the disk filled too: a command works on stage but cannot be saved, and
    //    the reply and every dashboard say so.
    let filler = inside("filler");
    let filled = fill(&filler);
    let mut operator = client_from(
        [127, 0, 0, 1],
        first.port,
        Role::Operator,
        Some(&first.token),
    )
    .await?;
    let hide = Command::SetVisible {
        slot: 2,
        visible: false,
    };
    let reply = command(&mut operator, 1, hide).await?;
    assert!(
        reply.as_ref().is_err_and(|e| e.contains("NOT SAVED")),
        "{reply:?}"
    );
    let show = api_state(first.port).await?;
    assert!(!show.slots[2].visible, "the change is on stage");
    assert!(show.unsaved.is_some());
    let during = lowest_rate_during(&mut stage, tokio::time::sleep(Duration::from_secs(2))).await;

    // 3. kill -9, and a restart on the full disk comes up with the last confirmed show.
    let pid = pid_file(&out.join("pid-1")).await?;
    std::process::Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()?;
    let second = output.next_start().await?;
    let show = api_state(second.port).await?;
    assert_eq!(second.token, first.token, "the same show file");
    assert!(show.slots[2].visible, "the unconfirmed change is not back");
    assert!(
        show.unsaved.is_some(),
        "the restart says it cannot save: {show:?}"
    );
    assert!(show.recording.is_none() && show.recording_failed.is_none());
    let mut stage = watcher(second.port).await?;
    let after = lowest_rate_during(&mut stage, tokio::time::sleep(Duration::from_secs(2))).await;

    // 4. Space again (the filler and an old file deleted): the show is saved within a few
    //    seconds, and the take is untouched.
    std::fs::remove_file(&filler)?;
    std::fs::remove_file(inside("old-take"))?;
    show_until(second.port, "saved again", |s| s.unsaved.is_none()).await?;
    let saved = bridge::show::store::ShowFile::new(inside("show/show.json"))
        .load()?
        .ok_or_else(|| anyhow::anyhow!("no show file"))?;
    assert_eq!(saved.token, first.token);
    assert_eq!(
        bridge::take::read(&inside("show/takes/full.take"))?
            .frames
            .len(),
        kept
    );
    println!(
        "disk full: the take kept {kept} frames; the stage got ≥ {rate:.1} frames/s while it \
         filled, ≥ {during:.1} with the disk full, ≥ {after:.1} after a restart on the full disk; \
         {filled} bytes of filler"
    );
    script.kill().await.ok();
    for (when, rate) in [("filling", rate), ("full", during), ("restarted", after)] {
        assert!(rate > 20.0, "the stage fell to {rate:.1} frames/s ({when})");
    }
    Ok(())
}
