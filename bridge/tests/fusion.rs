#![cfg(feature = "nodes")]
//! Issue 28's "done when", through the real binaries on loopback (Zenoh scouting off, explicit
//! endpoints on 127.0.0.x): three `kehastus node` processes replay the simulator's views of one
//! show (each sensor on its own clock, the wings' 200 ms ahead and behind), in step. The bridge,
//! fed by "Sensors (fused)", finds them; a calibration walk places the wings against the front;
//! the six performers of a 10 m stage come out as avatars, never one person twice; one node
//! killed blanks no frame and comes back with its place; a node with another show's key is
//! never heard.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use bridge::eval::multiview::{SimulatedNode, TEN_METRE_WIDENING, ten_metre_nodes, widen};
use bridge::node::wire::NodeKey;
use common::{Ws, client_from, command, free_port, node_command, start_bridge_with};
use futures_util::StreamExt as _;
use glam::{Quat, Vec3};
use shared::frame::{SlotState, StageFrame};
use shared::nodes::{FuseAgainStatus, NodesStatus, WalkAsk, WalkStatus};
use shared::protocol::{BridgeStatus, Message as _};
use shared::show::{Command, ShowState};
use shared::{JointId, Role, ServerMsg};
use tokio_tungstenite::tungstenite::Message;

/// Writes what `node` sends of the walk, and of the show, as two takes.
fn write_takes(dir: &Path, name: &str, node: &mut SimulatedNode) -> anyhow::Result<()> {
    let walk_frames = (bridge::source::demo::CALIBRATION_WALK_S * 30.0) as u64;
    let walk: Vec<_> = (0..walk_frames)
        .filter_map(|frame| node.walk_frame(frame, frame as i64 * 1_000_000 / 30))
        .collect();
    bridge::take::write(&dir.join(format!("walk-{name}.take")), &walk)?;
    let scene = bridge::source::demo::DemoScene::crossings(1);
    let show: Vec<_> = (0..bridge::source::demo::loop_frames())
        .filter_map(|frame| {
            let everyone = widen(&scene.everyone_at(frame), TEN_METRE_WIDENING);
            node.crowd_frame(frame, frame as i64 * 1_000_000 / 30, &everyone)
        })
        .collect();
    bridge::take::write(&dir.join(format!("show-{name}.take")), &show)?;
    Ok(())
}

/// `kehastus node` named `name` replaying `take` in step, calling the bridge at `bridge_at`,
/// saying its sensor sees what `node`'s does.
fn start_node(
    name: &str,
    key: &NodeKey,
    take: &Path,
    bridge_at: &str,
    node: &SimulatedNode,
) -> anyhow::Result<tokio::process::Child> {
    let view = format!(
        "{},0.5,{}",
        2.0 * node.sensor.half_fov_deg,
        node.sensor.range_m
    );
    Ok(node_command(name, &key.to_hex())
        .args([
            "--in-step",
            "--connect",
            bridge_at,
            "--view",
            &view,
            "--take",
        ])
        .arg(take)
        .spawn()?)
}

