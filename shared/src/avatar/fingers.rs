//! Fingers: which nodes they are (the VRM extension's finger bones, else names under the hand)
//! and how far each joint bends for a hand shape, so a closed hand makes a fist and a lasso
//! points two fingers on every rig that has fingers.

use crate::humanoid::{HandShape, HumanoidBone};

use super::rig_node::RigNode;

/// The five fingers, thumb first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Finger {
    /// The thumb.
    Thumb,
    /// The index finger.
    Index,
    /// The middle finger.
    Middle,
    /// The ring finger.
    Ring,
    /// The little finger.
    Little,
}

impl Finger {
    /// Every finger, thumb first.
    pub const ALL: [Self; 5] = [
        Self::Thumb,
        Self::Index,
        Self::Middle,
        Self::Ring,
        Self::Little,
    ];

    /// The VRM bone name's finger part.
    fn vrm_name(self) -> &'static str {
        match self {
            Self::Thumb => "Thumb",
            Self::Index => "Index",
            Self::Middle => "Middle",
            Self::Ring => "Ring",
            Self::Little => "Little",
        }
    }

    /// Words that name the finger in bone names.
    fn words(self) -> &'static [&'static str] {
        match self {
            Self::Thumb => &["thumb"],
            Self::Index => &["index", "pointer", "fore"],
            Self::Middle => &["middle", "mid"],
            Self::Ring => &["ring"],
            Self::Little => &["little", "pinky", "pinkie"],
        }
    }

    /// How far each of the finger's three joints bends in a fist, radians.
    fn fist_rad(self) -> [f32; 3] {
        let degrees = match self {
            Self::Thumb => [25.0, 35.0, 45.0],
            _ => [75.0, 95.0, 65.0],
        };
        degrees.map(f32::to_radians)
    }
}

/// How far joint `segment` (0 at the hand) of `finger` bends for `shape`, radians, toward the
/// palm.
pub fn bend_rad(shape: HandShape, finger: Finger, segment: usize) -> f32 {
    let pointing = matches!(finger, Finger::Index | Finger::Middle);
    let out = if pointing { 1.0 - shape.point } else { 1.0 };
    finger.fist_rad().get(segment).copied().unwrap_or(0.0) * shape.grip * out
}

/// For each hand (left, right), finger and joint from the hand out, the node.
pub type FingerMap = [[[Option<usize>; 3]; 5]; 2];

const SIDES: [(&str, HumanoidBone); 2] = [
    ("left", HumanoidBone::LeftHand),
    ("right", HumanoidBone::RightHand),
];

/// The finger nodes: from the VRM extension when the file has one (1.0 `VRMC_vrm`, 0.x `VRM`),
/// else (and for fingers the extension leaves out) from the names of the nodes under each hand.
pub fn map(
    document: &gltf::Document,
    nodes: &[RigNode],
    humanoid: &[Option<usize>; HumanoidBone::COUNT],
) -> FingerMap {
    let mut map = from_vrm(document, nodes.len());
    // A VRM may leave fingers out (no thumbs): those come from the names.
    let by_names = from_names(nodes, humanoid);
    for (side, named) in map.iter_mut().zip(by_names) {
        for (finger, named) in side.iter_mut().zip(named) {
            if finger.iter().all(Option::is_none) {
                *finger = named;
            }
        }
    }
    map
}

/// The VRM name of a finger joint: VRM 1.0 calls the thumb's joints metacarpal, proximal and
/// distal, VRM 0.x proximal, intermediate and distal, like the other fingers.
fn vrm_names(side: &str, finger: Finger, segment: usize) -> [String; 2] {
    let joints = ["Proximal", "Intermediate", "Distal"];
    let thumb_1 = ["Metacarpal", "Proximal", "Distal"];
    let name = |part: &str| format!("{side}{}{part}", finger.vrm_name());
    match finger {
        Finger::Thumb => [name(thumb_1[segment]), name(joints[segment])],
        _ => [name(joints[segment]), name(joints[segment])],
    }
}

fn from_vrm(document: &gltf::Document, node_count: usize) -> FingerMap {
    let mut map: FingerMap = Default::default();
    let Some(extensions) = document.extensions() else {
        return map;
    };
    // VRM 1.0: humanBones is an object of name → {node}; 0.x: an array of {bone, node}.
    let vrm1 = extensions
        .get("VRMC_vrm")
        .and_then(|v| v.get("humanoid")?.get("humanBones")?.as_object().cloned());
    let vrm0 = extensions
        .get("VRM")
        .and_then(|v| v.get("humanoid")?.get("humanBones")?.as_array().cloned());
    let node_of = |wanted: &str, thumb_vrm1: bool| -> Option<usize> {
        let node = if let Some(bones) = &vrm1 {
            bones.get(wanted)?.get("node")?.as_u64()
        } else if !thumb_vrm1 {
            vrm0.as_ref()?
                .iter()
                .find(|b| b.get("bone").and_then(|n| n.as_str()) == Some(wanted))?
                .get("node")?
                .as_u64()
        } else {
            None
        }?;
        usize::try_from(node).ok().filter(|&n| n < node_count)
    };
    for (hand, (side, _)) in map.iter_mut().zip(SIDES) {
        for (chain, finger) in hand.iter_mut().zip(Finger::ALL) {
            for (segment, node) in chain.iter_mut().enumerate() {
                let [vrm1_name, vrm0_name] = vrm_names(side, finger, segment);
                *node = if vrm1.is_some() {
                    node_of(&vrm1_name, true)
                } else {
                    node_of(&vrm0_name, false)
                };
            }
        }
    }
    map
}

