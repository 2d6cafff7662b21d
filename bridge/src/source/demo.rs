//! The built-in demo: scripted performers seen by a virtual Kinect v2, deterministic from a seed.
//!
//! The performers are animated in stage space and then seen by a sensor at the front edge of the
//! stage, 0.9 m up, tilted 4° down and looking upstage, so that calibration undoes a real-looking
//! camera transform. Positions get centimetre-scale noise from a hash of (seed, frame, joint), so
//! a frame depends only on its index: the demo replays identically.

use std::f32::consts::{PI, TAU};
use std::time::{Duration, Instant};

use glam::{Quat, Vec3, Vec4};
use shared::{JointId, TrackingState};

use super::{RawBody, RawFrame, RawJoint, Source};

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

/// How a performer moves over time.
#[derive(Clone, Copy, Debug)]
enum Script {
    /// Walks back and forth across the stage at a fixed depth.
    Crossing {
        z_m: f32,
        half_width_m: f32,
        period_s: f32,
    },
    /// Stands, sways and waves the right hand.
    Waving { x_m: f32, z_m: f32 },
    /// Walks in a circle; present for `on_s` of every `cycle_s`, re-entering with a new id.
    Circling {
        centre_x_m: f32,
        centre_z_m: f32,
        radius_m: f32,
        cycle_s: f32,
        on_s: f32,
    },
}

#[derive(Clone, Copy, Debug)]
struct Performer {
    height_m: f32,
    first_tracking_id: u64,
    script: Script,
}

/// Pose parameters of one performer at one instant, in their own body frame.
#[derive(Clone, Copy, Debug, Default)]
struct PoseParams {
    /// Walk cycle phase, radians.
    walk_phase: f32,
    /// Leg swing amplitude, radians; 0 when standing.
    stride_rad: f32,
    /// Waving phase of the right forearm, if waving.
    wave_phase: Option<f32>,
}

/// A performer placed on the stage.
#[derive(Clone, Copy, Debug)]
struct Placement {
    tracking_id: u64,
    position_m: Vec3,
    /// Rotation about +Y; 0 faces the audience (+Z).
    yaw_rad: f32,
    pose: PoseParams,
}

/// The scripted scene: who is where at a given frame, and what the sensor sees.
#[derive(Clone, Debug)]
pub struct DemoScene {
    seed: u64,
    mount: SensorMount,
    performers: Vec<Performer>,
}

impl DemoScene {
    /// The walking-skeleton scene: two performers always on stage and a third who leaves and
    /// comes back every 30 s.
    pub fn new(seed: u64) -> Self {
        let base_id = 72_057_594_037_927_936; // Kinect v2 ids are large 64-bit numbers.
        Self {
            seed,
            mount: DEMO_MOUNT,
            performers: vec![
                Performer {
                    height_m: 1.78,
                    first_tracking_id: base_id + 1_000,
                    script: Script::Crossing {
                        z_m: -2.4,
                        half_width_m: 1.3,
                        period_s: 12.0,
                    },
                },
                Performer {
                    height_m: 1.64,
                    first_tracking_id: base_id + 2_000,
                    script: Script::Waving {
                        x_m: 0.7,
                        z_m: -3.3,
                    },
                },
                Performer {
                    height_m: 1.71,
                    first_tracking_id: base_id + 3_000,
                    script: Script::Circling {
                        centre_x_m: -0.9,
                        centre_z_m: -3.1,
                        radius_m: 0.6,
                        cycle_s: 30.0,
                        on_s: 22.0,
                    },
                },
            ],
        }
    }

    /// The sensor mount the scene is seen from.
    pub fn mount(&self) -> SensorMount {
        self.mount
    }

