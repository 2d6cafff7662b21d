//! The built-in demo: scripted performers seen by a virtual Kinect v2, deterministic from a seed.
//!
//! The performers are animated in stage space and then seen by a sensor at the front edge of the
//! stage, 0.9 m up, tilted 4° down and looking upstage, so that calibration undoes a real-looking
//! camera transform. Positions get centimetre-scale noise from a hash of (seed, frame, joint), so
//! a frame depends only on its index: the demo replays identically.

use std::f32::consts::{PI, TAU};
use std::time::{Duration, Instant};

use glam::{Quat, Vec3, Vec4};
use shared::{Hand, HandState, JointId, TrackingState};

use super::{RawBody, RawFrame, RawJoint, Source};

mod scripts;

/// Which scripted scene the demo plays.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Scenario {
    /// The show demo: performers of different heights, entrances, exits, brief occlusions.
    #[default]
    Show,
    /// The tracker's hard case: performers of nearly one height crossing in pairs and threes,
    /// hidden behind each other for seconds, leaving at one side and returning at the other, and
    /// swapping places while hidden.
    Crossings,
    /// The calm demo: six performers side by side, each on their own spot all along (none
    /// hides another), swaying, waving and turning now and then: for rehearsing the dashboard.
    Calm,
}

/// Frames per second of the demo (the Kinect v2's rate).
pub const DEMO_RATE_HZ: f64 = 30.0;

/// Where the virtual sensor sits and how it is turned, in stage space.
#[derive(Clone, Copy, Debug)]
pub struct SensorMount {
    /// Height of the sensor above the floor, metres.
    pub height_m: f32,
    /// Downward tilt, radians.
    pub pitch_down_rad: f32,
}

impl SensorMount {
    /// Rotation taking camera-space directions to stage space: a half turn about Y (the sensor
    /// looks upstage, so its +Z is the stage's −Z and its +X, its own left, the stage's −X),
    /// then the tilt.
    pub fn stage_from_camera_rotation(&self) -> Quat {
        Quat::from_rotation_x(-self.pitch_down_rad) * Quat::from_rotation_y(PI)
    }

    /// The floor plane in camera space, as a Kinect reports it.
    pub fn floor_plane_in_camera(&self) -> Vec4 {
        let up_in_camera = self.stage_from_camera_rotation().inverse() * Vec3::Y;
        up_in_camera.extend(self.height_m)
    }

    /// Maps a stage-space point to camera space.
    pub fn camera_from_stage(&self, point_in_stage: Vec3) -> Vec3 {
        self.stage_from_camera_rotation().inverse()
            * (point_in_stage - Vec3::new(0.0, self.height_m, 0.0))
    }
}

/// The default mount of the demo's virtual sensor.
pub const DEMO_MOUNT: SensorMount = SensorMount {
    height_m: 0.9,
    pitch_down_rad: 4.0 * PI / 180.0,
};

/// What a performer does during part of the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Action {
    /// Waves the right hand.
    Wave,
    /// Crouches down and comes up again.
    Crouch,
    /// Turns the back to the audience (and the sensor) and turns round again.
    TurnBack,
}

/// One point of a performer's path: at `t_s` they are at (`x_m`, `z_m`) on the floor; between two
/// keys they walk in a straight line.
#[derive(Clone, Copy, Debug)]
struct Key {
    t_s: f32,
    x_m: f32,
    z_m: f32,
}

const fn key(t_s: f32, x_m: f32, z_m: f32) -> Key {
    Key { t_s, x_m, z_m }
}

#[derive(Clone, Debug)]
struct Performer {
    height_m: f32,
    path: Vec<Key>,
    actions: Vec<(f32, f32, Action)>,
}

/// Seconds of [`DemoScene::calibration_walk`].
pub const CALIBRATION_WALK_S: f32 = 20.0;

/// Seconds in one loop of the demo; the show demo repeats it forever.
pub const LOOP_S: f32 = 60.0;

/// Pose parameters of one performer at one instant, in their own body frame.
#[derive(Clone, Copy, Debug, Default)]
struct PoseParams {
    /// Walk cycle phase, radians.
    walk_phase: f32,
    /// Leg swing amplitude, radians; 0 when standing.
    stride_rad: f32,
    /// Waving phase of the right forearm, if waving.
    wave_phase: Option<f32>,
    /// 0 standing, 1 fully crouched.
    crouch: f32,
}

