//! Sensor nodes as the show knows them: where each node's sensor stands on the stage (found by
//! the walk calibration, kept in the show so a node that rejoins keeps it), the walk under way or
//! its result, and what the bridge reports of each node.

use serde::{Deserialize, Serialize};

/// The most nodes a show keeps places for.
pub const MAX_NODE_PLACEMENTS: usize = 16;
/// The shortest and longest calibration walk, seconds.
pub const WALK_SECONDS: std::ops::RangeInclusive<f32> = 5.0..=60.0;

/// Where one node's sensor stands: its levelled view turned about the vertical and shifted
/// onto the reference node's (the stage).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodePlacement {
    /// The node's name.
    pub node: String,
    /// The turn about +Y, degrees.
    pub yaw_deg: f32,
    /// The shift after the turn, metres (y is 0: both views stand on their own floor).
    pub offset_m: [f32; 3],
    /// How well the walk agreed with the place: root mean square, millimetres.
    pub residual_mm: f32,
    /// How far the walk went across what both saw, metres.
    pub extent_m: f32,
}

impl NodePlacement {
    /// Checks the values a file or a dashboard may hold.
    pub fn validate(&self) -> Result<(), String> {
        crate::names::validate_node_name(&self.node)?;
        let finite = self.yaw_deg.is_finite()
            && self
                .offset_m
                .iter()
                .all(|v| v.is_finite() && v.abs() < 1000.0)
            && self.residual_mm.is_finite()
            && self.extent_m.is_finite();
        if !finite || !(-360.0..=360.0).contains(&self.yaw_deg) {
            return Err(format!("node {:?}: its place is not a place", self.node));
        }
        Ok(())
    }
}

/// The nodes' calibration: which node the stage is measured from, and every other node's place;
/// and whether takes keep each node's own stream.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodeSetup {
    /// The node whose view is the stage (placed as a single sensor is, by the calibration tab);
    /// `None` before the first walk.
    pub reference: Option<String>,
    /// The other nodes' places, by name.
    pub placements: Vec<NodePlacement>,
    /// Whether a take also keeps what each node sent, as it came (`<take>.nodes/<node>.take`),
    /// so a rehearsal can be fused again after a better walk. Shows saved before keep them.
    #[serde(default = "keeps_streams")]
    pub keep_streams: bool,
}

fn keeps_streams() -> bool {
    true
}

impl Default for NodeSetup {
    fn default() -> Self {
        Self {
            reference: None,
            placements: Vec::new(),
            keep_streams: keeps_streams(),
        }
    }
}

/// A take's node streams fused again with the places now: under way, or its last result.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FuseAgainStatus {
    /// Fusing this take's streams.
    Fusing {
        /// The take.
        take: String,
    },
    /// Done: a new take.
    Done {
        /// The take fused again.
        take: String,
        /// The new take's name in the takes folder.
        new_take: String,
        /// Fused frames in it.
        frames: u32,
    },
    /// Nothing was written, and why.
    Failed {
        /// The take.
        take: String,
        /// Why.
        why: String,
    },
}

impl NodeSetup {
    /// Checks the values a file may hold.
    pub fn validate(&self) -> Result<(), String> {
        if let Some(reference) = &self.reference {
            crate::names::validate_node_name(reference)?;
        }
        if self.placements.len() > MAX_NODE_PLACEMENTS {
            return Err(format!(
                "{} node places, at most {MAX_NODE_PLACEMENTS}",
                self.placements.len()
            ));
        }
        for (i, placement) in self.placements.iter().enumerate() {
            placement.validate()?;
            if self.placements[..i]
                .iter()
                .any(|p| p.node == placement.node)
            {
                return Err(format!("node {:?} is placed twice", placement.node));
            }
        }
        Ok(())
    }

    /// Node `name`'s place, if it has one.
    pub fn placement(&self, name: &str) -> Option<&NodePlacement> {
        self.placements.iter().find(|p| p.node == name)
    }
}

