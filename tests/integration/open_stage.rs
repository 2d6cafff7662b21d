//! `kehastus open-stage` with the real Chromium: it waits for a bridge that is not up yet,
//! opens the stage of the output asked for (the bridge hears that stage), opens it again after
//! the browser is killed, and closes it when told to stop.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bridge::browser::kiosk::{BridgeAddress, KioskOptions};
use integration_tests::{connect_with_token, next_msg, spawn_bridge_at, temp_dir};
use shared::{Role, ServerMsg};

/// The browser processes started with `profile` (the main one, not its renderers and helpers,
/// which carry `--type=`), read from /proc as `ps` would.
fn browsers_with(profile: &Path) -> Vec<u32> {
    let wanted = format!("--user-data-dir={}", profile.display());
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            let Ok(cmdline) = std::fs::read(format!("/proc/{pid}/cmdline")) else {
                return false;
            };
            let args: Vec<&[u8]> = cmdline.split(|b| *b == 0).collect();
            args.contains(&wanted.as_bytes()) && !args.iter().any(|a| a.starts_with(b"--type="))
        })
        .collect()
}

/// Waits until the bridge lists a stage showing `output` that is not in `seen`; its client id.
async fn stage_of(
    ws: &mut integration_tests::Ws,
    output: &str,
    seen: &[u64],
    within: Duration,
) -> anyhow::Result<u64> {
    let deadline = Instant::now() + within;
    let mut last = String::new();
    loop {
        anyhow::ensure!(
            Instant::now() < deadline,
            "no stage of output {output:?} came; the clients last listed: {last}"
        );
        let msg = tokio::time::timeout(Duration::from_secs(5), next_msg(ws)).await??;
        if let ServerMsg::Status(status) = msg {
            last = format!("{:?}", status.clients);
            let stage = status.clients.iter().find(|c| {
                c.role == Role::Stage
                    && !seen.contains(&c.id)
                    && c.stats.as_ref().and_then(|s| s.output.as_deref()) == Some(output)
            });
            if let Some(stage) = stage {
                return Ok(stage.id);
            }
        }
    }
}

#[tokio::test]
async fn open_stage_waits_for_the_bridge_opens_the_output_and_reopens_after_a_crash()
-> anyhow::Result<()> {
    let Some(chromium) = crate::browser::prerequisites()? else {
        return Ok(());
    };
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let dir = temp_dir("open-stage");
    let profile: PathBuf = dir.join("stage-browser").join("side");
    let options = KioskOptions {
        bridge: BridgeAddress {
            host: "127.0.0.1".to_owned(),
            port,
        },
        output: "side".to_owned(),
        browser: chromium,
        profile_dir: profile.clone(),
        position: Some((0, 0)),
        // Headless here, with the tests' flags (a profile of its own is the kiosk's).
        extra_args: integration_tests::chromium::FLAGS
            .iter()
            .filter(|f| !f.starts_with("--remote-debugging"))
            .map(|f| (*f).to_owned())
            .collect(),
    };
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let kiosk = tokio::spawn(async move {
        bridge::browser::kiosk::run(&options, async {
            stop_rx.await.ok();
        })
        .await
    });

    // No bridge yet: no browser either (it would show an error page and stay on it).
    tokio::time::sleep(Duration::from_millis(2500)).await;
    assert!(
        browsers_with(&profile).is_empty(),
        "the browser opened before the bridge was up"
    );
    let addr = std::net::SocketAddr::from(([127, 0, 0, 1], port));
    let bridge = spawn_bridge_at(addr).await?;
    // The client list is the token's.
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(bridge.token())).await?;
    let first = stage_of(&mut ws, "side", &[], Duration::from_secs(40)).await?;
    let pids = browsers_with(&profile);
    assert_eq!(pids.len(), 1, "one browser for the stage: {pids:?}");

    // Killed, as a crash would: opened again, and the bridge hears a new stage.
    let killed = std::process::Command::new("kill")
        .args(["-9", &pids[0].to_string()])
        .status()?;
    assert!(killed.success());
    let again = Instant::now();
    let second = stage_of(&mut ws, "side", &[first], Duration::from_secs(40)).await?;
    println!(
        "the stage was back {:.1} s after its browser was killed",
        again.elapsed().as_secs_f32()
    );
    let new_pids = browsers_with(&profile);
    assert!(
        new_pids.len() == 1 && new_pids != pids,
        "{pids:?} then {new_pids:?}"
    );
    assert_ne!(first, second);

    // Told to stop: the browser goes with it.
    stop_tx.send(()).ok();
    tokio::time::timeout(Duration::from_secs(10), kiosk).await???;
    let deadline = Instant::now() + Duration::from_secs(10);
    while !browsers_with(&profile).is_empty() {
        anyhow::ensure!(
            Instant::now() < deadline,
            "the stage's browser outlived open-stage"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    Ok(())
}
