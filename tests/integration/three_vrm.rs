//! An independent oracle for the retarget: three-vrm (pixiv's reference implementation of VRM,
//! from the npm registry, run in Node by `tests/node/three_vrm_pose.mjs`) poses every VRM in
//! ../shared/data/avatars from the same stream as Kehastus, and each humanoid bone's node must
//! end up turned the same way in both — head, hands and feet included, the bones whose
//! direction no child defines. Figures go to `target/test-output/three-vrm-figures.json`.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context as _;
use glam::Quat;
use integration_tests::{node_packages, repo_root, run_with_input, test_output_dir};
use serde_json::{Value, json};
use shared::avatar::retarget::Retarget;
use shared::avatar::rig::Rig;
use shared::humanoid::{HumanoidBone, HumanoidPose};

/// The worst a bone may differ from three-vrm's, degrees: what single-precision maths leaves.
const WORST_DEG: f32 = 0.5;

/// The Node script, if Node.js and its packages are installed.
fn three_vrm() -> anyhow::Result<Option<PathBuf>> {
    Ok(node_packages(&["@pixiv/three-vrm", "three"])?.map(|dir| dir.join("three_vrm_pose.mjs")))
}

/// Poses of slot 1 from a recording run through the real pipeline, every `step`th.
fn poses(frames: &[bridge::source::RawFrame], step: usize) -> Vec<HumanoidPose> {
    let mut pipeline = bridge::pipeline::Pipeline::default();
    let poses: Vec<HumanoidPose> = frames
        .iter()
        .filter_map(|raw| {
            let frame = pipeline.process(raw, 0);
            let slot = &frame.slots[0];
            matches!(
                slot.state,
                shared::SlotState::Tracked | shared::SlotState::Entering
            )
            .then_some(slot.pose)
            .flatten()
        })
        .collect();
    poses.into_iter().step_by(step).collect()
}

/// three-vrm's posed world rotation of each bone's node, per pose.
fn posed_by_three_vrm(
    script: &Path,
    model: &Path,
    poses: &[HumanoidPose],
) -> anyhow::Result<Vec<serde_json::Map<String, Value>>> {
    let input: Vec<Value> = poses
        .iter()
        .map(|pose| {
            HumanoidBone::ALL
                .iter()
                .map(|bone| {
                    let q = pose.bone_rotations[bone.index()];
                    (bone.vrm_name().to_owned(), json!([q.x, q.y, q.z, q.w]))
                })
                .collect::<serde_json::Map<_, _>>()
                .into()
        })
        .collect();
    let stdout = run_with_input(
        Command::new("node").arg(script).arg(model),
        serde_json::to_vec(&input)?,
    )
    .with_context(|| format!("three-vrm failed on {}", model.display()))?;
    let frames: Vec<serde_json::Map<String, Value>> = serde_json::from_slice(&stdout)?;
    anyhow::ensure!(frames.len() == poses.len(), "{} frames back", frames.len());
    Ok(frames)
}

fn quat(value: &Value) -> Option<Quat> {
    let v: Vec<f32> = value
        .as_array()?
        .iter()
        .filter_map(|x| x.as_f64().map(|x| x as f32))
        .collect();
    (v.len() == 4).then(|| Quat::from_xyzw(v[0], v[1], v[2], v[3]).normalize())
}

#[test]
fn three_vrm_turns_every_bone_of_every_vrm_as_kehastus_does() -> anyhow::Result<()> {
    // Hundreds of MiB of rigs and poses: not while another test measures its memory.
    let _memory = integration_tests::PROCESS_MEMORY.blocking_lock();
    let data = repo_root().join("../shared/data");
    if !data.exists() {
        eprintln!("skipping: {} is not here", data.display());
        return Ok(());
    }
    let Some(script) = three_vrm()? else {
        return Ok(());
    };
    let kinectron =
        bridge::take::load_any(&data.join("skeletons/kinectron/recorded_skeleton.json"))?;
    let scene = bridge::source::demo::DemoScene::new(1);
    let demo: Vec<_> = (150..1950).map(|i| scene.frame_at(i)).collect();
    let mut all_poses = poses(&kinectron, 5);
    all_poses.extend(poses(&demo, 10));
    assert!(all_poses.len() > 100, "{} poses", all_poses.len());

    let mut models: Vec<PathBuf> = std::fs::read_dir(data.join("avatars"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|dir| dir.is_dir())
        .flat_map(|dir| std::fs::read_dir(dir).into_iter().flatten())
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "vrm"))
        .collect();
    models.sort();
    assert!(models.len() >= 2, "VRM files: {models:?}");

    let mut figures = Vec::new();
    let mut failures = Vec::new();
    for model in &models {
        let rig = Rig::load(&std::fs::read(model)?, &|_| None)?;
        let retarget = Retarget::new(&rig);
        let reference = posed_by_three_vrm(&script, model, &all_poses)?;
        let deltas: Vec<Vec<Quat>> = all_poses
            .iter()
            .map(|pose| retarget.deltas(&rig, pose))
            .collect();
        let name = model
            .strip_prefix(data.join("avatars"))
            .unwrap_or(model)
            .display()
            .to_string();
        for bone in HumanoidBone::ALL {
            let Some(node) = rig.humanoid[bone.index()] else {
                continue;
            };
            let bind = rig.nodes[node].bind_rotation();
            let (mut sum, mut worst, mut samples) = (0.0f64, 0.0f32, 0u32);
            for (deltas, theirs) in deltas.iter().zip(&reference) {
                let Some(theirs) = theirs.get(bone.vrm_name()).and_then(quat) else {
                    anyhow::bail!("three-vrm has no {} in {name}", bone.vrm_name());
                };
                let ours = (deltas[node] * bind).normalize();
                let angle = ours.angle_between(theirs).to_degrees();
                sum += f64::from(angle);
                worst = worst.max(angle);
                samples += 1;
            }
            let mean = sum / f64::from(samples.max(1));
            figures.push(json!({
                "model": name, "bone": bone.vrm_name(), "samples": samples,
                "mean_deg": (mean * 1000.0).round() / 1000.0,
                "worst_deg": (f64::from(worst) * 1000.0).round() / 1000.0,
            }));
            println!(
                "{name:<40} {:<14} mean {mean:.3} deg, worst {worst:.3} deg",
                bone.vrm_name()
            );
            if worst > WORST_DEG {
                failures.push(format!("{name} {}: worst {worst:.2} deg", bone.vrm_name()));
            }
        }
    }
    std::fs::write(
        test_output_dir().join("three-vrm-figures.json"),
        serde_json::to_string_pretty(&figures)?,
    )?;
    assert!(
        failures.is_empty(),
        "bones turned unlike three-vrm's (more than {WORST_DEG} deg):\n{}",
        failures.join("\n")
    );
    Ok(())
}
