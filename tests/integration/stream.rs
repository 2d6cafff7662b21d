//! Frames reach every client at the sensor's rate, in order, and a client that stops reading
//! slows nobody else.

use std::time::{Duration, Instant};

use futures_util::StreamExt as _;
use integration_tests::{connect_as, next_msg, spawn_bridge};
use shared::protocol::{ClientHello, Message as _, PROTOCOL_VERSION};
use shared::{ClientMsg, Role, ServerMsg};
use tokio_tungstenite::tungstenite::Message;

/// Receives frames for `duration`; returns their sequence numbers and arrival times.
async fn collect_frames(
    ws: &mut integration_tests::Ws,
    duration: Duration,
) -> anyhow::Result<Vec<(u64, Instant)>> {
    let start = Instant::now();
    let mut frames = Vec::new();
    while start.elapsed() < duration {
        if let ServerMsg::Frame(frame) = next_msg(ws).await? {
            assert_eq!(frame.slots.len(), shared::SLOT_COUNT);
            frames.push((frame.seq, Instant::now()));
        }
    }
    Ok(frames)
}

fn rate_hz(frames: &[(u64, Instant)]) -> f64 {
    let (Some(first), Some(last)) = (frames.first(), frames.last()) else {
        return 0.0;
    };
    (frames.len() - 1) as f64 / last.1.duration_since(first.1).as_secs_f64()
}

#[tokio::test]
async fn binary_clients_get_30_hz_of_increasing_frames_with_the_demo_performers()
-> anyhow::Result<()> {
    let bridge = spawn_bridge().await?;
    let mut ws = connect_as(bridge.local_addr(), Role::Stage).await?;
    let frames = collect_frames(&mut ws, Duration::from_secs(2)).await?;
    let rate = rate_hz(&frames);
    assert!((25.0..36.0).contains(&rate), "{rate:.1} Hz");
    assert!(
        frames.windows(2).all(|w| w[1].0 > w[0].0),
        "sequence numbers must increase"
    );

    // The demo's performers are on stage, in the lowest slots, in stage space.
    let ServerMsg::Frame(frame) = next_msg(&mut ws).await? else {
        anyhow::bail!("expected a frame");
    };
    let occupied: Vec<_> = frame.slots.iter().filter(|s| s.joints.is_some()).collect();
    assert!(occupied.len() >= 2, "{} performers", occupied.len());
    assert!(frame.slots[0].state.is_tracking() && frame.slots[1].state.is_tracking());
    for slot in occupied {
        let head = slot.joint(shared::JointId::Head).map(|j| j.position_m);
        let head = head.unwrap_or_default();
        assert!(
            (1.3..1.9).contains(&head.y) && head.z < -0.5,
            "head at {head}"
        );
    }
    bridge.shutdown().await
}

#[tokio::test]
async fn json_clients_get_the_same_frames_as_text() -> anyhow::Result<()> {
    let bridge = spawn_bridge().await?;
    let mut ws = integration_tests::connect(bridge.local_addr(), "?format=json").await?;
    let Some(Ok(Message::Text(hello))) = ws.next().await else {
        anyhow::bail!("the JSON client's first message was not text");
    };
    assert!(matches!(ServerMsg::from_json(&hello)?, ServerMsg::Hello(_)));
    let msg = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role: Role::Other,
        name: "json test".to_owned(),
        token: None,
    });
    futures_util::SinkExt::send(&mut ws, Message::Text(msg.to_json().into())).await?;
    let frames = collect_frames(&mut ws, Duration::from_secs(1)).await?;
    assert!(frames.len() >= 20, "{} frames in 1 s", frames.len());
    bridge.shutdown().await
}

#[tokio::test]
async fn a_client_that_stops_reading_skips_frames_and_slows_nobody() -> anyhow::Result<()> {
    let bridge = spawn_bridge().await?;
    let addr = bridge.local_addr();
    // The stalled client says Hello and then never reads again; its window fills at once.
    let stalled = integration_tests::connect_with_small_buffer(addr, Role::Preview).await?;
    let mut healthy = connect_as(addr, Role::Stage).await?;
    let frames = collect_frames(&mut healthy, Duration::from_secs(4)).await?;
    let rate = rate_hz(&frames);
    let worst_gap = frames
        .windows(2)
        .map(|w| w[1].1.duration_since(w[0].1))
        .max()
        .unwrap_or_default();
    // Were the hub to wait for the stalled client, the healthy one would get nothing once the
    // stalled window is full; the bounds leave room for a loaded CI machine.
    assert!(rate > 20.0, "healthy client got {rate:.1} Hz");
    assert!(
        worst_gap < Duration::from_millis(500),
        "a {worst_gap:?} gap"
    );
    // And the bridge did not queue for the stalled client: once it reads again it gets a few
    // frames its small buffers held, then jumps to the newest, having skipped the rest.
    let mut stalled = stalled;
    let resumed = collect_frames(&mut stalled, Duration::from_secs(1)).await?;
    let biggest_jump = resumed
        .windows(2)
        .map(|w| w[1].0 - w[0].0)
        .max()
        .unwrap_or(0);
    let last_healthy = frames.last().map_or(0, |f| f.0);
    let last_stalled = resumed.last().map_or(0, |f| f.0);
    assert!(
        biggest_jump > 30,
        "no skip after the stall: {:?}",
        resumed.iter().map(|f| f.0).collect::<Vec<_>>()
    );
    assert!(
        last_stalled >= last_healthy,
        "the stalled client is still behind"
    );
    bridge.shutdown().await
}

#[tokio::test]
async fn health_check_reports_the_stream() -> anyhow::Result<()> {
    let bridge = spawn_bridge().await?;
    let _client = connect_as(bridge.local_addr(), Role::Operator).await?;
    // Until the client is registered and frames flow: polled, not slept for.
    let url = format!("http://{}/healthz", bridge.local_addr());
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    let health = loop {
        let (_, body) = integration_tests::http("GET", &url, &[], &[]).await?;
        let health: serde_json::Value = serde_json::from_str(&body)?;
        let ready = health["seq"].as_u64().unwrap_or(0) > 5 && health["clients_total"] == 1;
        if ready || tokio::time::Instant::now() >= deadline {
            break health;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(health["status"], "ok", "{health}");
    assert_eq!(health["source"], "demo");
    assert!(health["seq"].as_u64().unwrap_or(0) > 5, "{health}");
    assert_eq!(health["clients_total"], 1, "{health}");
    // The count, not the list: what clients say of themselves is the dashboards' (with the
    // token), not a watchdog's.
    assert!(health.get("clients").is_none(), "{health}");
    bridge.shutdown().await
}
