//! Hostile clients against the real binary (issue 11): what an attacker on the same LAN, without
//! the token, can send. For each attack, bounded in count and time on loopback: the bridge's
//! peak resident memory (VmHWM of its process) stays bounded, a healthy watcher keeps about
//! 30 frames a second during and after, and the show is unchanged.

mod common;

use std::time::Duration;

use common::{
    Ws, lowest_rate_during, memory_mib, open_descriptors, start_bridge, watcher, watcher_from,
};
use futures_util::SinkExt as _;
use shared::protocol::{ClientHello, ClientStats, Message as _, PROTOCOL_VERSION};
use shared::{ClientMsg, Role};
use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;

/// A WebSocket upgrade by hand, then one binary frame claiming `len` bytes, sent whole.
async fn huge_frame(port: u16, len: usize) {
    let Ok(mut stream) = TcpStream::connect(("127.0.0.1", port)).await else {
        return;
    };
    let request = "GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
    if stream.write_all(request.as_bytes()).await.is_err() {
        return;
    }
    let mut response = [0u8; 1024];
    let _ = tokio::time::timeout(Duration::from_secs(5), stream.read(&mut response)).await;
    // A masked binary frame with a 64-bit length.
    let mut header = vec![0x82u8, 0x80 | 127];
    header.extend_from_slice(&(len as u64).to_be_bytes());
    header.extend_from_slice(&[1, 2, 3, 4]);
    if stream.write_all(&header).await.is_err() {
        return;
    }
    let chunk = vec![0x55u8; 1 << 20];
    let mut sent = 0;
    while sent < len {
        let n = chunk.len().min(len - sent);
        if stream.write_all(&chunk[..n]).await.is_err() {
            return; // Refused: the bridge closed the connection.
        }
        sent += n;
    }
    let _ = tokio::time::timeout(Duration::from_secs(5), stream.read(&mut response)).await;
}

/// A token-less `POST /api/models` with a body of `len` bytes.
async fn tokenless_upload(port: u16, len: usize) {
    let Ok(mut stream) = TcpStream::connect(("127.0.0.1", port)).await else {
        return;
    };
    let request = format!(
        "POST /api/models?name=big.glb HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: {len}\r\n\r\n"
    );
    if stream.write_all(request.as_bytes()).await.is_err() {
        return;
    }
    let chunk = vec![0u8; 1 << 20];
    let mut sent = 0;
    while sent < len {
        let n = chunk.len().min(len - sent);
        if stream.write_all(&chunk[..n]).await.is_err() {
            break;
        }
        sent += n;
    }
    let mut response = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(10), stream.read_to_end(&mut response)).await;
}

/// A watcher that reports a 60 kB "backend" name and keeps its connection.
async fn loud_watcher(port: u16, n: u8) -> Option<Ws> {
    // Each from its own address, as a hundred machines would be (one address may hold 64).
    let socket = tokio::net::TcpSocket::new_v4().ok()?;
    socket
        .bind(std::net::SocketAddr::from(([127, 0, 1, n], 0)))
        .ok()?;
    let stream = socket
        .connect(std::net::SocketAddr::from(([127, 0, 0, 1], port)))
        .await
        .ok()?;
    let (mut ws, _) = tokio_tungstenite::client_async(
        format!("ws://127.0.0.1:{port}/ws"),
        tokio_tungstenite::MaybeTlsStream::Plain(stream),
    )
    .await
    .ok()?;
    let hello = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role: Role::Preview,
        name: "loud".to_owned(),
        token: None,
    });
    ws.send(Message::Binary(hello.encode().into())).await.ok()?;
    let stats = ClientMsg::Stats(ClientStats {
        backend: Some("x".repeat(60_000)),
        ..ClientStats::default()
    });
    ws.send(Message::Binary(stats.encode().into())).await.ok()?;
    Some(ws)
}

/// The show as `/api/state` serves it, as text (to compare before and after).
async fn show_state(port: u16) -> String {
    common::http_get(port, "/api/state")
        .await
        .map(|(_, body)| body)
        .unwrap_or_default()
}

async fn healthz_bytes(port: u16) -> usize {
    let Ok(mut stream) = TcpStream::connect(("127.0.0.1", port)).await else {
        return 0;
    };
    let request = "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    stream.write_all(request.as_bytes()).await.ok();
    let mut response = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(10), stream.read_to_end(&mut response)).await;
    response.len()
}