/// Each node's sensor as the dashboard hears of it, against the simulator's: its field of view
/// and range, and where it stands and looks on the stage (the front node's view, 1.5 m
/// downstage of the simulator's origin).
fn check_views(status: &NodesStatus, simulated: &[(&'static str, SimulatedNode)]) {
    for (name, node) in simulated {
        let report = status.nodes.iter().find(|n| n.name == *name);
        let view = report.and_then(|n| n.view);
        let on_stage = report.and_then(|n| n.on_stage);
        let (Some(view), Some(on_stage)) = (view, on_stage) else {
            panic!("{name}: no view or place in {status:?}");
        };
        let truth = node.sensor.stage_from_node;
        let want_at = glam::Vec2::new(truth.translation_m.x, truth.translation_m.z - 1.5);
        let want_facing = glam::Vec2::new(truth.yaw_rad.sin(), truth.yaw_rad.cos());
        let at = glam::Vec2::from_array(on_stage.position_m);
        let facing = glam::Vec2::from_array(on_stage.facing);
        println!(
            "node {name} on the map: {} {:.1}°, {}–{} m, at {at:.3} looking {facing:.3} \
             ({:.1} cm and {:.2}° from where it stands)",
            view.kind.label(),
            view.fov_deg,
            view.near_m,
            view.far_m,
            at.distance(want_at) * 100.0,
            facing.angle_to(want_facing).to_degrees().abs()
        );
        assert_eq!(view.far_m, node.sensor.range_m);
        assert!((view.fov_deg - 2.0 * node.sensor.half_fov_deg).abs() < 1e-4);
        assert!(at.distance(want_at) < 0.02, "{name}: {on_stage:?}");
        assert!(facing.angle_to(want_facing).abs() < 1f32.to_radians());
    }
}

/// What the operator's socket brings next: a frame, a status or a show.
enum Heard {
    Frame(Box<StageFrame>),
    Status(Box<BridgeStatus>),
    Show(Box<ShowState>),
}

async fn next(ws: &mut Ws, within: Duration) -> anyhow::Result<Heard> {
    let deadline = Instant::now() + within;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let message = tokio::time::timeout(left, ws.next())
            .await
            .map_err(|_| anyhow::anyhow!("nothing within {within:?}"))?;
        let Some(Ok(Message::Binary(bytes))) = message else {
            anyhow::ensure!(message.is_some(), "the bridge closed the socket");
            continue;
        };
        match ServerMsg::decode(&bytes) {
            Ok(ServerMsg::Frame(frame)) => return Ok(Heard::Frame(Box::new(frame))),
            Ok(ServerMsg::Status(status)) => return Ok(Heard::Status(Box::new(status))),
            Ok(ServerMsg::Show(show)) => return Ok(Heard::Show(show)),
            _ => {}
        }
    }
}

/// The first status within `within` whose nodes `check` accepts.
async fn status_where(
    ws: &mut Ws,
    within: Duration,
    check: impl Fn(&NodesStatus) -> bool,
) -> anyhow::Result<NodesStatus> {
    let deadline = Instant::now() + within;
    while Instant::now() < deadline {
        if let Heard::Status(status) = next(ws, within).await?
            && let Some(nodes) = status.nodes
            && check(&nodes)
        {
            return Ok(*nodes);
        }
    }
    anyhow::bail!("no such node status within {within:?}")
}

fn present(nodes: &NodesStatus, name: &str) -> bool {
    nodes
        .nodes
        .iter()
        .any(|n| n.name == name && n.present && n.frames_per_s > 20.0)
}

/// The visible avatars' hips.
fn visible_hips(frame: &StageFrame) -> Vec<Vec3> {
    frame
        .slots
        .iter()
        .filter(|s| s.state == SlotState::Tracked && s.visibility > 0.5)
        .filter_map(|s| s.joints.as_ref())
        .map(|j| j[JointId::SpineBase.index()].position_m)
        .collect()
}

/// Avatars the audience sees, tracked or held.
fn shown(frame: &StageFrame) -> usize {
    frame
        .slots
        .iter()
        .filter(|s| s.visibility > 0.5 && s.joints.is_some())
        .count()
}

/// What one frame shows against the truth.
struct AgainstTruth {
    /// Avatars showing a performer another avatar shows too.
    doubled: u64,
    /// Avatars near no performer.
    strays: u64,
    /// Performers whom one of the sensors still running sees, and saw 2.5 s ago (someone who
    /// has just come on may wait unseen for up to 2 s while the tracker tells who they are).
    seen: usize,
}

/// The nodes play in step with the clock: the show's moment now, less the way through the
/// link and the pipeline, is the truth the frame shows (the stage is the front node's view:
/// the truth 1.5 m further upstage). `running`: the sensors whose nodes run.
fn against_truth(
    frame: &StageFrame,
    scene: &bridge::source::demo::DemoScene,
    running: &[&SimulatedNode],
) -> AgainstTruth {
    let lap = bridge::source::demo::loop_frames() * 1_000_000 / 30;
    let now = bridge::time::unix_time_micros().saturating_sub(60_000) % lap;
    let everyone = widen(&scene.everyone_at(now * 30 / 1_000_000), TEN_METRE_WIDENING);
    let before = (now + lap - 2_500_000) % lap;
    let everyone_before = widen(
        &scene.everyone_at(before * 30 / 1_000_000),
        TEN_METRE_WIDENING,
    );
    let hips_of = |j: &[Vec3; JointId::COUNT]| j[JointId::SpineBase.index()];
    let mut whom = Vec::new();
    let mut strays = 0;
    for hips in visible_hips(frame) {
        let nearest = everyone
            .iter()
            .map(|(p, j, _)| (*p, (hips_of(j) - Vec3::new(0.0, 0.0, 1.5)).distance(hips)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match nearest {
            Some((p, d)) if d < 0.5 => whom.push(p),
            _ => strays += 1,
        }
    }
    let shown = whom.len();
    whom.sort_unstable();
    whom.dedup();
    AgainstTruth {
        doubled: (shown - whom.len()) as u64,
        strays,
        seen: everyone
            .iter()
            .filter(|(p, j, _)| {
                let in_view = |j: &[Vec3; JointId::COUNT]| {
                    running.iter().any(|n| n.sensor.sees_floor(hips_of(j)))
                };
                let was = everyone_before.iter().find(|(q, _, _)| q == p);
                in_view(j) && was.is_some_and(|(_, j, _)| in_view(j))
            })
            .count(),
    }
}

/// The take just recorded kept the three nodes' streams; fused again with the places now, it
/// is a new take of about as many frames as the fused one.
async fn fuse_the_take_again(operator: &mut Ws, data: &Path) -> anyhow::Result<()> {
    let listed = loop {
        if let Heard::Show(show) = next(operator, Duration::from_secs(10)).await?
            && let Some(take) = show.takes.iter().find(|t| !t.node_streams.is_empty())
        {
            break take.clone();
        }
    };
    println!(
        "recorded {}: {} frames, the streams of {:?}",
        listed.name, listed.frames, listed.node_streams
    );
    assert_eq!(listed.node_streams, ["front", "left", "right"]);
    let stem = listed.name.trim_end_matches(".take");
    for node in &listed.node_streams {
        let stream = bridge::take::read(&data.join(format!("takes/{stem}.nodes/{node}.take")))?;
        println!("  {node}'s stream: {} frames", stream.frames.len());
        // The left node was killed for the show's last six seconds.
        assert!(stream.frames.len() > 200, "{node}: {}", stream.frames.len());
    }
    let again = Command::FuseAgain {
        take: listed.name.clone(),
    };
    assert_eq!(command(operator, 6, again).await?, Ok(()));
    let started = Instant::now();
    let (new_take, frames) = loop {
        if let Heard::Show(show) = next(operator, Duration::from_secs(20)).await? {
            match &show.fuse_again {
                Some(FuseAgainStatus::Done {
                    new_take, frames, ..
                }) => break (new_take.clone(), *frames),
                Some(FuseAgainStatus::Failed { why, .. }) => anyhow::bail!("not fused: {why}"),
                _ => {}
            }
        }
    };
    println!(
        "fused again in {:.2} s: {new_take}, {frames} frames (the live fusion kept {})",
        started.elapsed().as_secs_f32(),
        listed.frames
    );
    let ratio = f64::from(frames) / f64::from(listed.frames);
    assert!(
        (0.85..1.15).contains(&ratio),
        "{frames} against {}",
        listed.frames
    );
    let again = bridge::take::read(&data.join("takes").join(&new_take))?;
    assert_eq!(again.frames.len(), frames as usize);
    // As many moments with a performer as live (which part of the show the nodes played, and
    // so how often nobody was in view, depends on the time of day).
    let live = bridge::take::read(&data.join("takes").join(&listed.name))?;
    let share = |frames: &[bridge::source::RawFrame]| {
        frames.iter().filter(|f| !f.bodies.is_empty()).count() as f64 / frames.len().max(1) as f64
    };
    println!(
        "frames with a performer: live {:.1} %, fused again {:.1} %",
        100.0 * share(&live.frames),
        100.0 * share(&again.frames)
    );
    assert!((share(&again.frames) - share(&live.frames)).abs() < 0.05);
    Ok(())
}

/// The walk calibration run from the operator's socket: 20 s against the front node, each
/// wing's place checked against where the simulator put it.
async fn walk_and_check(
    operator: &mut Ws,
    simulated: &[(&'static str, SimulatedNode)],
) -> anyhow::Result<()> {
    // The walk: 20 s, placed against the front node.
    let ask = WalkAsk {
        seconds: 20.0,
        reference: Some("front".to_owned()),
    };
    assert_eq!(
        command(operator, 1, Command::CalibrateNodes(ask)).await?,
        Ok(())
    );
    let walked = loop {
        if let Heard::Show(show) = next(operator, Duration::from_secs(35)).await?
            && let Some(WalkStatus::Done { .. } | WalkStatus::Failed(_)) = &show.node_walk
        {
            break show;
        }
    };
    println!("the walk: {:?}", walked.node_walk);
    let truth_front = simulated[0].1.stage_from_node();
    for (name, node) in &simulated[1..] {
        let placement = walked
            .nodes
            .placement(name)
            .ok_or_else(|| anyhow::anyhow!("{name} not placed: {:?}", walked.node_walk))?;
        let truth = node.stage_from_node();
        let yaw = truth.yaw_rad - truth_front.yaw_rad;
        let shift = Quat::from_rotation_y(-truth_front.yaw_rad)
            * (truth.translation_m - truth_front.translation_m);
        let far = Vec3::new(0.0, 1.0, -4.0);
        let want = Quat::from_rotation_y(yaw) * far + shift;
        let got = Quat::from_rotation_y(placement.yaw_deg.to_radians()) * far
            + Vec3::from_array(placement.offset_m);
        let yaw_error = (placement.yaw_deg.to_radians() - yaw)
            .sin()
            .abs()
            .asin()
            .to_degrees();
        let error_mm = got.distance(want) * 1000.0;
        println!(
            "node {name} placed across processes: yaw off {yaw_error:.2}°, a point 4 m out off \
             {error_mm:.1} mm, residual {:.1} mm",
            placement.residual_mm
        );
        assert!(yaw_error < 1.0 && error_mm < 20.0, "{name}: {placement:?}");
    }

    Ok(())
}

/// Sixteen seconds of the fused show from the operator's socket, the left node killed after ten,
/// each frame checked against the truth.
async fn watch_the_show(
    operator: &mut Ws,
    nodes: &mut [tokio::process::Child],
    simulated: &[(&'static str, SimulatedNode)],
) -> anyhow::Result<()> {
    // Ten seconds of the show, then the left node killed for six. Which part of the show the
    // nodes play depends on the clock: what the stage must show is taken from the truth.
    let mut most = 0usize;
    let mut most_seen = 0usize;
    let (mut frames, mut blank_while_seen) = (0u64, 0u64);
    let (mut doubled, mut strays) = (0u64, 0u64);
    let scene = bridge::source::demo::DemoScene::crossings(1);
    let mut killed_at = None;
    let show_started = Instant::now();
    while show_started.elapsed() < Duration::from_secs(16) {
        if killed_at.is_none() && show_started.elapsed() > Duration::from_secs(10) {
            nodes[1].kill().await.ok();
            killed_at = Some(Instant::now());
        }
        let running: Vec<&SimulatedNode> = simulated
            .iter()
            .filter(|(name, _)| killed_at.is_none() || *name != "left")
            .map(|(_, node)| node)
            .collect();
        if let Heard::Frame(frame) = next(operator, Duration::from_secs(2)).await? {
            frames += 1;
            let count = shown(&frame);
            let truth = against_truth(&frame, &scene, &running);
            most = most.max(count);
            most_seen = most_seen.max(truth.seen);
            doubled += truth.doubled;
            strays += truth.strays;
            if let Some(killed) = killed_at
                && count == 0
                && truth.seen > 0
            {
                blank_while_seen += 1;
                if blank_while_seen <= 3 {
                    println!(
                        "  blank {:.3} s after the kill though {} performers are in view",
                        killed.elapsed().as_secs_f32(),
                        truth.seen
                    );
                }
            }
        }
    }
    println!(
        "the fused show: {frames} frames, up to {most} avatars (up to {most_seen} performers in \
         the sensors' views); against the truth {doubled} avatar-frames showing someone another \
         avatar shows, {strays} near nobody; {blank_while_seen} frames without an avatar while \
         a running node saw someone, after the left node was killed"
    );
    assert!(
        most + 1 >= most_seen,
        "{most} avatars, {most_seen} performers in view"
    );
    assert!(
        doubled * 100 < frames,
        "{doubled} doubled avatar-frames in {frames}"
    );
    assert!(
        strays * 10 < frames,
        "{strays} stray avatar-frames in {frames}"
    );
    assert_eq!(blank_while_seen, 0, "{blank_while_seen} blank frames");
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn three_nodes_are_found_walked_fused_and_survive_one_lost() -> anyhow::Result<()> {
    let bridge_at = format!("tcp/127.0.0.6:{}", free_port([127, 0, 0, 6]));
    let bridge = start_bridge_with(
        "fusion",
        &["--nodes-listen", &bridge_at, "--nodes-no-scouting", "nodes"],
    )
    .await?;
    let key = NodeKey::of_show(&bridge.token);
    let takes = bridge.dir.join("simulated");
    std::fs::create_dir_all(&takes)?;
    let mut simulated = ten_metre_nodes();
    for (name, node) in &mut simulated {
        write_takes(&takes, name, node)?;
    }
    let mut operator = client_from(
        [127, 0, 0, 1],
        bridge.port,
        Role::Operator,
        Some(&bridge.token),
    )
    .await?;

    // Found, by name, each at its rate; the key shown to the token's dashboard.
    let started = Instant::now();
    let mut nodes = Vec::new();
    for (name, node) in &simulated {
        nodes.push(start_node(
            name,
            &key,
            &takes.join(format!("walk-{name}.take")),
            &bridge_at,
            node,
        )?);
    }
    // Another show's node on the same LAN.
    let _intruder = start_node(
        "intruder",
        &NodeKey::of_show("another-show-entirely"),
        &takes.join("walk-front.take"),
        &bridge_at,
        &simulated[0].1,
    )?;
    let found = status_where(&mut operator, Duration::from_secs(20), |n| {
        ["front", "left", "right"]
            .iter()
            .all(|name| present(n, name))
    })
    .await?;
    println!(
        "three nodes found in {:.2} s: {:?}",
        started.elapsed().as_secs_f32(),
        found
            .nodes
            .iter()
            .map(|n| (n.name.as_str(), n.frames_per_s, n.clock_offset_ms))
            .collect::<Vec<_>>()
    );
    assert_eq!(found.key.as_deref(), Some(key.to_hex().as_str()));
    assert!(!found.nodes.iter().any(|n| n.name == "intruder"));

    walk_and_check(&mut operator, &simulated).await?;

    // The show: the same nodes replaying their view of six performers.
    for node in &mut nodes {
        node.kill().await.ok();
    }
    nodes.clear();
    for (name, node) in &simulated {
        nodes.push(start_node(
            name,
            &key,
            &takes.join(format!("show-{name}.take")),
            &bridge_at,
            node,
        )?);
    }
    let placed = status_where(&mut operator, Duration::from_secs(20), |n| {
        ["front", "left", "right"]
            .iter()
            .all(|name| present(n, name))
            && n.nodes.iter().all(|node| node.view.is_some())
    })
    .await?;
    check_views(&placed, &simulated);
    // The show recorded, each node's own stream kept beside the fused take (the default).
    assert_eq!(
        command(&mut operator, 4, Command::StartRecording).await?,
        Ok(())
    );
    watch_the_show(&mut operator, &mut nodes, &simulated).await?;
    assert_eq!(
        command(&mut operator, 5, Command::StopRecording).await?,
        Ok(())
    );
    fuse_the_take_again(&mut operator, &bridge.dir).await?;
    let lost = status_where(&mut operator, Duration::from_secs(5), |n| {
        n.nodes
            .iter()
            .any(|node| node.name == "left" && !node.present)
    })
    .await?;
    assert!(
        lost.warnings
            .iter()
            .any(|w| w.to_string().contains("\"left\" lost")),
        "{lost:?}"
    );
    let restarted = Instant::now();
    nodes[1] = start_node(
        "left",
        &key,
        &takes.join("show-left.take"),
        &bridge_at,
        &simulated[1].1,
    )?;
    let back = status_where(&mut operator, Duration::from_secs(10), |n| {
        present(n, "left")
    })
    .await?;
    println!(
        "the left node back in {:.2} s, still placed: {:?}",
        restarted.elapsed().as_secs_f32(),
        back.nodes
            .iter()
            .find(|n| n.name == "left")
            .map(|n| n.placed)
    );
    assert!(
        back.nodes
            .iter()
            .any(|n| n.name == "left"
                && matches!(n.placed, shared::nodes::NodePlaced::Placed { .. }))
    );
    // Off the nodes and back: the link closes with the source and opens again on its endpoint.
    let demo = shared::source::SourceChoice::Demo { seed: 1 };
    assert_eq!(
        command(&mut operator, 2, Command::SetSource(demo)).await?,
        Ok(())
    );
    tokio::time::sleep(Duration::from_secs(1)).await;
    let nodes_again = Command::SetSource(shared::source::SourceChoice::Nodes);
    assert_eq!(command(&mut operator, 3, nodes_again).await?, Ok(()));
    let reopened = Instant::now();
    status_where(&mut operator, Duration::from_secs(15), |n| {
        ["front", "left", "right"]
            .iter()
            .all(|name| present(n, name))
    })
    .await?;
    println!(
        "the nodes heard again {:.2} s after the show chose them again",
        reopened.elapsed().as_secs_f32()
    );
    Ok(())
}
