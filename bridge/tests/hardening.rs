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
    // A new show (its first folder scan may already have listed the built-in set).
    let state = api_state(started.port).await?;
    assert_eq!(state.cues.cues.len(), 0, "a new show");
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

/// A watcher from `local` that says it is a dashboard named with 200 bytes and reports the
/// most problems it may, each as long as it may be.
async fn loud_dashboard(local: [u8; 4], port: u16, n: usize) -> anyhow::Result<Ws> {
    use shared::protocol::{ClientStats, MAX_PROBLEM_BYTES, MAX_PROBLEMS};
    let name = format!("{n:x>200}");
    let mut ws = common::client_named(local, port, Role::Operator, None, &name).await?;
    let stats = shared::ClientMsg::Stats(ClientStats {
        problems: vec!["p".repeat(MAX_PROBLEM_BYTES); MAX_PROBLEMS],
        backend: Some("b".repeat(shared::protocol::MAX_BACKEND_BYTES)),
        ..ClientStats::default()
    });
    ws.send(Message::Binary(
        shared::protocol::Message::encode(&stats).into(),
    ))
    .await?;
    Ok(ws)
}

/// The size of the next Status `ws` gets, bytes as sent (within 5 s).
async fn next_status_bytes(ws: &mut Ws) -> anyhow::Result<(usize, shared::protocol::BridgeStatus)> {
    use shared::protocol::Message as _;
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let message = tokio::time::timeout(left, ws.next())
            .await
            .map_err(|_| anyhow::anyhow!("no Status within 5 s"))?;
        if let Some(Ok(Message::Binary(bytes))) = message
            && let Ok(shared::ServerMsg::Status(status)) = shared::ServerMsg::decode(&bytes)
        {
            return Ok((bytes.len(), status));
        }
    }
}

/// Drains `ws` in the background (a client that reads its replies), until dropped.
fn drain(
    ws: Ws,
) -> (
    futures_util::stream::SplitSink<Ws, Message>,
    tokio::task::JoinHandle<()>,
) {
    let (sink, mut stream) = ws.split();
    let reader = tokio::spawn(async move { while let Some(Ok(_)) = stream.next().await {} });
    (sink, reader)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn what_clients_say_and_refused_commands_cost_little() -> anyhow::Result<()> {
    let bridge = start_bridge_with("loud", &[]).await?;
    let port = bridge.port;
    // 64 dashboards without the token, each as loud as the protocol lets it be.
    let mut loud = Vec::new();
    for n in 0..64 {
        loud.push(loud_dashboard([127, 0, 1, 1 + (n % 8) as u8], port, n).await?);
    }
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let mut tablet = client_from([127, 0, 0, 1], port, Role::Operator, Some(&bridge.token)).await?;
    let (with_token, status) = next_status_bytes(&mut tablet).await?;
    assert!(status.clients_total >= 65, "{}", status.clients_total);
    assert_eq!(
        status.clients[0].name, "operator from [127, 0, 0, 1]",
        "the token holder first"
    );
    let (without_token, status) = next_status_bytes(&mut loud[0]).await?;
    assert!(
        status.clients.is_empty(),
        "a token-less dashboard got the client list"
    );
    let (_, healthz) = http_get(port, "/healthz").await?;

    // A client without the token sends 10 000 commands a second for two seconds (a client that
    // does not read its replies fast enough is let go: it comes back at once).
    let lines_before = bridge.output.lines();
    let started = Instant::now();
    let (mut sent, mut reconnects) = (0u32, 0u32);
    let mut flood = None;
    while started.elapsed() < Duration::from_secs(2) {
        let (sink, _) = match &mut flood {
            Some(flood) => flood,
            None => {
                reconnects += 1;
                flood.insert(drain(
                    client_from([127, 0, 0, 2], port, Role::Operator, None).await?,
                ))
            }
        };
        let msg = shared::ClientMsg::Command {
            id: sent,
            command: Command::SetVisible {
                slot: 0,
                visible: false,
            },
        };
        let mut fed = sink
            .feed(Message::Binary(
                shared::protocol::Message::encode(&msg).into(),
            ))
            .await
            .is_ok();
        sent += 1;
        if sent.is_multiple_of(100) {
            fed &= sink.flush().await.is_ok();
            let due = started + Duration::from_micros(u64::from(sent) * 100);
            tokio::time::sleep_until(due.into()).await;
        }
        if !fed && let Some((_, reader)) = flood.take() {
            reader.abort();
        }
    }
    let rate = f64::from(sent) / started.elapsed().as_secs_f64();
    if let Some((mut sink, reader)) = flood.take() {
        sink.flush().await.ok();
        tokio::time::sleep(Duration::from_millis(500)).await;
        reader.abort();
    }
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let logged = bridge.output.lines() - lines_before;
    let (_, metrics) = http_get(port, "/metrics").await?;
    let refused: f64 = metrics
        .lines()
        .find_map(|line| line.strip_prefix("kehastus_commands_refused_total "))
        .and_then(|value| value.parse().ok())
        .unwrap_or(0.0);
    println!(
        "64 loud token-less dashboards: the Status {with_token} bytes with the token, \
         {without_token} without; /healthz {} bytes; {sent} refused commands ({rate:.0}/s) made \
         {logged} log lines, /metrics counted {refused} ({reconnects} connections)",
        healthz.len()
    );
    assert!(with_token < 24 * 1024, "{with_token} bytes");
    assert!(without_token < 4 * 1024, "{without_token} bytes");
    assert!(healthz.len() < 1024, "/healthz is {} bytes", healthz.len());
    assert!(logged < 40, "{logged} log lines");
    assert!(
        refused >= f64::from(sent) * 0.9,
        "{refused} of {sent} counted"
    );
    assert!(
        api_state(port).await?.slots[0].visible,
        "a refused command changed the show"
    );
    Ok(())
}