/// A performer placed on the stage at one instant.
#[derive(Clone, Copy, Debug)]
struct Placement {
    position_m: Vec3,
    /// Rotation about +Y; 0 faces the audience (+Z).
    yaw_rad: f32,
    pose: PoseParams,
}

/// What the sensor makes of one performer at one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Seen {
    /// Not reported: off stage, out of range, or hidden behind someone.
    No,
    /// Reported; `occlusion` 0..1 is how much of the body someone nearer covers, `edge` whether
    /// the body is at the edge of the field of view.
    Yes { occlusion: f32, edge: bool },
}

/// One performer as the demo's ground truth knows them.
#[derive(Clone, Debug, PartialEq)]
pub struct Truth {
    /// Which performer (0..6): the identity that never changes.
    pub performer: usize,
    /// The id the virtual sensor gives them now (a new one each time they are found again).
    pub tracking_id: u64,
    /// Their true joints in stage space.
    pub joints_in_stage: [Vec3; JointId::COUNT],
}

/// The scripted scene: six performers who enter from the wings and leave again, cross paths
/// (the one behind turns Inferred, then is lost for a moment and found with a new id, as a Kinect
/// does), turn their backs, wave, walk and crouch. Deterministic from a seed; loops every minute.
#[derive(Clone, Debug)]
pub struct DemoScene {
    seed: u64,
    mount: SensorMount,
    performers: Vec<Performer>,
    /// Per loop frame, per performer: how the sensor sees them.
    seen: Vec<Vec<Seen>>,
    /// Per loop frame, per performer: how many times they were found before (their id's suffix).
    episode: Vec<Vec<u32>>,
    /// Episodes per performer in one loop, so ids of later loops never repeat earlier ones.
    episodes_per_loop: Vec<u32>,
}

/// Frames in one loop.
pub fn loop_frames() -> u64 {
    (f64::from(LOOP_S) * DEMO_RATE_HZ).round() as u64
}

impl DemoScene {
    /// The show demo with noise from `seed`.
    pub fn new(seed: u64) -> Self {
        Self::of(Scenario::Show, seed)
    }

    /// The tracker's hard case with noise from `seed` (see [`Scenario::Crossings`]).
    pub fn crossings(seed: u64) -> Self {
        Self::of(Scenario::Crossings, seed)
    }

    /// `scenario` with noise from `seed`.
    pub fn of(scenario: Scenario, seed: u64) -> Self {
        let performers = match scenario {
            Scenario::Show => scripts::show(),
            Scenario::Crossings => scripts::crossings(),
            Scenario::Calm => scripts::calm(),
        };
        let frames = loop_frames() as usize;
        let mut seen = Vec::with_capacity(frames);
        for frame in 0..frames {
            let t_s = frame as f32 / DEMO_RATE_HZ as f32;
            let placements: Vec<Placement> = performers.iter().map(|p| place(p, t_s)).collect();
            seen.push(see_all(&placements));
        }
        // A performer found again after a frame unseen is a new body to the sensor. The loop
        // starts where it ends, so an episode running across the seam counts once.
        let mut episode = vec![vec![0u32; performers.len()]; frames];
        let mut episodes_per_loop = vec![0u32; performers.len()];
        for p in 0..performers.len() {
            let mut count = 0u32;
            for frame in 0..frames {
                let previous = seen[(frame + frames - 1) % frames][p];
                if seen[frame][p] != Seen::No && previous == Seen::No {
                    count += 1;
                }
                episode[frame][p] = count;
            }
            episodes_per_loop[p] = count;
        }
        Self {
            seed,
            mount: DEMO_MOUNT,
            performers,
            seen,
            episode,
            episodes_per_loop,
        }
    }

    /// The sensor mount the scene is seen from.
    pub fn mount(&self) -> SensorMount {
        self.mount
    }

    fn tracking_id(&self, performer: usize, frame_index: u64) -> u64 {
        let frames = loop_frames();
        let lap = frame_index / frames;
        let in_loop = (frame_index % frames) as usize;
        let episode = self.episode[in_loop][performer];
        let per_loop = u64::from(self.episodes_per_loop[performer]);
        // Kinect v2 ids are large 64-bit numbers that never repeat.
        72_057_594_037_927_936 + performer as u64 * 1_000_000 + lap * per_loop + u64::from(episode)
    }

