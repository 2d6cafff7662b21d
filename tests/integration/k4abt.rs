//! The Azure Kinect / Femto source for real, against a double of the SDKs written in C
//! (`tests/doubles/k4a_double.c`, compiled here with the cc crate) and loaded through the same
//! run-time loading code a show PC uses: both tracker configuration layouts (SDK 1.0 and 1.1)
//! chosen by the probe, the joint mapping, units and axes (the double's T-pose arrives as a
//! T-pose in stage space), a sensor unplugged and plugged back in while a client watches, a
//! library that is missing, and an SDK whose version cannot be told.

#![cfg(all(target_os = "linux", target_arch = "x86_64"))]

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::Vec3;
use integration_tests::{connect_as, next_msg, temp_dir};
use shared::humanoid::HumanoidBone;
use shared::source::{ProcessingMode, SourceChoice};
use shared::{JointId, Role, ServerMsg, StageFrame};

const SOURCE: &str = "doubles/k4a_double.c";

/// Builds the double's two libraries into `dir`: `libk4a.so.1.4` and `libk4abt.so.<version>`
/// (or `k4abt_name`), with the tracker configuration of `layout` (10 or 11). Returns the
/// control file that unplugs the sensor.
fn build_double(dir: &Path, layout: u32, k4abt_name: &str) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let control = dir.join("control");
    std::fs::write(&control, "present")?;
    let source = integration_tests::repo_root().join("tests").join(SOURCE);
    let compiler = cc::Build::new()
        .target("x86_64-unknown-linux-gnu")
        .host("x86_64-unknown-linux-gnu")
        .opt_level(1)
        .debug(false)
        .cargo_metadata(false)
        .get_compiler();
    for (library, part) in [
        ("libk4a.so.1.4", "DOUBLE_K4A"),
        (k4abt_name, "DOUBLE_K4ABT"),
    ] {
        let status = compiler
            .to_command()
            .args([
                "-shared",
                "-fPIC",
                "-std=c11",
                "-Wall",
                "-Werror",
                "-D_POSIX_C_SOURCE=199309L",
            ])
            .arg(format!("-D{part}"))
            .arg(format!("-DK4ABT_LAYOUT={layout}"))
            .arg(format!("-DCONTROL_PATH=\"{}\"", control.display()))
            .arg("-o")
            .arg(dir.join(library))
            .arg(&source)
            .status()?;
        anyhow::ensure!(status.success(), "compiling the double's {library} failed");
    }
    Ok(control)
}

async fn k4abt_bridge(dir: &Path, processing: ProcessingMode) -> anyhow::Result<bridge::Bridge> {
    let mut config = integration_tests::config(
        SocketAddr::from(([127, 0, 0, 1], 0)),
        temp_dir("k4abt-show"),
        SourceChoice::AzureKinect {
            processing,
            device: 0,
        },
    );
    config.sensors.k4a.dirs = vec![dir.to_owned()];
    bridge::start(config).await
}

/// Frames until one satisfies `wanted`, or `timeout`.
async fn frame_where(
    ws: &mut integration_tests::Ws,
    timeout: Duration,
    wanted: impl Fn(&StageFrame) -> bool,
) -> anyhow::Result<StageFrame> {
    tokio::time::timeout(timeout, async {
        loop {
            if let ServerMsg::Frame(frame) = next_msg(ws).await?
                && wanted(&frame)
            {
                return Ok(frame);
            }
        }
    })
    .await
    .map_err(|_| anyhow::anyhow!("no such frame within {timeout:?}"))?
}

fn tracking(frame: &StageFrame) -> bool {
    frame.slots[0].state.is_tracking()
}

/// What the bridge's status says of the source, from `/healthz`.
async fn source_state(addr: SocketAddr) -> anyhow::Result<serde_json::Value> {
    let (_, body) =
        integration_tests::http("GET", &format!("http://{addr}/healthz"), &[], &[]).await?;
    let health: serde_json::Value = serde_json::from_str(&body)?;
    Ok(health["source_state"].clone())
}

