//! The webcam source through the real binary (issue 10): camera clients on loopback send
//! BlazePose bodies as a camera page does, and the stage's stream shows them as performers.
//! What the page itself does (the camera, BlazePose) is tested in headless Chromium.

mod common;

use std::time::{Duration, Instant};

use bridge::source::camera::example::standing;
use bridge::source::camera::placement::View;
use common::{Ws, client_from, command, start_bridge, watcher};
use futures_util::{SinkExt as _, StreamExt as _};
use shared::camera::{CameraMount, CameraPose, landmark as lm};
use shared::frame::{SlotState, StageFrame};
use shared::protocol::Message as _;
use shared::show::Command;
use shared::source::SourceChoice;
use shared::{ClientMsg, JointId, Role, ServerMsg};
use tokio_tungstenite::tungstenite::Message;

async fn send(ws: &mut Ws, pose: &CameraPose) -> anyhow::Result<()> {
    let message = ClientMsg::Camera(pose.clone());
    ws.send(Message::Binary(message.encode().into())).await?;
    Ok(())
}

/// The next frame on `ws` for which `check` holds, within 10 s.
async fn frame_where(
    ws: &mut Ws,
    check: impl Fn(&StageFrame) -> bool,
) -> anyhow::Result<StageFrame> {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let message = tokio::time::timeout(left, ws.next())
            .await
            .map_err(|_| anyhow::anyhow!("no such frame within 10 s"))?;
        if let Some(Ok(Message::Binary(bytes))) = message
            && let Ok(ServerMsg::Frame(frame)) = ServerMsg::decode(&bytes)
            && check(&frame)
        {
            return Ok(frame);
        }
    }
}

fn tracked(frame: &StageFrame) -> usize {
    frame
        .slots
        .iter()
        .filter(|s| s.state == SlotState::Tracked)
        .count()
}

#[tokio::test]
async fn camera_pages_with_the_token_put_their_performer_on_stage() -> anyhow::Result<()> {
    let mut bridge = start_bridge("camera").await?;
    let (port, token) = (bridge.port, bridge.token.clone());
    let mount = CameraMount {
        height_m: 1.2,
        tilt_down_deg: 0.0,
        vertical_fov_deg: 50.0,
    };
    let view = View {
        mount,
        aspect: 4.0 / 3.0,
    };
    let mut operator = client_from([127, 0, 0, 1], port, Role::Operator, Some(&token)).await?;
    let reply = command(
        &mut operator,
        1,
        Command::SetSource(SourceChoice::Cameras {
            mount,
            slots: Default::default(),
        }),
    )
    .await?;
    assert_eq!(reply, Ok(()));
    let mut stage = watcher(port).await?;
    // The demo's performers are gone: nobody tracked until a camera sends.
    frame_where(&mut stage, |f| tracked(f) == 0).await?;

    // A camera without the token: told so, and its pictures change nothing.
    let mut stranger = client_from([127, 0, 0, 2], port, Role::Camera, None).await?;
    let note = loop {
        let Some(Ok(Message::Binary(bytes))) = stranger.next().await else {
            anyhow::bail!("no welcome");
        };
        if let Ok(ServerMsg::Access { note, .. }) = ServerMsg::decode(&bytes) {
            break note.unwrap_or_default();
        }
    };
    assert!(note.contains("not used"), "{note}");
    for _ in 0..20 {
        send(&mut stranger, &standing(&view, 2.0)).await?;
        tokio::time::sleep(Duration::from_millis(33)).await;
    }
    let frame = frame_where(&mut stage, |_| true).await?;
    assert_eq!(
        tracked(&frame),
        0,
        "a camera without the token fed the stage"
    );

    // A camera with the token: a performer 2 m out, hips 0.94 m up.
    let mut camera = client_from([127, 0, 0, 3], port, Role::Camera, Some(&token)).await?;
    let sending = tokio::spawn(async move {
        // Bad pictures among good ones are refused, and the stream goes on.
        let mut broken = standing(&view, 2.0);
        broken.landmarks[lm::LEFT_KNEE].world_m[1] = f32::NAN;
        let mut short = standing(&view, 2.0);
        short.landmarks.truncate(17);
        for n in 0..150 {
            let pose = match n % 10 {
                3 => broken.clone(),
                6 => short.clone(),
                _ => standing(&view, 2.0),
            };
            if send(&mut camera, &pose).await.is_err() {
                break;
            }
            tokio::time::sleep(Duration::from_millis(33)).await;
        }
        camera
    });
    let frame = frame_where(&mut stage, |f| tracked(f) == 1).await?;
    let slot = frame
        .slots
        .iter()
        .find(|s| s.state == SlotState::Tracked)
        .ok_or_else(|| anyhow::anyhow!("no tracked slot"))?;
    let joints = slot.joints.ok_or_else(|| anyhow::anyhow!("no joints"))?;
    let hips = joints[JointId::SpineBase.index()].position_m;
    let head = joints[JointId::Head.index()].position_m;
    println!("camera performer: hips at {hips}, head at {head}");
    assert!((hips.y - 0.94).abs() < 0.05, "hips at {hips}");
    assert!((hips.z.abs() - 2.0).abs() < 0.1, "hips at {hips}");
    assert!(head.y > 1.5, "head at {head}");
    // Still one performer after the bad pictures.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let later = frame_where(&mut stage, |_| true).await?;
    assert_eq!(tracked(&later), 1, "{later:?}");
    let mut camera = sending.await?;
    // The camera closes: its performer leaves the stage.
    camera.close(None).await.ok();
    drop(camera);
    frame_where(&mut stage, |f| tracked(f) == 0).await?;
    bridge.child.kill().await.ok();
    Ok(())
}