#[tokio::test]
async fn hostile_clients_without_the_token_cannot_exhaust_the_bridge() -> anyhow::Result<()> {
    let mut bridge = start_bridge("attacks").await?;
    let port = bridge.port;
    let mut healthy = watcher(port).await?;
    let (base_peak, _) = memory_mib(bridge.pid);
    // The show once the bridge's first scan of its folders (beside the start) has listed the
    // built-in set: from then on nothing but a command changes it.
    let mut show_before = show_state(port).await;
    for _ in 0..100 {
        if show_before.contains("studio.glb") {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
        show_before = show_state(port).await;
    }
    assert!(show_before.contains("studio.glb"), "{show_before}");
    let mut report = Vec::new();

    // 1. Twenty connections each send one 16 MiB WebSocket frame.
    let frames = async {
        let attacks: Vec<_> = (0..20)
            .map(|_| tokio::spawn(huge_frame(port, 16 << 20)))
            .collect();
        for attack in attacks {
            attack.await.ok();
        }
    };
    let rate = lowest_rate_during(&mut healthy, frames).await;
    let (peak, _) = memory_mib(bridge.pid);
    report.push(format!(
        "16 MiB frames ×20: peak {peak:.0} MiB (from {base_peak:.0}), watcher ≥ {rate:.1}/s"
    ));
    let frames_growth = peak - base_peak;

    // 2. Eight token-less uploads of 60 MiB at once.
    let uploads = async {
        let attacks: Vec<_> = (0..8)
            .map(|_| tokio::spawn(tokenless_upload(port, 60 << 20)))
            .collect();
        for attack in attacks {
            attack.await.ok();
        }
    };
    let before_uploads = memory_mib(bridge.pid).0;
    let upload_rate = lowest_rate_during(&mut healthy, uploads).await;
    let (peak, _) = memory_mib(bridge.pid);
    report.push(format!(
        "token-less 60 MiB uploads ×8: peak {peak:.0} MiB, watcher ≥ {upload_rate:.1}/s"
    ));
    let uploads_growth = peak - before_uploads;

    // 3. A hundred watchers each report a 60 kB backend name.
    let mut loud = Vec::new();
    for n in 1..=100 {
        if let Some(ws) = loud_watcher(port, n).await {
            loud.push(ws);
        }
    }
    assert_eq!(loud.len(), 100, "not every loud watcher got in");
    tokio::time::sleep(Duration::from_millis(500)).await;
    let health = healthz_bytes(port).await;
    report.push(format!(
        "100 watchers with 60 kB names: /healthz {health} bytes"
    ));
    drop(loud);

    let after = lowest_rate_during(&mut healthy, tokio::time::sleep(Duration::from_secs(3))).await;
    report.push(format!("after: watcher ≥ {after:.1}/s"));
    println!("hostile clients: {}", report.join("; "));
    let show_after = show_state(port).await;
    bridge.child.kill().await.ok();
    assert_eq!(show_after, show_before, "the show changed");

    assert!(
        frames_growth < 64.0,
        "16 MiB frames grew the bridge by {frames_growth:.0} MiB"
    );
    assert!(
        uploads_growth < 64.0,
        "token-less uploads grew the bridge by {uploads_growth:.0} MiB"
    );
    assert!(
        health > 0 && health < 64 * 1024,
        "/healthz is {health} bytes"
    );
    for (what, rate) in [("frames", rate), ("uploads", upload_rate), ("after", after)] {
        assert!(
            rate > 20.0,
            "the healthy watcher fell to {rate:.1} frames/s ({what})"
        );
    }
    Ok(())
}

#[tokio::test]
async fn a_flood_of_connections_and_garbage_locks_no_one_out_and_fills_no_log() -> anyhow::Result<()>
{
    let mut bridge = start_bridge("flood").await?;
    let port = bridge.port;
    let descriptors_before = open_descriptors(bridge.pid);
    // Three hundred idle connections from one address: the door keeps 64 of them.
    let mut idle = Vec::new();
    for _ in 0..300 {
        if let Ok(stream) = TcpStream::connect(("127.0.0.1", port)).await {
            idle.push(stream);
        }
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let descriptors = open_descriptors(bridge.pid);
    // Another machine still gets in, and gets the stream.
    let mut other = watcher_from([127, 0, 0, 2], port).await?;
    let rate = lowest_rate_during(&mut other, tokio::time::sleep(Duration::from_secs(2))).await;
    drop(idle);

    // One client sends a thousand messages that are not protocol: a few log lines.
    let lines_before = bridge.output.lines();
    let mut noisy = watcher_from([127, 0, 0, 3], port).await?;
    for _ in 0..1000 {
        noisy.send(Message::Binary(vec![0u8; 64].into())).await?;
    }
    let still = lowest_rate_during(&mut noisy, tokio::time::sleep(Duration::from_secs(1))).await;
    let logged = bridge.output.lines() - lines_before;
    println!(
        "flood: 300 idle connections from one address held {} descriptors (from {descriptors_before}); \
         another machine got ≥ {rate:.1} frames/s; 1000 bad messages made {logged} log lines, the \
         noisy client still got ≥ {still:.1}/s",
        descriptors - descriptors_before
    );
    bridge.child.kill().await.ok();
    assert!(
        descriptors < descriptors_before + 80,
        "{descriptors} descriptors open"
    );
    assert!(rate > 20.0, "another machine got {rate:.1} frames/s");
    assert!(logged < 20, "1000 bad messages made {logged} log lines");
    Ok(())
}

/// `nodes` nodes drawing one mesh of `vertices` vertices, side by side or each the child of the
/// one before (`chain`): the shapes of the hostile models.
fn hostile_model(nodes: usize, vertices: usize, chain: bool) -> Vec<u8> {
    let bin = vec![0u8; vertices * 12];
    let node_list: Vec<serde_json::Value> = (0..nodes)
        .map(|i| {
            let mut node = serde_json::json!({"mesh": 0});
            if chain && i + 1 < nodes {
                node["children"] = serde_json::json!([i + 1]);
            }
            node
        })
        .collect();
    let roots: Vec<usize> = if chain { vec![0] } else { (0..nodes).collect() };
    shared::avatar::mannequin::glb_bytes(
        &serde_json::json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": roots}],
            "nodes": node_list,
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": vertices,
                           "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [0.0, 0.0, 0.0]}],
            "bufferViews": [{"buffer": 0, "byteLength": bin.len()}],
            "buffers": [{"byteLength": bin.len()}]
        }),
        &bin,
    )
}