    /// The true stage-space joints of every performer present at `frame_index`, with their
    /// tracking ids: the ground truth the sensor's view is made from.
    pub fn truth_at(&self, frame_index: u64) -> Vec<(u64, [Vec3; JointId::COUNT])> {
        let t_s = (frame_index as f64 / DEMO_RATE_HZ) as f32;
        self.performers
            .iter()
            .filter_map(|performer| place(performer, t_s))
            .map(|placement| {
                let performer_height = self
                    .performers
                    .iter()
                    .find(|p| same_performer(p, placement.tracking_id))
                    .map_or(1.7, |p| p.height_m);
                let rotation = Quat::from_rotation_y(placement.yaw_rad);
                let local = body_joints(performer_height, &placement.pose);
                (
                    placement.tracking_id,
                    local.map(|p| placement.position_m + rotation * p),
                )
            })
            .collect()
    }

    /// What the virtual sensor reports at `frame_index`.
    pub fn frame_at(&self, frame_index: u64) -> RawFrame {
        let bodies = self
            .truth_at(frame_index)
            .into_iter()
            .map(|(tracking_id, joints_in_stage)| {
                let mut joints = [RawJoint::default(); JointId::COUNT];
                for (i, (joint, point_in_stage)) in
                    joints.iter_mut().zip(joints_in_stage).enumerate()
                {
                    let noise = self.noise(frame_index, tracking_id, i);
                    joint.position_m = self.mount.camera_from_stage(point_in_stage) + noise;
                    joint.state = TrackingState::Tracked;
                }
                RawBody {
                    tracking_id,
                    joints,
                }
            })
            .collect();
        RawFrame {
            sensor_time_micros: (frame_index as f64 * 1e6 / DEMO_RATE_HZ) as u64,
            bodies,
            floor_plane: Some(self.mount.floor_plane_in_camera()),
        }
    }

    /// About 4 mm of noise per axis (the Kinect v2's jitter at rest), from a hash.
    fn noise(&self, frame_index: u64, tracking_id: u64, joint: usize) -> Vec3 {
        let axis = |axis: u64| {
            // Sum of two uniforms: a triangular distribution, close enough to sensor noise.
            let a = unit_hash(self.seed, frame_index, tracking_id, joint as u64 * 8 + axis);
            let b = unit_hash(
                self.seed,
                frame_index,
                tracking_id,
                joint as u64 * 8 + axis + 4,
            );
            (a + b - 1.0) * 0.007
        };
        Vec3::new(axis(0), axis(1), axis(2))
    }
}

fn same_performer(performer: &Performer, tracking_id: u64) -> bool {
    // Re-entries get ids first_tracking_id + cycle, well below the next performer's base.
    tracking_id >= performer.first_tracking_id && tracking_id < performer.first_tracking_id + 1_000
}