    /// Every performer the sensor reports at `frame_index`, with who they really are.
    pub fn truth_at(&self, frame_index: u64) -> Vec<Truth> {
        let in_loop = (frame_index % loop_frames()) as usize;
        let t_s = in_loop as f32 / DEMO_RATE_HZ as f32;
        self.performers
            .iter()
            .enumerate()
            .filter(|(p, _)| self.seen[in_loop][*p] != Seen::No)
            .map(|(p, performer)| {
                let placement = place(performer, t_s);
                let rotation = Quat::from_rotation_y(placement.yaw_rad);
                let local = body_joints(performer.height_m, &placement.pose);
                Truth {
                    performer: p,
                    tracking_id: self.tracking_id(p, frame_index),
                    joints_in_stage: local.map(|point| placement.position_m + rotation * point),
                }
            })
            .collect()
    }

    /// Every performer of the scene at `frame_index`, wherever they are (in the wings too):
    /// which one, their true joints in stage space, and which way they face (radians about
    /// +Y, 0 towards the audience). For views the demo's own sensor does not have. A performer
    /// past the end of their path is crossing behind the set to where the loop starts them
    /// again: in no view until the loop begins, so not listed.
    pub fn everyone_at(&self, frame_index: u64) -> Vec<(usize, [Vec3; JointId::COUNT], f32)> {
        let in_loop = (frame_index % loop_frames()) as usize;
        let t_s = in_loop as f32 / DEMO_RATE_HZ as f32;
        self.performers
            .iter()
            .enumerate()
            .filter(|(_, performer)| performer.path.last().is_none_or(|end| t_s <= end.t_s))
            .map(|(p, performer)| {
                let placement = place(performer, t_s);
                let rotation = Quat::from_rotation_y(placement.yaw_rad);
                let joints = body_joints(performer.height_m, &placement.pose)
                    .map(|point| placement.position_m + rotation * point);
                (p, joints, placement.yaw_rad)
            })
            .collect()
    }

    /// One performer, 1.75 m tall, walking a loop across the middle of the stage for
    /// `CALIBRATION_WALK_S` (the calibration walk, as the operator asks for it): their true
    /// joints in stage space `t_s` into the walk. The same body and gait as the demo's
    /// performers, for views the demo's own sensor does not have.
    pub fn calibration_walk(t_s: f32) -> [Vec3; JointId::COUNT] {
        let walker = Performer {
            height_m: 1.75,
            path: vec![
                key(0.0, -2.5, -2.0),
                key(5.0, 2.5, -2.0),
                key(10.0, 2.5, -5.0),
                key(15.0, -2.5, -5.0),
                key(CALIBRATION_WALK_S, -2.5, -2.0),
            ],
            actions: Vec::new(),
        };
        let placement = place(&walker, t_s.clamp(0.0, CALIBRATION_WALK_S));
        let rotation = Quat::from_rotation_y(placement.yaw_rad);
        body_joints(walker.height_m, &placement.pose)
            .map(|point| placement.position_m + rotation * point)
    }

    /// A crowd for benches: six bodies a frame, the demo at three moments of its loop merged
    /// (new tracking ids, shifted sideways so they do not stand in each other), `count` frames.
    pub fn crowd_frames(&self, count: u64) -> Vec<RawFrame> {
        (0..count)
            .map(|i| {
                let mut frame = self.frame_at(600 + i);
                for (k, offset) in [(1u64, 1500u64), (2, 1100)] {
                    let mut more = self.frame_at(offset + i).bodies;
                    for body in &mut more {
                        body.tracking_id += k << 40;
                        for joint in &mut body.joints {
                            joint.position_m.x += 0.3 * k as f32;
                        }
                    }
                    frame.bodies.extend(more);
                }
                frame.bodies.truncate(6);
                frame
            })
            .collect()
    }