/// What the double's tracker was created with: (layout, processing mode, creates).
fn double_config(dir: &Path, k4abt_name: &str) -> anyhow::Result<(i32, i32, i32)> {
    // SAFETY: the double's own functions, `int f(void)`; the library is the one the bridge
    // loaded (the same file, so the same handle and globals).
    #[expect(
        unsafe_code,
        reason = "reads the C double's record of what it was given"
    )]
    unsafe {
        let library = libloading::Library::new(dir.join(k4abt_name))?;
        let get = |name: &[u8]| -> anyhow::Result<i32> {
            let f: libloading::Symbol<'_, unsafe extern "C" fn() -> i32> = library.get(name)?;
            Ok(f())
        };
        Ok((
            get(b"k4abt_double_layout\0")?,
            get(b"k4abt_double_last_processing_mode\0")?,
            get(b"k4abt_double_creates\0")?,
        ))
    }
}

/// The double's T-pose, seen in stage space: arms level along ±X (the performer's left on the
/// audience's right), 2.5 m upstage, feet on the floor, facing the audience.
fn check_t_pose(frame: &StageFrame) {
    let slot = &frame.slots[0];
    let joint = |j: JointId| slot.joint(j).map(|j| j.position_m).unwrap_or(Vec3::NAN);
    let hand_left = joint(JointId::HandLeft);
    let hand_right = joint(JointId::HandRight);
    assert!(
        hand_left.distance(Vec3::new(0.78, 1.5, -2.5)) < 0.03,
        "left hand at {hand_left}"
    );
    assert!(
        hand_right.distance(Vec3::new(-0.78, 1.5, -2.5)) < 0.03,
        "right hand at {hand_right}"
    );
    let feet = [joint(JointId::AnkleLeft), joint(JointId::AnkleRight)];
    assert!(feet.iter().all(|f| f.y.abs() < 0.15), "ankles at {feet:?}");
    let Some(pose) = slot.pose else {
        panic!("slot 1 has no pose");
    };
    for bone in [
        HumanoidBone::LeftUpperArm,
        HumanoidBone::LeftLowerArm,
        HumanoidBone::RightUpperArm,
        HumanoidBone::RightLowerArm,
        HumanoidBone::Spine,
        HumanoidBone::LeftUpperLeg,
    ] {
        let direction = pose.bone_rotations[bone.index()] * bone.rest_direction();
        let error = direction.angle_between(bone.rest_direction()).to_degrees();
        assert!(error < 8.0, "{bone:?} is {error:.1}° off the T-pose");
    }
    // The head faces the audience (+Z), from the double's nose and ears.
    let head = pose.bone_rotations[HumanoidBone::Head.index()];
    let facing = (head * Vec3::Z).angle_between(Vec3::Z).to_degrees();
    assert!(
        facing < 15.0,
        "the head looks {facing:.0}° away from the audience"
    );
    assert!(
        head.is_finite() && (head.length() - 1.0).abs() < 1e-3,
        "{head}"
    );
}

