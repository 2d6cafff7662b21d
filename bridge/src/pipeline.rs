//! The per-frame pipeline: raw frame → calibrate → track → filter → stage frame. Pure: no IO, no
//! clock (the bridge time comes in as an argument).

use shared::filter::FilterSettings;
use shared::track::TrackSettings;
use shared::{JointId, SLOT_COUNT, SlotFrame, SlotState, StageFrame, StageJoint};

use crate::calibrate::{Calibration, StageFromSensor};
use crate::feet::PlantedFeet;
use crate::filter::SlotFilters;
use crate::filter::meter::FilterMeter;
use crate::hands::HandShaper;
use crate::pose::PoseSolver;
use crate::source::{RawFrame, RawJoint};
use crate::track::numbers::PerformerNumbers;
use crate::track::{SeenBody, SlotTracker};

/// A body in stage space, as the pipeline uses it.
struct StageBody {
    tracking_id: u64,
    joints: [RawJoint; JointId::COUNT],
    hands: [shared::Hand; 2],
    face: Option<glam::Quat>,
}

/// What the pipeline keeps of one slot's performer from frame to frame (the filters are kept
/// apart, by [`SlotFilters`], since their settings are shared).
#[derive(Clone, Debug, Default)]
struct SlotMemory {
    /// The last filtered joints: what an occluded or leaving avatar holds.
    held: Option<[StageJoint; JointId::COUNT]>,
    /// The pose solver, with its twist history.
    pose: PoseSolver,
    /// The last pose: what an occluded or leaving avatar holds.
    held_pose: Option<shared::humanoid::HumanoidPose>,
    /// The hands, smoothed from the sensor's hand states.
    hands: [HandShaper; 2],
    /// The planted feet, held against jitter.
    feet: PlantedFeet,
}

impl SlotMemory {
    /// Forgets the performer: a new one (or nobody) starts from nothing.
    fn reset(&mut self) {
        *self = Self::default();
    }
}

/// State carried from frame to frame.
#[derive(Clone, Debug, Default)]
pub struct Pipeline {
    calibration: Calibration,
    tracker: SlotTracker,
    filters: SlotFilters,
    /// Each slot's performer as far as the pipeline remembers them.
    slots: [SlotMemory; SLOT_COUNT],
    /// The floor plane, smoothed: the sensor re-estimates it every frame and it wobbles.
    floor_plane: Option<glam::Vec4>,
    next_seq: u64,
    meter: FilterMeter,
    /// The short numbers dashboards show for tracking ids.
    numbers: PerformerNumbers,
}

impl Pipeline {
    /// A pipeline with the given settings.
    pub fn new(calibration: Calibration, track: TrackSettings, filter: FilterSettings) -> Self {
        Self {
            calibration,
            tracker: SlotTracker::new(track),
            filters: SlotFilters::new(filter),
            ..Self::default()
        }
    }

    /// Changes the filters while running (the same kind keeps its state).
    pub fn set_filter_settings(&mut self, settings: FilterSettings) {
        self.filters.set_settings(settings);
    }

    /// Changes the tracking settings while running.
    pub fn set_track_settings(&mut self, settings: TrackSettings) {
        self.tracker.set_settings(settings);
    }

    /// Changes the calibration while running.
    pub fn set_calibration(&mut self, calibration: Calibration) {
        self.calibration = calibration;
    }

    /// The tracker, for the operator's pins.
    pub fn tracker_mut(&mut self) -> &mut SlotTracker {
        &mut self.tracker
    }

    /// The operator's pins, one per slot at most.
    pub fn set_pins(&mut self, pins: [Option<u64>; SLOT_COUNT]) {
        self.tracker.set_pins(pins);
    }

    /// The floor plane as smoothed so far, in sensor space.
    pub fn floor_plane(&self) -> Option<glam::Vec4> {
        self.floor_plane
    }

