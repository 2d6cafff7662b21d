//! A multi-view simulator: virtual sensors around the stage, each with its own place, field of
//! view and range, depth noise growing with the square of the distance (as on time-of-flight
//! sensors), its own clock offset and jitter, and dropped frames; seeing the demo's ground truth.
//! For the fusion's tests and figures: it knows where each sensor really is, which the code it
//! checks must find out.
//!
//! A sensor here reports its view already levelled by its floor (the floor step is the bridge's
//! existing `calibrate`, tested on its own); what is left to find is its turn and place on the
//! stage.

use glam::{Quat, Vec3};
use shared::JointId;

use crate::fusion::pairs::WalkerSample;
use crate::fusion::walk::StageFromNode;

/// One virtual sensor.
#[derive(Clone, Debug)]
pub struct VirtualSensor {
    /// Where it truly is: its levelled space on the stage.
    pub stage_from_node: StageFromNode,
    /// Half its horizontal field of view, degrees (a Kinect v2: 35).
    pub half_fov_deg: f32,
    /// The farthest it tracks, metres (a Kinect v2: 4.5).
    pub range_m: f32,
    /// Depth noise at 1 m, metres; it grows with the square of the distance.
    pub noise_at_1m_m: f32,
    /// How far its clock is behind the stage's at stage time 0, microseconds.
    pub clock_behind_micros: i64,
    /// How much faster its clock runs than the stage's, parts per million (negative: slower).
    pub clock_drift_ppm: f64,
    /// One frame in this many is dropped.
    pub drop_every: u64,
    /// Seeds its noise.
    pub seed: u64,
}

impl VirtualSensor {
    /// What the sensor reports of a body whose true joints are `joints_in_stage` at stage time
    /// `t_micros` (frame `frame`): the joints it can see in its levelled space, on its own
    /// clock; `None` when the frame is dropped or the body is out of its view.
    pub fn observe(
        &self,
        frame: u64,
        t_micros: i64,
        joints_in_stage: &[Vec3; JointId::COUNT],
    ) -> Option<WalkerSample> {
        if self.drop_every > 0 && frame % self.drop_every == self.seed % self.drop_every {
            return None;
        }
        let node_from_stage = Quat::from_rotation_y(self.stage_from_node.yaw_rad).inverse();
        let in_node =
            joints_in_stage.map(|p| node_from_stage * (p - self.stage_from_node.translation_m));
        let hips = in_node[JointId::SpineBase.index()];
        let ahead = hips.z;
        let in_view = ahead > 0.5
            && ahead < self.range_m
            && hips.x.abs() < ahead * self.half_fov_deg.to_radians().tan();
        if !in_view {
            return None;
        }
        let mut joints = [None; JointId::COUNT];
        for (joint, at) in in_node.iter().enumerate() {
            let distance = at.length();
            let sigma = self.noise_at_1m_m * distance * distance;
            let noise = hash_noise(self.seed, frame, joint as u64);
            // Most of it along the line of sight (depth), a third across.
            let along = at.normalize_or_zero();
            let noisy =
                *at + along * noise.x * sigma + Vec3::new(0.0, noise.y, noise.z) * sigma / 3.0;
            joints[joint] = Some(noisy);
        }
        Some(WalkerSample {
            t_micros: self.clock_micros(frame, t_micros),
            joints,
        })
    }

    /// Its own clock at stage time `t_micros` of frame `frame`: behind, drifting, and with a
    /// few milliseconds of jitter.
    pub fn clock_micros(&self, frame: u64, t_micros: i64) -> i64 {
        let jitter = (hash_noise(self.seed ^ 0xc10c, frame, 0).x * 3000.0) as i64;
        let drift = (t_micros as f64 * self.clock_drift_ppm * 1e-6) as i64;
        t_micros - self.clock_behind_micros + drift + jitter
    }
}

/// A node's frames on their way to the bridge: each delayed by the network (at least 300 µs,
/// mostly under 3 ms, one in forty held up to 40 ms) and put on the bridge's clock by the node
/// link's own clock model, as the live link does.
#[derive(Clone, Debug, Default)]
pub struct SimulatedLink {
    clock: Option<crate::node::clock::NodeClock>,
    seed: u64,
}

impl SimulatedLink {
    /// A link whose delays are drawn from `seed`.
    pub fn new(seed: u64) -> Self {
        Self { clock: None, seed }
    }

    /// When a frame taken at stage time `t_micros` (frame `frame`) with sensor time
    /// `sensor_micros` was taken, as the bridge works it out when the frame comes.
    pub fn captured_micros(&mut self, frame: u64, t_micros: i64, sensor_micros: i64) -> i64 {
        use crate::node::clock::NodeClock;
        let unit = (hash_noise(self.seed ^ 0xde1a, frame, 0).x + 1.0) / 2.0;
        let delay_micros = if frame % 40 == self.seed % 40 {
            300 + (f64::from(unit) * 40_000.0) as i64
        } else {
            300 + (-(1.0 - f64::from(unit).min(0.999)).ln() * 800.0) as i64
        };
        let arrived = t_micros + delay_micros;
        let clock = self
            .clock
            .get_or_insert_with(|| NodeClock::start(sensor_micros, arrived));
        clock.follow(sensor_micros, arrived);
        clock.bridge_micros(sensor_micros)
    }
}

/// Half a body's width, for who hides whom, metres (the demo's sensor uses the same).
const HALF_WIDTH_M: f32 = 0.25;

/// Whether `joint` is on an arm or a leg below the shoulder or hip.
fn is_limb(joint: JointId) -> bool {
    !matches!(
        joint,
        JointId::SpineBase
            | JointId::SpineMid
            | JointId::Neck
            | JointId::Head
            | JointId::ShoulderLeft
            | JointId::ShoulderRight
            | JointId::HipLeft
            | JointId::HipRight
            | JointId::SpineShoulder
    )
}

/// Whether `joint` is a hand's or a foot's.
fn is_extremity(joint: JointId) -> bool {
    matches!(
        joint,
        JointId::HandLeft
            | JointId::HandRight
            | JointId::HandTipLeft
            | JointId::HandTipRight
            | JointId::ThumbLeft
            | JointId::ThumbRight
            | JointId::FootLeft
            | JointId::FootRight
    )
}

impl VirtualSensor {
    /// Where the sensor is on the stage.
    pub fn position_m(&self) -> Vec3 {
        self.stage_from_node.translation_m
    }

    /// Whether a point on the stage is in the sensor's view (its floor position: range and
    /// field of view).
    pub fn sees_floor(&self, stage_m: Vec3) -> bool {
        let node = Quat::from_rotation_y(self.stage_from_node.yaw_rad).inverse()
            * (stage_m - self.stage_from_node.translation_m);
        node.z > 0.5
            && node.z < self.range_m
            && node.x.abs() < node.z * self.half_fov_deg.to_radians().tan()
    }