/// An upload with the token: the status code and the body.
async fn upload(port: u16, token: &str, name: &str, body: &[u8]) -> anyhow::Result<(u16, String)> {
    let head = format!(
        "POST /api/models?name={name} HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer \
         {token}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    common::http(port, &head, body, Duration::from_secs(60)).await
}

/// The models of the issue, uploaded by an operator with the token (an unlucky technician, or a
/// file from the internet): each refused with its reason, the bridge's memory bounded, the
/// stage's frames and every other operator's commands never waiting for the check.
#[tokio::test]
async fn hostile_models_are_refused_and_nothing_waits_for_their_check() -> anyhow::Result<()> {
    let mut bridge = start_bridge("models").await?;
    let (port, token) = (bridge.port, bridge.token.clone());
    let mut healthy = watcher(port).await?;
    let mut operator =
        common::client_from([127, 0, 0, 3], port, Role::Operator, Some(&token)).await?;
    let models = [
        // 3 000 nodes drawing one mesh of 1 000 vertices: 3 million drawn, from a 12 kB file.
        (
            "instanced",
            hostile_model(3_000, 1_000, false),
            "vertices drawn",
        ),
        // 30 000 nodes in a chain.
        ("chain", hostile_model(30_000, 3, true), "30000 nodes"),
        // The largest a check reads: 1.9 million vertices (22 MB), no skeleton.
        ("big", hostile_model(1, 1_900_000, false), "humanoid"),
    ];
    let mut report = Vec::new();
    let mut id: u32 = 100;
    for (name, bytes, reason) in models {
        let (before_peak, _) = memory_mib(bridge.pid);
        let size = bytes.len();
        let started = std::time::Instant::now();
        let uploading = tokio::spawn({
            let (token, file) = (token.clone(), format!("{name}.glb"));
            async move {
                let answer = upload(port, &token, &file, &bytes).await;
                (answer, started.elapsed().as_secs_f64())
            }
        });
        // Another operator changes the show all the while: each reply's wait, while the check
        // was still running.
        let mut waits = Vec::new();
        let mut refused = Vec::new();
        let rate = lowest_rate_during(&mut healthy, async {
            while !uploading.is_finished() {
                id += 1;
                let sent = std::time::Instant::now();
                let command = shared::show::Command::SetVisible {
                    slot: 4,
                    visible: id.is_multiple_of(2),
                };
                match common::command(&mut operator, id, command).await {
                    Ok(Ok(())) => {}
                    other => refused.push(format!("{other:?}")),
                }
                if !uploading.is_finished() {
                    waits.push(sent.elapsed().as_secs_f64());
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        })
        .await;
        let (answer, took) = uploading.await?;
        let (status, body) = answer?;
        let (peak, _) = memory_mib(bridge.pid);
        let longest_wait = waits.iter().copied().fold(0.0, f64::max);
        report.push(format!(
            "{name} ({size} bytes): {status} in {took:.2} s, peak {peak:.0} MiB (from \
             {before_peak:.0}), watcher ≥ {rate:.1}/s, {} commands answered meanwhile, the \
             longest in {longest_wait:.3} s",
            waits.len()
        ));
        assert_eq!(status, 422, "{name}: {body}");
        assert!(body.contains(reason), "{name}: {body}");
        assert!(refused.is_empty(), "{name}: commands refused: {refused:?}");
        assert!(
            rate > 20.0,
            "{name}: the watcher fell to {rate:.1} frames/s"
        );
        assert!(
            peak < before_peak.max(64.0) + 256.0,
            "{name}: peak {peak:.0} MiB"
        );
    }
    println!("hostile models: {}", report.join("; "));
    let listed = common::api_state(port).await?;
    assert!(
        listed.models.is_empty(),
        "a refused model was kept: {:?}",
        listed.models
    );
    bridge.child.kill().await.ok();
    Ok(())
}
