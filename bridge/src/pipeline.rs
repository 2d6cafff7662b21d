//! The per-frame pipeline: raw frame → calibrate → track → filter → stage frame. Pure: no IO, no
//! clock (the bridge time comes in as an argument).

use shared::{SLOT_COUNT, SlotFrame, SlotState, StageFrame, StageJoint};

use crate::calibrate::{Calibration, StageFromSensor};
use crate::filter::SlotFilters;
use crate::source::RawFrame;
use crate::track::SeedTracker;

/// State carried from frame to frame.
#[derive(Clone, Debug, Default)]
pub struct Pipeline {
    calibration: Calibration,
    tracker: SeedTracker,
    filters: SlotFilters,
    next_seq: u64,
}

impl Pipeline {
    /// A pipeline with the given calibration.
    pub fn new(calibration: Calibration) -> Self {
        Self {
            calibration,
            ..Self::default()
        }
    }

    /// Runs one raw frame through every step.
    pub fn process(&mut self, raw: &RawFrame, bridge_time_micros: u64) -> StageFrame {
        let stage_from_sensor = StageFromSensor::new(raw.floor_plane, &self.calibration);
        let ids: Vec<u64> = raw.bodies.iter().map(|body| body.tracking_id).collect();
        let assignment = self.tracker.assign(&ids);

        let mut slots = Vec::with_capacity(SLOT_COUNT);
        for (index, body_index) in assignment.into_iter().enumerate() {
            let slot_index = index as u8;
            let Some(body) = body_index.and_then(|i| raw.bodies.get(i)) else {
                self.filters.clear(index);
                slots.push(SlotFrame::empty(slot_index));
                continue;
            };
            let mut joints = stage_from_sensor.transform_body(body);
            self.filters
                .apply(index, body.tracking_id, &mut joints, raw.sensor_time_micros);
            slots.push(SlotFrame {
                index: slot_index,
                state: SlotState::Tracked,
                visibility: 1.0,
                tracking_id: Some(body.tracking_id),
                joints: Some(joints.map(|joint| StageJoint {
                    position_m: joint.position_m,
                    state: joint.state,
                })),
            });
        }

        let seq = self.next_seq;
        self.next_seq += 1;
        StageFrame {
            seq,
            sensor_time_micros: raw.sensor_time_micros,
            bridge_time_micros,
            slots,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::demo::DemoScene;

    #[test]
    fn demo_frames_fill_slots_in_order_and_count_up() {
        let scene = DemoScene::new(5);
        let mut pipeline = Pipeline::default();
        let start = crate::source::demo::LIVE_START_FRAME;
        let first = pipeline.process(&scene.frame_at(start), 0);
        let second = pipeline.process(&scene.frame_at(start + 1), 0);
        assert_eq!((first.seq, second.seq), (0, 1));
        assert_eq!(first.slots.len(), SLOT_COUNT);
        let occupied: Vec<bool> = first.slots.iter().map(|s| s.joints.is_some()).collect();
        assert_eq!(occupied, [true, true, true, false, false, false]);
        assert_eq!(first.slots[0].tracking_id, second.slots[0].tracking_id);
        // Stage space: the feet are near the floor, the performers upstage of the sensor.
        let joints = first.slots[0].joints.as_ref().map(|j| j[15].position_m);
        let foot = joints.unwrap_or_default();
        assert!(foot.y.abs() < 0.1 && foot.z < -1.0, "{foot}");
    }
}
