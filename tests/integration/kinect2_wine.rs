//! The Kinect v2 path run, not just compiled: the Windows bridge (`x86_64-pc-windows-gnu`, built
//! with Debian's mingw-w64) under Wine, its Kinect v2 source loading a `Kinect20.dll` test double
//! (`tests/kinect20_double`, the SDK's COM interfaces slot for slot) that plays the real
//! Kinectron recording at 30 Hz. One Wine process for the whole scenario: the stream read by a
//! Linux client on 127.0.0.1, unplug and replug, bad frames, and the take it recorded compared
//! with what the Kinectron importer makes of the same recording.
//!
//! `cargo xtask test` builds the three Windows files into one folder and names it in
//! `KEHASTUS_WINDOWS_DIR`: `kehastus.exe` with `bcryptprimitives.dll` beside it (a shim for Wine
//! 8, which lacks the library Rust's standard library takes its random numbers from on Windows
//! 10 and later), and the double in `double/kinect20.dll` (not beside the program, where
//! Windows would find it without being told).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::Quat;
use integration_tests::{Ws, connect_with_token, next_msg, repo_root, temp_dir};
use kinect20::script::{Body, Frame, Joint, Script};
use shared::frame::SlotState;
use shared::{JointId, Role, ServerMsg};

/// The face rotation the double gives every body: 20° about the sensor's vertical.
fn face_rotation() -> [f32; 4] {
    let q = Quat::from_rotation_y(20f32.to_radians());
    [q.x, q.y, q.z, q.w]
}

/// The double's floor: the sensor 0.9 m up, tilted 4° down.
const FLOOR_PLANE: [f32; 4] = [0.0, 0.997_564, -0.069_756, 0.9];

/// The Kinectron recording's values as the SDK gave them, read on their own (not by our
/// importer, which the result is compared with): a script for the double.
fn script_from_kinectron(path: &Path) -> anyhow::Result<Script> {
    let elements: Vec<serde_json::Value> = serde_json::from_slice(&std::fs::read(path)?)?;
    let mut frames: std::collections::BTreeMap<i64, Frame> = Default::default();
    for element in elements {
        if element["tracked"] != serde_json::Value::Bool(true) {
            continue;
        }
        let number = |v: &serde_json::Value| v.as_f64().unwrap_or(0.0) as f32;
        let ms = element["record_timestamp"].as_f64().unwrap_or(0.0);
        let ticks = (ms * 10_000.0).round() as i64;
        let tracking_id: u64 = element["trackingId"].as_str().unwrap_or("0").parse()?;
        let joints = element["joints"].as_array().cloned().unwrap_or_default();
        anyhow::ensure!(joints.len() == 25, "{} joints", joints.len());
        let mut body = Body {
            tracking_id,
            hands: [
                element["leftHandState"].as_i64().unwrap_or(0) as i32,
                0,
                element["rightHandState"].as_i64().unwrap_or(0) as i32,
                0,
            ],
            joints: [Joint::default(); 25],
            orientations: [[0.0; 4]; 25],
        };
        for (i, joint) in joints.iter().enumerate() {
            let position = [
                number(&joint["cameraX"]),
                number(&joint["cameraY"]),
                number(&joint["cameraZ"]),
            ];
            body.joints[i] = Joint {
                position,
                tracking_state: if position == [0.0; 3] { 0 } else { 2 },
            };
            body.orientations[i] = [
                number(&joint["orientationX"]),
                number(&joint["orientationY"]),
                number(&joint["orientationZ"]),
                number(&joint["orientationW"]),
            ];
        }
        let frame = frames.entry(ticks).or_insert_with(|| Frame {
            relative_ticks: ticks,
            floor_plane: FLOOR_PLANE,
            bodies: Vec::new(),
        });
        if frame.bodies.len() < 6 && !frame.bodies.iter().any(|b| b.tracking_id == tracking_id) {
            frame.bodies.push(body);
        }
    }
    Ok(Script {
        face_rotation: face_rotation(),
        frames: frames.into_values().collect(),
    })
}

/// A Linux path as Wine's Z: drive names it.
fn on_z(path: &Path) -> String {
    format!("Z:{}", path.display()).replace('/', "\\")
}

