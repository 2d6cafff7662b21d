//! The OSC output read by a third-party decoder (python-osc, `tests/python/osc_receive.py`):
//! six performers of the demo's crowd through the real pipeline, in the NI mate profile (each
//! tracked performer's 15 joints under NI mate's names, `_N` from slot 2, turned back into
//! stage space the way Vuo's Filter Skeleton does, a datagram each, then `/NI_mate_sync`) and the flat one
//! (`/pN/tracked` and a float per axis per joint); and the running bridge sending to the
//! receiver the operator names, at most at the rate set, with its health in the status.

use std::collections::HashMap;
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use bridge::output::osc::{self, NI_MATE_JOINTS, NI_MATE_SYNC};
use glam::Vec3;
use integration_tests::osc::{OscReceiver, Received};
use integration_tests::{
    command, connect_with_token, next_msg, spawn_bridge_with, temp_dir, venv_python,
};
use shared::output::{OscOutSettings, OscProfile};
use shared::show::Command as ShowCommand;
use shared::{JointId, Role, ServerMsg, StageFrame, TrackingState};

/// The crowd's frames through the pipeline, once all six are tracked.
fn crowd(count: usize) -> Vec<StageFrame> {
    let scene = bridge::source::demo::DemoScene::new(1);
    let mut pipeline = bridge::pipeline::Pipeline::default();
    scene
        .crowd_frames(300)
        .iter()
        .map(|raw| pipeline.process(raw, 0))
        .filter(|frame| frame.slots.iter().all(|s| s.state.is_tracking()))
        .step_by(7)
        .take(count)
        .collect()
}

fn floats(args: &[serde_json::Value]) -> Vec<f32> {
    args.iter()
        .map(|v| v.as_f64().unwrap_or(f64::NAN) as f32)
        .collect()
}

/// Sends each frame's datagrams in `profile` through loopback and reads them with python-osc.
fn round_trip(
    python: &std::path::Path,
    profile: OscProfile,
    frames: &[StageFrame],
) -> anyhow::Result<Vec<Vec<Received>>> {
    let per_frame: Vec<Vec<_>> = frames
        .iter()
        .map(|frame| osc::packets(profile, frame))
        .collect();
    let count: usize = per_frame.iter().map(Vec::len).sum();
    let receiver = OscReceiver::start(python, count, 5.0)?;
    let sender = UdpSocket::bind("127.0.0.1:0")?;
    for packets in &per_frame {
        for packet in packets {
            sender.send_to(&rosc::encoder::encode(packet)?, receiver.addr())?;
        }
        // A frame at a time, as the bridge sends them: a burst of all would overflow the
        // receiver's socket buffer.
        std::thread::sleep(Duration::from_millis(30));
    }
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()?;
    let received = runtime.block_on(receiver.collect(count, Duration::from_secs(10)));
    anyhow::ensure!(received.len() == count, "datagrams lost on loopback");
    Ok(received)
}

