//! The VMC output read by a third-party OSC decoder (python-osc, `tests/python/osc_receive.py`,
//! in the venv `cargo xtask test` makes): every bone of a posed frame arrives, and composing the
//! received local transforms down the hierarchy (in Unity's axes, mirrored back) gives the
//! pose's world rotations and the performer's joints; a T-pose arrives as a T-pose; and the
//! running bridge sends to the receivers the operator names, refuses hostile settings with a
//! sentence, reports its packets, and stops when told.

use std::collections::HashMap;
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use bridge::output::vmc;
use glam::{Quat, Vec3};
use integration_tests::osc::{OscReceiver, Received};
use integration_tests::{
    api_state, command, connect_with_token, next_msg, spawn_bridge_with, temp_dir, venv_python,
};
use serde_json::Value;
use shared::humanoid::{HumanoidBone, HumanoidPose};
use shared::output::VmcSettings;
use shared::show::Command as ShowCommand;
use shared::{JointId, Role, ServerMsg, SlotFrame, SlotState};

fn float(value: &Value) -> f32 {
    value.as_f64().unwrap_or(f64::NAN) as f32
}

/// Each bone's local transform as received: position, rotation (Unity's axes).
fn bones(datagram: &[Received]) -> HashMap<String, (Vec3, Quat)> {
    datagram
        .iter()
        .filter(|(address, args)| address == "/VMC/Ext/Bone/Pos" && args.len() == 8)
        .map(|(_, args)| {
            let f: Vec<f32> = args[1..].iter().map(float).collect();
            (
                args[0].as_str().unwrap_or_default().to_owned(),
                (
                    Vec3::new(f[0], f[1], f[2]),
                    Quat::from_xyzw(f[3], f[4], f[5], f[6]),
                ),
            )
        })
        .collect()
}

/// Slot 1's tracked frames of the demo, through the real pipeline.
fn demo_slots(count: usize) -> Vec<SlotFrame> {
    let scene = bridge::source::demo::DemoScene::new(1);
    let mut pipeline = bridge::pipeline::Pipeline::default();
    (0..1800)
        .map(|i| pipeline.process(&scene.frame_at(i), 0).slots[0].clone())
        .filter(|slot| slot.state == SlotState::Tracked && slot.pose.is_some())
        .step_by(97)
        .take(count)
        .collect()
}

#[test]
fn every_bone_of_a_posed_frame_arrives_with_its_values() -> anyhow::Result<()> {
    let Some(python) = venv_python("pythonosc")? else {
        return Ok(());
    };
    let mut slots = demo_slots(8);
    assert_eq!(slots.len(), 8);
    // And the T-pose, on the same performer's joints.
    let mut t_pose = slots[0].clone();
    t_pose.pose = t_pose
        .pose
        .map(|pose| HumanoidPose::rest(pose.hips_position_m));
    slots.push(t_pose);

    let receiver = OscReceiver::start(&python, slots.len(), 5.0)?;
    let sender = UdpSocket::bind("127.0.0.1:0")?;
    let mut largest = 0;
    for slot in &slots {
        let bytes = rosc::encoder::encode(&vmc::bundle(slot, 1.5))?;
        largest = largest.max(bytes.len());
        sender.send_to(&bytes, receiver.addr())?;
    }
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()?;
    let received = runtime.block_on(receiver.collect(slots.len(), Duration::from_secs(10)));
    assert_eq!(received.len(), slots.len(), "datagrams lost on loopback");

    let mut worst_deg = 0.0f32;
    let mut worst_m = 0.0f32;
    for (slot, datagram) in slots.iter().zip(&received) {
        let (Some(pose), Some(joints)) = (&slot.pose, &slot.joints) else {
            unreachable!("tracked slots have poses");
        };
        let addresses: Vec<&str> = datagram.iter().map(|(a, _)| a.as_str()).collect();
        assert_eq!(addresses.first(), Some(&"/VMC/Ext/Root/Pos"));
        assert!(
            addresses.ends_with(&["/VMC/Ext/OK", "/VMC/Ext/T"]),
            "{addresses:?}"
        );
        let ok = &datagram[datagram.len() - 2].1;
        assert_eq!(
            ok.iter().filter_map(Value::as_i64).collect::<Vec<_>>(),
            [1, 3, 0, 1]
        );
        let bones = bones(datagram);
        assert_eq!(bones.len(), HumanoidBone::COUNT, "{:?}", bones.keys());
        // Compose the received locals down the hierarchy, as a receiver does, in Unity's axes.
        let mut world: HashMap<HumanoidBone, (Vec3, Quat)> = HashMap::new();
        for bone in HumanoidBone::ALL {
            let (p, q) = bones[bone.unity_name()];
            let composed = match bone.parent() {
                None => (p, q),
                Some(parent) => {
                    let (pp, pq) = world[&parent];
                    (pp + pq * p, pq * q)
                }
            };
            world.insert(bone, composed);
        }
        let hips = pose.hips_position_m;
        for bone in HumanoidBone::ALL {
            let (p, q) = world[&bone];
            // Back from Unity's axes: (−x, y, z) and (x, −y, −z, w).
            let q = Quat::from_xyzw(q.x, -q.y, -q.z, q.w);
            let p = Vec3::new(-p.x, p.y, p.z);
            worst_deg = worst_deg.max(
                q.angle_between(pose.bone_rotations[bone.index()])
                    .to_degrees(),
            );
            let expected = match bone {
                HumanoidBone::Hips => hips,
                _ => {
                    hips + joints[bone.start_joint().index()].position_m
                        - joints[JointId::SpineBase.index()].position_m
                }
            };
            worst_m = worst_m.max(p.distance(expected));
        }
    }
    println!(
        "VMC through python-osc: worst {worst_deg:.4} deg, {worst_m:.6} m; bundles of at most \
         {largest} bytes"
    );
    assert!(
        worst_deg < 0.05 && worst_m < 1e-4,
        "{worst_deg} deg, {worst_m} m"
    );

    // The T-pose: every local rotation the identity.
    let t_bones = bones(&received[received.len() - 1]);
    for (name, (_, q)) in &t_bones {
        assert!(
            q.angle_between(Quat::IDENTITY).to_degrees() < 0.01,
            "{name}: {q}"
        );
    }
    Ok(())
}