    /// What the sensor makes of everyone on the stage at `frame` (each performer's number, true
    /// joints and facing, as `DemoScene::everyone_at` gives them), already placed on the stage
    /// by its true place: each body it reports, with whose it is. Nearer people hide those
    /// behind (limbs guessed, then everything, then the body lost); a body seen from behind
    /// comes with left and right swapped, as a Kinect takes a back for a front.
    pub fn observe_crowd(
        &self,
        frame: u64,
        everyone: &[(usize, [Vec3; JointId::COUNT], f32)],
        view: usize,
    ) -> Vec<(usize, crate::fusion::fuse::ViewBody)> {
        use crate::fusion::fuse::{ViewBody, ViewJoint};
        use shared::TrackingState;
        if self.drop_every > 0 && frame % self.drop_every == self.seed % self.drop_every {
            return Vec::new();
        }
        let node_from_stage = Quat::from_rotation_y(self.stage_from_node.yaw_rad).inverse();
        let to_node = |p: Vec3| node_from_stage * (p - self.stage_from_node.translation_m);
        let half_fov_tan = self.half_fov_deg.to_radians().tan();
        let hips: Vec<Vec3> = everyone
            .iter()
            .map(|(_, joints, _)| to_node(joints[JointId::SpineBase.index()]))
            .collect();
        let in_view = |h: Vec3| h.z > 0.5 && h.z < self.range_m && h.x.abs() < h.z * half_fov_tan;
        let mut seen = Vec::new();
        for (i, (performer, joints, yaw)) in everyone.iter().enumerate() {
            let me = hips[i];
            if !in_view(me) {
                continue;
            }
            let occlusion = hips
                .iter()
                .enumerate()
                .filter(|(j, other)| *j != i && in_view(**other) && other.z < me.z - 0.2)
                .map(|(_, other)| {
                    let apart = (me.x / me.z - other.x / other.z).abs();
                    let reach = HALF_WIDTH_M / other.z + HALF_WIDTH_M / me.z;
                    (1.0 - apart / reach).clamp(0.0, 1.0)
                })
                .fold(0.0, f32::max);
            if occlusion >= 0.65 {
                continue;
            }
            let facing = Vec3::new(yaw.sin(), 0.0, yaw.cos());
            let to_sensor = self.position_m() - joints[JointId::SpineBase.index()];
            let from_behind = facing.dot(to_sensor.normalize_or_zero()) < -0.3;
            let body_joints = JointId::ALL.map(|joint| {
                let source = if from_behind { joint.mirrored() } else { joint };
                let at = to_node(joints[source.index()]);
                let guessed = occlusion >= 0.45
                    || (occlusion >= 0.2 && is_limb(joint))
                    || (from_behind && is_extremity(joint));
                let distance = at.length();
                let sigma =
                    self.noise_at_1m_m * distance * distance + if guessed { 0.05 } else { 0.0 };
                let noise = hash_noise(self.seed ^ *performer as u64, frame, joint as u64);
                let along = at.normalize_or_zero();
                let noisy =
                    at + along * noise.x * sigma + Vec3::new(0.0, noise.y, noise.z) * sigma / 3.0;
                ViewJoint {
                    position_m: self.stage_from_node.transform_point(noisy),
                    state: if guessed {
                        TrackingState::Inferred
                    } else {
                        TrackingState::Tracked
                    },
                    distance_m: distance,
                }
            });
            seen.push((
                *performer,
                ViewBody {
                    view,
                    sensor_m: self.position_m(),
                    joints: body_joints,
                },
            ));
        }
        seen
    }
}

/// A deterministic noise in [−1, 1]³ from (seed, frame, joint).
fn hash_noise(seed: u64, frame: u64, joint: u64) -> Vec3 {
    let mut state = seed
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(frame.wrapping_mul(0xbf58_476d_1ce4_e5b9))
        .wrapping_add(joint.wrapping_mul(0x94d0_49bb_1331_11eb));
    let mut unit = || {
        state ^= state >> 33;
        state = state.wrapping_mul(0xff51_afd7_ed55_8ccd);
        state ^= state >> 33;
        (state >> 11) as f32 / (1u64 << 53) as f32 * 2.0 - 1.0
    };
    Vec3::new(unit(), unit(), unit())
}

/// Every sample `sensor` gives of the demo's calibration walk, 30 frames a second.
pub fn observe_walk(sensor: &VirtualSensor) -> Vec<WalkerSample> {
    let frames = (crate::source::demo::CALIBRATION_WALK_S * 30.0) as u64;
    (0..frames)
        .filter_map(|frame| {
            let t_micros = (frame as i64) * 1_000_000 / 30;
            let truth = crate::source::demo::DemoScene::calibration_walk(t_micros as f32 / 1e6);
            sensor.observe(frame, t_micros, &truth)
        })
        .collect()
}

/// A virtual sensor as a sensor node's source gives it: raw frames in the sensor's own camera
/// space (mounted at a height, tilted down, its floor plane reported), each person with a
/// tracking id that holds while the sensor keeps seeing them and is new when it finds them
/// again. For the fusion's whole path: the node link, the walk calibration and the fusion see
/// what a Kinect on a node would send.
#[derive(Clone, Debug)]
pub struct SimulatedNode {
    /// The sensor and its place.
    pub sensor: VirtualSensor,
    /// How it is mounted.
    pub mount: crate::source::demo::SensorMount,
    /// Per performer: seen last frame, and how many times found.
    seen: Vec<(bool, u64)>,
}

impl SimulatedNode {
    /// `sensor` mounted `height_m` above the floor, tilted down by `pitch_down_deg`.
    pub fn new(sensor: VirtualSensor, height_m: f32, pitch_down_deg: f32) -> Self {
        Self {
            sensor,
            mount: crate::source::demo::SensorMount {
                height_m,
                pitch_down_rad: pitch_down_deg.to_radians(),
            },
            seen: Vec::new(),
        }
    }

    /// Where the node truly is, as the bridge places a node: its view levelled by its floor
    /// (the sensor looking along −Z, as a single sensor's view is put on the stage) turned and
    /// shifted onto the stage.
    pub fn stage_from_node(&self) -> StageFromNode {
        StageFromNode {
            yaw_rad: self.sensor.stage_from_node.yaw_rad + std::f32::consts::PI,
            translation_m: self.sensor.stage_from_node.translation_m,
        }
    }

    /// A point of the sensor's levelled space (+Z ahead) in its camera space.
    fn camera_from_node(&self, node_m: Vec3) -> Vec3 {
        self.mount
            .camera_from_stage(Quat::from_rotation_y(std::f32::consts::PI) * node_m)
    }