/// What the operator asks for: a walk of `seconds`, measured against `reference` (`None`: the
/// node that saw the walker longest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WalkAsk {
    /// The walk's length, seconds ([`WALK_SECONDS`]).
    pub seconds: f32,
    /// The node the others are placed against.
    pub reference: Option<String>,
}

impl WalkAsk {
    /// Checks the values a dashboard may send.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.seconds.is_finite() && WALK_SECONDS.contains(&self.seconds)) {
            return Err(format!(
                "a calibration walk lasts {} to {} s, not {}",
                WALK_SECONDS.start(),
                WALK_SECONDS.end(),
                self.seconds
            ));
        }
        if let Some(reference) = &self.reference {
            crate::names::validate_node_name(reference)?;
        }
        Ok(())
    }
}

/// How one node came out of a walk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WalkOutcome {
    /// The node.
    pub node: String,
    /// Its new place, or why it has none (the old one, if any, is kept).
    pub result: Result<NodePlacement, String>,
}

/// The walk calibration: under way, or how the last one came out. Not kept in the show file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum WalkStatus {
    /// A performer is walking; it ends at this wall-clock time (Unix µs).
    Walking {
        /// When the walk ends.
        until_unix_micros: u64,
    },
    /// Done: the reference, and each other node's outcome.
    Done {
        /// The node the others were placed against.
        reference: String,
        /// Each other node.
        nodes: Vec<WalkOutcome>,
    },
    /// Nothing could be measured, and why.
    Failed(String),
}

/// What kind of sensor a node runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum NodeSensor {
    /// A Kinect for Windows v2.
    KinectV2,
    /// An Azure Kinect or Orbbec Femto.
    AzureKinect,
    /// A webcam.
    Camera,
    /// A recording or the demo played back (a rehearsal, a test).
    Replay,
}

impl NodeSensor {
    /// For people.
    pub fn label(self) -> &'static str {
        match self {
            Self::KinectV2 => "Kinect v2",
            Self::AzureKinect => "Azure Kinect",
            Self::Camera => "webcam",
            Self::Replay => "replay",
        }
    }

    /// What such a sensor sees, by its maker's figures (a replay: as the Kinect v2 it
    /// usually recorded).
    pub fn typical_view(self) -> SensorView {
        let (fov_deg, near_m, far_m) = match self {
            // Microsoft: 70.6° × 60°, bodies 0.5–4.5 m.
            Self::KinectV2 | Self::Replay => (70.6, 0.5, 4.5),
            // Azure Kinect NFOV unbinned: 75° × 65°, 0.5–3.86 m.
            Self::AzureKinect => (75.0, 0.5, 3.86),
            // A typical webcam's 60-70° and a whole body in the picture.
            Self::Camera => (65.0, 1.5, 6.0),
        };
        SensorView {
            kind: self,
            fov_deg,
            near_m,
            far_m,
        }
    }
}

/// What a node's sensor sees on the floor: its kind, horizontal field of view and range.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorView {
    /// The sensor.
    pub kind: NodeSensor,
    /// Its horizontal field of view, degrees.
    pub fov_deg: f32,
    /// The nearest it tracks a body, metres.
    pub near_m: f32,
    /// The farthest, metres.
    pub far_m: f32,
}

impl SensorView {
    /// The widest field of view and the farthest range a view may claim.
    pub const MAX_FOV_DEG: f32 = 180.0;
    /// The farthest range a view may claim, metres.
    pub const MAX_RANGE_M: f32 = 20.0;

