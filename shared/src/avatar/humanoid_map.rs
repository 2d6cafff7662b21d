//! Which node is which humanoid bone: the VRM extension when the file has one (1.0
//! `VRMC_vrm.humanoid`, 0.x `VRM.humanoid`), else the bones' names (Mixamo, Blender, Kinect and
//! plain-word conventions), else the skeleton's shape (hips branch into two legs and a spine, the
//! chest into two arms and a neck).

use crate::humanoid::HumanoidBone;

use super::AvatarError;
use super::rig_node::RigNode;

/// How the humanoid bones were found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MappingSource {
    /// The VRM 1.0 extension.
    Vrm1,
    /// The VRM 0.x extension.
    Vrm0,
    /// Bone names.
    Names,
    /// The skeleton's topology.
    Topology,
}

type Mapping = [Option<usize>; HumanoidBone::COUNT];

/// Maps a document's nodes to humanoid bones.
pub fn map(
    document: &gltf::Document,
    nodes: &[RigNode],
) -> Result<(Mapping, MappingSource), AvatarError> {
    if let Some(mapping) = from_vrm1(document, nodes.len()) {
        return Ok((mapping, MappingSource::Vrm1));
    }
    if let Some(mapping) = from_vrm0(document, nodes.len()) {
        return Ok((mapping, MappingSource::Vrm0));
    }
    // Skin joints first: a mesh's own node may carry a bone's name (RobotExpressive's
    // `Hand.L` mesh beside its `LowerArm.L` joint), and posing it moves nothing.
    let joints: Vec<bool> = nodes.iter().map(|n| n.is_joint).collect();
    if joints.contains(&true) {
        let by_joint_names = from_names(nodes, &joints);
        if usable(&by_joint_names) {
            return Ok((by_joint_names, MappingSource::Names));
        }
    }
    let by_names = from_names(nodes, &vec![true; nodes.len()]);
    if usable(&by_names) {
        return Ok((by_names, MappingSource::Names));
    }
    let by_shape = from_topology(nodes);
    if usable(&by_shape) {
        return Ok((by_shape, MappingSource::Topology));
    }
    Err(AvatarError::NotHumanoid(
        "no VRM humanoid, no recognisable bone names, and no hips with two legs and a spine"
            .to_owned(),
    ))
}

/// Enough to pose: hips, and an arm or a leg on each side.
fn usable(mapping: &Mapping) -> bool {
    use HumanoidBone::*;
    let has = |b: HumanoidBone| mapping[b.index()].is_some();
    has(Hips)
        && (has(LeftUpperArm) || has(LeftUpperLeg))
        && (has(RightUpperArm) || has(RightUpperLeg))
}

fn bone_by_vrm_name(name: &str) -> Option<HumanoidBone> {
    HumanoidBone::ALL.into_iter().find(|b| b.vrm_name() == name)
}

fn from_vrm1(document: &gltf::Document, node_count: usize) -> Option<Mapping> {
    let bones = document
        .extensions()?
        .get("VRMC_vrm")?
        .get("humanoid")?
        .get("humanBones")?
        .as_object()?;
    let mut mapping = [None; HumanoidBone::COUNT];
    for (name, value) in bones {
        let (Some(bone), Some(node)) = (
            bone_by_vrm_name(name),
            value.get("node").and_then(|n| n.as_u64()),
        ) else {
            continue;
        };
        if (node as usize) < node_count {
            mapping[bone.index()] = Some(node as usize);
        }
    }
    usable(&mapping).then_some(mapping)
}

fn from_vrm0(document: &gltf::Document, node_count: usize) -> Option<Mapping> {
    let bones = document
        .extensions()?
        .get("VRM")?
        .get("humanoid")?
        .get("humanBones")?
        .as_array()?;
    let mut mapping = [None; HumanoidBone::COUNT];
    for entry in bones {
        let (Some(bone), Some(node)) = (
            entry
                .get("bone")
                .and_then(|b| b.as_str())
                .and_then(bone_by_vrm_name),
            entry.get("node").and_then(|n| n.as_u64()),
        ) else {
            continue;
        };
        if (node as usize) < node_count {
            mapping[bone.index()] = Some(node as usize);
        }
    }
    usable(&mapping).then_some(mapping)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    Left,
    Right,
}

/// Splits a name into lowercase words: at separators, at lower→upper case changes, between
/// letters and digits. "mixamorig:LeftUpLeg" → mixamorig, left, up, leg.
fn words(name: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut current = String::new();
    let mut previous: Option<char> = None;
    for c in name.chars() {
        let boundary = match previous {
            None => false,
            Some(p) => {
                !c.is_alphanumeric()
                    || (p.is_lowercase() && c.is_uppercase())
                    || (p.is_alphabetic() != c.is_alphabetic() && p.is_alphanumeric())
            }
        };
        if boundary && !current.is_empty() {
            words.push(std::mem::take(&mut current).to_lowercase());
        }
        if c.is_alphanumeric() {
            current.push(c);
        }
        previous = Some(c);
    }
    if !current.is_empty() {
        words.push(current.to_lowercase());
    }
    words
}