    fn node_from_stage(&self, stage_m: Vec3) -> Vec3 {
        Quat::from_rotation_y(self.sensor.stage_from_node.yaw_rad).inverse()
            * (stage_m - self.sensor.stage_from_node.translation_m)
    }

    /// The sensor's clock at stage time `t_micros` of frame `frame`, counting from 10 s.
    fn sensor_time(&self, frame: u64, t_micros: i64) -> u64 {
        u64::try_from(self.sensor.clock_micros(frame, t_micros) + 10_000_000).unwrap_or(0)
    }

    /// Whether the sensor drops frame `frame`.
    pub fn drops(&self, frame: u64) -> bool {
        let every = self.sensor.drop_every;
        every > 0 && frame % every == self.sensor.seed % every
    }

    /// What the node sends of everyone at `frame` (stage time `t_micros`), or `None` for a
    /// dropped frame.
    pub fn crowd_frame(
        &mut self,
        frame: u64,
        t_micros: i64,
        everyone: &[(usize, [Vec3; JointId::COUNT], f32)],
    ) -> Option<crate::source::RawFrame> {
        use crate::source::{RawBody, RawFrame, RawJoint};
        if self.drops(frame) {
            return None;
        }
        let seen = self.sensor.observe_crowd(frame, everyone, 0);
        let performers = everyone.iter().map(|(p, _, _)| p + 1).max().unwrap_or(0);
        if self.seen.len() < performers {
            self.seen.resize(performers, (false, 0));
        }
        let mut now_seen = vec![false; self.seen.len()];
        let mut bodies = Vec::new();
        for (performer, body) in seen {
            now_seen[performer] = true;
            let (was, episode) = &mut self.seen[performer];
            if !*was {
                *episode += 1;
            }
            let tracking_id = (self.sensor.seed << 40) + (performer as u64) * 100_000 + *episode;
            let joints = body.joints.map(|joint| RawJoint {
                position_m: self.camera_from_node(self.node_from_stage(joint.position_m)),
                orientation: None,
                state: joint.state,
            });
            bodies.push(RawBody::new(tracking_id, joints));
        }
        for (performer, seen) in now_seen.into_iter().enumerate() {
            self.seen[performer].0 = seen;
        }
        bodies.truncate(crate::source::MAX_BODIES);
        Some(RawFrame {
            sensor_time_micros: self.sensor_time(frame, t_micros),
            bodies,
            floor_plane: Some(self.mount.floor_plane_in_camera()),
        })
    }

    /// What the node sends of the calibration walk at `frame` (stage time `t_micros`): the
    /// walker when in view, no body when not, `None` for a dropped frame.
    pub fn walk_frame(&self, frame: u64, t_micros: i64) -> Option<crate::source::RawFrame> {
        use crate::source::{RawBody, RawFrame, RawJoint};
        use shared::TrackingState;
        if self.drops(frame) {
            return None;
        }
        let truth = crate::source::demo::DemoScene::calibration_walk(t_micros as f32 / 1e6);
        let Some(sample) = self.sensor.observe(frame, t_micros, &truth) else {
            // Nobody in view: a frame without bodies, as a sensor sends.
            return Some(RawFrame {
                sensor_time_micros: self.sensor_time(frame, t_micros),
                bodies: Vec::new(),
                floor_plane: Some(self.mount.floor_plane_in_camera()),
            });
        };
        let joints = sample.joints.map(|joint| RawJoint {
            position_m: joint.map_or(Vec3::ZERO, |at| self.camera_from_node(at)),
            orientation: None,
            state: if joint.is_some() {
                TrackingState::Tracked
            } else {
                TrackingState::NotTracked
            },
        });
        Some(RawFrame {
            sensor_time_micros: self.sensor_time(frame, t_micros),
            bodies: vec![RawBody::new((self.sensor.seed << 40) + 7, joints)],
            floor_plane: Some(self.mount.floor_plane_in_camera()),
        })
    }
}

/// Everyone moved sideways as if the stage were `factor` times as wide (each performer's path
/// stretched across; their bodies unchanged).
pub fn widen(
    everyone: &[(usize, [Vec3; JointId::COUNT], f32)],
    factor: f32,
) -> Vec<(usize, [Vec3; JointId::COUNT], f32)> {
    everyone
        .iter()
        .map(|(performer, joints, yaw)| {
            let shift = joints[JointId::SpineBase.index()].x * (factor - 1.0);
            (
                *performer,
                joints.map(|p| p + Vec3::new(shift, 0.0, 0.0)),
                *yaw,
            )
        })
        .collect()
}

/// How a run kept performers on their avatars, scored from outside: each frame, the avatars
/// driven by a body that frame (not those holding a lost performer's last pose) are matched to
/// the true performers by hips, one least-distance assignment within 0.5 m, so two performers
/// side by side never both count as the nearer one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IdentityScore {
    /// Live avatar-frames scored (visible, and moved by a body this frame).
    pub avatar_frames: u64,
    /// Of those, showing the performer the slot showed first.
    pub right: u64,
    /// Live avatars matched to no performer (a ghost, or a second avatar of someone).
    pub strays: u64,
    /// Visible avatar-frames holding a lost performer's last pose (neither right nor wrong).
    pub held: u64,
    /// Performer-frames on stage with no visible avatar within 0.5 m.
    pub missing: u64,
    /// Performer-frames scored.
    pub performer_frames: u64,
}

impl IdentityScore {
    /// Frames on the right avatar, as a share.
    pub fn right_share(&self) -> f64 {
        self.right as f64 / self.avatar_frames.max(1) as f64
    }
}

