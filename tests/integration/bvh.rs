//! BVH export read back by a third-party parser with its own forward kinematics (bvhio, in the
//! venv `cargo xtask test` makes; `tests/python/bvh_forward_kinematics.py`): every joint of
//! every frame of the real recordings' performers is where our own forward kinematics of the
//! exported motion puts it, within 1 mm; the file's rate and length are the take's; the
//! skeleton stands close to the sensor's joints; an export never replaces a file; and the
//! dashboard's download (`GET /api/takes/{take}/slot{N}.bvh`) gives the same file with the
//! operator token and a sentence without it.

use std::path::Path;
use std::process::Command;

use anyhow::Context as _;
use bridge::export::{self, ExportError, timeline};
use integration_tests::{repo_root, temp_dir, venv_python};
use serde_json::Value;
use shared::humanoid::HumanoidBone;
use shared::show::ShowState;

/// bvhio's reading of a file: frame count, frame time, and per joint name its world positions.
struct Read {
    frames: usize,
    frame_time_s: f64,
    joints: serde_json::Map<String, Value>,
}

fn read_with_bvhio(python: &Path, file: &Path) -> anyhow::Result<Read> {
    let out = Command::new(python)
        .arg(repo_root().join("tests/python/bvh_forward_kinematics.py"))
        .arg(file)
        .output()
        .context("running bvhio")?;
    anyhow::ensure!(
        out.status.success(),
        "bvhio could not read {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let value: Value = serde_json::from_slice(&out.stdout)?;
    Ok(Read {
        frames: value["frames"].as_u64().context("frames")? as usize,
        frame_time_s: value["frame_time"].as_f64().context("frame_time")?,
        joints: value["joints"].as_object().context("joints")?.clone(),
    })
}

#[test]
fn exported_bvh_read_by_bvhio_matches_our_forward_kinematics_within_a_millimetre() {
    let Some(python) = venv_python("bvhio").unwrap() else {
        return;
    };
    let data = repo_root().join("../shared/data/skeletons");
    if !data.is_dir() {
        eprintln!("skipping: {} is not here", data.display());
        return;
    }
    let show = ShowState::default();
    for name in [
        "kinectron/recorded_skeleton.json",
        "msr-labanotation/Ges01_wavehand.csv",
    ] {
        let take = data.join(name);
        let out_dir = temp_dir("bvh");
        let written = export::export_bvh(&take, &show, &out_dir).unwrap();
        let frames = bridge::take::load_any(&take).unwrap();
        let solved = timeline::solve(&frames, &show);
        let motions = timeline::slot_motions(&solved);
        assert_eq!(written.len(), motions.len());
        assert!(!written.is_empty());
        for (file, motion) in written.iter().zip(&motions) {
            let read = read_with_bvhio(&python, &file.path).unwrap();
            assert_eq!(read.frames, motion.poses.len(), "{name}");
            assert!((read.frame_time_s - motion.frame_time_s).abs() < 1e-6);
            // The take's length at the take's rate.
            let span_s = (solved.t_micros.last().unwrap() - solved.t_micros[0]) as f64 / 1e6;
            assert!(
                ((read.frames - 1) as f64 * read.frame_time_s - span_s).abs() <= read.frame_time_s,
                "{name}: {} frames of {} s for {span_s} s",
                read.frames,
                read.frame_time_s
            );
            let mut worst_m = 0.0f64;
            for (k, pose) in motion.poses.iter().enumerate() {
                let ours = motion.skeleton.joint_positions(pose);
                for bone in HumanoidBone::ALL {
                    let theirs = &read.joints[bone.unity_name()][k];
                    let p = ours[bone.index()];
                    let d = [p.x, p.y, p.z]
                        .iter()
                        .zip(theirs.as_array().unwrap())
                        .map(|(a, b)| (f64::from(*a) - b.as_f64().unwrap()).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    worst_m = worst_m.max(d);
                }
            }
            eprintln!(
                "{name} slot {}: {} frames, bvhio against our forward kinematics worst {:.4} mm",
                file.slot + 1,
                read.frames,
                worst_m * 1e3
            );
            assert!(worst_m < 1e-3, "{name}: {worst_m} m");

            // How near the exported skeleton stands to what the sensor saw (a rigid skeleton
            // cannot follow a sensor whose bone lengths jitter, so this is a figure, bounded).
            let (mut total_m, mut count, mut worst_seen_m) = (0.0f64, 0u32, 0.0f32);
            for sample in solved.slots[file.slot].iter().flatten().filter(|s| s.seen) {
                let posed = motion.skeleton.joint_positions(&sample.pose);
                for bone in HumanoidBone::ALL {
                    let joint = sample.joints[bone.start_joint().index()];
                    if joint.state == shared::TrackingState::Tracked {
                        let d = posed[bone.index()].distance(joint.position_m);
                        total_m += f64::from(d);
                        count += 1;
                        worst_seen_m = worst_seen_m.max(d);
                    }
                }
            }
            let mean_mm = total_m / f64::from(count.max(1)) * 1e3;
            eprintln!(
                "{name} slot {}: skeleton against the sensor's joints mean {mean_mm:.1} mm, \
                 worst {:.1} mm over {count} joints",
                file.slot + 1,
                worst_seen_m * 1e3
            );
            assert!(mean_mm < 40.0, "{name}: {mean_mm} mm");
        }

        // Again into the same folder: refused, and the files are as they were.
        let before: Vec<Vec<u8>> = written
            .iter()
            .map(|f| std::fs::read(&f.path).unwrap())
            .collect();
        match export::export_bvh(&take, &show, &out_dir) {
            Err(ExportError::Exists(path)) => assert_eq!(path, written[0].path),
            other => panic!("a second export into the same folder gave {other:?}"),
        }
        for (file, bytes) in written.iter().zip(before) {
            assert_eq!(std::fs::read(&file.path).unwrap(), bytes);
        }
        std::fs::remove_dir_all(&out_dir).ok();
    }
}

#[test]
fn a_file_that_is_not_a_take_is_refused_and_nothing_is_written() {
    let dir = temp_dir("bvh-bad");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("notes.take");
    std::fs::write(&bad, b"this is not a take").unwrap();
    let out_dir = dir.join("out");
    let err = export::export_bvh(&bad, &ShowState::default(), &out_dir).unwrap_err();
    assert!(matches!(err, ExportError::Take(_)), "{err}");
    assert!(!out_dir.exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[tokio::test]
async fn the_dashboard_downloads_a_takes_performer_with_the_token_only() -> anyhow::Result<()> {
    let bridge = integration_tests::spawn_crowd_bridge().await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let url = |path: &str| format!("http://{addr}{path}");
    let bearer = format!("Bearer {token}");
    let auth = [("Authorization", bearer.as_str())];
    let (status, body) =
        integration_tests::http("GET", &url("/api/takes/crowd.take/slot3.bvh"), &auth, &[]).await?;
    assert_eq!(status, 200, "{body}");
    // What `kehastus export` writes for the slot, from the same take and show.
    let show = integration_tests::api_state(addr).await?;
    let take = bridge.show().takes_dir().join("crowd.take");
    let expected = export::bvh_of_slot(&take, &show, 2)?;
    assert_eq!(body.as_bytes(), expected.as_slice());
    assert!(body.starts_with("HIERARCHY\nROOT Hips"));

    // The GLB: the slot's model as the show has it (none: the mannequin), read by the gltf crate
    // with its animation.
    let (status, _) =
        integration_tests::http("GET", &url("/api/takes/crowd.take/slot3.glb"), &auth, &[]).await?;
    assert_eq!(status, 200);
    let glb = integration_tests::http_bytes(&url("/api/takes/crowd.take/slot3.glb"), &auth).await?;
    let expected = export::download(&take, &show, 2, true, bridge.show().models_dir())?;
    assert_eq!(glb, expected.bytes);
    assert_eq!(expected.file_name, "crowd-slot3-mannequin.glb");
    let parsed = gltf::Gltf::from_slice(&glb)?;
    assert_eq!(
        parsed
            .animations()
            .next()
            .and_then(|a| a.name().map(str::to_owned)),
        Some("crowd slot 3".to_owned())
    );

    for (path, headers, wanted, says) in [
        (
            "/api/takes/crowd.take/slot3.bvh",
            &[][..],
            401,
            "need the operator token",
        ),
        (
            "/api/takes/crowd.take/slot3.bvh",
            &[("Authorization", "Bearer nope")][..],
            401,
            "token is wrong",
        ),
        (
            "/api/takes/crowd.take/slot9.bvh",
            &auth[..],
            404,
            "slot1.bvh to slot6.bvh",
        ),
        (
            "/api/takes/missing.take/slot1.bvh",
            &auth[..],
            404,
            "no take",
        ),
        (
            "/api/takes/..%2Fshow.json/slot1.bvh",
            &auth[..],
            400,
            "take name",
        ),
    ] {
        let (status, body) = integration_tests::http("GET", &url(path), headers, &[]).await?;
        assert_eq!(status, wanted, "{path}: {body}");
        assert!(body.contains(says), "{path}: {body}");
    }
    bridge.shutdown().await
}