fn side_and_base(name: &str) -> (Option<Side>, String, Vec<String>) {
    let all = words(name);
    let mut side = None;
    let mut base = Vec::new();
    for word in &all {
        match word.as_str() {
            "left" | "l" => side = Some(Side::Left),
            "right" | "r" => side = Some(Side::Right),
            "mixamorig" | "bip" | "bip01" | "j" | "c" | "def" | "skeleton" => {}
            _ => base.push(word.clone()),
        }
    }
    (side, base.concat(), all)
}

/// Bones by their nodes' names, among the nodes `allowed`.
fn from_names(nodes: &[RigNode], allowed: &[bool]) -> Mapping {
    use HumanoidBone::*;
    let mut mapping = [None; HumanoidBone::COUNT];
    // Candidates per bone, best word first.
    let center: [(HumanoidBone, &[&str]); 5] = [
        (Hips, &["hips", "pelvis", "spinebase", "hip"]),
        (Spine, &["spine", "abdomen", "spinemid", "spine0"]),
        (
            Chest,
            &[
                "chest",
                "spine2",
                "torso",
                "spineshoulder",
                "spine1",
                "upperchest",
            ],
        ),
        (Neck, &["neck"]),
        (Head, &["head"]),
    ];
    let sided: [(HumanoidBone, HumanoidBone, &[&str]); 7] = [
        (
            LeftShoulder,
            RightShoulder,
            &["shoulder", "clavicle", "collar"],
        ),
        (LeftUpperArm, RightUpperArm, &["upperarm", "uparm", "arm"]),
        (
            LeftLowerArm,
            RightLowerArm,
            &["lowerarm", "forearm", "elbow", "loarm"],
        ),
        (LeftHand, RightHand, &["hand", "wrist"]),
        (
            LeftUpperLeg,
            RightUpperLeg,
            &["upperleg", "upleg", "thigh", "hip"],
        ),
        (
            LeftLowerLeg,
            RightLowerLeg,
            &["lowerleg", "leg", "shin", "calf", "knee"],
        ),
        (LeftFoot, RightFoot, &["foot", "ankle"]),
    ];
    let skip = |all: &[String]| {
        all.iter().any(|w| {
            matches!(
                w.as_str(),
                "end" | "tip" | "nub" | "target" | "pole" | "ik" | "mesh" | "twist"
            )
        })
    };
    let parsed: Vec<(Option<Side>, String, bool)> = nodes
        .iter()
        .map(|node| {
            let (side, base, all) = side_and_base(&node.name);
            (side, base, skip(&all))
        })
        .collect();
    let find = |wanted_side: Option<Side>, candidates: &[&str], taken: &Mapping| -> Option<usize> {
        for candidate in candidates {
            let found = parsed
                .iter()
                .enumerate()
                .find(|(i, (side, base, skipped))| {
                    !skipped
                        && allowed[*i]
                        && *side == wanted_side
                        && base == candidate
                        && !taken.contains(&Some(*i))
                });
            if let Some((i, _)) = found {
                return Some(i);
            }
        }
        None
    };
    for (bone, candidates) in center {
        mapping[bone.index()] = find(None, candidates, &mapping);
    }
    // Arms and legs in chain order, so "leg" is the lower leg only where an upper leg exists
    // (Mixamo's UpLeg/Leg) and the whole leg where it stands alone (one bone per limb).
    for (left, right, candidates) in sided {
        for (bone, side) in [(left, Side::Left), (right, Side::Right)] {
            let chain_has_upper = match bone {
                LeftLowerLeg => mapping[LeftUpperLeg.index()].is_some(),
                RightLowerLeg => mapping[RightUpperLeg.index()].is_some(),
                LeftLowerArm => mapping[LeftUpperArm.index()].is_some(),
                RightLowerArm => mapping[RightUpperArm.index()].is_some(),
                _ => true,
            };
            if !chain_has_upper {
                continue;
            }
            let mut found = find(Some(side), candidates, &mapping);
            if matches!(bone, LeftUpperLeg | RightUpperLeg) && found.is_none() {
                found = find(Some(side), &["leg"], &mapping);
            }
            mapping[bone.index()] = found;
        }
    }
    mapping
}

/// The nodes from `start` down while each has exactly one child.
fn chain(nodes: &[RigNode], start: usize) -> Vec<usize> {
    let mut out = vec![start];
    let mut at = start;
    while let [only] = nodes[at].children.as_slice() {
        if out.contains(only) || out.len() > 16 {
            break;
        }
        out.push(*only);
        at = *only;
    }
    out
}

fn subtree(nodes: &[RigNode], start: usize) -> Vec<usize> {
    let mut out = vec![start];
    let mut i = 0;
    while i < out.len() && out.len() < 1000 {
        for &c in &nodes[out[i]].children {
            if !out.contains(&c) {
                out.push(c);
            }
        }
        i += 1;
    }
    out
}