/// Scores one stage frame against the truth: `owners` holds which performer each slot showed
/// first.
pub fn score_frame(
    frame: &shared::frame::StageFrame,
    truth: &[(usize, [Vec3; JointId::COUNT], f32)],
    on_stage: impl Fn(Vec3) -> bool,
    owners: &mut [Option<usize>; shared::SLOT_COUNT],
    score: &mut IdentityScore,
) {
    use crate::track::assign::{FORBIDDEN, minimum_cost};
    use shared::SlotState;
    const WITHIN_M: f32 = 0.5;
    let hips = JointId::SpineBase.index();
    let visible: Vec<(usize, Vec3, bool)> = frame
        .slots
        .iter()
        .filter(|slot| slot.visibility >= 0.5)
        .filter_map(|slot| {
            let joints = slot.joints.as_ref()?;
            let live = matches!(slot.state, SlotState::Tracked | SlotState::Entering);
            Some((usize::from(slot.index), joints[hips].position_m, live))
        })
        .collect();
    let live: Vec<(usize, Vec3)> = visible
        .iter()
        .filter(|(_, _, live)| *live)
        .map(|&(slot, at, _)| (slot, at))
        .collect();
    score.held += (visible.len() - live.len()) as u64;
    // Rows: live avatars; columns: performers, then one "nobody" per avatar.
    let costs: Vec<Vec<f64>> = live
        .iter()
        .map(|(_, at)| {
            let mut row: Vec<f64> = truth
                .iter()
                .map(|(_, t, _)| {
                    let d = t[hips].distance(*at);
                    if d < WITHIN_M {
                        f64::from(d)
                    } else {
                        FORBIDDEN
                    }
                })
                .collect();
            row.extend(std::iter::repeat_n(f64::from(WITHIN_M), live.len()));
            row
        })
        .collect();
    for ((slot, _), column) in live.iter().zip(minimum_cost(&costs)) {
        score.avatar_frames += 1;
        match truth.get(column) {
            Some((performer, _, _)) => {
                let owner = owners[*slot].get_or_insert(*performer);
                score.right += u64::from(owner == performer);
            }
            None => score.strays += 1,
        }
    }
    for (_, t, _) in truth {
        if on_stage(t[hips]) {
            score.performer_frames += 1;
            let shown = visible
                .iter()
                .any(|(_, at, _)| at.distance(t[hips]) < WITHIN_M);
            score.missing += u64::from(!shown);
        }
    }
}

/// Three nodes round a 10 m stage: one in front (downstage of the edge, where a single
/// sensor would be) and one in each wing looking across, each mounted at its own height and
/// tilt, the wings' clocks 200 ms ahead and behind and drifting 90 ppm fast and 120 ppm slow
/// (their crystals' worst and a little more).
pub fn ten_metre_nodes() -> Vec<(&'static str, SimulatedNode)> {
    ten_metre_nodes_with_noise(0)
}

/// [`ten_metre_nodes`] with their noise drawn from `noise_seed` (0 is theirs).
pub fn ten_metre_nodes_with_noise(noise_seed: u64) -> Vec<(&'static str, SimulatedNode)> {
    let sensor = |yaw_deg: f32,
                  x: f32,
                  z: f32,
                  range_m,
                  (clock_behind_micros, clock_drift_ppm),
                  seed: u64| {
        VirtualSensor {
            stage_from_node: StageFromNode {
                yaw_rad: yaw_deg.to_radians(),
                translation_m: Vec3::new(x, 0.0, z),
            },
            half_fov_deg: 35.0,
            range_m,
            noise_at_1m_m: 0.003,
            clock_behind_micros,
            clock_drift_ppm,
            drop_every: 23,
            seed: seed + noise_seed,
        }
    };
    vec![
        (
            "front",
            SimulatedNode::new(sensor(180.0, 0.0, 1.5, 5.5, (0, 0.0), 11), 1.0, 4.0),
        ),
        (
            "left",
            SimulatedNode::new(sensor(90.0, -6.0, -3.0, 4.5, (200_000, 90.0), 12), 1.2, 6.0),
        ),
        (
            "right",
            SimulatedNode::new(
                sensor(-90.0, 6.0, -3.0, 4.5, (-200_000, -120.0), 13),
                1.1,
                3.0,
            ),
        ),
    ]
}

