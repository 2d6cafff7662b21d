//! The second hostile round's smaller defects, each against the real binary: a FIFO named
//! `show.json` does not hang the start, the take download does not follow links out of
//! `takes/`, a client's Close is answered, and a name the bridge does not answer to (a DNS
//! rebinding page's) gets nothing.

mod common;

use std::time::{Duration, Instant};

use common::{Ws, api_state, client_from, command, http, http_get, start_bridge_with};
use futures_util::{SinkExt as _, StreamExt as _};
use shared::Role;
use shared::show::Command;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::protocol::CloseFrame;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;

#[tokio::test]
async fn a_fifo_named_show_json_is_set_aside_and_the_show_starts() -> anyhow::Result<()> {
    let dir = common::temp_dir("fifo-show");
    let status = std::process::Command::new("mkfifo")
        .arg(dir.join("show.json"))
        .status()?;
    anyhow::ensure!(status.success(), "mkfifo failed");
    // The data folder is the FIFO's: start the binary on it by hand.
    let mut child = tokio::process::Command::new(env!("CARGO_BIN_EXE_kehastus"))
        .args(["--bind", "127.0.0.1", "--port", "0", "--data"])
        .arg(&dir)
        .env("RUST_LOG", "info")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .kill_on_drop(true)
        .spawn()?;
    let mut output = common::Output::read(&mut child)?;
    let started = output.next_start().await?;
    let state = api_state(started.port).await?;
    assert_eq!(state.revision, 0, "a new show");
    let kept: Vec<String> = std::fs::read_dir(&dir)?
        .filter_map(|entry| entry.ok())
        .map(|entry| entry.file_name().to_string_lossy().into_owned())
        .filter(|name| name.starts_with("show.unreadable"))
        .collect();
    assert_eq!(kept.len(), 1, "the FIFO is kept beside: {kept:?}");
    assert!(
        std::fs::metadata(dir.join("show.json"))?.is_file(),
        "a new show file"
    );
    Ok(())
}

/// Records about a second of the demo into `takes/`; the take's name.
async fn record_a_take(operator: &mut Ws, port: u16) -> anyhow::Result<String> {
    assert_eq!(command(operator, 1, Command::StartRecording).await?, Ok(()));
    tokio::time::sleep(Duration::from_secs(1)).await;
    assert_eq!(command(operator, 2, Command::StopRecording).await?, Ok(()));
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        if let Some(take) = api_state(port).await?.takes.first() {
            return Ok(take.name.clone());
        }
        anyhow::ensure!(Instant::now() < deadline, "no take was listed");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test]
async fn the_take_download_does_not_follow_links() -> anyhow::Result<()> {
    let bridge = start_bridge_with("linked-take", &[]).await?;
    let port = bridge.port;
    let mut operator =
        client_from([127, 0, 0, 1], port, Role::Operator, Some(&bridge.token)).await?;
    let take = record_a_take(&mut operator, port).await?;
    let download = |name: &str| {
        format!(
            "GET /api/takes/{name}/slot1.bvh HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: \
             Bearer {}\r\nConnection: close\r\n\r\n",
            bridge.token
        )
    };
    let (status, body) = http(port, &download(&take), &[], Duration::from_secs(30)).await?;
    assert_eq!(status, 200, "the take itself: {body}");
    assert!(body.starts_with("HIERARCHY"), "{body:.40}");
    // The same take outside the folder, linked in: not followed.
    let outside = bridge.dir.join("outside.take");
    std::fs::copy(bridge.dir.join("takes").join(&take), &outside)?;
    std::os::unix::fs::symlink(&outside, bridge.dir.join("takes/linked.take"))?;
    let (status, body) = http(port, &download("linked.take"), &[], Duration::from_secs(30)).await?;
    assert_eq!(status, 404, "{body:.80}");
    Ok(())
}

#[tokio::test]
async fn a_close_from_the_client_is_answered() -> anyhow::Result<()> {
    let bridge = start_bridge_with("close", &[]).await?;
    let mut watcher = client_from([127, 0, 0, 1], bridge.port, Role::Preview, None).await?;
    // Into the stream first: frames flow.
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut frames = 0;
    while frames < 3 {
        anyhow::ensure!(Instant::now() < deadline, "no frames");
        if let Some(Ok(Message::Binary(_))) = watcher.next().await {
            frames += 1;
        }
    }
    watcher
        .send(Message::Close(Some(CloseFrame {
            code: CloseCode::Normal,
            reason: "the page is closed".into(),
        })))
        .await?;
    let answered = tokio::time::timeout(Duration::from_secs(3), async {
        loop {
            match watcher.next().await {
                Some(Ok(Message::Close(frame))) => return Ok(frame),
                Some(Ok(_)) => {}
                Some(Err(err)) => return Err(format!("the socket failed instead: {err}")),
                None => return Err("closed without an answer".to_owned()),
            }
        }
    })
    .await;
    match answered {
        Ok(Ok(_)) => Ok(()),
        Ok(Err(why)) => anyhow::bail!("{why}"),
        Err(_) => anyhow::bail!("no answer to the Close within 3 s"),
    }
}

#[tokio::test]
async fn a_name_the_bridge_does_not_answer_to_gets_nothing() -> anyhow::Result<()> {
    let bridge = start_bridge_with("host", &["--allow-host", "stage.theatre.ee"]).await?;
    let port = bridge.port;
    let get = |path: &str, host: &str| {
        format!("GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n")
    };
    for path in ["/api/state", "/healthz", "/metrics", "/", "/ws"] {
        let (status, body) = http(
            port,
            &get(path, &format!("rebound.example.com:{port}")),
            &[],
            Duration::from_secs(5),
        )
        .await?;
        assert_eq!(status, 421, "{path}: {body:.80}");
        assert!(body.contains("--allow-host"), "{body}");
    }
    for host in [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        "stagepc.local".to_owned(),
        "stage.theatre.ee".to_owned(),
    ] {
        let (status, _) =
            http(port, &get("/api/state", &host), &[], Duration::from_secs(5)).await?;
        assert_eq!(status, 200, "{host}");
    }
    let (status, _) = http_get(port, "/api/state").await?;
    assert_eq!(status, 200);
    Ok(())
}