    /// The filter's live jitter and lag since the last call.
    pub fn take_filter_readout(&mut self) -> Option<shared::protocol::FilterReadout> {
        self.meter.take_readout()
    }

    /// Starts over with nobody on stage (a new source, or a replay that jumped): slots, filters
    /// and held poses are cleared; settings, calibration, pins and the frame count stay.
    pub fn reset_tracking(&mut self) {
        self.tracker.reset();
        for (index, slot) in self.slots.iter_mut().enumerate() {
            self.filters.clear(index);
            slot.reset();
        }
        self.floor_plane = None;
    }

    /// Swaps two slots, with everything they hold: each performer keeps their filters, pose,
    /// hands and planted feet in the other slot.
    pub fn swap(&mut self, a: usize, b: usize) {
        if a < SLOT_COUNT && b < SLOT_COUNT {
            self.tracker.swap(a, b);
            self.filters.swap(a, b);
            self.slots.swap(a, b);
        }
    }

    /// The transform the last frame was put on the stage with (the calibration and the
    /// smoothed floor plane), for evaluations that compare with the sensor's own figures.
    pub fn stage_from_sensor(&self) -> StageFromSensor {
        StageFromSensor::new(self.floor_plane, &self.calibration)
    }

    /// Runs one raw frame through every step.
    pub fn process(&mut self, raw: &RawFrame, bridge_time_micros: u64) -> StageFrame {
        // Only a plane that looks like one updates the smoothed plane; an all-zero plane is the
        // sensor's "no floor found".
        if let Some(plane) = raw.floor_plane.filter(|p| p.truncate().length() > 0.5) {
            self.floor_plane = Some(match self.floor_plane {
                Some(smoothed) => smoothed.lerp(plane, 0.05),
                None => plane,
            });
        }
        let stage_from_sensor = StageFromSensor::new(self.floor_plane, &self.calibration);
        let bodies: Vec<StageBody> = raw
            .bodies
            .iter()
            .map(|body| StageBody {
                tracking_id: body.tracking_id,
                joints: stage_from_sensor.transform_body(body),
                hands: stage_from_sensor.transform_hands(body.hands),
                face: stage_from_sensor.transform_face(body.face),
            })
            .collect();
        let seen: Vec<SeenBody<'_>> = bodies
            .iter()
            .map(|body| SeenBody {
                tracking_id: body.tracking_id,
                joints: &body.joints,
            })
            .collect();
        let assignment = self.tracker.update(&seen, raw.sensor_time_micros);

        let mut slots = Vec::with_capacity(SLOT_COUNT);
        for (index, slot) in assignment.iter().enumerate() {
            let slot_index = index as u8;
            let memory = &mut self.slots[index];
            let joints = match (slot.body.and_then(|i| bodies.get(i)), slot.tracking_id) {
                (Some(body), _) => {
                    let mut joints = body.joints;
                    if slot.new_performer {
                        self.filters.clear(index);
                        memory.reset();
                    }
                    self.filters.apply(
                        index,
                        body.tracking_id,
                        &mut joints,
                        raw.sensor_time_micros,
                    );
                    self.meter.observe(
                        index,
                        body.tracking_id,
                        &body.joints,
                        &joints,
                        raw.sensor_time_micros,
                    );
                    memory.feet.hold(raw.sensor_time_micros, &mut joints);
                    let orientations = joints.map(|joint| joint.orientation);
                    let joints = joints.map(|joint| StageJoint {
                        position_m: joint.position_m,
                        state: joint.state,
                    });
                    memory.held = Some(joints);
                    let mut pose = memory.pose.solve_body(&joints, &orientations, body.face);
                    for (shape, (shaper, hand)) in pose
                        .hands
                        .iter_mut()
                        .zip(memory.hands.iter_mut().zip(body.hands))
                    {
                        *shape = shaper.update(hand, raw.sensor_time_micros);
                    }
                    memory.held_pose = Some(pose);
                    Some(joints)
                }
                // Occluded or leaving: the avatar holds its last pose.
                (None, Some(_)) => memory.held,
                (None, None) => {
                    self.filters.clear(index);
                    memory.reset();
                    None
                }
            };
            if slot.state == SlotState::Empty || joints.is_none() {
                slots.push(SlotFrame::empty(slot_index));
                continue;
            }
            slots.push(SlotFrame {
                index: slot_index,
                state: slot.state,
                visibility: slot.visibility,
                tracking_id: slot.tracking_id,
                performer: slot.tracking_id.map(|id| self.numbers.number(id)),
                joints,
                pose: self.slots[index].held_pose,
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
    use crate::source::demo::{DemoScene, LIVE_START_FRAME};

    #[test]
    fn demo_frames_fill_slots_in_order_and_count_up() {
        let scene = DemoScene::new(5);
        let mut pipeline = Pipeline::default();
        let first = pipeline.process(&scene.frame_at(LIVE_START_FRAME), 0);
        let second = pipeline.process(&scene.frame_at(LIVE_START_FRAME + 1), 0);
        assert_eq!((first.seq, second.seq), (0, 1));
        assert_eq!(first.slots.len(), SLOT_COUNT);
        let occupied: Vec<bool> = first.slots.iter().map(|s| s.joints.is_some()).collect();
        assert_eq!(occupied, [true, true, true, false, false, false]);
        assert_eq!(first.slots[0].tracking_id, second.slots[0].tracking_id);
        assert_eq!(
            first.slots[0].state,
            SlotState::Entering,
            "new avatars fade in"
        );
        // Stage space: the feet are near the floor, the performers upstage of the sensor.
        let foot = first.slots[0]
            .joint(JointId::FootLeft)
            .map(|j| j.position_m)
            .unwrap_or_default();
        assert!(foot.y.abs() < 0.1 && foot.z < -1.0, "{foot}");
    }

    /// Regression: a swap left the planted feet behind. Each slot's foot state then met the
    /// other performer's feet, took them for a foot that jumped, and let go of the anchor: a
    /// planted foot leapt to where its joint had drifted (2 cm here) and was planted anew.
    #[test]
    fn a_swap_takes_each_performers_planted_feet_along() {
        let scene = DemoScene::new(5);
        let still = scene.frame_at(LIVE_START_FRAME);
        let mut pipeline = Pipeline::default();
        let frame_at = |pipeline: &mut Pipeline, k: u64| {
            let mut raw = still.clone();
            raw.sensor_time_micros += k * 33_333;
            // Everyone sways slowly, 1 cm a second: within a planted foot's slack, so each
            // foot is held where it was planted while its joint drifts away from there.
            for body in &mut raw.bodies {
                for joint in &mut body.joints {
                    joint.position_m.x += 0.000_33 * k as f32;
                }
            }
            pipeline.process(&raw, 0)
        };
        // Two seconds of it: the feet are planted and anchored, 2 cm from their joints.
        let mut before = StageFrame::empty(0);
        for k in 0..60 {
            before = frame_at(&mut pipeline, k);
        }
        let feet = |frame: &StageFrame, slot: usize| {
            [
                JointId::FootLeft,
                JointId::AnkleLeft,
                JointId::FootRight,
                JointId::AnkleRight,
            ]
            .map(|j| frame.slots[slot].joint(j).map(|j| j.position_m))
        };
        assert!(feet(&before, 0)[0].is_some() && feet(&before, 1)[0].is_some());
        pipeline.swap(0, 1);
        let after = frame_at(&mut pipeline, 60);
        assert_eq!(after.slots[0].tracking_id, before.slots[1].tracking_id);
        for (slot, was) in [(0, 1), (1, 0)] {
            for (now, then) in feet(&after, slot).into_iter().zip(feet(&before, was)) {
                let (Some(now), Some(then)) = (now, then) else {
                    panic!("a foot went missing");
                };
                assert!(
                    now.distance(then) < 1e-3,
                    "slot {}: a foot at {now}, its performer's at {then}",
                    slot + 1
                );
            }
        }
    }

    #[test]
    fn settings_change_while_running() {
        let scene = DemoScene::new(5);
        let mut pipeline = Pipeline::default();
        for i in 0..30 {
            pipeline.process(&scene.frame_at(LIVE_START_FRAME + i), 0);
        }
        // The raw filter passes the noise through; the frames go on, the slots stay.
        pipeline.set_filter_settings(FilterSettings {
            kind: shared::filter::PositionFilterKind::None,
            ..FilterSettings::default()
        });
        let raw = scene.frame_at(LIVE_START_FRAME + 30);
        let frame = pipeline.process(&raw, 0);
        let transform = StageFromSensor::new(raw.floor_plane, &Calibration::default());
        let unfiltered = transform.transform_body(&raw.bodies[0]);
        let sent = frame.slots[0]
            .joints
            .unwrap_or([StageJoint::default(); JointId::COUNT]);
        assert!(sent[3].position_m.distance(unfiltered[3].position_m) < 1e-3);
        // A seed policy from now on: a lost performer vanishes at once.
        pipeline.set_track_settings(TrackSettings {
            policy: shared::track::TrackPolicy::Seed,
            ..TrackSettings::default()
        });
        let empty = RawFrame {
            sensor_time_micros: raw.sensor_time_micros + 33_333,
            bodies: Vec::new(),
            floor_plane: raw.floor_plane,
        };
        let frame = pipeline.process(&empty, 0);
        assert!(frame.slots.iter().all(|s| s.state == SlotState::Empty));
    }

    #[test]
    fn the_face_turns_the_head_and_the_hands_close() {
        use shared::humanoid::HumanoidBone;
        use shared::{Hand, HandState};
        let scene = DemoScene::new(5);
        let mut pipeline = Pipeline::default();
        let mut frame = StageFrame::empty(0);
        for i in 0..20 {
            let mut raw = scene.frame_at(LIVE_START_FRAME + i);
            for body in &mut raw.bodies {
                // Turned 30° to the performer's left, as the Kinect's face tracker says it.
                body.face = Some(glam::Quat::from_rotation_y(30f32.to_radians()));
                body.hands = [
                    Hand {
                        state: HandState::Closed,
                        confident: true,
                    },
                    Hand::default(),
                ];
            }
            frame = pipeline.process(&raw, 0);
        }
        let pose = frame.slots[0].pose.unwrap();
        let head = pose.bone_rotations[HumanoidBone::Head.index()];
        let neck = pose.bone_rotations[HumanoidBone::Neck.index()];
        let look = head * glam::Vec3::Z;
        let body = neck * glam::Vec3::Z;
        // Stage space: the performer's left is +X; the head looks 30° to the left of the body's
        // facing at most (the neck leans a little).
        let turned = look.x.atan2(look.z).to_degrees() - body.x.atan2(body.z).to_degrees();
        assert!((turned - 30.0).abs() < 12.0, "the head turned {turned:.1}°");
        assert!(
            pose.hands[0].grip > 0.95 && pose.hands[1] == shared::humanoid::HandShape::OPEN,
            "{:?}",
            pose.hands
        );
        // In mirror mode the face is dropped and the hands swap.
        pipeline.set_calibration(Calibration {
            mirror: true,
            ..Calibration::default()
        });
        let mut raw = scene.frame_at(LIVE_START_FRAME + 20);
        for body in &mut raw.bodies {
            body.hands = [
                Hand {
                    state: HandState::Closed,
                    confident: true,
                },
                Hand::default(),
            ];
        }
        let mirrored = pipeline.process(&raw, 0);
        // The right hand, open so far, starts closing: the left fist is now its own.
        let hands = mirrored.slots[0].pose.unwrap().hands;
        assert!(hands[1].grip > 0.2, "{hands:?}");
    }
}