    /// What the virtual sensor reports at `frame_index`.
    pub fn frame_at(&self, frame_index: u64) -> RawFrame {
        let in_loop = (frame_index % loop_frames()) as usize;
        let t_s = in_loop as f32 / DEMO_RATE_HZ as f32;
        let bodies = self
            .truth_at(frame_index)
            .into_iter()
            .filter_map(|truth| {
                let Seen::Yes { occlusion, edge } = self.seen[in_loop][truth.performer] else {
                    return None;
                };
                let placement = place(&self.performers[truth.performer], t_s);
                // Seen from behind, a Kinect takes the body for one facing it: left and right
                // come out swapped, and the limbs are guesses.
                let from_behind = placement.yaw_rad.cos() < -0.3;
                let mut joints = [RawJoint::default(); JointId::COUNT];
                for joint in JointId::ALL {
                    let source = if from_behind { joint.mirrored() } else { joint };
                    let limb = is_limb(joint);
                    let inferred = occlusion >= 0.45
                        || (occlusion >= 0.2 && limb)
                        || (edge && limb)
                        || (from_behind && is_extremity(joint));
                    let state = if inferred {
                        TrackingState::Inferred
                    } else {
                        TrackingState::Tracked
                    };
                    let noise = self.noise(frame_index, truth.tracking_id, joint.index(), state);
                    let point_in_stage = truth.joints_in_stage[source.index()];
                    joints[joint.index()] = RawJoint {
                        position_m: self.mount.camera_from_stage(point_in_stage) + noise,
                        orientation: None,
                        state,
                    };
                }
                Some(RawBody {
                    hands: demo_hands(truth.performer, t_s, &joints),
                    ..RawBody::new(truth.tracking_id, joints)
                })
            })
            .collect();
        RawFrame {
            sensor_time_micros: (frame_index as f64 * 1e6 / DEMO_RATE_HZ) as u64,
            bodies,
            floor_plane: Some(self.mount.floor_plane_in_camera()),
        }
    }

