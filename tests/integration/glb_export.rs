//! The GLB export of the real Kinectron take on every model in ../shared/data/avatars and the
//! default mannequin, checked by two third-party programs: the Khronos glTF Validator (npm
//! `gltf-validator`, `tests/node/gltf_validate.mjs`) finds no error the model's own file does not
//! have (the mannequin's and most real models': none at all), and three.js (GLTFLoader
//! and AnimationMixer, `tests/node/gltf_animation.mjs`) plays the animation so that every
//! humanoid bone stands where the stage puts it for the take's pose (within 1 mm) and points
//! the same way (within 1°).

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

use anyhow::Context as _;
use bridge::export::{self, Format, timeline};
use glam::Vec3;
use integration_tests::{node_packages, repo_root, run_with_input, temp_dir};
use serde_json::Value;
use shared::avatar::retarget::Retarget;
use shared::avatar::rig::Rig;
use shared::humanoid::HumanoidBone;
use shared::show::ShowState;

/// The worst a bone's direction may differ from the pose's, degrees.
const WORST_DEG: f32 = 1.0;

fn node(dir: &Path, script: &str, args: &[&str], stdin: &str) -> anyhow::Result<Value> {
    let out = run_with_input(
        Command::new("node")
            .arg(dir.join(script))
            .args(args)
            .current_dir(dir),
        stdin.as_bytes().to_vec(),
    )?;
    Ok(serde_json::from_slice(&out)?)
}

#[test]
fn every_model_carries_the_take_as_an_animation_three_js_plays_right() -> anyhow::Result<()> {
    let Some(dir) = node_packages(&["three", "gltf-validator"])? else {
        return Ok(());
    };
    let take = repo_root().join("../shared/data/skeletons/kinectron/recorded_skeleton.json");
    let avatars = repo_root().join("../shared/data/avatars");
    if !take.is_file() || !avatars.is_dir() {
        eprintln!("skipping: ../shared/data is not here");
        return Ok(());
    }
    let mut models: Vec<(String, Vec<u8>)> = vec![(
        "mannequin".to_owned(),
        shared::avatar::mannequin::mannequin_glb([0.5, 0.5, 0.5]),
    )];
    for file in [
        "CesiumMan/CesiumMan.glb",
        "RobotExpressive/RobotExpressive.glb",
        "Kenney-MiniCharacter/character-female-a.glb",
        "Cryptovoxels-VRM0/cryptovoxels.vrm",
        "VRM1-DebugRobot/debug_robot.vrm",
    ] {
        let path = avatars.join(file);
        let stem = path
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        models.push((stem, std::fs::read(&path)?));
    }
    let show = ShowState::default();
    let frames = bridge::take::load_any(&take)?;
    let motions = timeline::slot_motions(&timeline::solve(&frames, &show));
    let motion = &motions[0];
    let out_dir = temp_dir("glb");
    for (name, model) in &models {
        let written = export::export(
            &take,
            &show,
            &out_dir,
            &[Format::Glb {
                model_name: name.clone(),
                model: model.clone(),
            }],
        )?;
        let file = &written[0].path;
        let size = std::fs::metadata(file)?.len();
        // No error the model's own file does not have already (some real models carry a few,
        // such as weights that do not sum to one).
        let report = node(&dir, "gltf_validate.mjs", &[&file.to_string_lossy()], "")?;
        let original_path = out_dir.join(format!("{name}-original.glb"));
        std::fs::write(&original_path, model)?;
        let original = node(
            &dir,
            "gltf_validate.mjs",
            &[&original_path.to_string_lossy()],
            "",
        )?;
        let errors = |r: &Value| -> BTreeSet<String> {
            r["errors"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|e| e.as_str().map(str::to_owned))
                .collect()
        };
        let new_errors: Vec<String> = errors(&report)
            .difference(&errors(&original))
            .take(5)
            .cloned()
            .collect();
        assert!(
            new_errors.is_empty(),
            "{name}: the export adds errors: {new_errors:?}"
        );
        let own_errors = original["numErrors"].as_u64().unwrap_or(0);
        // Every 10th frame, played by three.js.
        let ks: Vec<usize> = (0..motion.poses.len()).step_by(10).collect();
        let times: Vec<f64> = ks.iter().map(|&k| k as f64 * motion.frame_time_s).collect();
        let played = node(
            &dir,
            "gltf_animation.mjs",
            &[&file.to_string_lossy(), "recorded_skeleton slot 1"],
            &serde_json::to_string(&times)?,
        )?;
        let rig = Rig::load(model, &|_| None)?;
        let retarget = Retarget::new(&rig);
        let (mut worst_deg, mut worst_m, mut compared, mut placed) = (0.0f32, 0.0f32, 0, 0);
        for (i, &k) in ks.iter().enumerate() {
            let pose = &motion.poses[k];
            // Where the stage puts each node for this pose.
            let deltas = retarget.deltas(&rig, pose);
            let stage_from_model = retarget.stage_from_model(&rig, pose, motion.leg_m);
            let staged: Vec<Vec3> = retarget
                .posed_positions(&rig, &deltas)
                .iter()
                .map(|p| stage_from_model.transform_point3(*p))
                .collect();
            let played_at = |node: usize| -> Option<Vec3> {
                let p = played[i][node.to_string()].as_array()?;
                Some(Vec3::new(
                    p[0].as_f64()? as f32,
                    p[1].as_f64()? as f32,
                    p[2].as_f64()? as f32,
                ))
            };
            for bone in HumanoidBone::ALL {
                let Some(node) = rig.humanoid[bone.index()] else {
                    continue;
                };
                let played_here = played_at(node).context("a humanoid node three.js lacks")?;
                if std::env::var("GLB_DEBUG").is_ok() && i < 2 && bone == HumanoidBone::Hips
                    || std::env::var("GLB_DEBUG").is_ok()
                        && i == 0
                        && bone == HumanoidBone::LeftHand
                {
                    eprintln!(
                        "DBG {name} k={k} {bone:?} node {node}: played {played_here} staged {}",
                        staged[node]
                    );
                }
                worst_m = worst_m.max(played_here.distance(staged[node]));
                placed += 1;
                // The bone's direction: toward its child bone on the chain.
                let child = HumanoidBone::ALL.iter().find(|c| {
                    c.parent() == Some(bone)
                        && !matches!(
                            c,
                            HumanoidBone::LeftShoulder
                                | HumanoidBone::RightShoulder
                                | HumanoidBone::LeftUpperLeg
                                | HumanoidBone::RightUpperLeg
                        )
                });
                let Some(to) = child.and_then(|c| rig.humanoid[c.index()]) else {
                    continue;
                };
                let (Some(played_dir), Some(staged_dir)) = (
                    played_at(to).and_then(|b| (b - played_here).try_normalize()),
                    (staged[to] - staged[node]).try_normalize(),
                ) else {
                    continue;
                };
                worst_deg = worst_deg.max(played_dir.angle_between(staged_dir).to_degrees());
                compared += 1;
            }
        }
        println!(
            "GLB {name}: {size} bytes, {} frames, validator: no new error ({own_errors} of the \
             model's own), warnings {}; three.js worst {:.2} mm over {placed} bone-frames, \
             {worst_deg:.3}° over {compared} with a child bone",
            motion.poses.len(),
            report["warnings"],
            worst_m * 1e3
        );
        assert!(placed > 0, "{name}: no bones compared");
        assert!(worst_deg < WORST_DEG, "{name}: {worst_deg}°");
        assert!(worst_m < 1e-3, "{name}: {worst_m} m");
    }
    std::fs::remove_dir_all(&out_dir).ok();
    Ok(())
}
