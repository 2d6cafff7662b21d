//! The door under a crowd and a slow-header attack, with the real binary: 700 connections that
//! trickle their request headers from 10 addresses and 300 real watchers from 10 more fill
//! every place anyone may take, and still a stage page that reloads, and a tablet with the
//! token that comes back, get in within 2 s; what was refused shows in `/metrics`.

mod common;

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use common::{Ws, client_from, start_bridge};
use futures_util::StreamExt as _;
use shared::protocol::Message as _;
use shared::{Role, ServerMsg};
use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
use tokio::net::{TcpSocket, TcpStream};
use tokio_tungstenite::tungstenite::Message;

/// A TCP connection to the bridge from `local` (another machine on the LAN).
async fn connect_from(local: [u8; 4], port: u16) -> std::io::Result<TcpStream> {
    let socket = TcpSocket::new_v4()?;
    socket.bind(SocketAddr::from((local, 0)))?;
    socket
        .connect(SocketAddr::from(([127, 0, 0, 1], port)))
        .await
}

/// One of the attacker's places: a request whose headers come a byte a second, opened again
/// whenever the bridge closes it, until `stop`.
async fn trickle(local: [u8; 4], port: u16, stop: Arc<AtomicBool>, held: Arc<AtomicUsize>) {
    const REQUEST: &[u8] =
        b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa";
    while !stop.load(Ordering::Relaxed) {
        let Ok(mut stream) = connect_from(local, port).await else {
            tokio::time::sleep(Duration::from_millis(200)).await;
            continue;
        };
        held.fetch_add(1, Ordering::Relaxed);
        for byte in REQUEST {
            if stop.load(Ordering::Relaxed) || stream.write_all(&[*byte]).await.is_err() {
                break;
            }
            // A refused connection is closed at once: its read ends.
            let mut probe = [0u8; 64];
            if let Ok(Ok(0) | Err(_)) =
                tokio::time::timeout(Duration::from_secs(1), stream.read(&mut probe)).await
            {
                break;
            }
        }
        held.fetch_sub(1, Ordering::Relaxed);
    }
}

/// A real watcher that reads its frames until `stop`, and comes back whenever it is turned
/// away.
async fn crowd_watcher(local: [u8; 4], port: u16, stop: Arc<AtomicBool>, held: Arc<AtomicUsize>) {
    while !stop.load(Ordering::Relaxed) {
        let Ok(mut ws) = client_from(local, port, Role::Preview, None).await else {
            tokio::time::sleep(Duration::from_millis(100)).await;
            continue;
        };
        held.fetch_add(1, Ordering::Relaxed);
        while !stop.load(Ordering::Relaxed) {
            match tokio::time::timeout(Duration::from_secs(1), ws.next()).await {
                Ok(Some(Ok(_))) | Err(_) => {}
                Ok(_) => break,
            }
        }
        held.fetch_sub(1, Ordering::Relaxed);
    }
}

/// How long `role` from `local` takes to connect and get its first frame (`None`: not within
/// 5 s).
async fn time_to_first_frame(
    local: [u8; 4],
    port: u16,
    role: Role,
    token: Option<&str>,
) -> Option<(Duration, Ws)> {
    let started = Instant::now();
    let attempt = async {
        let mut ws = client_from(local, port, role, token).await.ok()?;
        loop {
            match ws.next().await? {
                Ok(Message::Binary(bytes)) => {
                    if let Ok(ServerMsg::Frame(_)) = ServerMsg::decode(&bytes) {
                        return Some(ws);
                    }
                }
                Ok(_) => {}
                Err(_) => return None,
            }
        }
    };
    let ws = tokio::time::timeout(Duration::from_secs(5), attempt)
        .await
        .ok()??;
    Some((started.elapsed(), ws))
}

/// `GET path` from `local`: the body, if it was answered.
async fn get_from(local: [u8; 4], port: u16, path: &str) -> Option<String> {
    let mut stream = connect_from(local, port).await.ok()?;
    let head = format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    stream.write_all(head.as_bytes()).await.ok()?;
    let mut response = Vec::new();
    tokio::time::timeout(Duration::from_secs(5), stream.read_to_end(&mut response))
        .await
        .ok()?
        .ok()?;
    let text = String::from_utf8_lossy(&response).into_owned();
    text.split_once("\r\n\r\n").map(|(_, body)| body.to_owned())
}