    /// Gaussian noise of 4 mm per axis (15 mm for Inferred joints), and now and then an outlier
    /// of 30–50 cm, as a Kinect v2 jitters; all from a hash, so frames replay identically.
    fn noise(
        &self,
        frame_index: u64,
        tracking_id: u64,
        joint: usize,
        state: TrackingState,
    ) -> Vec3 {
        let h = |k: u64| unit_hash(self.seed, frame_index, tracking_id, joint as u64 * 16 + k);
        let gaussian = |k: u64| {
            let u1 = h(k).max(1e-7);
            let u2 = h(k + 1);
            (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
        };
        let sigma = if state == TrackingState::Inferred {
            0.015
        } else {
            0.004
        };
        let mut noise = Vec3::new(gaussian(0), gaussian(2), gaussian(4)) * sigma;
        if h(6) < 0.002 {
            let direction = Vec3::new(h(7) - 0.5, h(8) - 0.5, h(9) - 0.5).normalize_or_zero();
            noise += direction * (0.3 + 0.2 * h(10));
        }
        noise
    }
}

fn is_limb(joint: JointId) -> bool {
    use JointId::*;
    !matches!(joint, SpineBase | SpineMid | Neck | Head | SpineShoulder)
}

fn is_extremity(joint: JointId) -> bool {
    use JointId::*;
    matches!(
        joint,
        HandLeft
            | HandRight
            | HandTipLeft
            | HandTipRight
            | ThumbLeft
            | ThumbRight
            | FootLeft
            | FootRight
    )
}

fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// How far into an action (0 → 1 → 0, with one-second ramps at both ends).
fn action_weight(actions: &[(f32, f32, Action)], which: Action, t_s: f32) -> f32 {
    actions
        .iter()
        .filter(|(_, _, a)| *a == which)
        .map(|&(start, end, _)| smoothstep(t_s - start).min(smoothstep(end - t_s)))
        .fold(0.0, f32::max)
}

/// Where the performer is at `t_s` (within the loop) and what they are doing.
fn place(performer: &Performer, t_s: f32) -> Placement {
    let path = &performer.path;
    let segment = path
        .windows(2)
        .find(|w| t_s >= w[0].t_s && t_s < w[1].t_s)
        .map_or((path[0], path[0]), |w| (w[0], w[1]));
    let (a, b) = segment;
    let span = (b.t_s - a.t_s).max(1e-3);
    let u = ((t_s - a.t_s) / span).clamp(0.0, 1.0);
    let position_m = Vec3::new(
        a.x_m + (b.x_m - a.x_m) * u,
        0.0,
        a.z_m + (b.z_m - a.z_m) * u,
    );
    let velocity = Vec3::new(b.x_m - a.x_m, 0.0, b.z_m - a.z_m) / span;
    let speed = velocity.length();
    let walking = speed > 0.05;
    let back = action_weight(&performer.actions, Action::TurnBack, t_s);
    let yaw_rad = if walking {
        velocity.x.atan2(velocity.z)
    } else {
        PI * back
    };
    let wave = action_weight(&performer.actions, Action::Wave, t_s);
    Placement {
        position_m,
        yaw_rad,
        pose: PoseParams {
            walk_phase: t_s * TAU * 0.9,
            stride_rad: if walking {
                (0.25 + 0.2 * speed).min(0.5)
            } else {
                0.0
            },
            wave_phase: (wave > 0.5).then_some(t_s * TAU * 1.2),
            crouch: action_weight(&performer.actions, Action::Crouch, t_s),
        },
    }
}

/// How the sensor (at the stage's front edge, looking upstage) sees each performer: range
/// 0.5–4.5 m, a 70° field of view, and people nearer the sensor hiding those behind them.
fn see_all(placements: &[Placement]) -> Vec<Seen> {
    const HALF_WIDTH_M: f32 = 0.25;
    let half_fov_tan = (35f32).to_radians().tan();
    placements
        .iter()
        .enumerate()
        .map(|(i, me)| {
            let depth = -me.position_m.z;
            let lateral = me.position_m.x.abs();
            if !(0.5..=4.5).contains(&depth) || lateral > depth * half_fov_tan {
                return Seen::No;
            }
            let edge = lateral > depth * half_fov_tan - 0.35;
            let my_angle = me.position_m.x / depth;
            let occlusion = placements
                .iter()
                .enumerate()
                .filter(|(j, other)| *j != i && -other.position_m.z < depth - 0.2)
                .filter(|(_, other)| {
                    let d = -other.position_m.z;
                    (0.5..=4.5).contains(&d) && other.position_m.x.abs() <= d * half_fov_tan
                })
                .map(|(_, other)| {
                    let other_depth = -other.position_m.z;
                    let apart = (my_angle - other.position_m.x / other_depth).abs();
                    let reach = HALF_WIDTH_M / other_depth + HALF_WIDTH_M / depth;
                    (1.0 - apart / reach).clamp(0.0, 1.0)
                })
                .fold(0.0, f32::max);
            if occlusion >= 0.65 {
                Seen::No
            } else {
                Seen::Yes { occlusion, edge }
            }
        })
        .collect()
}

/// The joints of a performer of height `height_m` in their own frame: +X their left, +Y up,
/// +Z the way they face, feet on the floor at the origin.
fn body_joints(height_m: f32, pose: &PoseParams) -> [Vec3; JointId::COUNT] {
    use JointId::*;
    let s = height_m / 1.75;
    let mut p = [Vec3::ZERO; JointId::COUNT];
    let hip_y = 0.95 * s;
    p[SpineBase.index()] = Vec3::new(0.0, hip_y, 0.0);
    p[SpineMid.index()] = Vec3::new(0.0, hip_y + 0.25 * s, 0.0);
    p[SpineShoulder.index()] = Vec3::new(0.0, hip_y + 0.47 * s, 0.0);
    p[Neck.index()] = Vec3::new(0.0, hip_y + 0.55 * s, 0.01 * s);
    p[Head.index()] = Vec3::new(0.0, hip_y + 0.68 * s, 0.03 * s);

    // Legs: forward swing `a` (+Z), knee bend `b` while the leg swings back.
    for (side, hip, knee, ankle, foot, sign) in [
        (1.0, HipLeft, KneeLeft, AnkleLeft, FootLeft, 1.0),
        (-1.0, HipRight, KneeRight, AnkleRight, FootRight, -1.0),
    ] {
        // A crouch swings both thighs forward and folds the knees; the feet stay down.
        let a = sign * pose.stride_rad * pose.walk_phase.sin() + 1.1 * pose.crouch;
        let b =
            (pose.stride_rad * 1.6 * (-sign * pose.walk_phase.cos())).max(0.0) + 2.0 * pose.crouch;
        let hip_pos = Vec3::new(side * 0.09 * s, hip_y - 0.04 * s, 0.0);
        let thigh = Vec3::new(0.0, -a.cos(), a.sin());
        let shin = Vec3::new(0.0, -(a - b).cos(), (a - b).sin());
        p[hip.index()] = hip_pos;
        p[knee.index()] = hip_pos + thigh * 0.44 * s;
        p[ankle.index()] = p[knee.index()] + shin * 0.42 * s;
        p[foot.index()] = p[ankle.index()] + Vec3::new(0.0, -0.04 * s, 0.13 * s);
    }

    // Arms swing against the legs; the right one waves when asked.
    for (side, shoulder, elbow, wrist, hand, tip, thumb) in [
        (
            1.0,
            ShoulderLeft,
            ElbowLeft,
            WristLeft,
            HandLeft,
            HandTipLeft,
            ThumbLeft,
        ),
        (
            -1.0,
            ShoulderRight,
            ElbowRight,
            WristRight,
            HandRight,
            HandTipRight,
            ThumbRight,
        ),
    ] {
        let shoulder_pos = Vec3::new(side * 0.18 * s, hip_y + 0.45 * s, 0.0);
        let swing = -side * 0.8 * pose.stride_rad * pose.walk_phase.sin();
        let abduction: f32 = 0.12;
        let (upper, fore) = match pose.wave_phase {
            Some(phase) if side < 0.0 => {
                let wag = 0.5 * phase.sin();
                (
                    Vec3::new(-0.75, 0.6, 0.15).normalize_or_zero(),
                    Vec3::new(-wag.sin(), wag.cos(), 0.1).normalize_or_zero(),
                )
            }
            _ => (
                Vec3::new(
                    side * abduction.sin(),
                    -abduction.cos() * swing.cos(),
                    swing.sin(),
                ),
                Vec3::new(
                    side * abduction.sin(),
                    -(swing + 0.3).cos(),
                    (swing + 0.3).sin(),
                ),
            ),
        };
        p[shoulder.index()] = shoulder_pos;
        p[elbow.index()] = shoulder_pos + upper * 0.28 * s;
        p[wrist.index()] = p[elbow.index()] + fore * 0.25 * s;
        p[hand.index()] = p[wrist.index()] + fore * 0.07 * s;
        p[tip.index()] = p[hand.index()] + fore * 0.08 * s;
        p[thumb.index()] = p[wrist.index()] + fore * 0.04 * s + Vec3::new(0.0, 0.0, 0.04 * s);
    }

    // Keep the lower ankle on the floor (ankle joint 8 cm up), so walking does not float.
    let lowest_ankle = p[AnkleLeft.index()].y.min(p[AnkleRight.index()].y);
    let lift = 0.08 * s - lowest_ankle;
    for point in &mut p {
        point.y += lift;
    }
    p
}

/// What the demo's hands do: open when raised (a wave), else each performer's hands take turns
/// at open, closed and lasso, four seconds each, so every hand state is on stage in a minute.
fn demo_hands(performer: usize, t_s: f32, joints: &[RawJoint; JointId::COUNT]) -> [Hand; 2] {
    [
        (JointId::HandLeft, JointId::ShoulderLeft),
        (JointId::HandRight, JointId::ShoulderRight),
    ]
    .map(|(hand, shoulder)| {
        let raised = joints[hand.index()].position_m.y > joints[shoulder.index()].position_m.y;
        let turn = (t_s / 4.0) as usize + performer;
        let state = if raised {
            HandState::Open
        } else {
            [HandState::Open, HandState::Closed, HandState::Lasso][turn % 3]
        };
        Hand {
            state,
            confident: joints[hand.index()].state == TrackingState::Tracked,
        }
    })
}

/// A uniform number in [0, 1) from four integers (SplitMix64 finaliser).
fn unit_hash(a: u64, b: u64, c: u64, d: u64) -> f32 {
    let mut x = a
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(b.wrapping_mul(0xBF58_476D_1CE4_E5B9))
        .wrapping_add(c.wrapping_mul(0x94D0_49BB_1331_11EB))
        .wrapping_add(d);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 31;
    (x >> 40) as f32 / (1u64 << 24) as f32
}

/// Where the live demo starts in its loop: five seconds in, three performers are on stage.
pub const LIVE_START_FRAME: u64 = 150;

/// The demo as a source that never fails.
#[derive(Clone, Copy, Debug)]
pub struct DemoBackend {
    /// Seed of the demo's noise.
    pub seed: u64,
    /// Which scene.
    pub scenario: Scenario,
}

impl super::Backend for DemoBackend {
    fn name(&self) -> String {
        match self.scenario {
            Scenario::Calm => "calm demo".to_owned(),
            Scenario::Show | Scenario::Crossings => "demo".to_owned(),
        }
    }

