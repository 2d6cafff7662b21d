#![cfg(feature = "nodes")]
//! Sensor nodes over real Zenoh sessions between processes on loopback (multicast scouting
//! off, explicit endpoints on 127.0.0.x): two `kehastus node` processes replaying the demo are
//! found by their presence and their frames arrive; a message forged without the key is
//! refused and counted; a node killed, or frozen (a pulled cable: no close, only silence), is
//! noticed gone within the lease, and comes back.

mod common;

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use bridge::node::link::{self, LinkOptions};
use bridge::node::receive::{Nodes, listen};
use bridge::node::wire::{self, NodeKey, NodeMessage};
use common::{free_port, node_command};

/// `kehastus node` named `name` replaying the demo, listening on `endpoint`.
fn start_node(name: &str, key: &NodeKey, endpoint: &str) -> anyhow::Result<tokio::process::Child> {
    Ok(node_command(name, &key.to_hex())
        .args(["--listen", endpoint])
        .spawn()?)
}

/// Waits up to `within` for `check` over the nodes' state.
async fn until(
    nodes: &Nodes,
    within: Duration,
    check: impl Fn(&BTreeMap<String, bridge::node::receive::NodeState>) -> bool,
) -> Option<Duration> {
    let started = Instant::now();
    while started.elapsed() < within {
        if check(&nodes.snapshot()) {
            return Some(started.elapsed());
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    None
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nodes_are_found_forgeries_refused_and_a_lost_node_noticed_and_back() -> anyhow::Result<()>
{
    let key = NodeKey::of_show("the-show-token-of-this-test");
    let left_at = format!("tcp/127.0.0.2:{}", free_port([127, 0, 0, 2]));
    let right_at = format!("tcp/127.0.0.3:{}", free_port([127, 0, 0, 3]));
    let left = start_node("left", &key, &left_at)?;
    let mut right = start_node("right", &key, &right_at)?;
    let nodes = Nodes::default();
    let bridge_at = format!("tcp/127.0.0.4:{}", free_port([127, 0, 0, 4]));
    let options = LinkOptions {
        listen: vec![bridge_at.clone()],
        connect: vec![left_at.clone(), right_at.clone()],
        scouting: false,
    };
    let listening = listen(&options, key.clone(), nodes.clone())
        .await
        .map_err(|why| anyhow::anyhow!("{why}"))?;
    let both = |n: &BTreeMap<String, bridge::node::receive::NodeState>| {
        ["left", "right"]
            .iter()
            .all(|name| n.get(*name).is_some_and(|s| s.present && s.frames >= 30))
    };
    let found = until(&nodes, Duration::from_secs(30), both).await;
    anyhow::ensure!(
        found.is_some(),
        "the nodes were not found: {:?}",
        nodes.snapshot().keys()
    );

    // The link's delay: the node's send time against the arrival, same clock on loopback.
    let mut delays_ms = Vec::new();
    let mut last_sequence = None;
    let deadline = Instant::now() + Duration::from_secs(3);
    while Instant::now() < deadline {
        if let Some(state) = nodes.snapshot().get("left")
            && let Some(bridge::node::receive::TimedFrame {
                message, arrived, ..
            }) = &state.newest
            && last_sequence != Some(message.sequence)
        {
            last_sequence = Some(message.sequence);
            let arrived_unix = bridge::time::unix_time_micros()
                .saturating_sub(arrived.elapsed().as_micros() as u64);
            delays_ms.push(arrived_unix.saturating_sub(message.sent_unix_micros) as f64 / 1e3);
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    delays_ms.sort_by(f64::total_cmp);
    let p = |q: f64| delays_ms[((delays_ms.len() - 1) as f64 * q) as usize];
    let (frames, lost) = nodes
        .snapshot()
        .get("left")
        .map_or((0, 0), |s| (s.frames, s.lost));

    // Someone on the LAN who knows the show's keys but not its node key.
    let forger = zenoh::open(
        link::config(&LinkOptions {
            listen: vec![],
            connect: vec![bridge_at.clone()],
            scouting: false,
        })
        .map_err(|why| anyhow::anyhow!("{why}"))?,
    )
    .await
    .map_err(|err| anyhow::anyhow!("{err}"))?;
    let wrong = NodeKey::of_show("not-the-show-token");
    let forged = wire::encode(
        &NodeMessage {
            node: "left".to_owned(),
            sequence: u64::MAX / 2,
            sent_unix_micros: 0,
            view: shared::nodes::NodeSensor::Replay.typical_view(),
            frame: bridge::source::demo::DemoScene::new(3).frame_at(10),
        },
        &wrong,
    )
    .map_err(|why| anyhow::anyhow!("{why}"))?;
    let refused_before = nodes.refused();
    let sent_at = Instant::now();
    while nodes.refused() < refused_before + 5 && sent_at.elapsed() < Duration::from_secs(10) {
        forger
            .put(link::bodies_key(&key, "left"), forged.clone())
            .await
            .map_err(|err| anyhow::anyhow!("{err}"))?;
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let refused = nodes.refused() - refused_before;
    let left_sequence = nodes
        .snapshot()
        .get("left")
        .and_then(|s| s.newest.as_ref().map(|f| f.message.sequence))
        .unwrap_or(0);
    forger.close().await.ok();

    // A node's PC fails: noticed within the lease; it comes back by itself.
    right.kill().await?;
    let gone = until(&nodes, Duration::from_secs(5), |n| {
        n.get("right").is_some_and(|s| !s.present)
    })
    .await;
    let _right = start_node("right", &key, &right_at)?;
    let frames_before = nodes.snapshot().get("right").map_or(0, |s| s.frames);
    let back = until(&nodes, Duration::from_secs(30), |n| {
        n.get("right")
            .is_some_and(|s| s.present && s.frames > frames_before + 10)
    })
    .await;
    // A node's PC freezes (or its cable is pulled): no close, only silence; the lease tells.
    let left_pid = left.id().unwrap_or(0).to_string();
    std::process::Command::new("kill")
        .args(["-STOP", &left_pid])
        .status()?;
    let frozen = until(&nodes, Duration::from_secs(5), |n| {
        n.get("left").is_some_and(|s| !s.present)
    })
    .await;
    std::process::Command::new("kill")
        .args(["-CONT", &left_pid])
        .status()?;
    let thawed_frames = nodes.snapshot().get("left").map_or(0, |s| s.frames);
    let thawed = until(&nodes, Duration::from_secs(30), |n| {
        n.get("left")
            .is_some_and(|s| s.present && s.frames > thawed_frames + 10)
    })
    .await;
    listening.close().await;
    println!("nodes: left frozen (SIGSTOP): gone after {frozen:?}; thawed: back after {thawed:?}");
    println!(
        "nodes: both found in {found:?}; left sent {frames} frames, {lost} lost; link delay p50 \
         {:.2} ms, p99 {:.2} ms ({} frames); {refused} forged messages refused; right killed: \
         gone after {gone:?}, back after {back:?}",
        p(0.5),
        p(0.99),
        delays_ms.len()
    );
    assert!(refused >= 5, "forged messages were not refused ({refused})");
    assert!(left_sequence < u64::MAX / 2, "a forged frame was taken");
    assert!(p(0.99) < 5.0, "link delay p99 {:.2} ms", p(0.99));
    let gone = gone.ok_or_else(|| anyhow::anyhow!("the killed node was never noticed gone"))?;
    assert!(gone < Duration::from_millis(1500), "noticed after {gone:?}");
    anyhow::ensure!(back.is_some(), "the node did not come back");
    let frozen = frozen.ok_or_else(|| anyhow::anyhow!("the frozen node was never noticed"))?;
    assert!(
        frozen < Duration::from_millis(2500),
        "a frozen node noticed after {frozen:?} (lease {} ms)",
        link::LEASE_MS
    );
    anyhow::ensure!(thawed.is_some(), "the frozen node did not come back");
    Ok(())
}