/// The Windows files, or `None` (said) where they are not built and the run does not require
/// them (`KEHASTUS_REQUIRE_WINE=1`, as CI sets, makes it an error).
pub(crate) fn windows_dir() -> anyhow::Result<Option<PathBuf>> {
    let dir = std::env::var_os("KEHASTUS_WINDOWS_DIR").map(PathBuf::from);
    let ready = dir.as_ref().filter(|d| {
        [
            "kehastus.exe",
            "double/kinect20.dll",
            "bcryptprimitives.dll",
        ]
        .iter()
        .all(|f| d.join(f).is_file())
    });
    let wine = std::process::Command::new("wine")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let required = std::env::var("KEHASTUS_REQUIRE_WINE").is_ok_and(|v| v == "1");
    match (ready, wine, required) {
        (Some(dir), true, _) => Ok(Some(dir.clone())),
        (_, _, true) => anyhow::bail!(
            "this test must run, but Wine or the Windows files in KEHASTUS_WINDOWS_DIR ({dir:?}) \
             are missing (cargo xtask test builds them)"
        ),
        _ => {
            eprintln!(
                "skipping: no Wine, or no Windows build in KEHASTUS_WINDOWS_DIR (cargo xtask test)"
            );
            Ok(None)
        }
    }
}

/// `wine kehastus.exe ARGS` with the double's script and control, in the prefix `prefix`.
fn wine(windows: &Path, prefix: &Path, script: &Path, control: &Path) -> tokio::process::Command {
    let mut command = tokio::process::Command::new("wine");
    command
        .arg(windows.join("kehastus.exe"))
        .env("WINEPREFIX", prefix)
        .env("WINEDEBUG", "-all")
        .env("KINECT20_DOUBLE_SCRIPT", on_z(script))
        .env("KINECT20_DOUBLE_CONTROL", on_z(control))
        .env("RUST_LOG", "info")
        .kill_on_drop(true);
    command
}

/// The next stage frame within `within` (status and show messages skipped).
async fn frame(ws: &mut Ws, within: Duration) -> anyhow::Result<shared::frame::StageFrame> {
    tokio::time::timeout(within, async {
        loop {
            if let ServerMsg::Frame(frame) = next_msg(ws).await? {
                return Ok(frame);
            }
        }
    })
    .await?
}

fn tracked(frame: &shared::frame::StageFrame) -> usize {
    frame
        .slots
        .iter()
        .filter(|s| s.state == SlotState::Tracked)
        .count()
}

/// Waits up to `within` for a frame that `check` passes; how long it took.
async fn until(
    ws: &mut Ws,
    within: Duration,
    check: impl Fn(&shared::frame::StageFrame) -> bool,
) -> anyhow::Result<Duration> {
    let started = Instant::now();
    while started.elapsed() < within {
        if check(&frame(ws, within).await?) {
            return Ok(started.elapsed());
        }
    }
    anyhow::bail!("not within {within:?}")
}

