//! The walk calibration from the nodes' frames: the walker's samples taken from each node's
//! frames (levelled by its floor, on the bridge's clock), then every node placed against the
//! reference from them ([`super::pairs`], [`super::walk`]). Pure.

use std::collections::BTreeMap;

use shared::nodes::{NodePlacement, WalkOutcome};
use shared::{JointId, TrackingState};

use super::pairs::{WalkerSample, pair_walk};
use super::walk::fit_walk;
use crate::calibrate::{Calibration, StageFromSensor};
use crate::source::RawFrame;

/// The most samples kept of one node's walk (a minute at 30 Hz).
pub const MAX_SAMPLES: usize = 60 * 30;

/// The walker as `frame` shows them, taken at `captured_micros` on the bridge's clock: the
/// joints it tracked, levelled by its floor. `None` unless exactly one person is in view (with
/// two, nobody can tell whom the other views see).
pub fn walker_sample(frame: &RawFrame, captured_micros: i64) -> Option<WalkerSample> {
    let [body] = frame.bodies.as_slice() else {
        return None;
    };
    let levelled = StageFromSensor::new(frame.floor_plane, &Calibration::default());
    let joints = JointId::ALL.map(|joint| {
        let raw = body.joints[joint.index()];
        (raw.state == TrackingState::Tracked).then(|| levelled.transform_point(raw.position_m))
    });
    Some(WalkerSample {
        t_micros: captured_micros,
        joints,
    })
}

/// Every node placed against the reference (`reference`, or the node that saw the walker
/// longest) from its walk `samples`: the reference's name and each other node's outcome.
pub fn place_nodes(
    samples: &BTreeMap<String, Vec<WalkerSample>>,
    reference: Option<&str>,
) -> Result<(String, Vec<WalkOutcome>), String> {
    let reference = match reference {
        Some(name) => name.to_owned(),
        None => samples
            .iter()
            .max_by_key(|(_, s)| s.len())
            .map(|(name, _)| name.clone())
            .ok_or("no sensor node sent anything during the walk")?,
    };
    let Some(seen) = samples.get(&reference).filter(|s| !s.is_empty()) else {
        return Err(format!(
            "the reference node {reference:?} saw nobody alone during the walk: walk where it sees you"
        ));
    };
    let outcomes = samples
        .iter()
        .filter(|(name, _)| **name != reference)
        .map(|(name, node)| {
            let pairs = pair_walk(seen, node, 0);
            let result = fit_walk(&pairs)
                .map(|fit| NodePlacement {
                    node: name.clone(),
                    yaw_deg: fit.stage_from_node.yaw_rad.to_degrees(),
                    offset_m: fit.stage_from_node.translation_m.to_array(),
                    residual_mm: fit.residual_mm,
                    extent_m: fit.extent_m,
                })
                .map_err(|err| err.to_string());
            WalkOutcome {
                node: name.clone(),
                result,
            }
        })
        .collect();
    Ok((reference, outcomes))
}