/// A figure of `/metrics` (the first sample of the family, or the sum of its samples).
fn metric(metrics: &str, family: &str) -> f64 {
    metrics
        .lines()
        .filter(|line| {
            line.strip_prefix(family)
                .is_some_and(|rest| rest.starts_with(' ') || rest.starts_with('{'))
        })
        .filter_map(|line| line.rsplit(' ').next()?.parse::<f64>().ok())
        .sum()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stage_and_a_tablet_get_in_while_a_crowd_and_slow_requests_fill_the_door()
-> anyhow::Result<()> {
    let bridge = start_bridge("door").await?;
    let (port, token) = (bridge.port, bridge.token.clone());
    let (stage_at, tablet_at) = ([127, 0, 0, 50], [127, 0, 0, 51]);
    // The show's own machines, before the crowd: a tablet with the token, and a stage page
    // that draws for more than 10 s.
    let (_, tablet) = time_to_first_frame(tablet_at, port, Role::Operator, Some(&token))
        .await
        .ok_or_else(|| anyhow::anyhow!("the tablet did not get in"))?;
    let (_, mut stage) = time_to_first_frame(stage_at, port, Role::Stage, None)
        .await
        .ok_or_else(|| anyhow::anyhow!("the stage did not get in"))?;
    let until = Instant::now() + Duration::from_secs(11);
    while Instant::now() < until {
        tokio::time::timeout(Duration::from_millis(500), stage.next())
            .await
            .ok();
    }

    let stop = Arc::new(AtomicBool::new(false));
    let (trickling, watching) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
    let mut attackers = Vec::new();
    for n in 0..700u32 {
        let local = [127, 0, 1, 1 + (n % 10) as u8];
        attackers.push(tokio::spawn(trickle(
            local,
            port,
            stop.clone(),
            trickling.clone(),
        )));
    }
    for n in 0..300u32 {
        let local = [127, 0, 2, 1 + (n % 10) as u8];
        attackers.push(tokio::spawn(crowd_watcher(
            local,
            port,
            stop.clone(),
            watching.clone(),
        )));
    }
    // Until the door is full for everyone else: a new machine is turned away.
    let deadline = Instant::now() + Duration::from_secs(30);
    let full = loop {
        tokio::time::sleep(Duration::from_millis(500)).await;
        let stranger = time_to_first_frame([127, 0, 3, 1], port, Role::Preview, None).await;
        if stranger.is_none() {
            break true;
        }
        if Instant::now() > deadline {
            break false;
        }
    };
    let held = (
        trickling.load(Ordering::Relaxed),
        watching.load(Ordering::Relaxed),
    );
    anyhow::ensure!(full, "the crowd never filled the door: {held:?} held");

    // Past the request-header time: the slow requests are closed and opened again, and the
    // door stays full for a new machine.
    // (The slow requests time out together and come back at once: a stranger may slip in
    // between, but not every time.)
    tokio::time::sleep(Duration::from_secs(6)).await;
    let mut strangers_refused = 0;
    for n in 0..5 {
        let stranger = time_to_first_frame([127, 0, 3, 2 + n], port, Role::Preview, None).await;
        strangers_refused += usize::from(stranger.is_none());
    }
    anyhow::ensure!(strangers_refused > 0, "the door was not full any more");
    // The stage page reloads, the tablet comes back from a Wi-Fi blip; the crowd takes the
    // places they leave.
    drop(stage);
    drop(tablet);
    tokio::time::sleep(Duration::from_secs(1)).await;
    let stage_back = time_to_first_frame(stage_at, port, Role::Stage, None).await;
    let tablet_back = time_to_first_frame(tablet_at, port, Role::Operator, Some(&token)).await;
    let metrics = get_from(tablet_at, port, "/metrics")
        .await
        .unwrap_or_default();
    stop.store(true, Ordering::Relaxed);
    for attacker in attackers {
        attacker.abort();
    }
    let figure = |family: &str| metric(&metrics, family);
    println!(
        "door: {} trickling and {} watching held; the stage back in {:?}, the tablet in {:?}; \
         {} connections open ({} in the reserve), {} refused, {} timed out, {} let into the reserve",
        held.0,
        held.1,
        stage_back.as_ref().map(|(t, _)| *t),
        tablet_back.as_ref().map(|(t, _)| *t),
        figure("kehastus_connections_open"),
        figure("kehastus_connections_open_in_reserve"),
        figure("kehastus_connections_refused_total"),
        figure("kehastus_connections_timed_out_total"),
        figure("kehastus_connections_reserve_admitted_total"),
    );
    let (stage_time, _) = stage_back.ok_or_else(|| anyhow::anyhow!("the stage was locked out"))?;
    let (tablet_time, _) =
        tablet_back.ok_or_else(|| anyhow::anyhow!("the tablet was locked out"))?;
    assert!(stage_time < Duration::from_secs(2), "stage: {stage_time:?}");
    assert!(
        tablet_time < Duration::from_secs(2),
        "tablet: {tablet_time:?}"
    );
    assert!(
        figure("kehastus_connections_refused_total") > 0.0,
        "{metrics}"
    );
    assert!(
        figure("kehastus_connections_timed_out_total") > 0.0,
        "{metrics}"
    );
    assert!(figure("kehastus_connections_reserve_admitted_total") >= 2.0);
    Ok(())
}