fn from_topology(nodes: &[RigNode]) -> Mapping {
    use HumanoidBone::*;
    let mut mapping = [None; HumanoidBone::COUNT];
    let joints: Vec<usize> = (0..nodes.len()).filter(|&i| nodes[i].is_joint).collect();
    let pool = if joints.is_empty() {
        (0..nodes.len()).collect()
    } else {
        joints
    };
    // The hips: the highest node (fewest ancestors) with three or more children, one of which
    // leads to another such branch (the chest).
    let depth = |mut n: usize| {
        let mut d = 0;
        while let Some(p) = nodes[n].parent {
            n = p;
            d += 1;
            if d > 1000 {
                break;
            }
        }
        d
    };
    let branches = |n: usize| nodes[n].children.len() >= 3;
    let Some(hips) = pool
        .iter()
        .copied()
        .filter(|&n| branches(n))
        .filter(|&n| {
            nodes[n]
                .children
                .iter()
                .any(|&c| subtree(nodes, c).into_iter().any(branches))
        })
        .min_by_key(|&n| depth(n))
    else {
        return mapping;
    };
    mapping[Hips.index()] = Some(hips);
    let Some(&spine_start) = nodes[hips]
        .children
        .iter()
        .find(|&&c| subtree(nodes, c).into_iter().any(branches))
    else {
        return mapping;
    };
    let spine_chain = chain(nodes, spine_start);
    let chest = *spine_chain.last().unwrap_or(&spine_start);
    if spine_chain.len() >= 2 {
        mapping[Spine.index()] = Some(spine_chain[0]);
    }
    mapping[Chest.index()] = Some(chest);

    let up = (nodes[chest].bind_position() - nodes[hips].bind_position()).normalize_or_zero();
    let reach = |start: usize| {
        let end = chain(nodes, start).last().copied().unwrap_or(start);
        let offset = nodes[end].bind_position() - nodes[chest].bind_position();
        (offset - up * offset.dot(up)).length()
    };
    let side_of = |a: usize, b: usize| -> (usize, usize) {
        let (sa, _, _) = side_and_base(&nodes[a].name);
        let (sb, _, _) = side_and_base(&nodes[b].name);
        match (sa, sb) {
            (Some(Side::Left), _) | (_, Some(Side::Right)) => (a, b),
            (Some(Side::Right), _) | (_, Some(Side::Left)) => (b, a),
            // No names to go by: glTF models face +Z, so their left is +X.
            _ if nodes[a].bind_position().x >= nodes[b].bind_position().x => (a, b),
            _ => (b, a),
        }
    };
    // Arms reach out sideways from the chest; the neck goes up.
    let mut upper: Vec<usize> = nodes[chest].children.clone();
    upper.sort_by(|&a, &b| reach(b).total_cmp(&reach(a)));
    if upper.len() >= 3 {
        let (left, right) = side_of(upper[0], upper[1]);
        for (start, bones) in [
            (left, [LeftShoulder, LeftUpperArm, LeftLowerArm, LeftHand]),
            (
                right,
                [RightShoulder, RightUpperArm, RightLowerArm, RightHand],
            ),
        ] {
            let arm = chain(nodes, start);
            let skip = usize::from(arm.len() < 4);
            for (node, bone) in arm.iter().zip(bones.iter().skip(skip)) {
                mapping[bone.index()] = Some(*node);
            }
        }
        let neck = chain(nodes, upper[2]);
        match neck.as_slice() {
            [only] => mapping[Head.index()] = Some(*only),
            [neck, head, ..] => {
                mapping[Neck.index()] = Some(*neck);
                mapping[Head.index()] = Some(*head);
            }
            [] => {}
        }
    }
    let legs: Vec<usize> = nodes[hips]
        .children
        .iter()
        .copied()
        .filter(|&c| c != spine_start)
        .collect();
    if legs.len() >= 2 {
        let (left, right) = side_of(legs[0], legs[1]);
        for (start, bones) in [
            (left, [LeftUpperLeg, LeftLowerLeg, LeftFoot]),
            (right, [RightUpperLeg, RightLowerLeg, RightFoot]),
        ] {
            for (node, bone) in chain(nodes, start).iter().zip(bones) {
                mapping[bone.index()] = Some(*node);
            }
        }
    }
    mapping
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_split_into_words_across_conventions() {
        assert_eq!(
            words("mixamorig:LeftUpLeg"),
            ["mixamorig", "left", "up", "leg"]
        );
        assert_eq!(words("upper_arm.L"), ["upper", "arm", "l"]);
        assert_eq!(words("arm-left"), ["arm", "left"]);
        assert_eq!(words("Spine1"), ["spine", "1"]);
        assert_eq!(
            words("Skeleton_arm_joint_L__4_"),
            ["skeleton", "arm", "joint", "l", "4"]
        );
        assert_eq!(side_and_base("ElbowLeft").1, "elbow");
        assert_eq!(side_and_base("Left arm").0, Some(Side::Left));
    }
}