#[test]
fn ni_mate_and_flat_profiles_arrive_as_their_receivers_read_them() -> anyhow::Result<()> {
    let Some(python) = venv_python("pythonosc")? else {
        return Ok(());
    };
    let frames = crowd(4);
    assert_eq!(frames.len(), 4);

    // NI mate: a datagram per message, each frame ending with the sync.
    let received = round_trip(&python, OscProfile::NiMate, &frames)?;
    assert!(
        received.iter().all(|d| d.len() == 1),
        "a datagram per message"
    );
    let messages: Vec<&Received> = received.iter().flatten().collect();
    let per_frame: Vec<&[&Received]> = messages
        .split_inclusive(|(a, _)| a == NI_MATE_SYNC)
        .collect();
    assert_eq!(per_frame.len(), frames.len());
    let mut worst_m = 0.0f32;
    for (frame, messages) in frames.iter().zip(&per_frame) {
        assert_eq!(messages.last().map(|(a, _)| a.as_str()), Some(NI_MATE_SYNC));
        let by_name: HashMap<&str, Vec<f32>> = messages
            .iter()
            .map(|(a, args)| (a.as_str(), floats(args)))
            .collect();
        for slot in &frame.slots {
            let joints = slot.joints.as_ref().expect("tracked");
            for (name, id) in NI_MATE_JOINTS {
                let joint = joints[id.index()];
                let address = match slot.index {
                    0 => name.to_owned(),
                    i => format!("{name}_{}", i + 1),
                };
                let Some(xyz) = by_name.get(address.as_str()) else {
                    assert_eq!(joint.state, TrackingState::NotTracked, "{address} missing");
                    continue;
                };
                // As Vuo's Filter Skeleton reads it: x and z negated.
                let vuo = Vec3::new(-xyz[0], xyz[1], -xyz[2]);
                worst_m = worst_m.max(vuo.distance(joint.position_m));
            }
        }
    }
    assert!(worst_m < 1e-6, "{worst_m} m");
    println!(
        "OSC NI mate: {} frames of six performers, worst {worst_m} m, {} datagrams a frame",
        frames.len(),
        messages.len() / frames.len()
    );

    // Flat: one bundle per slot per frame, a float per address.
    let received = round_trip(&python, OscProfile::Flat, &frames)?;
    let mut worst_m = 0.0f32;
    for (k, datagram) in received.iter().enumerate() {
        let frame = &frames[k / shared::SLOT_COUNT];
        let slot = &frame.slots[k % shared::SLOT_COUNT];
        let n = slot.index + 1;
        assert_eq!(datagram[0].0, format!("/p{n}/tracked"));
        assert_eq!(floats(&datagram[0].1), vec![1.0]);
        let values: HashMap<&str, f32> = datagram
            .iter()
            .map(|(a, args)| (a.as_str(), floats(args)[0]))
            .collect();
        let joints = slot.joints.as_ref().expect("tracked");
        for id in JointId::ALL {
            let joint = joints[id.index()];
            if joint.state == TrackingState::NotTracked {
                continue;
            }
            let name = osc::flat_name(id);
            let get = |axis: &str| values[format!("/p{n}/{name}/{axis}").as_str()];
            let p = Vec3::new(get("tx"), get("ty"), get("tz"));
            worst_m = worst_m.max(p.distance(joint.position_m));
        }
    }
    assert!(worst_m < 1e-6, "{worst_m} m");
    Ok(())
}

#[tokio::test]
async fn the_bridge_sends_joints_to_the_receiver_at_the_rate_set() -> anyhow::Result<()> {
    let Some(python) = venv_python("pythonosc")? else {
        return Ok(());
    };
    let receiver = OscReceiver::start(&python, 10_000, 3.0)?;
    let bridge =
        spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), temp_dir("osc-out")).await?;
    let token = bridge.token().to_owned();
    let (mut operator, _, _) =
        connect_with_token(bridge.local_addr(), Role::Operator, Some(&token)).await?;
    let settings = OscOutSettings {
        enabled: true,
        target: Some(receiver.addr()),
        profile: OscProfile::Flat,
        max_rate_hz: 10,
    };
    assert_eq!(
        command(&mut operator, 1, ShowCommand::SetOscOut(settings.clone())).await?,
        Ok(())
    );
    // Six bundles a frame, at most ten frames a second.
    let started = Instant::now();
    let datagrams = receiver.collect(60, Duration::from_secs(10)).await;
    let elapsed = started.elapsed().as_secs_f32();
    assert_eq!(datagrams.len(), 60);
    assert!(
        (0.6..3.0).contains(&elapsed),
        "60 bundles in {elapsed:.2} s at 10 frames/s"
    );
    assert!(
        datagrams
            .iter()
            .any(|d| d[0].0 == "/p1/tracked" && d.len() > 60),
        "no performer's joints"
    );
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        anyhow::ensure!(Instant::now() < deadline, "no status with OSC packets");
        if let ServerMsg::Status(status) = next_msg(&mut operator).await?
            && status
                .outputs
                .iter()
                .any(|o| o.name == "OSC" && o.enabled && o.packets_per_s > 0.0)
        {
            break;
        }
    }
    let mut bad = settings;
    bad.target = "127.0.0.1:0".parse().ok();
    assert!(
        command(&mut operator, 2, ShowCommand::SetOscOut(bad))
            .await?
            .is_err_and(|e| e.contains("port 0"))
    );
    bridge.shutdown().await
}
