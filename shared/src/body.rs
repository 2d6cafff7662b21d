//! The Kinect v2 body model: 25 joints in the SDK's `JointType` order and their hierarchy.

use serde::{Deserialize, Serialize};

/// A joint of the Kinect v2 skeleton, numbered as the SDK's `JointType`.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[expect(
    missing_docs,
    reason = "The names are the SDK's own and say what they are."
)]
pub enum JointId {
    SpineBase = 0,
    SpineMid = 1,
    Neck = 2,
    Head = 3,
    ShoulderLeft = 4,
    ElbowLeft = 5,
    WristLeft = 6,
    HandLeft = 7,
    ShoulderRight = 8,
    ElbowRight = 9,
    WristRight = 10,
    HandRight = 11,
    HipLeft = 12,
    KneeLeft = 13,
    AnkleLeft = 14,
    FootLeft = 15,
    HipRight = 16,
    KneeRight = 17,
    AnkleRight = 18,
    FootRight = 19,
    SpineShoulder = 20,
    HandTipLeft = 21,
    ThumbLeft = 22,
    HandTipRight = 23,
    ThumbRight = 24,
}

impl JointId {
    /// Number of joints in a body.
    pub const COUNT: usize = 25;

    /// Every joint, in index order.
    pub const ALL: [Self; Self::COUNT] = [
        Self::SpineBase,
        Self::SpineMid,
        Self::Neck,
        Self::Head,
        Self::ShoulderLeft,
        Self::ElbowLeft,
        Self::WristLeft,
        Self::HandLeft,
        Self::ShoulderRight,
        Self::ElbowRight,
        Self::WristRight,
        Self::HandRight,
        Self::HipLeft,
        Self::KneeLeft,
        Self::AnkleLeft,
        Self::FootLeft,
        Self::HipRight,
        Self::KneeRight,
        Self::AnkleRight,
        Self::FootRight,
        Self::SpineShoulder,
        Self::HandTipLeft,
        Self::ThumbLeft,
        Self::HandTipRight,
        Self::ThumbRight,
    ];

    /// The joint's index, `0..COUNT`.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The joint with this index, if there is one.
    pub fn from_index(index: usize) -> Option<Self> {
        Self::ALL.get(index).copied()
    }

    /// The joint on the other side of the body (a joint on the spine is itself).
    pub const fn mirrored(self) -> Self {
        use JointId::*;
        match self {
            ShoulderLeft => ShoulderRight,
            ElbowLeft => ElbowRight,
            WristLeft => WristRight,
            HandLeft => HandRight,
            HipLeft => HipRight,
            KneeLeft => KneeRight,
            AnkleLeft => AnkleRight,
            FootLeft => FootRight,
            HandTipLeft => HandTipRight,
            ThumbLeft => ThumbRight,
            ShoulderRight => ShoulderLeft,
            ElbowRight => ElbowLeft,
            WristRight => WristLeft,
            HandRight => HandLeft,
            HipRight => HipLeft,
            KneeRight => KneeLeft,
            AnkleRight => AnkleLeft,
            FootRight => FootLeft,
            HandTipRight => HandTipLeft,
            ThumbRight => ThumbLeft,
            SpineBase | SpineMid | Neck | Head | SpineShoulder => self,
        }
    }

    /// The parent joint in the SDK's hierarchy (thumbs hang off the wrist, hand tips off the
    /// hand); `None` for the root, `SpineBase`.
    pub const fn parent(self) -> Option<Self> {
        use JointId::*;
        Some(match self {
            SpineBase => return None,
            SpineMid => SpineBase,
            Neck => SpineShoulder,
            Head => Neck,
            ShoulderLeft => SpineShoulder,
            ElbowLeft => ShoulderLeft,
            WristLeft => ElbowLeft,
            HandLeft => WristLeft,
            ShoulderRight => SpineShoulder,
            ElbowRight => ShoulderRight,
            WristRight => ElbowRight,
            HandRight => WristRight,
            HipLeft => SpineBase,
            KneeLeft => HipLeft,
            AnkleLeft => KneeLeft,
            FootLeft => AnkleLeft,
            HipRight => SpineBase,
            KneeRight => HipRight,
            AnkleRight => KneeRight,
            FootRight => AnkleRight,
            SpineShoulder => SpineMid,
            HandTipLeft => HandLeft,
            ThumbLeft => WristLeft,
            HandTipRight => HandRight,
            ThumbRight => WristRight,
        })
    }