/// The source's state in the bridge's status, as a dashboard reads it.
async fn source_state(ws: &mut Ws) -> anyhow::Result<String> {
    tokio::time::timeout(Duration::from_secs(5), async {
        loop {
            if let ServerMsg::Status(status) = next_msg(ws).await? {
                return Ok(format!("{:?}", status.source));
            }
        }
    })
    .await?
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_windows_bridge_runs_a_kinect_v2_under_wine() -> anyhow::Result<()> {
    let Some(windows) = windows_dir()? else {
        return Ok(());
    };
    let recording = repo_root().join("../shared/data/skeletons/kinectron/recorded_skeleton.json");
    if !recording.is_file() {
        eprintln!("skipping: {} is missing", recording.display());
        return Ok(());
    }
    let dir = temp_dir("kinect2-wine");
    let sdk = dir.join("sdk");
    std::fs::create_dir_all(&sdk)?;
    // One library, under both of the SDK's names.
    let double = windows.join("double/kinect20.dll");
    std::fs::copy(&double, sdk.join("Kinect20.dll"))?;
    std::fs::copy(&double, sdk.join("Kinect20.Face.dll"))?;
    let script = script_from_kinectron(&recording)?;
    let frames_in_script = script.frames.len();
    std::fs::write(dir.join("script.kdbl"), script.encode())?;
    let control = dir.join("control");
    std::fs::write(&control, "normal")?;
    let prefix = dir.join("wine-prefix");

    // `sensors` says what is there, and what is not.
    let started = Instant::now();
    let missing = wine(&windows, &prefix, &dir.join("script.kdbl"), &control)
        .arg("sensors")
        .output()
        .await?;
    let missing = String::from_utf8_lossy(&missing.stdout).into_owned();
    println!(
        "`kehastus.exe sensors` without the SDK ({:.1} s, the Wine prefix made):\n{missing}",
        started.elapsed().as_secs_f32()
    );
    assert!(
        missing.contains("the Kinect for Windows SDK 2.0 is not installed"),
        "{missing}"
    );
    let present = wine(&windows, &prefix, &dir.join("script.kdbl"), &control)
        .args(["--kinect2-dir", &on_z(&sdk), "sensors"])
        .output()
        .await?;
    let present = String::from_utf8_lossy(&present.stdout).into_owned();
    println!("with the double:\n{present}");
    assert!(present.contains("Kinect20.dll") && present.contains("a Kinect v2 is plugged in"));
    assert!(present.contains("face runtime:") && present.contains("Kinect20.Face.dll"));

    // The show: one Wine process.
    let port = {
        let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
        listener.local_addr()?.port()
    };
    let data = dir.join("data");
    let take = dir.join("wine.take");
    let mut bridge = wine(&windows, &prefix, &dir.join("script.kdbl"), &control)
        .args(["--bind", "127.0.0.1", "--port", &port.to_string()])
        .args(["--data", &on_z(&data), "--kinect2-dir", &on_z(&sdk)])
        .args(["--record", &on_z(&take), "kinect2"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()?;
    let addr = std::net::SocketAddr::from(([127, 0, 0, 1], port));
    let started = Instant::now();
    let mut ws = loop {
        if let Ok((ws, _, _)) = connect_with_token(addr, Role::Operator, None).await {
            break ws;
        }
        anyhow::ensure!(
            started.elapsed() < Duration::from_secs(60),
            "the bridge never listened"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    let up = started.elapsed();
    let first = until(&mut ws, Duration::from_secs(20), |f| tracked(f) > 0).await?;
    println!(
        "under Wine: listening after {:.1} s, the first tracked performer {:.2} s later",
        up.as_secs_f32(),
        first.as_secs_f32()
    );
    // Three seconds of the recording as it plays.
    let playing = Instant::now();
    let mut frames = 0u32;
    while playing.elapsed() < Duration::from_secs(3) {
        frames += u32::from(tracked(&frame(&mut ws, Duration::from_secs(5)).await?) > 0);
    }
    println!("{frames} frames with a tracked performer in 3 s");
    assert!(frames > 60, "{frames}");

    // Unplugged: the dashboard says so, the avatars hold and fade; plugged in again: back.
    std::fs::write(&control, "unplugged")?;
    let unplugged = Instant::now();
    until(&mut ws, Duration::from_secs(5), |f| tracked(f) == 0).await?;
    let noticed = unplugged.elapsed();
    // The avatar holds the last pose for the tracker's grace (1.5 s), then fades (0.8 s).
    let (mut held, mut faded) = (false, false);
    let watching = Instant::now();
    while watching.elapsed() < Duration::from_secs(3) && !faded {
        let frame = frame(&mut ws, Duration::from_secs(5)).await?;
        let shown = frame
            .slots
            .iter()
            .filter(|s| s.joints.is_some())
            .map(|s| s.visibility)
            .fold(0.0f32, f32::max);
        held |= watching.elapsed() < Duration::from_millis(300) && shown > 0.5;
        faded |= held && shown < 0.05;
    }
    let state = source_state(&mut ws).await?;
    let (_, health) =
        integration_tests::http("GET", &format!("http://{addr}/healthz"), &[], b"").await?;
    println!(
        "unplugged: no tracked performer after {:.2} s, the avatar held ({held}) and faded \
         ({faded}); the source: {state}; /healthz: {health}",
        noticed.as_secs_f32()
    );
    assert!(held && faded);
    assert!(state.contains("unplugged"), "{state}");
    assert!(health.contains("unplugged"), "{health}");
    std::fs::write(&control, "normal")?;
    let replugged = Instant::now();
    let back = until(&mut ws, Duration::from_secs(10), |f| tracked(f) > 0).await?;
    println!(
        "plugged in again: tracked again after {:.2} s",
        back.as_secs_f32()
    );
    assert!(
        replugged.elapsed() < Duration::from_secs(5),
        "{:?}",
        replugged.elapsed()
    );

    // No frame for a while, a failing frame, then bodies a second of NaN and 1e30 m away: the
    // bridge goes on, and nothing it sends is not a number.
    for mode in ["pending", "fail", "nan", "huge"] {
        std::fs::write(&control, mode)?;
        let until_next = Instant::now() + Duration::from_secs(1);
        while Instant::now() < until_next {
            let frame = frame(&mut ws, Duration::from_secs(5)).await?;
            let finite = frame
                .slots
                .iter()
                .filter_map(|s| s.joints.as_ref())
                .flatten()
                .all(|j| j.position_m.is_finite() && j.position_m.length() < 100.0);
            assert!(finite, "{mode}: a joint that is not on the stage");
        }
        std::fs::write(&control, "normal")?;
        until(&mut ws, Duration::from_secs(10), |f| tracked(f) > 0).await?;
        println!("{mode}: the bridge went on and the performer came back");
    }

    // What the Windows bridge recorded is what the Kinectron importer makes of the recording.
    drop(ws);
    bridge.kill().await.ok();
    let recorded = bridge::take::read(&take)?.frames;
    let imported = bridge::take::load_any(&recording)?;
    // The take's times are the pipeline's (forward across the sensor's restarts), so each
    // recorded body is matched to the recording's frame it came from by its values: the
    // nearest of that tracking id's bodies.
    let imported_bodies: Vec<&bridge::source::RawBody> =
        imported.iter().flat_map(|f| f.bodies.iter()).collect();
    let (mut compared, mut worst_mm, mut worst_deg, mut faces) = (0usize, 0f32, 0f32, 0usize);
    for frame in &recorded {
        assert_eq!(frame.floor_plane.map(|p| p.to_array()), Some(FLOOR_PLANE));
        for body in &frame.bodies {
            let farthest_mm = |want: &bridge::source::RawBody| {
                JointId::ALL
                    .iter()
                    .map(|j| {
                        body.joints[j.index()]
                            .position_m
                            .distance(want.joints[j.index()].position_m)
                    })
                    .fold(0.0f32, f32::max)
                    * 1000.0
            };
            let Some(want) = imported_bodies
                .iter()
                .filter(|b| b.tracking_id == body.tracking_id)
                .min_by(|a, b| farthest_mm(a).total_cmp(&farthest_mm(b)))
            else {
                anyhow::bail!("tracking id {} is not the recording's", body.tracking_id);
            };
            if body
                .joints
                .iter()
                .all(|j| j.state == shared::TrackingState::NotTracked)
            {
                continue; // The double's NaN or 1e30 m body: nothing of it was taken.
            }
            compared += 1;
            worst_mm = worst_mm.max(farthest_mm(want));
            for joint in JointId::ALL {
                let (got, expected) = (body.joints[joint.index()], want.joints[joint.index()]);
                assert_eq!(got.state, expected.state, "{joint:?}");
                if let (Some(a), Some(b)) = (got.orientation, expected.orientation) {
                    worst_deg = worst_deg.max(a.angle_between(b).to_degrees());
                }
            }
            assert_eq!(body.hands, want.hands);
            if let Some(face) = body.face {
                faces += 1;
                let given = Quat::from_array(face_rotation());
                assert!(face.angle_between(given).to_degrees() < 0.5, "{face:?}");
            }
        }
    }
    println!(
        "the take under Wine: {} frames ({frames_in_script} in the script); {compared} bodies \
         compared with the importer's: worst {worst_mm:.3} mm, {worst_deg:.3}°; {faces} with \
         the face tracker's rotation",
        recorded.len()
    );
    assert!(compared > 100, "{compared}");
    assert!(worst_mm <= 1.0 && worst_deg <= 0.5);
    assert!(faces * 2 > compared, "{faces} faces in {compared} bodies");

    kinect_v2_node(&windows, &prefix, &dir, &sdk, &control).await?;
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

/// The same Kinect v2 on a Windows sensor node: `kehastus.exe node --sensor kinect2` under
/// Wine, its frames over Zenoh (TCP on 127.0.0.9, scouting off) to a receiving link here.
async fn kinect_v2_node(
    windows: &Path,
    prefix: &Path,
    dir: &Path,
    sdk: &Path,
    control: &Path,
) -> anyhow::Result<()> {
    use bridge::node::receive::{Nodes, listen};
    use bridge::node::wire::NodeKey;
    let key = NodeKey::of_show("the-show-token-of-the-wine-node-test");
    let port = {
        let listener = std::net::TcpListener::bind("127.0.0.9:0")?;
        listener.local_addr()?.port()
    };
    let node_at = format!("tcp/127.0.0.9:{port}");
    let started = Instant::now();
    let _node = wine(windows, prefix, &dir.join("script.kdbl"), control)
        .args(["--kinect2-dir", &on_z(sdk), "node", "--name", "stage-left"])
        .args([
            "--key",
            &key.to_hex(),
            "--no-scouting",
            "--listen",
            &node_at,
        ])
        .args(["--sensor", "kinect2"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()?;
    let nodes = Nodes::default();
    let listening = listen(
        &bridge::node::link::LinkOptions {
            listen: Vec::new(),
            connect: vec![node_at],
            scouting: false,
        },
        key,
        nodes.clone(),
    )
    .await
    .map_err(|why| anyhow::anyhow!("{why}"))?;
    let mut heard = None;
    while started.elapsed() < Duration::from_secs(30) {
        if let Some(state) = nodes.snapshot().get("stage-left")
            && state.frames >= 30
            && let Some(newest) = &state.newest
            && !newest.message.frame.bodies.is_empty()
        {
            heard = Some((state.frames, newest.message.view));
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let (frames, view) = heard
        .ok_or_else(|| anyhow::anyhow!("the Windows node's Kinect v2 never reached the link"))?;
    println!(
        "a Windows sensor node under Wine: {frames} frames with the performer over Zenoh {:.1} s \
         after it started, its sensor {view:?}",
        started.elapsed().as_secs_f32()
    );
    assert_eq!(view.kind, shared::nodes::NodeSensor::KinectV2);
    listening.close().await;
    Ok(())
}