#[tokio::test]
async fn the_k4abt_source_runs_against_a_double_of_the_sdks() -> anyhow::Result<()> {
    let root = temp_dir("k4abt-double");
    for (layout, k4abt_name) in [(11, "libk4abt.so.1.1"), (10, "libk4abt.so.1.0")] {
        let dir = root.join(format!("sdk-{layout}"));
        let control = build_double(&dir, layout, k4abt_name)?;
        let bridge = k4abt_bridge(&dir, ProcessingMode::Cpu).await?;
        let addr = bridge.local_addr();
        let mut ws = connect_as(addr, Role::Other).await?;
        let frame = frame_where(&mut ws, Duration::from_secs(20), tracking)
            .await
            .map_err(|err| anyhow::anyhow!("SDK {layout}: no performer came through: {err:#}"))?;
        check_t_pose(&frame);
        assert_eq!(source_state(addr).await?, serde_json::json!("Running"));
        let (seen_layout, mode, creates) = double_config(&dir, k4abt_name)?;
        assert_eq!(
            (seen_layout, mode, creates),
            (layout as i32, 1, 1),
            "CPU is mode 1"
        );

        if layout == 11 {
            // Unplugged mid-show: the stream goes on, the avatar holds and leaves, the source
            // says why and comes back by itself within 2 s of being plugged in again.
            std::fs::write(&control, "absent")?;
            let gone = frame_where(&mut ws, Duration::from_secs(10), |f| !tracking(f)).await?;
            assert!(gone.slots[0].tracking_id.is_some() || gone.slots[0].joints.is_none());
            let deadline = Instant::now() + Duration::from_secs(10);
            let mut state = source_state(addr).await?;
            while state.get("Retrying").is_none() && Instant::now() < deadline {
                tokio::time::sleep(Duration::from_millis(100)).await;
                state = source_state(addr).await?;
            }
            let reason = state["Retrying"]["reason"]
                .as_str()
                .unwrap_or_default()
                .to_owned();
            assert!(
                reason.contains("unplugged") || reason.contains("plugged in"),
                "{state}"
            );
            // Frames keep coming while it is away: the stage fades instead of freezing.
            let counted = Instant::now();
            let mut frames = 0;
            while counted.elapsed() < Duration::from_secs(2) {
                if let ServerMsg::Frame(_) = next_msg(&mut ws).await? {
                    frames += 1;
                }
            }
            assert!(
                frames >= 15,
                "only {frames} frames in 2 s while the sensor was away"
            );
            std::fs::write(&control, "present")?;
            let plugged = Instant::now();
            frame_where(&mut ws, Duration::from_secs(5), tracking).await?;
            let back = plugged.elapsed();
            assert!(back < Duration::from_secs(2), "back after {back:?}");
            println!(
                "k4abt double: unplugged and back on stage {:.0} ms after the replug",
                back.as_secs_f64() * 1e3
            );
            assert_eq!(
                double_config(&dir, k4abt_name)?.2,
                2,
                "a new tracker for the new session"
            );
        }
        bridge.shutdown().await?;
    }

    // SDK 1.0 knows only GPU and CPU: CUDA is refused with the reason.
    let bridge = k4abt_bridge(&root.join("sdk-10"), ProcessingMode::Cuda).await?;
    let reason = wait_for_retry(bridge.local_addr()).await?;
    assert!(reason.contains("needs Body Tracking SDK 1.1"), "{reason}");
    bridge.shutdown().await?;

    // No SDK at all: the reason names what was looked for; the stream goes on.
    let empty = root.join("empty");
    std::fs::create_dir_all(&empty)?;
    let bridge = k4abt_bridge(&empty, ProcessingMode::Gpu).await?;
    let reason = wait_for_retry(bridge.local_addr()).await?;
    assert!(
        reason.contains("libk4a.so.1.4") && reason.contains("not found"),
        "{reason}"
    );
    let mut ws = connect_as(bridge.local_addr(), Role::Other).await?;
    frame_where(&mut ws, Duration::from_secs(5), |_| true).await?;
    bridge.shutdown().await?;

    // A k4abt whose version cannot be told is not guessed at.
    let unknown = root.join("unknown");
    build_double(&unknown, 11, "libk4abt.so")?;
    let bridge = k4abt_bridge(&unknown, ProcessingMode::Cpu).await?;
    let reason = wait_for_retry(bridge.local_addr()).await?;
    assert!(reason.contains("--k4abt-version"), "{reason}");
    bridge.shutdown().await?;

    // What `kehastus sensors` prints for the double.
    let options = bridge::source::SensorOptions {
        k4a: bridge::source::k4abt::K4aOptions {
            dirs: vec![root.join("sdk-11")],
            layout: None,
        },
        kinect2_dirs: Vec::new(),
    };
    let text =
        bridge::source::probe::describe(&bridge::source::probe::probe_all(&options, None, true));
    assert!(
        text.contains("Azure Kinect / Orbbec Femto (k4abt): available: 1 sensor found")
            && text.contains("body tracking SDK 1.1")
            && text.contains("#0: 000123412312"),
        "{text}"
    );
    std::fs::remove_dir_all(&root).ok();
    Ok(())
}