/// Lowercase words of a name: split at non-letters and at lower→upper case changes.
fn words(name: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut current = String::new();
    let mut previous: Option<char> = None;
    for c in name.chars() {
        let boundary =
            !c.is_alphabetic() || previous.is_some_and(|p| p.is_lowercase() && c.is_uppercase());
        if boundary && !current.is_empty() {
            words.push(std::mem::take(&mut current).to_lowercase());
        }
        if c.is_alphabetic() {
            current.push(c);
        }
        previous = Some(c);
    }
    if !current.is_empty() {
        words.push(current.to_lowercase());
    }
    words
}

/// Every node under `root`, with its depth below it, shallowest first.
fn descendants(nodes: &[RigNode], root: usize) -> Vec<(usize, usize)> {
    let mut under: Vec<(usize, usize)> = Vec::new();
    let mut stack = vec![(root, 0usize)];
    while let Some((node, depth)) = stack.pop() {
        if under.len() > nodes.len() {
            break; // A cycle: the rig is broken, the fingers are not worth it.
        }
        for &child in nodes.get(node).map_or(&[][..], |n| &n.children) {
            under.push((child, depth + 1));
            stack.push((child, depth + 1));
        }
    }
    under.sort_by_key(|&(node, depth)| (depth, node));
    under
}

fn names_a_finger(name: &str) -> bool {
    let words = words(name);
    Finger::ALL
        .iter()
        .any(|finger| words.iter().any(|w| finger.words().contains(&w.as_str())))
}

fn from_names(nodes: &[RigNode], humanoid: &[Option<usize>; HumanoidBone::COUNT]) -> FingerMap {
    let mut map: FingerMap = Default::default();
    for (side_index, (_, hand_bone)) in SIDES.iter().enumerate() {
        // Under the hand; where the rig's fingers hang off the forearm instead (palms without a
        // hand bone, an IK rig's hand elsewhere), under the forearm.
        let roots = [Some(*hand_bone), hand_bone.parent()]
            .into_iter()
            .flatten()
            .filter_map(|bone| humanoid[bone.index()]);
        let Some(under) = roots.map(|root| descendants(nodes, root)).find(|under| {
            under
                .iter()
                .any(|&(node, _)| names_a_finger(&nodes[node].name))
        }) else {
            continue;
        };
        for (finger_index, finger) in Finger::ALL.iter().enumerate() {
            let joints: Vec<usize> = under
                .iter()
                .filter(|(node, _)| {
                    let words = nodes.get(*node).map(|n| words(&n.name)).unwrap_or_default();
                    let named = words.iter().any(|w| finger.words().contains(&w.as_str()));
                    let leaf_marker = words
                        .iter()
                        .any(|w| matches!(w.as_str(), "end" | "tip" | "nub"));
                    named && !leaf_marker
                })
                .map(|&(node, _)| node)
                .take(3)
                .collect();
            for (segment, node) in joints.into_iter().enumerate() {
                map[side_index][finger_index][segment] = Some(node);
            }
        }
    }
    map
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fist_bends_every_finger_and_a_lasso_keeps_two_out() {
        for finger in Finger::ALL {
            assert_eq!(bend_rad(HandShape::OPEN, finger, 0), 0.0);
            assert!(bend_rad(HandShape::FIST, finger, 1) > 0.5);
        }
        assert_eq!(bend_rad(HandShape::LASSO, Finger::Index, 0), 0.0);
        assert_eq!(bend_rad(HandShape::LASSO, Finger::Middle, 2), 0.0);
        assert!(bend_rad(HandShape::LASSO, Finger::Ring, 0) > 1.0);
        assert_eq!(bend_rad(HandShape::FIST, Finger::Index, 3), 0.0);
        assert_eq!(words("IndexFinger1_L"), ["index", "finger", "l"]);
        assert_eq!(words("leftIndexProximal"), ["left", "index", "proximal"]);
        assert_eq!(
            vrm_names("left", Finger::Thumb, 0),
            [
                "leftThumbMetacarpal".to_owned(),
                "leftThumbProximal".to_owned()
            ]
        );
    }
}