#[tokio::test]
async fn the_bridge_sends_each_slot_to_its_receiver_until_told_to_stop() -> anyhow::Result<()> {
    let Some(python) = venv_python("pythonosc")? else {
        return Ok(());
    };
    let receiver = OscReceiver::start(&python, 10_000, 3.0)?;
    let data = temp_dir("vmc");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let (mut operator, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;

    let mut settings = VmcSettings {
        enabled: true,
        ..VmcSettings::default()
    };
    settings.targets[0] = Some(receiver.addr());
    settings.targets[1] = Some(receiver.addr());
    assert_eq!(
        command(&mut operator, 1, ShowCommand::SetVmc(settings.clone())).await?,
        Ok(())
    );
    let started = Instant::now();
    let datagrams = receiver.collect(60, Duration::from_secs(10)).await;
    let elapsed = started.elapsed().as_secs_f32();
    assert_eq!(datagrams.len(), 60, "in {elapsed:.1} s");
    assert!(
        datagrams
            .iter()
            .all(|d| d.iter().any(|(a, _)| a == "/VMC/Ext/T")),
        "a bundle without its time"
    );
    let posed = datagrams
        .iter()
        .filter(|d| bones(d).len() == HumanoidBone::COUNT)
        .count();
    assert!(posed > 0, "no bundle carried a performer's bones");
    println!(
        "the bridge: 60 bundles for two slots in {elapsed:.2} s, {posed} with a performer's bones"
    );

    // The dashboard's status says how the output is doing.
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        anyhow::ensure!(Instant::now() < deadline, "no status with VMC packets");
        if let ServerMsg::Status(status) = next_msg(&mut operator).await?
            && status
                .outputs
                .iter()
                .any(|o| o.name == "VMC" && o.enabled && o.packets_per_s > 0.0)
        {
            break;
        }
    }

    // Hostile settings: refused with a sentence, nothing changed.
    let before = api_state(addr).await?;
    let mut bad = settings.clone();
    bad.targets[3] = "127.0.0.1:0".parse().ok();
    let refused = command(&mut operator, 2, ShowCommand::SetVmc(bad)).await?;
    assert!(
        refused
            .as_ref()
            .is_err_and(|e| e.contains("slot 4") && e.contains("port 0")),
        "{refused:?}"
    );
    let mut bad = settings.clone();
    bad.max_rate_hz = 1000;
    assert!(
        command(&mut operator, 3, ShowCommand::SetVmc(bad))
            .await?
            .is_err()
    );
    assert_eq!(api_state(addr).await?.outputs, before.outputs);

    // Off: nothing more arrives.
    settings.enabled = false;
    assert_eq!(
        command(&mut operator, 4, ShowCommand::SetVmc(settings)).await?,
        Ok(())
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    while receiver.datagrams.try_recv().is_ok() {}
    let after = receiver.collect(1, Duration::from_secs(1)).await;
    assert!(
        after.is_empty(),
        "{} bundles after VMC was turned off",
        after.len()
    );
    bridge.shutdown().await
}