/// How much wider than the demo's the 10 m stage is.
pub const TEN_METRE_WIDENING: f32 = 10.0 / 7.2;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fusion::pairs::pair_walk;
    use crate::fusion::walk::fit_walk;

    /// Two Kinect-like sensors 7 m apart at the sides of the stage's front, each turned
    /// towards the middle upstage: their views meet over about 2 m across the middle.
    fn two_sensors() -> (VirtualSensor, VirtualSensor) {
        let sensor = |yaw_deg: f32, x: f32, z: f32, clock_behind_micros, seed| VirtualSensor {
            stage_from_node: StageFromNode {
                yaw_rad: yaw_deg.to_radians(),
                translation_m: Vec3::new(x, 0.0, z),
            },
            half_fov_deg: 35.0,
            range_m: 4.5,
            noise_at_1m_m: 0.002,
            clock_behind_micros,
            clock_drift_ppm: 0.0,
            drop_every: 17,
            seed,
        };
        (
            // Stage left, looking towards (0.8, −0.6) on the floor.
            sensor(126.9, -3.5, -1.0, 0, 1),
            // Stage right, looking towards (−0.8, −0.6), its clock 180 ms behind.
            sensor(-126.9, 3.5, -1.2, 180_000, 2),
        )
    }

    #[test]
    fn a_simulated_walk_places_the_second_sensor_within_2_cm_and_1_degree() {
        let (reference, node) = two_sensors();
        // The reference's view on the stage (it is placed already).
        let on_stage: Vec<WalkerSample> = observe_walk(&reference)
            .into_iter()
            .map(|sample| WalkerSample {
                joints: sample
                    .joints
                    .map(|j| j.map(|p| reference.stage_from_node.transform_point(p))),
                ..sample
            })
            .collect();
        let seen = observe_walk(&node);
        // The clock offset as the node link measures it (to within a millisecond).
        let pairs = pair_walk(&on_stage, &seen, node.clock_behind_micros + 700);
        let fit = fit_walk(&pairs).expect("a fit");
        let truth = node.stage_from_node;
        let yaw_error_deg = (fit.stage_from_node.yaw_rad - truth.yaw_rad)
            .to_degrees()
            .abs();
        let far = Vec3::new(0.0, 1.0, 4.0);
        let error_4m_mm = fit
            .stage_from_node
            .transform_point(far)
            .distance(truth.transform_point(far))
            * 1000.0;
        println!(
            "simulated walk (20 s, two sensors 7 m apart, noise 2 mm at 1 m growing with the \
             square of the distance, 180 ms clock offset): {} samples and {} in view, {} pairs, \
             {} agree; yaw off by {yaw_error_deg:.2}°, a point 4 m out off by {error_4m_mm:.1} \
             mm, residual {:.1} mm",
            on_stage.len(),
            seen.len(),
            fit.pairs,
            fit.inliers,
            fit.residual_mm
        );
        assert!(yaw_error_deg < 1.0, "{yaw_error_deg}°");
        assert!(error_4m_mm < 20.0, "{error_4m_mm} mm");
        // Without the clock offset, the walker is a step out: the fit is worse or refused.
        let unpaired = pair_walk(&on_stage, &seen, 0);
        let wrong = fit_walk(&unpaired);
        assert!(
            wrong
                .as_ref()
                .map_or(true, |w| w.residual_mm > fit.residual_mm * 1.5),
            "{wrong:?}"
        );
    }

    /// The demo's front sensor and one at each side of the stage, looking across it.
    fn three_sensors() -> Vec<VirtualSensor> {
        let sensor = |yaw_deg: f32, x: f32, z: f32, seed| VirtualSensor {
            stage_from_node: StageFromNode {
                yaw_rad: yaw_deg.to_radians(),
                translation_m: Vec3::new(x, 0.0, z),
            },
            half_fov_deg: 35.0,
            range_m: 4.5,
            noise_at_1m_m: 0.003,
            clock_behind_micros: 0,
            clock_drift_ppm: 0.0,
            drop_every: 23,
            seed,
        };
        vec![
            sensor(180.0, 0.0, 0.0, 11),
            sensor(90.0, -5.0, -3.0, 12),
            sensor(-90.0, 5.0, -3.0, 13),
        ]
    }

    #[test]
    fn three_views_of_the_show_are_one_body_each_and_closer_to_the_truth_than_any_one() {
        use crate::fusion::fuse::{associate, fuse};
        use crate::source::demo::{DemoScene, loop_frames};
        use shared::TrackingState;
        let scene = DemoScene::new(1);
        let sensors = three_sensors();
        // Per sensor: error sum and count over joints it tracked that another view tracked too;
        // the fused error over the same joints.
        let mut single = vec![(0.0f64, 0u64); sensors.len()];
        let mut fused_on = vec![(0.0f64, 0u64); sensors.len()];
        // The same, only where the view saw the person's front (no swap to undo).
        let mut single_front = vec![(0.0f64, 0u64); sensors.len()];
        let mut fused_front = vec![(0.0f64, 0u64); sensors.len()];
        let (mut people_frames, mut doubled) = (0u64, 0u64);
        for frame in (0..loop_frames()).step_by(2) {
            let everyone = scene.everyone_at(frame);
            let mut bodies = Vec::new();
            let mut whose = Vec::new();
            for (view, sensor) in sensors.iter().enumerate() {
                for (performer, body) in sensor.observe_crowd(frame, &everyone, view) {
                    whose.push(performer);
                    bodies.push(body);
                }
            }
            let people = associate(&bodies);
            let mut seen: Vec<usize> = whose.clone();
            seen.sort_unstable();
            seen.dedup();
            people_frames += seen.len() as u64;
            doubled += people.len().saturating_sub(seen.len()) as u64;
            for members in &people {
                let fused = fuse(&bodies, members);
                // The person the fused body is: most of its members' performer.
                let performer = whose[members[0]];
                let (_, truth, yaw) = &everyone[performer];
                let facing = Vec3::new(yaw.sin(), 0.0, yaw.cos());
                for joint in JointId::ALL {
                    let j = joint.index();
                    let trackers: Vec<usize> = members
                        .iter()
                        .copied()
                        .filter(|&m| whose[m] == performer)
                        .filter(|&m| bodies[m].joints[j].state == TrackingState::Tracked)
                        .collect();
                    if trackers.len() < 2 {
                        continue;
                    }
                    let fused_error = f64::from(fused.joints[j].0.distance(truth[j]));
                    for &m in &trackers {
                        let view = bodies[m].view;
                        let error = f64::from(bodies[m].joints[j].position_m.distance(truth[j]));
                        single[view].0 += error;
                        single[view].1 += 1;
                        fused_on[view].0 += fused_error;
                        fused_on[view].1 += 1;
                        let to_sensor = bodies[m].sensor_m - truth[JointId::SpineBase.index()];
                        if facing.dot(to_sensor.normalize_or_zero()) >= -0.3 {
                            single_front[view].0 += error;
                            single_front[view].1 += 1;
                            fused_front[view].0 += fused_error;
                            fused_front[view].1 += 1;
                        }
                    }
                }
            }
        }
        let mean = |(sum, n): (f64, u64)| {
            if n == 0 {
                f64::NAN
            } else {
                sum / n as f64 * 1000.0
            }
        };
        let ratios: Vec<f64> = (0..sensors.len())
            .map(|s| mean(single[s]) / mean(fused_on[s]))
            .collect();
        let front_ratios: Vec<f64> = (0..sensors.len())
            .map(|s| mean(single_front[s]) / mean(fused_front[s]))
            .collect();
        println!(
            "  where the view saw the front: single {:.1} / {:.1} / {:.1} mm, fused {:.1} / \
             {:.1} / {:.1} mm (ratios {:.2} / {:.2} / {:.2})",
            mean(single_front[0]),
            mean(single_front[1]),
            mean(single_front[2]),
            mean(fused_front[0]),
            mean(fused_front[1]),
            mean(fused_front[2]),
            front_ratios[0],
            front_ratios[1],
            front_ratios[2],
        );
        // Stage covered: a 0.25 m grid over the demo's stage (7.2 × 3.5 m) seen by a sensor.
        let (mut by_front, mut by_any, mut cells) = (0u32, 0u32, 0u32);
        for ix in 0..=28 {
            for iz in 0..=14 {
                let at = Vec3::new(-3.5 + 0.25 * ix as f32, 0.0, -1.5 - 0.25 * iz as f32);
                cells += 1;
                by_front += u32::from(sensors[0].sees_floor(at));
                by_any += u32::from(sensors.iter().any(|s| s.sees_floor(at)));
            }
        }
        println!(
            "three views of the show demo: single views {:.1} / {:.1} / {:.1} mm, fused on the \
             same joints {:.1} / {:.1} / {:.1} mm (ratios {:.2} / {:.2} / {:.2}); {doubled} \
             extra bodies in {people_frames} person-frames; stage covered {:.0} % by the front \
             sensor, {:.0} % by the three",
            mean(single[0]),
            mean(single[1]),
            mean(single[2]),
            mean(fused_on[0]),
            mean(fused_on[1]),
            mean(fused_on[2]),
            ratios[0],
            ratios[1],
            ratios[2],
            100.0 * f64::from(by_front) / f64::from(cells),
            100.0 * f64::from(by_any) / f64::from(cells),
        );
        assert!(
            doubled * 100 < people_frames,
            "{doubled} extra bodies in {people_frames}"
        );
        let best = ratios.iter().copied().fold(f64::MAX, f64::min);
        assert!(
            best >= 1.5,
            "the fused joints are only {best:.2}× better than the best view"
        );
        assert!(by_any > by_front);
    }

    /// When a node's frame `frame` (taken at stage time `t_micros`) was taken on the bridge's
    /// clock, as the node link's clock model works it out from the sensor's time when the
    /// frame comes over `link`.
    fn captured(
        link: &mut SimulatedLink,
        frame: u64,
        t_micros: i64,
        raw: &crate::source::RawFrame,
    ) -> i64 {
        link.captured_micros(frame, t_micros, raw.sensor_time_micros as i64)
    }

    /// One link for each node.
    fn links(nodes: &[(&'static str, SimulatedNode)]) -> Vec<SimulatedLink> {
        nodes
            .iter()
            .map(|(_, node)| SimulatedLink::new(node.sensor.seed))
            .collect()
    }

    /// The walk, 20 s, each node's frames as its sensor gives them, through the bridge's walk
    /// calibration: each node's place, each checked against where it truly is.
    fn walk_and_place(
        nodes: &[(&'static str, SimulatedNode)],
    ) -> std::collections::BTreeMap<&'static str, StageFromNode> {
        use crate::fusion::placing::{place_nodes, walker_sample};
        use std::collections::BTreeMap;
        let mut samples: BTreeMap<String, Vec<WalkerSample>> = BTreeMap::new();
        let walk_frames = (crate::source::demo::CALIBRATION_WALK_S * 30.0) as u64;
        let mut links = links(nodes);
        for frame in 0..walk_frames {
            let t_micros = frame as i64 * 1_000_000 / 30;
            for ((name, node), link) in nodes.iter().zip(&mut links) {
                if let Some(raw) = node.walk_frame(frame, t_micros)
                    && let Some(sample) = walker_sample(&raw, captured(link, frame, t_micros, &raw))
                {
                    samples.entry((*name).to_owned()).or_default().push(sample);
                }
            }
        }
        let (reference, outcomes) = place_nodes(&samples, Some("front")).expect("placed");
        assert_eq!(reference, "front");
        let truth_ref = nodes[0].1.stage_from_node();
        let mut places = BTreeMap::from([(
            "front",
            StageFromNode {
                yaw_rad: 0.0,
                translation_m: Vec3::ZERO,
            },
        )]);
        for outcome in &outcomes {
            let placement = outcome.result.as_ref().expect("every wing placed");
            let (_, node) = nodes.iter().find(|(n, _)| *n == outcome.node).unwrap();
            let truth = node.stage_from_node();
            // The node's place relative to the reference's.
            let yaw = truth.yaw_rad - truth_ref.yaw_rad;
            let shift = Quat::from_rotation_y(-truth_ref.yaw_rad)
                * (truth.translation_m - truth_ref.translation_m);
            let found = StageFromNode {
                yaw_rad: placement.yaw_deg.to_radians(),
                translation_m: Vec3::from_array(placement.offset_m),
            };
            let yaw_error = (found.yaw_rad - yaw).sin().abs().asin().to_degrees();
            let far = Vec3::new(0.0, 1.0, -4.0);
            let want = Quat::from_rotation_y(yaw) * far + shift;
            let error_mm = found.transform_point(far).distance(want) * 1000.0;
            println!(
                "walk placed {:?}: yaw off {yaw_error:.2}°, a point 4 m out off {error_mm:.1} mm, \
                 residual {:.1} mm over {:.1} m",
                outcome.node, placement.residual_mm, placement.extent_m
            );
            assert!(yaw_error < 1.0 && error_mm < 20.0);
            places.insert(
                nodes.iter().find(|(n, _)| *n == outcome.node).unwrap().0,
                found,
            );
        }
        places
    }

    #[test]
    fn the_outside_score_agrees_with_the_truth_ids_on_the_demo_s_own_sensor() {
        // eval::identity scores this run by the sensor's ids against the truth: every avatar
        // right. Scored from outside by position, it must come out the same, or the fused
        // run's figure below would measure the scorer.
        use crate::pipeline::Pipeline;
        use crate::source::demo::{DemoScene, loop_frames};
        let scene = DemoScene::crossings(1);
        let mut pipeline =
            Pipeline::new(Default::default(), Default::default(), Default::default());
        let (mut score, mut owners) = (IdentityScore::default(), [None; 6]);
        for frame in 0..2 * loop_frames() {
            let out = pipeline.process(&scene.frame_at(frame), 0);
            let truth: Vec<_> = scene
                .truth_at(frame)
                .iter()
                .map(|t| (t.performer, t.joints_in_stage, 0.0))
                .collect();
            score_frame(&out, &truth, |_| true, &mut owners, &mut score);
        }
        println!("the demo's own sensor, scored from outside: {score:?}");
        assert_eq!(score.right, score.avatar_frames, "{score:?}");
        assert_eq!(score.strays, 0, "{score:?}");
    }

    #[test]
    fn each_node_is_drawn_where_it_stands_and_looks_where_its_bodies_land() {
        use crate::calibrate::Calibration;
        use crate::fusion::live::{Fuser, NodeView, node_on_stage};
        use crate::pipeline::Pipeline;
        let mut nodes = ten_metre_nodes();
        let reference = nodes[0].1.stage_from_node();
        let place_of = |node: &SimulatedNode| {
            let truth = node.stage_from_node();
            StageFromNode {
                yaw_rad: truth.yaw_rad - reference.yaw_rad,
                translation_m: Quat::from_rotation_y(-reference.yaw_rad)
                    * (truth.translation_m - reference.translation_m),
            }
        };
        // The stage as the simulator's: the front node 1.5 m downstage of the origin.
        let as_simulated = Calibration {
            offset_m: Vec3::new(0.0, 0.0, 1.5),
            ..Default::default()
        };
        // And turned, shifted and mirrored by an operator.
        let turned = Calibration {
            yaw_rad: 25f32.to_radians(),
            offset_m: Vec3::new(0.4, 0.0, 1.0),
            mirror: true,
            ..Default::default()
        };
        let scene = crate::source::demo::DemoScene::crossings(1);
        for (name, node) in &mut nodes {
            let place = place_of(node);
            let floor_plane = Some(node.mount.floor_plane_in_camera());
            let drawn = node_on_stage(&place, floor_plane, &as_simulated);
            let truth = node.sensor.stage_from_node;
            let (want_at, want_facing) = (
                glam::Vec2::new(truth.translation_m.x, truth.translation_m.z),
                glam::Vec2::new(truth.yaw_rad.sin(), truth.yaw_rad.cos()),
            );
            let at = glam::Vec2::from_array(drawn.position_m);
            let facing = glam::Vec2::from_array(drawn.facing);
            println!(
                "{name}: drawn at {at:?} facing {facing:?}, truly {want_at:?} {want_facing:?}"
            );
            assert!(at.distance(want_at) < 1e-3 && facing.distance(want_facing) < 1e-3);

            // Someone standing 2.5 m straight ahead of the sensor, seen by it alone.
            let (_, joints, _) = scene.everyone_at(0)[0];
            let hips = joints[JointId::SpineBase.index()];
            let ahead = truth.translation_m + Vec3::new(want_facing.x, 0.0, want_facing.y) * 2.5;
            let shift = Vec3::new(ahead.x - hips.x, 0.0, ahead.z - hips.z);
            let person = vec![(
                0,
                joints.map(|p| p + shift),
                truth.yaw_rad + std::f32::consts::PI,
            )];
            let drawn = node_on_stage(&place, floor_plane, &turned);
            let mut pipeline = Pipeline::new(turned, Default::default(), Default::default());
            let mut fuser = Fuser::new();
            let mut landed = None;
            let mut link = SimulatedLink::new(node.sensor.seed);
            for frame in 1..12 {
                let t_micros = frame as i64 * 33_333;
                let Some(raw) = node.crowd_frame(frame, t_micros, &person) else {
                    continue;
                };
                let at_micros = captured(&mut link, frame, t_micros, &raw);
                let views = [NodeView {
                    name,
                    stage_from_node: place,
                    newest: (&raw, at_micros),
                    previous: None,
                }];
                if let Some(fused) = fuser.fuse(at_micros, &views) {
                    let out = pipeline.process(&fused, 0);
                    landed = out
                        .slots
                        .iter()
                        .find_map(|s| s.joint(JointId::SpineBase))
                        .map(|j| glam::Vec2::new(j.position_m.x, j.position_m.z));
                }
            }
            let landed = landed.expect("the body is on stage");
            let want = glam::Vec2::from_array(drawn.position_m)
                + glam::Vec2::from_array(drawn.facing) * 2.5;
            println!(
                "{name}, turned and mirrored: a body 2.5 m ahead landed {landed:?}, the map says {want:?}"
            );
            assert!(landed.distance(want) < 0.1, "{landed:?} vs {want:?}");
        }
    }

    /// What two minutes of six performers crossing the 10 m stage come to, fused from the three
    /// nodes and from the front node alone.
    struct TenMetreRun {
        fused: IdentityScore,
        front: IdentityScore,
        /// Fused bodies more than there were performers in any view.
        doubled: u64,
        /// Fused ids, and how many of them passed to another performer.
        new_ids: u64,
        id_switches: u64,
    }

    fn ten_metre_run(noise_seed: u64) -> TenMetreRun {
        use crate::fusion::live::{Fuser, NodeView};
        use crate::pipeline::Pipeline;
        use crate::source::demo::{DemoScene, loop_frames};
        let mut nodes = ten_metre_nodes_with_noise(noise_seed);
        let places = walk_and_place(&nodes);
        // The show: six performers crossing a 10 m stage, two loops.
        let scene = DemoScene::crossings(1);
        let calibration = crate::calibrate::Calibration {
            offset_m: Vec3::new(0.0, 0.0, 1.5), // The front node stands 1.5 m downstage.
            ..Default::default()
        };
        let mut fused_pipeline = Pipeline::new(calibration, Default::default(), Default::default());
        let mut single_pipeline =
            Pipeline::new(calibration, Default::default(), Default::default());
        let mut fuser = Fuser::new();
        let (mut fused_score, mut single_score) =
            (IdentityScore::default(), IdentityScore::default());
        let (mut fused_owners, mut single_owners) = ([None; 6], [None; 6]);
        let mut newest: Vec<Option<(crate::source::RawFrame, i64)>> = vec![None; nodes.len()];
        let mut previous = newest.clone();
        let mut id_owner: std::collections::HashMap<u64, usize> = Default::default();
        let (mut id_switches, mut new_ids) = (0u64, 0u64);
        let mut doubled = 0u64;
        let mut links = links(&nodes);
        for frame in 0..2 * loop_frames() {
            let t_micros = frame as i64 * 1_000_000 / 30;
            let everyone = widen(&scene.everyone_at(frame), TEN_METRE_WIDENING);
            for (i, (_, node)) in nodes.iter_mut().enumerate() {
                if let Some(raw) = node.crowd_frame(frame, t_micros, &everyone) {
                    let at = captured(&mut links[i], frame, t_micros, &raw);
                    previous[i] = newest[i].replace((raw, at));
                }
            }
            let views: Vec<NodeView<'_>> = nodes
                .iter()
                .enumerate()
                .filter_map(|(i, (name, _))| {
                    let (raw, at) = newest[i].as_ref()?;
                    Some(NodeView {
                        name,
                        stage_from_node: places[name],
                        newest: (raw, *at),
                        previous: previous[i].as_ref().map(|(raw, at)| (raw, *at)),
                    })
                })
                .collect();
            let at = views.iter().map(|v| v.newest.1).max().unwrap_or(t_micros);
            let fused = fuser.fuse(at, &views);
            let on_stage = |hips: Vec3| nodes.iter().any(|(_, n)| n.sensor.sees_floor(hips));
            if let Some(raw) = &fused {
                let out = fused_pipeline.process(raw, 0);
                score_frame(
                    &out,
                    &everyone,
                    on_stage,
                    &mut fused_owners,
                    &mut fused_score,
                );
                let people = everyone
                    .iter()
                    .filter(|(_, j, _)| on_stage(j[JointId::SpineBase.index()]))
                    .count();
                doubled += raw.bodies.len().saturating_sub(people) as u64;
                for body in &raw.bodies {
                    let hips = fused_pipeline
                        .stage_from_sensor()
                        .transform_point(body.joints[JointId::SpineBase.index()].position_m);
                    let Some((p, _)) = everyone
                        .iter()
                        .map(|(p, j, _)| (*p, j[JointId::SpineBase.index()].distance(hips)))
                        .filter(|(_, d)| *d < 0.5)
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                    else {
                        continue;
                    };
                    match id_owner.insert(body.tracking_id, p) {
                        None => new_ids += 1,
                        Some(old) if old != p => id_switches += 1,
                        _ => {}
                    }
                }
            }
            if let Some((raw, _)) = &newest[0] {
                let out = single_pipeline.process(raw, 0);
                score_frame(
                    &out,
                    &everyone,
                    on_stage,
                    &mut single_owners,
                    &mut single_score,
                );
            }
        }
        TenMetreRun {
            fused: fused_score,
            front: single_score,
            doubled,
            new_ids,
            id_switches,
        }
    }

    fn covered(s: &IdentityScore) -> f64 {
        1.0 - s.missing as f64 / s.performer_frames.max(1) as f64
    }

    fn report(noise_seed: u64, run: &TenMetreRun) {
        println!(
            "six performers crossing a 10 m stage, 2 min, node noise {noise_seed}: fused from three \
             nodes {:.2} % of {} live avatar-frames on the right avatar, {} strays, performers \
             shown {:.1} %; the front node alone {:.2} % of {}, {} strays, shown {:.1} %; {} extra \
             bodies; {} fused ids, {} moved to another performer",
            100.0 * run.fused.right_share(),
            run.fused.avatar_frames,
            run.fused.strays,
            100.0 * covered(&run.fused),
            100.0 * run.front.right_share(),
            run.front.avatar_frames,
            run.front.strays,
            100.0 * covered(&run.front),
            run.doubled,
            run.new_ids,
            run.id_switches,
        );
    }

    #[test]
    fn three_nodes_walked_and_fused_show_more_of_a_10_m_stage_and_keep_identity() {
        let run = ten_metre_run(0);
        report(0, &run);
        // The goal of issue 28; on other noise it is not always met (docs/BENCHMARKS.md, and
        // `ten_metre_identity_over_noise` below).
        assert!(run.fused.right_share() >= 0.99, "{:?}", run.fused);
        assert!(covered(&run.fused) > covered(&run.front) + 0.15);
        assert!(
            run.doubled * 1000 < run.fused.avatar_frames,
            "{}",
            run.doubled
        );
        assert_eq!(run.fused.strays, 0);
        assert_eq!(run.id_switches, 0);
    }

    /// What fused frames show against the truth: bodies more than the performers in view, and
    /// how far each fused body's hips lie from the nearest performer's (mean, metres).
    fn fused_against_truth(
        fused: &[crate::source::RawFrame],
        truth: &[Vec<(usize, [Vec3; JointId::COUNT], f32)>],
        nodes: &[(&'static str, SimulatedNode)],
    ) -> (u64, f64) {
        let calibration = crate::calibrate::Calibration {
            offset_m: Vec3::new(0.0, 0.0, 1.5), // The front node stands 1.5 m downstage.
            ..Default::default()
        };
        let pipeline =
            crate::pipeline::Pipeline::new(calibration, Default::default(), Default::default());
        let (mut doubled, mut error_m, mut bodies) = (0u64, 0.0f64, 0u64);
        for raw in fused {
            // The bridge's clock is the stage's, plus the network's shortest way.
            let frame = ((raw.sensor_time_micros * 30 + 500_000) / 1_000_000) as usize;
            let Some(everyone) = truth.get(frame) else {
                continue;
            };
            let hips = JointId::SpineBase.index();
            let people = everyone
                .iter()
                .filter(|(_, j, _)| nodes.iter().any(|(_, n)| n.sensor.sees_floor(j[hips])))
                .count();
            doubled += raw.bodies.len().saturating_sub(people) as u64;
            for body in &raw.bodies {
                let at = pipeline
                    .stage_from_sensor()
                    .transform_point(body.joints[hips].position_m);
                if let Some(d) = everyone
                    .iter()
                    .map(|(_, j, _)| j[hips].distance(at))
                    .min_by(f32::total_cmp)
                {
                    error_m += f64::from(d);
                    bodies += 1;
                }
            }
        }
        (doubled, error_m / bodies.max(1) as f64)
    }

    /// A rehearsal recorded with the left wing's place 40 cm and 3° off (the sensor knocked
    /// after its walk), its nodes' streams kept as the bridge keeps them (each frame timed by the
    /// node link), fused again with the places a new walk finds: the second fusing shows each
    /// performer once and closer to the truth.
    #[test]
    fn a_rehearsal_fused_again_after_a_better_walk_is_closer_to_the_truth() {
        use crate::fusion::again::fuse_streams;
        use crate::source::demo::DemoScene;
        use shared::nodes::{NodePlacement, NodeSetup};
        use std::collections::BTreeMap;
        let mut nodes = ten_metre_nodes();
        let places = walk_and_place(&nodes);
        let setup_of = |places: &BTreeMap<&'static str, StageFromNode>| NodeSetup {
            reference: Some("front".to_owned()),
            placements: places
                .iter()
                .filter(|(name, _)| **name != "front")
                .map(|(name, place)| NodePlacement {
                    node: (*name).to_owned(),
                    yaw_deg: place.yaw_rad.to_degrees(),
                    offset_m: place.translation_m.to_array(),
                    residual_mm: 0.0,
                    extent_m: 0.0,
                })
                .collect(),
            keep_streams: true,
        };
        let mut knocked = places.clone();
        if let Some(left) = knocked.get_mut("left") {
            left.yaw_rad += 3f32.to_radians();
            left.translation_m += Vec3::new(0.4, 0.0, 0.1);
        }
        // Forty seconds of the show, as the bridge keeps each node's stream.
        let scene = DemoScene::crossings(1);
        let mut links = links(&nodes);
        let mut streams: BTreeMap<String, Vec<crate::source::RawFrame>> = BTreeMap::new();
        let mut truth = Vec::new();
        for frame in 0..40 * 30 {
            let t_micros = frame as i64 * 1_000_000 / 30;
            let everyone = widen(&scene.everyone_at(frame), TEN_METRE_WIDENING);
            for (i, (name, node)) in nodes.iter_mut().enumerate() {
                if let Some(mut raw) = node.crowd_frame(frame, t_micros, &everyone) {
                    let at = captured(&mut links[i], frame, t_micros, &raw);
                    raw.sensor_time_micros = u64::try_from(at).unwrap_or(0);
                    streams.entry((*name).to_owned()).or_default().push(raw);
                }
            }
            truth.push(everyone);
        }
        let as_recorded = fuse_streams(&streams, &setup_of(&knocked));
        let again = fuse_streams(&streams, &setup_of(&places));
        let (doubled_before, error_before) = fused_against_truth(&as_recorded, &truth, &nodes);
        let (doubled_again, error_again) = fused_against_truth(&again, &truth, &nodes);
        println!(
            "a 40 s rehearsal with the left wing knocked 40 cm and 3°: fused as recorded {} \
             frames, {doubled_before} extra bodies, hips {:.1} cm from the truth; fused again \
             after a new walk {} frames, {doubled_again} extra bodies, hips {:.1} cm",
            as_recorded.len(),
            100.0 * error_before,
            again.len(),
            100.0 * error_again
        );
        // 30 fused frames a second, as live.
        assert!((1150..=1201).contains(&again.len()), "{}", again.len());
        assert!(doubled_again * 100 < again.len() as u64, "{doubled_again}");
        assert!(doubled_again < doubled_before);
        assert!(error_again * 2.0 < error_before && error_again < 0.05);
    }

    /// The same run over six draws of the nodes' noise, for docs/BENCHMARKS.md:
    /// `cargo test -p bridge --lib ten_metre_identity_over_noise -- --ignored --nocapture`.
    #[test]
    #[ignore = "a figure for docs/BENCHMARKS.md, 30 s"]
    fn ten_metre_identity_over_noise() {
        for noise_seed in (0..6).map(|k| k * 100) {
            report(noise_seed, &ten_metre_run(noise_seed));
        }
    }
}