/// The "stand still for 3 s" helper through the real binary: a camera sends a person standing
/// still on a mark; the operator's guessed tilt and field of view are replaced by measured
/// ones, and every client sees the result in the show.
#[tokio::test]
async fn a_person_standing_still_on_a_mark_measures_the_cameras() -> anyhow::Result<()> {
    use shared::camera::{MeasureStatus, MountMeasure};
    let bridge = start_bridge("camera-measure").await?;
    let (port, token) = (bridge.port, bridge.token.clone());
    // The camera as it is: level, 50° of view. The operator guessed 20° down and 70°.
    let truth = View {
        mount: CameraMount {
            height_m: 1.1,
            tilt_down_deg: 0.0,
            vertical_fov_deg: 50.0,
        },
        aspect: 16.0 / 9.0,
    };
    let guessed = CameraMount {
        tilt_down_deg: 20.0,
        vertical_fov_deg: 70.0,
        ..truth.mount
    };
    let mut operator = client_from([127, 0, 0, 1], port, Role::Operator, Some(&token)).await?;
    let ask = MountMeasure {
        // The standing body's eyes are 1.60 m up: a 1.71 m person.
        person_height_m: 1.71,
        distance_m: 3.0,
    };
    let refused = command(&mut operator, 1, Command::MeasureCameras(ask)).await?;
    assert!(
        refused
            .as_ref()
            .is_err_and(|why| why.contains("use the cameras first")),
        "{refused:?}"
    );
    let chosen = SourceChoice::Cameras {
        mount: guessed,
        slots: Default::default(),
    };
    assert_eq!(
        command(&mut operator, 2, Command::SetSource(chosen)).await?,
        Ok(())
    );
    let mut camera = client_from([127, 0, 0, 3], port, Role::Camera, Some(&token)).await?;
    let still = standing(&truth, 3.0);
    let sending = tokio::spawn(async move {
        for _ in 0..150 {
            if send(&mut camera, &still).await.is_err() {
                break;
            }
            tokio::time::sleep(Duration::from_millis(40)).await;
        }
    });
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(
        command(&mut operator, 3, Command::MeasureCameras(ask)).await?,
        Ok(())
    );
    let state = common::api_state(port).await?;
    assert_eq!(state.camera_measure, Some(MeasureStatus::Measuring));
    let deadline = Instant::now() + Duration::from_secs(10);
    let state = loop {
        let state = common::api_state(port).await?;
        if state.camera_measure != Some(MeasureStatus::Measuring) {
            break state;
        }
        anyhow::ensure!(Instant::now() < deadline, "still measuring after 10 s");
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    sending.abort();
    let Some(MeasureStatus::Measured(measured)) = state.camera_measure else {
        anyhow::bail!("not measured: {:?}", state.camera_measure);
    };
    println!(
        "measured {measured:?} (truth {:?}, guessed {guessed:?})",
        truth.mount
    );
    assert_eq!(
        state.source,
        SourceChoice::Cameras {
            mount: measured,
            slots: Default::default()
        }
    );
    assert!(
        measured.tilt_down_deg.abs() < 1.0 && (measured.vertical_fov_deg - 50.0).abs() < 1.0,
        "{measured:?}"
    );
    Ok(())
}

/// The operator puts the camera page "right" on slot 5: its performer is there, the other
/// camera's is where the tracker puts it (the lowest free slot), and both stay when the
/// pictures go on.
#[tokio::test]
async fn the_operator_chooses_which_camera_feeds_which_slot() -> anyhow::Result<()> {
    let bridge = start_bridge("camera-slots").await?;
    let (port, token) = (bridge.port, bridge.token.clone());
    let mount = CameraMount {
        height_m: 1.2,
        tilt_down_deg: 0.0,
        vertical_fov_deg: 50.0,
    };
    let view = View {
        mount,
        aspect: 4.0 / 3.0,
    };
    let mut operator = client_from([127, 0, 0, 1], port, Role::Operator, Some(&token)).await?;
    let mut slots: shared::camera::CameraSlots = Default::default();
    slots[4] = Some("right".to_owned());
    let chosen = SourceChoice::Cameras { mount, slots };
    assert_eq!(
        command(&mut operator, 1, Command::SetSource(chosen)).await?,
        Ok(())
    );
    let mut stage = watcher(port).await?;
    let mut senders = Vec::new();
    for (local, name, distance_m) in [
        ([127, 0, 0, 3], "left", 2.0),
        ([127, 0, 0, 4], "right", 4.0),
    ] {
        let mut camera =
            common::client_named(local, port, Role::Camera, Some(&token), name).await?;
        let pose = standing(&view, distance_m);
        senders.push(tokio::spawn(async move {
            for _ in 0..120 {
                if send(&mut camera, &pose).await.is_err() {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(33)).await;
            }
        }));
    }
    let frame = frame_where(&mut stage, |f| tracked(f) == 2).await?;
    let out_m = |slot: usize| {
        frame.slots[slot]
            .joints
            .map(|j| j[JointId::SpineBase.index()].position_m.z.abs())
    };
    println!("slot 1 at {:?} m, slot 5 at {:?} m", out_m(0), out_m(4));
    assert_eq!(frame.slots[4].state, SlotState::Tracked, "{frame:?}");
    assert!(
        out_m(4).is_some_and(|z| (z - 4.0).abs() < 0.2),
        "slot 5: {:?}",
        out_m(4)
    );
    assert!(
        out_m(0).is_some_and(|z| (z - 2.0).abs() < 0.2),
        "slot 1: {:?}",
        out_m(0)
    );
    // Two seconds on: the same two slots.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let later = frame_where(&mut stage, |_| true).await?;
    assert_eq!(
        (later.slots[0].state, later.slots[4].state),
        (SlotState::Tracked, SlotState::Tracked)
    );
    for sender in senders {
        sender.abort();
    }
    Ok(())
}

/// The page learns the bridge's clock from pings (answered about five a second, no more), and
/// stamps its pictures with it; the dashboard then shows how old a camera's pictures are when
/// they arrive.
#[tokio::test]
async fn pictures_stamped_with_the_bridges_clock_show_their_age_on_the_dashboard()
-> anyhow::Result<()> {
    use shared::protocol::ClientStats;
    let bridge = start_bridge("camera-clock").await?;
    let (port, token) = (bridge.port, bridge.token.clone());
    let unix_micros = || {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_micros() as u64)
            .unwrap_or(0)
    };
    let mut camera =
        common::client_named([127, 0, 0, 3], port, Role::Camera, Some(&token), "door").await?;
    // Three pings at once: one answer, with the bridge's clock.
    for sent_micros in [1, 2, 3] {
        let ping = ClientMsg::Ping { sent_micros };
        camera.send(Message::Binary(ping.encode().into())).await?;
    }
    let mut pongs = Vec::new();
    let until = Instant::now() + Duration::from_secs(1);
    while let Ok(Some(Ok(message))) = tokio::time::timeout(
        until.saturating_duration_since(Instant::now()),
        camera.next(),
    )
    .await
    {
        if let Message::Binary(bytes) = message
            && let Ok(ServerMsg::Pong {
                sent_micros,
                bridge_micros,
            }) = ServerMsg::decode(&bytes)
        {
            pongs.push((sent_micros, bridge_micros));
        }
    }
    assert_eq!(pongs.len(), 1, "{pongs:?}");
    assert_eq!(pongs[0].0, 1);
    assert!(pongs[0].1.abs_diff(unix_micros()) < 2_000_000, "{pongs:?}");

    // A picture taken 80 ms ago on the bridge's clock, then the page's figures.
    let view = View {
        mount: CameraMount::default(),
        aspect: 16.0 / 9.0,
    };
    let pose = CameraPose {
        t_micros: unix_micros() - 80_000,
        ..standing(&view, 2.5)
    };
    send(&mut camera, &pose).await?;
    let stats = ClientMsg::Stats(ClientStats {
        frames_drawn_per_s: 12.0,
        ..ClientStats::default()
    });
    camera.send(Message::Binary(stats.encode().into())).await?;
    let mut operator = client_from([127, 0, 0, 1], port, Role::Operator, Some(&token)).await?;
    let deadline = Instant::now() + Duration::from_secs(5);
    let age_ms = loop {
        anyhow::ensure!(Instant::now() < deadline, "no status with the camera's age");
        let Some(Ok(Message::Binary(bytes))) = operator.next().await else {
            continue;
        };
        if let Ok(ServerMsg::Status(status)) = ServerMsg::decode(&bytes)
            && let Some(age) = status
                .clients
                .iter()
                .find(|c| c.name == "door")
                .and_then(|c| c.stats.as_ref())
                .map(|s| s.newest_frame_age_ms)
        {
            break age;
        }
    };
    println!("a picture taken 80 ms before it was sent: {age_ms:.1} ms old on arrival");
    assert!((80.0..300.0).contains(&age_ms), "{age_ms}");
    Ok(())
}