    fn rate_hz(&self) -> f32 {
        DEMO_RATE_HZ as f32
    }

    fn open(&mut self) -> Result<Box<dyn Source>, super::SourceError> {
        Ok(Box::new(DemoSource::of(self.scenario, self.seed)))
    }
}

/// The demo as a live source, paced at 30 Hz by the wall clock.
pub struct DemoSource {
    scene: DemoScene,
    start: Instant,
    frame_index: u64,
}

impl DemoSource {
    /// A live demo of [`DemoScene::new`] with `seed`.
    pub fn new(seed: u64) -> Self {
        Self::of(Scenario::Show, seed)
    }

    /// A live demo of `scenario` with `seed`.
    pub fn of(scenario: Scenario, seed: u64) -> Self {
        Self {
            scene: DemoScene::of(scenario, seed),
            start: Instant::now(),
            frame_index: 0,
        }
    }
}

impl Source for DemoSource {
    fn next_frame(&mut self) -> Result<super::Poll, super::SourceError> {
        let due = Duration::from_secs_f64(self.frame_index as f64 / DEMO_RATE_HZ);
        super::sleep_until(self.start, due);
        let frame = self.scene.frame_at(LIVE_START_FRAME + self.frame_index);
        self.frame_index += 1;
        Ok(super::Poll::Frame(frame))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_deterministic_and_loop_with_new_ids() {
        let scene = DemoScene::new(7);
        assert_eq!(scene.frame_at(100), DemoScene::new(7).frame_at(100));
        assert_ne!(scene.frame_at(100), DemoScene::new(8).frame_at(100));
        let a = scene.truth_at(100);
        let b = scene.truth_at(100 + loop_frames());
        assert_eq!(a.len(), b.len());
        for (first, second) in a.iter().zip(&b) {
            assert_eq!(first.performer, second.performer);
            assert_eq!(first.joints_in_stage, second.joints_in_stage);
            // A performer who was lost during the loop is found with a new id next time round;
            // one seen all along (performer 2) keeps theirs, as a Kinect would.
            if first.performer == 2 {
                assert_eq!(first.tracking_id, second.tracking_id);
            } else {
                assert!(second.tracking_id > first.tracking_id, "ids never repeat");
            }
        }
    }

    #[test]
    fn bodies_stand_on_the_floor_at_human_size() {
        let scene = DemoScene::new(1);
        for frame_index in (0..loop_frames()).step_by(7) {
            for truth in scene.truth_at(frame_index) {
                let joints = &truth.joints_in_stage;
                let lowest = joints.iter().map(|p| p.y).fold(f32::MAX, f32::min);
                let head = joints[JointId::Head.index()].y;
                assert!(
                    (-0.02..0.12).contains(&lowest),
                    "{truth:?}: feet at {lowest}"
                );
                assert!(
                    (0.9..2.0).contains(&head),
                    "{}: head at {head}",
                    truth.performer
                );
                for (parent, child) in JointId::bones() {
                    let len = joints[parent.index()].distance(joints[child.index()]);
                    assert!(len < 0.5, "bone {} is {len} m", child.name());
                }
            }
        }
    }

    #[test]
    fn the_scenario_has_what_the_tracker_must_survive() {
        let scene = DemoScene::new(1);
        let frames = loop_frames();
        let mut most_at_once = 0;
        let mut ids_per_performer = vec![std::collections::BTreeSet::new(); 6];
        let mut inferred_frames = 0;
        let mut crouched = false;
        for frame_index in 0..frames {
            let truth = scene.truth_at(frame_index);
            most_at_once = most_at_once.max(truth.len());
            for t in &truth {
                ids_per_performer[t.performer].insert(t.tracking_id);
                let head = t.joints_in_stage[JointId::Head.index()].y;
                crouched |= head < 1.3;
            }
            let raw = scene.frame_at(frame_index);
            if raw
                .bodies
                .iter()
                .any(|b| b.joints.iter().any(|j| j.state == TrackingState::Inferred))
            {
                inferred_frames += 1;
            }
        }
        assert!(most_at_once >= 4, "at most {most_at_once} on stage at once");
        assert!(
            ids_per_performer.iter().all(|ids| !ids.is_empty()),
            "everyone appears"
        );
        let reentries: usize = ids_per_performer.iter().map(|ids| ids.len() - 1).sum();
        assert!(reentries >= 5, "only {reentries} re-entries with a new id");
        assert!(
            inferred_frames > 100,
            "{inferred_frames} frames with Inferred joints"
        );
        assert!(crouched, "somebody crouches");
    }

    /// Each performer's spans unseen by the sensor within one loop: (first, last) frame, with the
    /// floor positions where they vanished and where they came back.
    fn hidden_spans(scene: &DemoScene) -> Vec<Vec<(usize, usize, Vec3, Vec3)>> {
        let frames = loop_frames() as usize;
        let at = |performer: usize, frame: usize| {
            let t_s = (frame % frames) as f32 / DEMO_RATE_HZ as f32;
            place(&scene.performers[performer], t_s).position_m
        };
        (0..scene.performers.len())
            .map(|p| {
                let seen = |frame: usize| scene.seen[frame % frames][p] != Seen::No;
                // Start at a frame where they are seen, so spans across the seam stay whole.
                let Some(first_seen) = (0..frames).find(|&f| seen(f)) else {
                    return Vec::new();
                };
                let mut spans = Vec::new();
                let mut frame = first_seen;
                while frame < first_seen + frames {
                    if !seen(frame) {
                        let start = frame;
                        while !seen(frame) {
                            frame += 1;
                        }
                        spans.push((start, frame - 1, at(p, start - 1), at(p, frame)));
                    }
                    frame += 1;
                }
                spans
            })
            .collect()
    }

    #[test]
    fn the_crossings_hide_similar_performers_for_seconds_and_swap_two() {
        let scene = DemoScene::crossings(1);
        let heights: Vec<f32> = scene.performers.iter().map(|p| p.height_m).collect();
        let spread = heights.iter().copied().fold(0.0, f32::max)
            - heights.iter().copied().fold(f32::MAX, f32::min);
        assert!(spread <= 0.05, "heights {heights:?}");
        let spans = hidden_spans(&scene);
        let seconds = |(a, b, _, _): &(usize, usize, Vec3, Vec3)| (b + 1 - a) as f32 / 30.0;
        for (p, list) in spans.iter().enumerate() {
            for span in list {
                eprintln!(
                    "performer {p}: unseen {:.2}–{:.2} s ({:.2} s), from {:.2?} to {:.2?}",
                    span.0 as f32 / 30.0,
                    span.1 as f32 / 30.0,
                    seconds(span),
                    span.2,
                    span.3
                );
            }
        }
        let all: Vec<_> = spans.iter().flatten().collect();
        let behind = all
            .iter()
            .filter(|s| (1.0..=3.2).contains(&seconds(s)))
            .count();
        assert!(behind >= 3, "{behind} spans of 1–3 s behind someone");
        let other_side = all
            .iter()
            .filter(|s| s.2.x * s.3.x < 0.0 && s.2.x.abs() > 1.0 && s.3.x.abs() > 1.0)
            .count();
        assert!(other_side >= 4, "{other_side} returns at the other side");
        // Two hidden at once who come back each on the side the other left.
        let swapped = spans[2].iter().any(|a| {
            spans[3]
                .iter()
                .any(|b| a.0.max(b.0) <= a.1.min(b.1) && a.2.x > b.2.x && a.3.x < b.3.x)
        });
        assert!(swapped, "2 and 3 swap places while hidden");
    }

    #[test]
    fn the_floor_plane_gives_height_above_the_floor() {
        let mount = DEMO_MOUNT;
        let plane = mount.floor_plane_in_camera();
        for point_in_stage in [
            Vec3::ZERO,
            Vec3::new(1.0, 1.5, -3.0),
            Vec3::new(-2.0, 0.3, -1.0),
        ] {
            let p = mount.camera_from_stage(point_in_stage);
            let height = plane.truncate().dot(p) + plane.w;
            assert!((height - point_in_stage.y).abs() < 1e-5);
        }
    }
}
