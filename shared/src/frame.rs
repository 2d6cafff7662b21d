//! What the bridge broadcasts each sensor frame: the six avatar slots in stage space.
//!
//! Stage space: metres, right-handed, +Y up, floor at y = 0, +Z toward the audience, +X to the
//! audience's right. A performer facing the audience faces +Z.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::body::{JointId, TrackingState};
use crate::humanoid::HumanoidPose;

/// Number of avatar slots on the stage (the Kinect v2 tracks up to six bodies).
pub const SLOT_COUNT: usize = 6;

/// One broadcast frame: every slot, every time, so a client never has to remember a slot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageFrame {
    /// Increases by one per frame the bridge produces; a client that sees a gap skipped frames.
    pub seq: u64,
    /// The sensor's clock for this frame, in microseconds (its origin is the sensor's own).
    pub sensor_time_micros: u64,
    /// The bridge's clock when the frame left the pipeline, microseconds since the Unix epoch.
    pub bridge_time_micros: u64,
    /// Exactly [`SLOT_COUNT`] slots, in slot order.
    pub slots: Vec<SlotFrame>,
}

impl StageFrame {
    /// A frame with every slot empty.
    pub fn empty(seq: u64) -> Self {
        Self {
            seq,
            sensor_time_micros: 0,
            bridge_time_micros: 0,
            slots: (0..SLOT_COUNT as u8).map(SlotFrame::empty).collect(),
        }
    }
}

/// Where a slot is in its life: Empty → Entering → Tracked ⇄ Occluded → Leaving → Empty.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SlotState {
    /// Nobody is assigned; the avatar is hidden.
    #[default]
    Empty,
    /// A performer was just assigned; the avatar fades in.
    Entering,
    /// The performer is seen.
    Tracked,
    /// The performer was lost for a moment; the pose is held.
    Occluded,
    /// The performer is gone; the avatar fades out.
    Leaving,
}

impl SlotState {
    /// Whether a performer is currently seen in this slot (the seed's "Tracking").
    pub fn is_tracking(self) -> bool {
        matches!(self, Self::Entering | Self::Tracked)
    }
}

/// One avatar slot in a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlotFrame {
    /// The slot's index, `0..SLOT_COUNT`; people see it as `index + 1`.
    pub index: u8,
    /// The slot's state.
    pub state: SlotState,
    /// How visible the avatar is, 0 (hidden) to 1 (fully shown), for fades.
    pub visibility: f32,
    /// The sensor's id of the performer in this slot, if any.
    pub tracking_id: Option<u64>,
    /// The bridge's short number for that id (1, 2, 3… in the order ids came on stage), for
    /// people to read out ("performer 12") where the sensor's id has seventeen digits.
    pub performer: Option<u32>,
    /// The filtered joints in stage space; `None` when the slot is empty.
    pub joints: Option<[StageJoint; JointId::COUNT]>,
    /// The performer's humanoid pose; `None` when the slot is empty.
    pub pose: Option<HumanoidPose>,
}

impl SlotFrame {
    /// An empty slot.
    pub fn empty(index: u8) -> Self {
        Self {
            index,
            state: SlotState::Empty,
            visibility: 0.0,
            tracking_id: None,
            performer: None,
            joints: None,
            pose: None,
        }
    }

    /// The position of a joint, if the slot has joints.
    pub fn joint(&self, joint: JointId) -> Option<&StageJoint> {
        self.joints.as_ref().map(|joints| &joints[joint.index()])
    }
}

/// A joint in stage space.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageJoint {
    /// Position in stage space, metres.
    pub position_m: Vec3,
    /// How sure the sensor was.
    pub state: TrackingState,
}