/// The stream's frame rate over `seconds`, as a watcher sees it: frames numbered between the
/// first and the last it got, over the bridge's time between them (a watcher that reads late
/// in a busy test process neither adds nor loses frames this way).
async fn frame_rate(ws: &mut Ws, seconds: f64) -> f64 {
    let start = Instant::now();
    let mut first: Option<(u64, u64)> = None;
    let mut last = (0, 0);
    while start.elapsed().as_secs_f64() < seconds {
        let left = Duration::from_secs_f64(seconds).saturating_sub(start.elapsed());
        if let Ok(Some(Ok(Message::Binary(bytes)))) = tokio::time::timeout(left, ws.next()).await
            && let Ok(ServerMsg::Frame(frame)) = ServerMsg::decode(&bytes)
        {
            last = (frame.seq, frame.bridge_time_micros);
            first.get_or_insert(last);
        }
    }
    let Some(first) = first else { return 0.0 };
    let span_s = last.1.saturating_sub(first.1) as f64 / 1e6;
    if span_s <= 0.0 {
        return 0.0;
    }
    last.0.saturating_sub(first.0) as f64 / span_s
}

/// Six camera pages at 30 pictures a second, then one of them at 2 000: every watcher gets
/// the show's 30 frames a second either way (it got one frame per picture: 166 and 511).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn camera_pictures_are_paced_into_the_shows_frame_rate() -> anyhow::Result<()> {
    let bridge = start_bridge("camera-pace").await?;
    let (port, token) = (bridge.port, bridge.token.clone());
    let mount = CameraMount::default();
    let view = View {
        mount,
        aspect: 16.0 / 9.0,
    };
    let mut operator = client_from([127, 0, 0, 1], port, Role::Operator, Some(&token)).await?;
    let chosen = SourceChoice::Cameras {
        mount,
        slots: Default::default(),
    };
    assert_eq!(
        command(&mut operator, 1, Command::SetSource(chosen)).await?,
        Ok(())
    );
    let mut preview = common::watcher_from([127, 0, 0, 9], port).await?;
    let fast = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let mut senders = Vec::new();
    for n in 0..6u8 {
        let mut camera =
            common::client_named([127, 0, 0, 10 + n], port, Role::Camera, Some(&token), "cam")
                .await?;
        let pose = standing(&view, 1.5 + f32::from(n) * 0.5);
        let fast = fast.clone();
        senders.push(tokio::spawn(async move {
            let mut next = tokio::time::Instant::now();
            loop {
                if send(&mut camera, &pose).await.is_err() {
                    break;
                }
                // Camera 0 goes to 2 000 pictures a second once told.
                let every = if n == 0 && fast.load(std::sync::atomic::Ordering::Relaxed) {
                    Duration::from_micros(500)
                } else {
                    Duration::from_millis(33)
                };
                next += every;
                tokio::time::sleep_until(next).await;
            }
        }));
    }
    frame_where(&mut preview, |f| tracked(f) == 6).await?;
    let honest = frame_rate(&mut preview, 3.0).await;
    fast.store(true, std::sync::atomic::Ordering::Relaxed);
    tokio::time::sleep(Duration::from_millis(500)).await;
    let flooded = frame_rate(&mut preview, 3.0).await;
    println!("six cameras at 30/s: {honest:.1} frames/s; one at 2 000/s: {flooded:.1} frames/s");
    for sender in senders {
        sender.abort();
    }
    assert!((honest - 30.0).abs() <= 1.0, "{honest:.1} frames/s");
    assert!((flooded - 30.0).abs() <= 1.0, "{flooded:.1} frames/s");
    Ok(())
}
