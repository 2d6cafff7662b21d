//! Every performer's joints as plain OSC, for TouchDesigner, Isadora, Vuo or Max. Pure.
//!
//! Two profiles ([`OscProfile`]):
//!
//! - **NI mate** ("Basic"), what Vuo's *Filter Skeleton*, Isadora and the NI mate add-ons read:
//!   one datagram per message, as NI mate sends them (its addresses have no leading slash, which
//!   decoders such as python-osc do not look for inside a bundle); per tracked performer 15 messages `Head`, `Neck`, `Torso`,
//!   `Right_Shoulder` … `Left_Foot` (NI mate's names, no leading slash, the performer's own
//!   left and right), three floats each; slot 1 bare, slot N ≥ 2 suffixed `_N` (`Left_Hand_2`;
//!   in Vuo, user N); `/NI_mate_sync` last. Positions in NI mate's sensor-style axes, metres:
//!   x to the sensor's left and z away from it, which is the stage's (−x, y, −z) — receivers
//!   negate x and z back, so Vuo's points are the stage's.
//! - **Flat**, for TouchDesigner's OSC In CHOP (one channel per address, one float each): one
//!   bundle per slot per frame, `/p1/tracked` (1 or 0) and, while tracked, `/p1/hand_l/tx`,
//!   `ty`, `tz` for all 25 joints, in stage space (metres, +Y up, +Z toward the audience).
//!
//! A joint the sensor did not see (`NotTracked`) is not sent: a receiver keeps its last value.

use rosc::{OscBundle, OscMessage, OscPacket, OscTime, OscType};
use shared::output::OscProfile;
use shared::{JointId, SlotFrame, StageFrame, StageJoint, TrackingState};

/// NI mate's 15 joints in Vuo's order, and the Kinect joint each is.
pub const NI_MATE_JOINTS: [(&str, JointId); 15] = [
    ("Head", JointId::Head),
    ("Neck", JointId::Neck),
    ("Torso", JointId::SpineMid),
    ("Right_Shoulder", JointId::ShoulderRight),
    ("Left_Shoulder", JointId::ShoulderLeft),
    ("Right_Elbow", JointId::ElbowRight),
    ("Left_Elbow", JointId::ElbowLeft),
    ("Right_Hand", JointId::HandRight),
    ("Left_Hand", JointId::HandLeft),
    ("Right_Hip", JointId::HipRight),
    ("Left_Hip", JointId::HipLeft),
    ("Right_Knee", JointId::KneeRight),
    ("Left_Knee", JointId::KneeLeft),
    ("Right_Foot", JointId::FootRight),
    ("Left_Foot", JointId::FootLeft),
];

/// NI mate's end-of-frame message.
pub const NI_MATE_SYNC: &str = "/NI_mate_sync";

/// The flat profile's name of a joint (`hand_l`, `spine_base`).
pub fn flat_name(joint: JointId) -> &'static str {
    use JointId::*;
    match joint {
        SpineBase => "spine_base",
        SpineMid => "spine_mid",
        Neck => "neck",
        Head => "head",
        ShoulderLeft => "shoulder_l",
        ElbowLeft => "elbow_l",
        WristLeft => "wrist_l",
        HandLeft => "hand_l",
        ShoulderRight => "shoulder_r",
        ElbowRight => "elbow_r",
        WristRight => "wrist_r",
        HandRight => "hand_r",
        HipLeft => "hip_l",
        KneeLeft => "knee_l",
        AnkleLeft => "ankle_l",
        FootLeft => "foot_l",
        HipRight => "hip_r",
        KneeRight => "knee_r",
        AnkleRight => "ankle_r",
        FootRight => "foot_r",
        SpineShoulder => "spine_shoulder",
        HandTipLeft => "hand_tip_l",
        ThumbLeft => "thumb_l",
        HandTipRight => "hand_tip_r",
        ThumbRight => "thumb_r",
    }
}

fn message(addr: String, args: Vec<OscType>) -> OscPacket {
    OscPacket::Message(OscMessage { addr, args })
}

fn bundle(content: Vec<OscPacket>) -> OscPacket {
    // Time tag 1: "now".
    OscPacket::Bundle(OscBundle {
        timetag: OscTime {
            seconds: 0,
            fractional: 1,
        },
        content,
    })
}

/// A slot's joints when a performer is tracked in it now.
fn tracked(slot: &SlotFrame) -> Option<&[StageJoint; JointId::COUNT]> {
    slot.joints.as_ref().filter(|_| slot.state.is_tracking())
}

fn seen(joint: &StageJoint) -> bool {
    joint.state != TrackingState::NotTracked && joint.position_m.is_finite()
}

/// The datagrams for one frame in `profile`.
pub fn packets(profile: OscProfile, frame: &StageFrame) -> Vec<OscPacket> {
    match profile {
        OscProfile::NiMate => ni_mate(frame),
        OscProfile::Flat => frame.slots.iter().map(flat).collect(),
    }
}

fn ni_mate(frame: &StageFrame) -> Vec<OscPacket> {
    let mut content = Vec::new();
    for slot in &frame.slots {
        let Some(joints) = tracked(slot) else {
            continue;
        };
        let suffix = match slot.index {
            0 => String::new(),
            i => format!("_{}", i + 1),
        };
        for (name, id) in NI_MATE_JOINTS {
            let joint = &joints[id.index()];
            if !seen(joint) {
                continue;
            }
            let p = joint.position_m;
            content.push(message(
                format!("{name}{suffix}"),
                vec![
                    OscType::Float(-p.x),
                    OscType::Float(p.y),
                    OscType::Float(-p.z),
                ],
            ));
        }
    }
    content.push(message(NI_MATE_SYNC.to_owned(), vec![]));
    content
}

fn flat(slot: &SlotFrame) -> OscPacket {
    let n = slot.index + 1;
    let joints = tracked(slot);
    let mut content = vec![message(
        format!("/p{n}/tracked"),
        vec![OscType::Float(if joints.is_some() { 1.0 } else { 0.0 })],
    )];
    for (id, joint) in JointId::ALL.iter().zip(joints.into_iter().flatten()) {
        if !seen(joint) {
            continue;
        }
        let name = flat_name(*id);
        let p = joint.position_m;
        for (axis, value) in [("tx", p.x), ("ty", p.y), ("tz", p.z)] {
            content.push(message(
                format!("/p{n}/{name}/{axis}"),
                vec![OscType::Float(value)],
            ));
        }
    }
    bundle(content)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_joint_has_its_own_flat_name() {
        let names: std::collections::HashSet<&str> =
            JointId::ALL.iter().map(|j| flat_name(*j)).collect();
        assert_eq!(names.len(), JointId::COUNT);
    }

    #[test]
    fn an_empty_frame_is_a_sync_or_untracked_slots() {
        let frame = StageFrame::empty(3);
        let ni = packets(OscProfile::NiMate, &frame);
        assert!(
            matches!(&ni[..], [OscPacket::Message(m)] if m.addr == NI_MATE_SYNC),
            "{ni:?}"
        );
        let flat = packets(OscProfile::Flat, &frame);
        assert_eq!(flat.len(), shared::SLOT_COUNT);
    }
}