    /// Whether this is a view a sensor can have.
    pub fn check(&self) -> Result<(), String> {
        if !(self.fov_deg.is_finite() && self.fov_deg >= 1.0 && self.fov_deg <= Self::MAX_FOV_DEG) {
            return Err(format!(
                "a field of view of {}°, not 1–{}°",
                self.fov_deg,
                Self::MAX_FOV_DEG
            ));
        }
        if !(self.near_m.is_finite()
            && self.far_m.is_finite()
            && self.near_m >= 0.0
            && self.near_m < self.far_m
            && self.far_m <= Self::MAX_RANGE_M)
        {
            return Err(format!(
                "a range of {}–{} m, not within 0–{} m",
                self.near_m,
                self.far_m,
                Self::MAX_RANGE_M
            ));
        }
        Ok(())
    }
}

/// Where a node's sensor stands on the stage's floor, as the stage sees it (after the walk's
/// places and the operator's calibration), and which way it looks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodeOnStage {
    /// Its place on the floor, stage x and z, metres.
    pub position_m: [f32; 2],
    /// The way it looks along the floor, a unit vector in stage x and z.
    pub facing: [f32; 2],
}

/// A node as the bridge sees it, for the dashboard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodeReport {
    /// Its name.
    pub name: String,
    /// Whether it is there now (its presence token).
    pub present: bool,
    /// Frames per second from it, over the last second.
    pub frames_per_s: f32,
    /// Its wall clock minus the bridge's, milliseconds (its frames are put on the bridge's clock
    /// either way).
    pub clock_offset_ms: f32,
    /// Frames it numbered that never came.
    pub lost: u64,
    /// Bodies in its newest frame.
    pub bodies: u8,
    /// Seconds since it came or went.
    pub since_s: f32,
    /// Whether it is the reference, placed, or neither (its bodies are not used until a walk).
    pub placed: NodePlaced,
    /// How far its bodies are from where the others see them, over the last seconds,
    /// millimetres (a knocked sensor shows here).
    pub disagreement_mm: Option<f32>,
    /// What its sensor sees, as the node says (once a frame came).
    pub view: Option<SensorView>,
    /// Where it stands on the stage (the reference, and nodes a walk placed).
    pub on_stage: Option<NodeOnStage>,
}

/// Whether a node's bodies can be put on the stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum NodePlaced {
    /// The stage is measured from it.
    Reference,
    /// A walk placed it, this well (mm).
    Placed {
        /// The walk's residual, millimetres.
        residual_mm: f32,
    },
    /// Not yet: a walk places it.
    NotPlaced,
}

/// The nodes, for the dashboard: only when the show is fed by the nodes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NodesStatus {
    /// Each node heard from, by name.
    pub nodes: Vec<NodeReport>,
    /// Messages refused: not signed with the show's key, broken, too long, too many nodes.
    pub refused: u64,
    /// Why the last one was refused.
    pub last_refusal: Option<String>,
    /// The key to give a node (`kehastus node --key …`): only to dashboards with the token.
    pub key: Option<String>,
    /// Warnings for the operator ("node 'left' disagrees by 14 cm: recalibrate"), each said in
    /// the page's language.
    pub warnings: Vec<crate::said::Said>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_setup_with_a_node_twice_or_a_bad_place_is_refused() {
        let place = |node: &str, yaw_deg: f32| NodePlacement {
            node: node.to_owned(),
            yaw_deg,
            offset_m: [1.0, 0.0, -2.0],
            residual_mm: 12.0,
            extent_m: 4.0,
        };
        let mut setup = NodeSetup {
            reference: Some("centre".to_owned()),
            placements: vec![place("left", 30.0), place("right", -30.0)],
            ..NodeSetup::default()
        };
        assert_eq!(setup.validate(), Ok(()));
        assert_eq!(setup.placement("left").map(|p| p.yaw_deg), Some(30.0));
        setup.placements.push(place("left", 10.0));
        assert!(setup.validate().is_err());
        setup.placements.pop();
        setup.placements.push(place("up", f32::NAN));
        assert!(setup.validate().is_err());
        assert!(
            WalkAsk {
                seconds: 2.0,
                reference: None
            }
            .validate()
            .is_err()
        );
    }
}