/// The reason the source gives while it retries.
async fn wait_for_retry(addr: SocketAddr) -> anyhow::Result<String> {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let state = source_state(addr).await?;
        if let Some(reason) = state["Retrying"]["reason"].as_str() {
            return Ok(reason.to_owned());
        }
        anyhow::ensure!(
            Instant::now() < deadline,
            "the source never said why it fails: {state}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// Supervision: the sensor fails every other second for ten seconds. A watcher keeps its stream
/// at about the frame rate the whole time, a dashboard sees the source go from running to
/// retrying and back, and the bridge's memory stays flat.
#[tokio::test]
async fn a_sensor_that_fails_every_other_second_stops_no_one() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let dir = temp_dir("k4abt-flaky");
    let control = build_double(&dir, 11, "libk4abt.so.1.1")?;
    let bridge = k4abt_bridge(&dir, ProcessingMode::Cpu).await?;
    let addr = bridge.local_addr();
    let mut watcher = connect_as(addr, Role::Preview).await?;
    let mut dashboard = connect_as(addr, Role::Operator).await?;
    frame_where(&mut watcher, Duration::from_secs(20), tracking).await?;
    let rss_before = resident_kib();

    let flipper = tokio::spawn({
        let control = control.clone();
        async move {
            for second in 0..10 {
                let state = if second % 2 == 0 { "absent" } else { "present" };
                std::fs::write(&control, state).ok();
                tokio::time::sleep(Duration::from_secs(1)).await;
            }
            std::fs::write(&control, "present").ok();
        }
    });
    let started = Instant::now();
    let (mut frames, mut states) = (0u32, Vec::<String>::new());
    let mut last_seq = None;
    while started.elapsed() < Duration::from_secs(10) {
        tokio::select! {
            message = next_msg(&mut watcher) => {
                if let ServerMsg::Frame(frame) = message? {
                    assert!(last_seq.is_none_or(|s| frame.seq > s), "the sequence went back");
                    last_seq = Some(frame.seq);
                    frames += 1;
                }
            }
            message = next_msg(&mut dashboard) => {
                if let ServerMsg::Status(status) = message? {
                    let state = match status.source.state {
                        shared::source::SourceState::Running => "running",
                        shared::source::SourceState::Retrying { .. } => "retrying",
                        _ => "other",
                    };
                    if states.last().map(String::as_str) != Some(state) {
                        states.push(state.to_owned());
                    }
                }
            }
        }
    }
    flipper.await?;
    let rss_after = resident_kib();
    let rate = f64::from(frames) / started.elapsed().as_secs_f64();
    println!(
        "flaky sensor: {frames} frames in 10 s ({rate:.1}/s) to a watcher; the dashboard saw {states:?}; \
         resident memory {rss_before} → {rss_after} KiB"
    );
    assert!(rate > 20.0, "the watcher got {rate:.1} frames/s");
    let flips = states.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(flips >= 3, "the dashboard saw only {states:?}");
    assert!(
        rss_after < rss_before + 32 * 1024,
        "resident memory grew from {rss_before} to {rss_after} KiB"
    );
    // And it comes back for good.
    frame_where(&mut watcher, Duration::from_secs(5), tracking).await?;
    bridge.shutdown().await?;
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

/// This process's resident memory, KiB (Linux).
fn resident_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            status
                .lines()
                .find_map(|l| l.strip_prefix("VmRSS:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        })
        .unwrap_or(0)
}

/// A free TCP port on `ip` (loopback), for a Zenoh endpoint.
fn free_port(ip: [u8; 4]) -> u16 {
    std::net::TcpListener::bind(SocketAddr::from((ip, 0)))
        .and_then(|l| l.local_addr())
        .map_or(0, |a| a.port())
}

/// A sensor node running the Azure Kinect source (`kehastus node --sensor azure-kinect`'s
/// code, in this process) against the double, feeding a bridge whose source is the nodes over
/// real Zenoh sessions on loopback: the dashboard hears the node as an Azure Kinect with the
/// sensor's own figures, and the double's T-pose reaches the stage as it does from a local
/// sensor (the node being the stage's reference).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_azure_kinect_on_a_sensor_node_reaches_the_stage() -> anyhow::Result<()> {
    use bridge::node::link::LinkOptions;
    use bridge::node::publish::{NodeOptions, run};
    use bridge::node::wire::NodeKey;
    use shared::nodes::NodeSensor;

    let dir = temp_dir("k4abt-node");
    build_double(&dir, 11, "libk4abt.so.1.1")?;
    let bridge_at = format!("tcp/127.0.0.9:{}", free_port([127, 0, 0, 9]));
    let mut config = integration_tests::config(
        SocketAddr::from(([127, 0, 0, 1], 0)),
        temp_dir("k4abt-node-show"),
        SourceChoice::Nodes,
    );
    config.nodes = LinkOptions {
        listen: vec![bridge_at.clone()],
        connect: Vec::new(),
        scouting: false,
    };
    let bridge = bridge::start(config).await?;
    let addr = bridge.local_addr();
    let (mut operator, _, _) =
        integration_tests::connect_with_token(addr, Role::Operator, Some(bridge.token())).await?;

    let mut sensors = bridge::source::SensorOptions::default();
    sensors.k4a.dirs = vec![dir.clone()];
    let options = NodeOptions {
        name: "femto".to_owned(),
        source: SourceChoice::AzureKinect {
            processing: ProcessingMode::Cpu,
            device: 0,
        },
        takes_dir: dir.join("takes"),
        key: NodeKey::of_show(bridge.token()),
        link: LinkOptions {
            listen: Vec::new(),
            connect: vec![bridge_at],
            scouting: false,
        },
        in_step: false,
        view: NodeSensor::AzureKinect.typical_view(),
        sensors,
        camera_page: None,
    };
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let node = tokio::spawn(run(options, async {
        stopped.await.ok();
    }));

    let heard = tokio::time::timeout(Duration::from_secs(20), async {
        loop {
            if let ServerMsg::Status(status) = next_msg(&mut operator).await?
                && let Some(nodes) = status.nodes
                && let Some(femto) = nodes.nodes.iter().find(|n| n.name == "femto")
                && femto.bodies > 0
            {
                return anyhow::Ok(femto.clone());
            }
        }
    })
    .await
    .map_err(|_| anyhow::anyhow!("the node was not heard with a body within 20 s"))??;
    println!(
        "the femto node heard: {} frames/s, {:?}, {:?}",
        heard.frames_per_s, heard.view, heard.on_stage
    );
    assert_eq!(heard.view, Some(NodeSensor::AzureKinect.typical_view()));
    assert_eq!(heard.placed, shared::nodes::NodePlaced::Reference);
    let frame = frame_where(&mut operator, Duration::from_secs(10), tracking).await?;
    check_t_pose(&frame);

    stop.send(()).ok();
    tokio::time::timeout(Duration::from_secs(10), node)
        .await
        .map_err(|_| anyhow::anyhow!("the node did not stop"))??
        .map_err(|why| anyhow::anyhow!("the node failed: {why}"))?;
    Ok(())
}