    /// The bones of the skeleton as (parent, child) pairs: one per non-root joint.
    pub fn bones() -> impl Iterator<Item = (Self, Self)> {
        Self::ALL
            .into_iter()
            .filter_map(|child| child.parent().map(|parent| (parent, child)))
    }

    /// The SDK's name of the joint.
    pub fn name(self) -> &'static str {
        use JointId::*;
        match self {
            SpineBase => "SpineBase",
            SpineMid => "SpineMid",
            Neck => "Neck",
            Head => "Head",
            ShoulderLeft => "ShoulderLeft",
            ElbowLeft => "ElbowLeft",
            WristLeft => "WristLeft",
            HandLeft => "HandLeft",
            ShoulderRight => "ShoulderRight",
            ElbowRight => "ElbowRight",
            WristRight => "WristRight",
            HandRight => "HandRight",
            HipLeft => "HipLeft",
            KneeLeft => "KneeLeft",
            AnkleLeft => "AnkleLeft",
            FootLeft => "FootLeft",
            HipRight => "HipRight",
            KneeRight => "KneeRight",
            AnkleRight => "AnkleRight",
            FootRight => "FootRight",
            SpineShoulder => "SpineShoulder",
            HandTipLeft => "HandTipLeft",
            ThumbLeft => "ThumbLeft",
            HandTipRight => "HandTipRight",
            ThumbRight => "ThumbRight",
        }
    }
}

/// How sure the sensor is of a joint (Kinect v2 `TrackingState`), ordered from least to most
/// sure.
#[repr(u8)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub enum TrackingState {
    /// Not seen at all; the position is meaningless.
    #[default]
    NotTracked = 0,
    /// Not seen, guessed from the rest of the body: noisy.
    Inferred = 1,
    /// Seen.
    Tracked = 2,
}

/// What a hand is doing (Kinect v2 `HandState`, the same numbers).
#[repr(u8)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum HandState {
    /// The sensor cannot tell.
    #[default]
    Unknown = 0,
    /// The hand is not seen.
    NotTracked = 1,
    /// An open hand.
    Open = 2,
    /// A fist.
    Closed = 3,
    /// Index and middle finger out, the rest closed (the SDK's "lasso").
    Lasso = 4,
}

impl HandState {
    /// The state with the SDK's number; `None` for numbers it does not use.
    pub fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            0 => Self::Unknown,
            1 => Self::NotTracked,
            2 => Self::Open,
            3 => Self::Closed,
            4 => Self::Lasso,
            _ => return None,
        })
    }

    /// Whether the state says what the fingers do (open, closed or lasso).
    pub fn is_known(self) -> bool {
        matches!(self, Self::Open | Self::Closed | Self::Lasso)
    }
}

/// A hand as the sensor reports it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Hand {
    /// What the fingers do.
    pub state: HandState,
    /// The sensor's confidence is high (Kinect v2 `TrackingConfidence_High`).
    pub confident: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_match_the_sdk_order() {
        for (i, joint) in JointId::ALL.iter().enumerate() {
            assert_eq!(joint.index(), i);
            assert_eq!(JointId::from_index(i), Some(*joint));
        }
        assert_eq!(JointId::from_index(JointId::COUNT), None);
    }

    #[test]
    fn a_mirror_swaps_sides_and_keeps_the_spine() {
        for joint in JointId::ALL {
            assert_eq!(joint.mirrored().mirrored(), joint);
            let name = format!("{joint:?}");
            let other = format!("{:?}", joint.mirrored());
            assert_eq!(
                name.replace("Left", "Right"),
                other.replace("Left", "Right")
            );
            assert_eq!(
                name == other,
                !name.contains("Left") && !name.contains("Right")
            );
        }
    }

    #[test]
    fn parents_match_the_sdk_hierarchy() {
        // The SDK's parent array, from the sensor brief (index → parent, -1 = root).
        let expected: [i32; 25] = [
            -1, 0, 20, 2, 20, 4, 5, 6, 20, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18, 1, 7, 6, 11, 10,
        ];
        for joint in JointId::ALL {
            let got = joint.parent().map_or(-1, |p| p.index() as i32);
            assert_eq!(got, expected[joint.index()], "{}", joint.name());
        }
        assert_eq!(JointId::bones().count(), 24);
    }

    #[test]
    fn every_joint_reaches_the_root() {
        for joint in JointId::ALL {
            let mut current = joint;
            let mut steps = 0;
            while let Some(parent) = current.parent() {
                current = parent;
                steps += 1;
                assert!(steps < JointId::COUNT, "cycle at {}", joint.name());
            }
            assert_eq!(current, JointId::SpineBase);
        }
    }
}