/// Where the performer is at `t_s`, or `None` while they are off stage.
fn place(performer: &Performer, t_s: f32) -> Option<Placement> {
    // Walking: 1.8 strides a second at 0.4 rad of leg swing.
    let walk_phase = t_s * TAU * 0.9;
    match performer.script {
        Script::Crossing {
            z_m,
            half_width_m,
            period_s,
        } => {
            let phase = (t_s / period_s).fract() * TAU;
            let x_m = half_width_m * phase.sin();
            let moving_right = phase.cos() >= 0.0;
            Some(Placement {
                tracking_id: performer.first_tracking_id,
                position_m: Vec3::new(x_m, 0.0, z_m),
                yaw_rad: if moving_right { PI / 2.0 } else { -PI / 2.0 },
                pose: PoseParams {
                    walk_phase,
                    stride_rad: 0.4 * phase.cos().abs().sqrt(),
                    wave_phase: None,
                },
            })
        }
        Script::Waving { x_m, z_m } => Some(Placement {
            tracking_id: performer.first_tracking_id,
            position_m: Vec3::new(x_m + 0.15 * (t_s * 0.7).sin(), 0.0, z_m),
            yaw_rad: 0.25 * (t_s * 0.3).sin(),
            pose: PoseParams {
                walk_phase: 0.0,
                stride_rad: 0.0,
                wave_phase: Some(t_s * TAU * 1.2),
            },
        }),
        Script::Circling {
            centre_x_m,
            centre_z_m,
            radius_m,
            cycle_s,
            on_s,
        } => {
            let cycle = (t_s / cycle_s).floor();
            if t_s - cycle * cycle_s >= on_s {
                return None;
            }
            let angle = t_s * TAU / 8.0;
            Some(Placement {
                // A person who leaves and comes back is a new body to the Kinect.
                tracking_id: performer.first_tracking_id + cycle as u64,
                position_m: Vec3::new(
                    centre_x_m + radius_m * angle.cos(),
                    0.0,
                    centre_z_m + radius_m * angle.sin(),
                ),
                // Walking counter-clockwise seen from above: the tangent direction.
                yaw_rad: -angle,
                pose: PoseParams {
                    walk_phase,
                    stride_rad: 0.35,
                    wave_phase: None,
                },
            })
        }
    }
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
        let a = sign * pose.stride_rad * pose.walk_phase.sin();
        let b = (pose.stride_rad * 1.6 * (-sign * pose.walk_phase.cos())).max(0.0);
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

/// The demo as a live source, paced at 30 Hz by the wall clock.
pub struct DemoSource {
    scene: DemoScene,
    start: Instant,
    frame_index: u64,
}

impl DemoSource {
    /// A live demo of [`DemoScene::new`] with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            scene: DemoScene::new(seed),
            start: Instant::now(),
            frame_index: 0,
        }
    }
}

impl Source for DemoSource {
    fn name(&self) -> String {
        "demo".to_owned()
    }

    fn next_frame(&mut self) -> Option<RawFrame> {
        let due = Duration::from_secs_f64(self.frame_index as f64 / DEMO_RATE_HZ);
        super::sleep_until(self.start, due);
        let frame = self.scene.frame_at(self.frame_index);
        self.frame_index += 1;
        Some(frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_deterministic_and_move() {
        let scene = DemoScene::new(7);
        assert_eq!(scene.frame_at(100), DemoScene::new(7).frame_at(100));
        assert_ne!(scene.frame_at(100), DemoScene::new(8).frame_at(100));
        let a = scene.truth_at(0);
        let b = scene.truth_at(30);
        assert!(a.len() >= 2);
        let moved = a[0].1[0].distance(b[0].1[0]);
        assert!(moved > 0.2, "the walker moved only {moved} m in 1 s");
    }

    #[test]
    fn bodies_stand_on_the_floor_at_human_size() {
        let scene = DemoScene::new(1);
        for frame_index in (0..900).step_by(7) {
            for (id, joints) in scene.truth_at(frame_index) {
                let lowest = joints.iter().map(|p| p.y).fold(f32::MAX, f32::min);
                let head = joints[JointId::Head.index()].y;
                assert!((-0.02..0.12).contains(&lowest), "{id}: feet at {lowest}");
                assert!((1.4..1.8).contains(&head), "{id}: head at {head}");
                for (parent, child) in JointId::bones() {
                    let len = joints[parent.index()].distance(joints[child.index()]);
                    assert!(len < 0.5, "{id}: bone {} is {len} m", child.name());
                }
            }
        }
    }

    #[test]
    fn the_third_performer_returns_with_a_new_id() {
        let scene = DemoScene::new(1);
        let ids_at = |s: u64| -> Vec<u64> {
            scene
                .truth_at(s * 30)
                .into_iter()
                .map(|(id, _)| id)
                .collect()
        };
        assert_eq!(ids_at(10).len(), 3);
        assert_eq!(ids_at(25).len(), 2, "gone between 22 s and 30 s");
        let first = ids_at(10);
        let second = ids_at(40);
        assert_eq!(second.len(), 3);
        assert_ne!(first[2], second[2]);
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
