//! Retarget fidelity on every real model in ../shared/data/avatars: pose the rig natively from
//! the real Kinectron recording and from the demo scenario, and compare each mapped bone's posed
//! direction (from posed joint positions) with the input bone (VRMs: three_vrm.rs). Figures go to
//! `target/test-output/retarget-figures.json` and docs/BENCHMARKS.md.

use std::path::Path;

use glam::Vec3;
use integration_tests::{AVATAR_FILES, repo_root, test_output_dir};
use shared::avatar::humanoid_map::MappingSource;
use shared::avatar::retarget::Retarget;
use shared::avatar::rig::Rig;
use shared::humanoid::{HumanoidBone, HumanoidPose};
use shared::{JointId, StageJoint, TrackingState};

fn load(path: &Path) -> anyhow::Result<Rig> {
    let bytes = std::fs::read(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(Rig::load(&bytes, &|uri: &str| {
        std::fs::read(dir.join(uri)).ok()
    })?)
}

/// Poses and joints of slot 1 from a recording run through the real pipeline.
fn poses(frames: &[bridge::source::RawFrame]) -> Vec<(HumanoidPose, [StageJoint; JointId::COUNT])> {
    let mut pipeline = bridge::pipeline::Pipeline::default();
    frames
        .iter()
        .filter_map(|raw| {
            let frame = pipeline.process(raw, 0);
            let slot = &frame.slots[0];
            let live = matches!(
                slot.state,
                shared::SlotState::Tracked | shared::SlotState::Entering
            );
            live.then_some((slot.pose?, slot.joints?))
        })
        .collect()
}

#[derive(Default, Debug)]
struct Errors {
    samples: u32,
    sum_deg: f64,
    worst_deg: f32,
    worst_bone: &'static str,
}

fn measure(
    rig: &Rig,
    retarget: &Retarget,
    poses: &[(HumanoidPose, [StageJoint; JointId::COUNT])],
) -> Errors {
    let mut errors = Errors::default();
    let stage_from_model = retarget.facing.inverse();
    for (pose, joints) in poses {
        let deltas = retarget.deltas(rig, pose);
        let positions = retarget.posed_positions(rig, &deltas);
        for bone in HumanoidBone::ALL {
            let Some(node) = rig.humanoid[bone.index()] else {
                continue;
            };
            if !retarget.has_direction(bone) {
                continue;
            }
            let (head, tail) = bone.kinect_joints();
            if joints[head.index()].state == TrackingState::NotTracked
                || joints[tail.index()].state == TrackingState::NotTracked
            {
                continue;
            }
            let observed = (joints[tail.index()].position_m - joints[head.index()].position_m)
                .normalize_or_zero();
            let child = bone_child_position(rig, bone, node, &positions, &deltas);
            let Some(posed) = child.map(|c| stage_from_model * (c - positions[node])) else {
                continue;
            };
            let angle = posed
                .normalize_or_zero()
                .angle_between(observed)
                .to_degrees();
            errors.samples += 1;
            errors.sum_deg += f64::from(angle);
            if angle > errors.worst_deg {
                errors.worst_bone = bone.vrm_name();
            }
            errors.worst_deg = errors.worst_deg.max(angle);
        }
    }
    errors
}

/// Where the posed bone points to: its mapped child bone; for an end bone, what the rig says of
/// it (a foot's toes: its one child or the one named so; a head's or a hand's line from the
/// bone above it, turned as the bone is turned).
fn bone_child_position(
    rig: &Rig,
    bone: HumanoidBone,
    node: usize,
    positions: &[Vec3],
    deltas: &[glam::Quat],
) -> Option<Vec3> {
    // The next bone of the chain (the head continues the neck's line past the Kinect's head
    // joint, so it is the neck's next bone too).
    let child_bone = HumanoidBone::ALL.into_iter().find(|&b| {
        b.parent() == Some(bone)
            && (b.kinect_joints().0 == bone.kinect_joints().1 || b == HumanoidBone::Head)
            && rig.humanoid[b.index()].is_some()
    });
    if let Some(child) = child_bone.and_then(|b| rig.humanoid[b.index()]) {
        return Some(positions[child]);
    }
    if matches!(bone, HumanoidBone::LeftFoot | HumanoidBone::RightFoot) {
        return rig.toes(node).map(|t| positions[t]);
    }
    let above = std::iter::successors(bone.parent(), |b| b.parent()).find_map(|b| rig.node(b))?;
    let line = rig.nodes[node].bind_position() - above.bind_position();
    Some(positions[node] + deltas[node] * line)
}

#[test]
fn every_model_follows_the_pose_bone_for_bone() -> anyhow::Result<()> {
    // Hundreds of MiB of rigs and poses: not while another test measures its memory.
    let _memory = integration_tests::PROCESS_MEMORY.blocking_lock();
    let data = repo_root().join("../shared/data");
    if !data.exists() {
        eprintln!("skipping: {} is not here", data.display());
        return Ok(());
    }
    let kinectron =
        bridge::take::load_any(&data.join("skeletons/kinectron/recorded_skeleton.json"))?;
    let scene = bridge::source::demo::DemoScene::new(1);
    let demo: Vec<_> = (150..1950).map(|i| scene.frame_at(i)).collect();
    let inputs = [("kinectron", poses(&kinectron)), ("demo", poses(&demo))];

    let mut figures = Vec::new();
    let mut rigs = vec![(
        "default mannequin (generated)".to_owned(),
        Rig::load(&shared::avatar::mannequin::mannequin_glb([0.5; 3]), &|_| {
            None
        })?,
    )];
    for model in AVATAR_FILES {
        rigs.push((model.to_owned(), load(&data.join("avatars").join(model))?));
    }
    // A VRM turns its bones from the rest pose its file declares, not from the directions of
    // its nodes: three_vrm.rs holds those to three-vrm's.
    rigs.retain(|(_, rig)| !matches!(rig.mapping, MappingSource::Vrm0 | MappingSource::Vrm1));
    for (model, rig) in &rigs {
        let rig = rig.clone();
        let retarget = Retarget::new(&rig);
        let mapped = rig.humanoid.iter().filter(|n| n.is_some()).count();
        for (input, poses) in &inputs {
            let errors = measure(&rig, &retarget, poses);
            let mean = (errors.sum_deg / f64::from(errors.samples.max(1))) as f32;
            println!(
                "{model:<45} {input:<9} mapping {:?} ({mapped} bones): mean {mean:.2} deg, worst {:.2} deg over {}",
                rig.mapping, errors.worst_deg, errors.samples
            );
            figures.push(serde_json::json!({
                "model": model, "input": input, "mapping": format!("{:?}", rig.mapping),
                "mapped_bones": mapped, "samples": errors.samples,
                "mean_deg": (mean * 100.0).round() / 100.0,
                "worst_deg": (errors.worst_deg * 100.0).round() / 100.0,
            }));
            assert!(errors.samples > 100, "{model} {input}: {errors:?}");
            assert!(
                mean <= 1.0 && errors.worst_deg <= 3.0,
                "{model} {input}: mean {mean}, {errors:?}"
            );
        }
    }
    std::fs::write(
        test_output_dir().join("retarget-figures.json"),
        serde_json::to_string_pretty(&figures)?,
    )?;
    Ok(())
}

#[test]
fn every_model_is_mapped_with_both_sides() -> anyhow::Result<()> {
    let data = repo_root().join("../shared/data/avatars");
    if !data.exists() {
        eprintln!("skipping: {} is not here", data.display());
        return Ok(());
    }
    for model in AVATAR_FILES {
        let rig = load(&data.join(model))?;
        for bone in [
            HumanoidBone::Hips,
            HumanoidBone::LeftUpperArm,
            HumanoidBone::RightUpperArm,
            HumanoidBone::LeftUpperLeg,
            HumanoidBone::RightUpperLeg,
        ] {
            assert!(
                rig.humanoid[bone.index()].is_some(),
                "{model}: no {}",
                bone.vrm_name()
            );
        }
        // Left is left: the left arm is on the model's left of its facing.
        let retarget = Retarget::new(&rig);
        let left = rig
            .node(HumanoidBone::LeftUpperArm)
            .map(|n| n.bind_position())
            .unwrap_or_default();
        let right = rig
            .node(HumanoidBone::RightUpperArm)
            .map(|n| n.bind_position())
            .unwrap_or_default();
        let across = retarget.facing.inverse() * (left - right);
        assert!(
            across.x > 0.0,
            "{model}: left arm not on the left ({across})"
        );
    }
    Ok(())
}

/// The VRM 1.0 debug robot has no skin: rigid meshes hang under its bone nodes. Each must move
/// as its bone does: posed, every part keeps its shape, and the parts of the lowered arm go
/// down with it while the rest stay where they were.
#[test]
fn rigid_parts_under_bone_nodes_move_with_their_bones() -> anyhow::Result<()> {
    let path = repo_root().join("../shared/data/avatars/VRM1-DebugRobot/debug_robot.vrm");
    if !path.is_file() {
        eprintln!("skipping: {} is not there", path.display());
        return Ok(());
    }
    let model = shared::avatar::model::AvatarModel::load(&std::fs::read(&path)?, &|_| None)?;
    // The rigid parts, by the node each hangs from; they are drawn merged by colour.
    let mut parts: Vec<(usize, usize, Vec<usize>)> = Vec::new(); // (mesh, node, vertices)
    for (m, mesh) in model.meshes.iter().enumerate() {
        for (slot, &node) in mesh.joint_nodes.iter().enumerate() {
            let vertices: Vec<usize> = (0..mesh.vertices.len())
                .filter(|&v| mesh.vertices[v].joints[0] as usize == slot)
                .collect();
            if !vertices.is_empty() {
                parts.push((m, node, vertices));
            }
        }
    }
    assert!(
        parts.len() >= 20,
        "{} parts: the rigid meshes were not read",
        parts.len()
    );
    assert!(
        model.meshes.len() <= 4,
        "{} draws for one robot",
        model.meshes.len()
    );
    let hips = Vec3::new(0.0, 0.9, -2.0);
    let rest = HumanoidPose::rest(hips);
    let mut lowered = rest;
    let down = glam::Quat::from_rotation_z(-std::f32::consts::FRAC_PI_2);
    for bone in [
        HumanoidBone::LeftUpperArm,
        HumanoidBone::LeftLowerArm,
        HumanoidBone::LeftHand,
    ] {
        lowered.bone_rotations[bone.index()] = down;
    }
    let skin = |pose: &HumanoidPose| -> Vec<Vec<Vec3>> {
        let palettes = model.palettes(pose, 0.8);
        parts
            .iter()
            .map(|(m, _, vertices)| {
                vertices
                    .iter()
                    .map(|&v| model.meshes[*m].vertices[v].skinned_position(&palettes[*m]))
                    .collect()
            })
            .collect()
    };
    let (at_rest, posed) = (skin(&rest), skin(&lowered));
    // Where each humanoid bone's node is, on the stage, for a pose.
    let bone_positions = |pose: &HumanoidPose| -> Vec<Vec3> {
        let deltas = model.retarget.deltas(&model.rig, pose);
        let stage_from_model = model.retarget.stage_from_model(&model.rig, pose, 0.8);
        model
            .retarget
            .posed_positions(&model.rig, &deltas)
            .iter()
            .map(|p| stage_from_model.transform_point3(*p))
            .collect()
    };
    let (bones_at_rest, bones_posed) = (bone_positions(&rest), bone_positions(&lowered));
    let is_bone = |n: usize| model.rig.humanoid.contains(&Some(n));
    let centroid =
        |points: &[Vec3]| points.iter().copied().sum::<Vec3>() / points.len().max(1) as f32;
    let mut moved = 0;
    let mut hand_drop_m = 0.0f32;
    for (part, (a, b)) in at_rest.iter().zip(&posed).enumerate() {
        // Rigid: the distances between a part's vertices do not change.
        for (i, j) in [
            (0, a.len() / 2),
            (0, a.len() - 1),
            (a.len() / 3, a.len() - 1),
        ] {
            let (before, after) = (a[i].distance(a[j]), b[i].distance(b[j]));
            assert!(
                (before - after).abs() < 1e-3,
                "part {part} changed shape: {before} → {after}"
            );
        }
        // Attached: it keeps its distance to the bone it hangs under.
        let mut bone = parts[part].1;
        while !is_bone(bone) {
            match model.rig.nodes[bone].parent {
                Some(parent) => bone = parent,
                None => break,
            }
        }
        let before = centroid(a).distance(bones_at_rest[bone]);
        let after = centroid(b).distance(bones_posed[bone]);
        assert!(
            (before - after).abs() < 1e-3,
            "part {part} came off its bone: {before} → {after}"
        );
        if centroid(a).distance(centroid(b)) > 0.05 {
            moved += 1;
            assert!(
                centroid(a).x > 0.0,
                "part {part} moved but is not on the left arm"
            );
        }
        if model.rig.humanoid[HumanoidBone::LeftHand.index()] == Some(bone) {
            hand_drop_m = hand_drop_m.max(centroid(a).y - centroid(b).y);
        }
    }
    assert!(
        hand_drop_m > 0.2,
        "the left hand's parts went down only {hand_drop_m} m"
    );
    assert!(moved >= 2, "only {moved} parts followed the lowered arm");
    assert!(
        moved < at_rest.len() / 2,
        "{moved} parts moved: more than an arm"
    );
    println!(
        "debug robot: {} rigid parts, {moved} followed the lowered left arm, its hand {hand_drop_m:.2} m down",
        at_rest.len()
    );
    Ok(())
}

/// Textured models keep their base colour textures (JPEG in CesiumMan, PNG in the others), and
/// their meshes carry texture coordinates inside the texture.
#[test]
fn base_colour_textures_are_decoded() -> anyhow::Result<()> {
    let data = repo_root().join("../shared/data/avatars");
    if !data.exists() {
        eprintln!("skipping: {} is not here", data.display());
        return Ok(());
    }
    for (file, min_textures) in [
        ("CesiumMan/CesiumMan.glb", 1),
        ("Cryptovoxels-VRM0/cryptovoxels.vrm", 0),
        ("Kenney-MiniCharacter/character-female-a.glb", 0), // its colormap.png is not shipped
        ("RobotExpressive/RobotExpressive.glb", 0),
    ] {
        let path = data.join(file);
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let model =
            shared::avatar::model::AvatarModel::load(&std::fs::read(&path)?, &|uri: &str| {
                std::fs::read(dir.join(uri)).ok()
            })?;
        if file.starts_with("Kenney") {
            let warned = model.warnings.iter().any(|w| w.contains("colormap.png"));
            assert!(
                warned,
                "{file}: the missing texture is not reported: {:?}",
                model.warnings
            );
        }
        assert!(
            model.textures.len() >= min_textures,
            "{file}: {} textures",
            model.textures.len()
        );
        let decoded: Vec<&shared::avatar::texture::Texture> = model
            .textures
            .iter()
            .filter_map(shared::avatar::texture::TextureData::rgba)
            .collect();
        assert_eq!(
            decoded.len(),
            model.textures.len(),
            "{file}: natively, textures are decoded"
        );
        for texture in &decoded {
            assert_eq!(
                texture.rgba.len(),
                (texture.width * texture.height * 4) as usize
            );
            assert!(texture.width.max(texture.height) <= shared::avatar::texture::MAX_TEXTURE_SIDE);
        }
        let textured: Vec<_> = model
            .meshes
            .iter()
            .filter(|m| m.texture.is_some())
            .collect();
        assert_eq!(textured.is_empty(), min_textures == 0, "{file}");
        for mesh in textured {
            let inside = mesh
                .vertices
                .iter()
                .filter(|v| v.uv.iter().all(|c| (-0.01..=1.01).contains(c)))
                .count();
            assert!(
                inside * 10 >= mesh.vertices.len() * 9,
                "{file}: texture coordinates outside"
            );
        }
        println!(
            "{file}: {} textures ({}), {} of {} meshes textured",
            model.textures.len(),
            decoded
                .iter()
                .map(|t| format!("{}×{}", t.width, t.height))
                .collect::<Vec<_>>()
                .join(", "),
            model.meshes.iter().filter(|m| m.texture.is_some()).count(),
            model.meshes.len()
        );
    }
    Ok(())
}

/// A closed hand makes a fist on every rig with fingers (the mannequin and the three real models
/// that have them): each finger's tip comes closer to the wrist; the lasso keeps the index and
/// middle fingers out and curls the others.
#[test]
fn closed_hands_make_fists_on_every_rig_with_fingers() -> anyhow::Result<()> {
    use shared::avatar::fingers::Finger;
    use shared::humanoid::HandShape;
    let mut rigs = vec![(
        "mannequin".to_owned(),
        Rig::load(&shared::avatar::mannequin::mannequin_glb([0.5; 3]), &|_| {
            None
        })?,
    )];
    for model in [
        "RobotExpressive/RobotExpressive.glb",
        "Cryptovoxels-VRM0/cryptovoxels.vrm",
        "VRM1-DebugRobot/debug_robot.vrm",
    ] {
        let path = repo_root().join("../shared/data/avatars").join(model);
        if path.is_file() {
            rigs.push((model.to_owned(), load(&path)?));
        } else {
            eprintln!("skipping {model}: {} is not there", path.display());
        }
    }
    let mut report = Vec::new();
    for (name, rig) in &rigs {
        let retarget = Retarget::new(rig);
        let posed = |shape: HandShape| {
            let mut pose = HumanoidPose::rest(Vec3::ZERO);
            pose.hands = [shape; 2];
            let deltas = retarget.deltas(rig, &pose);
            retarget.posed_positions(rig, &deltas)
        };
        let (open, fist, lasso) = (
            posed(HandShape::OPEN),
            posed(HandShape::FIST),
            posed(HandShape::LASSO),
        );
        let mut fingers = 0;
        for (side, hand) in [(0, HumanoidBone::LeftHand), (1, HumanoidBone::RightHand)] {
            // The hand, or where a rig without a hand bone hangs its palms: the forearm.
            let wrist = rig.humanoid[hand.index()]
                .or_else(|| hand.parent().and_then(|arm| rig.humanoid[arm.index()]))
                .ok_or_else(|| anyhow::anyhow!("{name}: no hand and no forearm"))?;
            for (f, finger) in Finger::ALL.into_iter().enumerate() {
                let chain: Vec<usize> = rig.fingers[side][f].iter().flatten().copied().collect();
                let Some(&last) = chain.last() else { continue };
                if chain.len() < 2 {
                    continue;
                }
                // The tip: past the last joint where the rig has a node there. A finger folds
                // toward the wrist; the thumb folds across the palm, toward the little finger.
                let tip = rig.nodes[last].children.first().copied().unwrap_or(last);
                let knuckle = |f: usize| rig.fingers[side][f][0];
                // A finger folds toward the node it hangs off: the hand, or a palm bone.
                let base = knuckle(f)
                    .and_then(|k| rig.nodes[k].parent)
                    .unwrap_or(wrist);
                let toward = if finger == Finger::Thumb {
                    knuckle(4).or(knuckle(3)).unwrap_or(wrist)
                } else {
                    base
                };
                let reach = |positions: &[Vec3]| positions[tip].distance(positions[toward]);
                let (o, c, l) = (reach(&open), reach(&fist), reach(&lasso));
                let closes = if finger == Finger::Thumb { 0.97 } else { 0.85 };
                // Thumbs sit every which way on third-party rigs (off the forearm, pointing
                // down): their fold is checked on the mannequin, whose thumb is the VRM T-pose's.
                if finger == Finger::Thumb && name != "mannequin" {
                    continue;
                }
                assert!(
                    c < o * closes,
                    "{name} {finger:?} side {side}: open {o:.3}, fist {c:.3}"
                );
                if matches!(finger, Finger::Index | Finger::Middle) {
                    assert!(
                        (l - o).abs() < o * 0.03,
                        "{name} {finger:?}: the lasso keeps it out ({o:.3} vs {l:.3})"
                    );
                } else if finger != Finger::Thumb {
                    assert!(l < o * closes, "{name} {finger:?}: the lasso curls it");
                }
                fingers += 1;
            }
        }
        assert!(fingers >= 6, "{name}: only {fingers} fingers found");
        report.push(format!("{name}: {fingers} fingers curl"));
    }
    println!("fists: {}", report.join("; "));
    Ok(())
}
