//! Pose: the normalized humanoid pose from filtered joints. Each bone's world rotation takes its
//! T-pose direction onto the observed one (swing, from positions) and a secondary rest axis onto
//! an observed one (twist: the elbow's and knee's bend planes, the thumbs, the hip and shoulder
//! lines). Where the sensor gives bone orientations (Kinect v2), the arms' twist comes from them:
//! measured on the real Kinectron take, the sensor's bone Y axis is the bone, its Z axis is the
//! upper arm's bend-plane normal (±90° from the fold direction, left +, right −, in every frame)
//! and within a few degrees of the thumb direction on the forearm, so it keeps the twist when the
//! arm is straight and positions say nothing. A bone with an unseen end holds its last good
//! rotation. Rotations stay in one hemisphere from frame to frame and are lightly smoothed, less
//! the faster they turn.

use glam::{Mat3, Quat, Vec3};
use shared::humanoid::{HumanoidBone, HumanoidPose};
use shared::{JointId, StageJoint, TrackingState};

/// Below this (sine of the angle) a bend plane is too flat to say anything about twist.
const MIN_BEND_SIN: f32 = 0.26;
/// A Kinect v2 now and then reports a bone's roll half a turn round, for a frame or for a
/// second (the Kinectron take's wrists: 19 times in 286 frames), its thumbs with it. The pose
/// follows such a reversal only once it has lasted this many frames...
const SENSOR_FLIP_FRAMES: u32 = 5;
/// ...and then turns over in steps of at most this much a frame, never a snap, radians.
const REVERSAL_STEP_RAD: f32 = std::f32::consts::FRAC_PI_3;

/// One slot's pose solver; it remembers the last good rotations.
#[derive(Clone, Debug)]
pub struct PoseSolver {
    last: Option<[Quat; HumanoidBone::COUNT]>,
    /// Per bone, frames the sensor's roll has been half a turn from the pose's.
    sensor_reversed_frames: [u32; HumanoidBone::COUNT],
    /// Rotation smoothing: 0 = none, up to 1 = heavy.
    pub smoothing: f32,
}

/// A bone's secondary axis in the T-pose, and where it points now (`None`: not seen, keep the
/// parent's or the last twist): the hip and shoulder lines for the trunk, the elbow's fold for
/// the upper arm, the thumb (or the sensor's roll, `sensor_z`, made `continuous` across its
/// reversals) for the forearm and hand, the knee's and ankle's folds for the legs.
fn secondary_axis(
    bone: HumanoidBone,
    joints: &[StageJoint; JointId::COUNT],
    direction: Vec3,
    sensor_z: Option<Vec3>,
    continuous: &mut dyn FnMut(Vec3) -> Vec3,
) -> (Vec3, Option<Vec3>) {
    use HumanoidBone::*;
    use JointId as J;
    let p = |j: JointId| joints[j.index()].position_m;
    let seen = |j: JointId| joints[j.index()].state != TrackingState::NotTracked;
    let line =
        |left: JointId, right: JointId| (seen(left) && seen(right)).then(|| p(left) - p(right));
    // The secondary axis in the T-pose, and where it is now (None: keep the parent's or
    // the last twist).
    match bone {
        Hips => (Vec3::X, line(J::HipLeft, J::HipRight)),
        Spine => (
            Vec3::X,
            match (
                line(J::HipLeft, J::HipRight),
                line(J::ShoulderLeft, J::ShoulderRight),
            ) {
                (Some(h), Some(s)) => Some(h.normalize_or_zero() + s.normalize_or_zero()),
                (h, s) => h.or(s),
            },
        ),
        Chest => (Vec3::X, line(J::ShoulderLeft, J::ShoulderRight)),
        Neck | Head => (Vec3::X, None),
        LeftShoulder | RightShoulder => (Vec3::Z, None),
        LeftUpperArm | RightUpperArm => {
            let (elbow, wrist) = if bone == LeftUpperArm {
                (J::ElbowLeft, J::WristLeft)
            } else {
                (J::ElbowRight, J::WristRight)
            };
            // The elbow folds the forearm forward (+Z) from the T-pose. The sensor's roll
            // axis is the fold plane's normal: the fold is a quarter turn from it.
            let bend = (seen(elbow) && seen(wrist))
                .then(|| perpendicular(p(wrist) - p(elbow), direction))
                .flatten();
            let from_sensor = sensor_z.map(|z| {
                if bone == LeftUpperArm {
                    direction.cross(z)
                } else {
                    z.cross(direction)
                }
            });
            let from_sensor = if bend.is_none() {
                from_sensor.map(&mut *continuous)
            } else {
                None
            };
            (Vec3::Z, bend.or(from_sensor))
        }
        LeftLowerArm | RightLowerArm | LeftHand | RightHand => {
            let (wrist, thumb) = if matches!(bone, LeftLowerArm | LeftHand) {
                (J::WristLeft, J::ThumbLeft)
            } else {
                (J::WristRight, J::ThumbRight)
            };
            // Palms down in the T-pose: the thumbs point forward. The sensor's roll axis
            // follows the thumb and is steadier than the thumb's position.
            let roll = (seen(wrist) && seen(thumb))
                .then(|| perpendicular(p(thumb) - p(wrist), direction))
                .flatten();
            (Vec3::Z, sensor_z.map(&mut *continuous).or(roll))
        }
        LeftUpperLeg | RightUpperLeg => {
            let (knee, ankle) = if bone == LeftUpperLeg {
                (J::KneeLeft, J::AnkleLeft)
            } else {
                (J::KneeRight, J::AnkleRight)
            };
            // The knee points forward: the shin folds back.
            let bend = (seen(knee) && seen(ankle))
                .then(|| perpendicular(p(ankle) - p(knee), direction).map(|v| -v))
                .flatten();
            (Vec3::Z, bend)
        }
        LeftLowerLeg | RightLowerLeg => {
            let (ankle, foot) = if bone == LeftLowerLeg {
                (J::AnkleLeft, J::FootLeft)
            } else {
                (J::AnkleRight, J::FootRight)
            };
            let toes = (seen(ankle) && seen(foot))
                .then(|| perpendicular(p(foot) - p(ankle), direction))
                .flatten();
            (Vec3::Z, toes)
        }
        LeftFoot | RightFoot => {
            let (knee, ankle) = if bone == LeftFoot {
                (J::KneeLeft, J::AnkleLeft)
            } else {
                (J::KneeRight, J::AnkleRight)
            };
            let up = (seen(knee) && seen(ankle))
                .then(|| perpendicular(p(knee) - p(ankle), direction))
                .flatten();
            (Vec3::Y, up)
        }
    }
}

/// The head's world rotation where the face tracker saw the face, within 80° of the neck.
fn head_toward(neck: Quat, face: Quat) -> Quat {
    let turn = neck.inverse() * face;
    let limit = 80f32.to_radians();
    let (axis, angle) = turn.to_axis_angle();
    if angle.abs() > limit && axis.is_finite() {
        neck * Quat::from_axis_angle(axis, limit.copysign(angle))
    } else {
        face
    }
}

/// Smooths small changes from `last` (jitter) and lets big ones (movement) through, on the
/// same hemisphere as before.
fn smooth(
    world: &mut [Quat; HumanoidBone::COUNT],
    last: &[Quat; HumanoidBone::COUNT],
    smoothing: f32,
) {
    for (q, previous) in world.iter_mut().zip(last) {
        if q.dot(*previous) < 0.0 {
            *q = -*q;
        }
        let angle = q.angle_between(*previous);
        let follow = (1.0 - smoothing + angle / 0.35).clamp(0.05, 1.0);
        *q = previous.slerp(*q, follow).normalize();
        if q.dot(*previous) < 0.0 {
            *q = -*q;
        }
    }
}

fn rotation_between_frames(rest: (Vec3, Vec3), observed: (Vec3, Vec3)) -> Option<Quat> {
    let frame = |(primary, secondary): (Vec3, Vec3)| -> Option<Mat3> {
        let x = primary.try_normalize()?;
        let y = (secondary - x * x.dot(secondary)).try_normalize()?;
        Some(Mat3::from_cols(x, y, x.cross(y)))
    };
    let world_from_rest = frame(observed)? * frame(rest)?.transpose();
    Some(Quat::from_mat3(&world_from_rest).normalize())
}

/// The component of `v` perpendicular to the unit vector `axis`, if it is long enough.
fn perpendicular(v: Vec3, axis: Vec3) -> Option<Vec3> {
    let v = v.try_normalize()?;
    let p = v - axis * axis.dot(v);
    (p.length() > MIN_BEND_SIN).then_some(p)
}

/// The roll to pose a bone with from the sensor's `target` axis (perpendicular to `direction`),
/// given the roll it had last frame: the sensor's own motion is followed as it is; a reversal
/// (more than a quarter turn from last frame's roll, which no arm does in a frame) is ignored
/// until it lasts, then turned over in steps.
fn sensor_roll(target: Vec3, last: Option<Vec3>, direction: Vec3, reversed: &mut u32) -> Vec3 {
    let (Some(target), Some(last)) = (
        target.try_normalize(),
        last.and_then(|l| perpendicular(l, direction))
            .and_then(Vec3::try_normalize),
    ) else {
        *reversed = 0;
        return target;
    };
    if last.dot(target) >= 0.0 {
        *reversed = 0;
        return target;
    }
    *reversed += 1;
    if *reversed < SENSOR_FLIP_FRAMES {
        return -target;
    }
    let angle = direction.dot(last.cross(target)).atan2(last.dot(target));
    Quat::from_axis_angle(
        direction,
        angle.clamp(-REVERSAL_STEP_RAD, REVERSAL_STEP_RAD),
    ) * last
}

impl Default for PoseSolver {
    fn default() -> Self {
        Self::new()
    }
}

impl PoseSolver {
    /// A solver with the default light smoothing.
    pub fn new() -> Self {
        Self {
            last: None,
            sensor_reversed_frames: [0; HumanoidBone::COUNT],
            smoothing: 0.5,
        }
    }

    /// A solver with rotation `smoothing` (0 = none, up to 1 = heavy).
    pub fn with_smoothing(smoothing: f32) -> Self {
        Self {
            smoothing,
            ..Self::new()
        }
    }

    /// Forgets the last pose (a new performer).
    pub fn reset(&mut self) {
        self.last = None;
        self.sensor_reversed_frames = [0; HumanoidBone::COUNT];
    }

    /// Solves the pose of one body from positions alone.
    pub fn solve(&mut self, joints: &[StageJoint; JointId::COUNT]) -> HumanoidPose {
        self.solve_with_orientations(joints, &[None; JointId::COUNT])
    }

    /// Solves the pose of one body; `orientations` are the sensor's absolute bone orientations
    /// in stage space, stored at each bone's tail joint (Kinect v2: +Y along the bone).
    pub fn solve_with_orientations(
        &mut self,
        joints: &[StageJoint; JointId::COUNT],
        orientations: &[Option<Quat>; JointId::COUNT],
    ) -> HumanoidPose {
        self.solve_body(joints, orientations, None)
    }

    /// [`Self::solve_with_orientations`], with the head turned as the face tracker says where it
    /// saw the face (`face`: the head's world rotation in stage space), within 80° of the neck.
    pub fn solve_body(
        &mut self,
        joints: &[StageJoint; JointId::COUNT],
        orientations: &[Option<Quat>; JointId::COUNT],
        face: Option<Quat>,
    ) -> HumanoidPose {
        use HumanoidBone::*;
        use JointId as J;
        let p = |j: JointId| joints[j.index()].position_m;
        let seen = |j: JointId| joints[j.index()].state != TrackingState::NotTracked;
        let mut world = [Quat::IDENTITY; HumanoidBone::COUNT];
        for bone in HumanoidBone::ALL {
            let parent = bone.parent().map_or(Quat::IDENTITY, |b| world[b.index()]);
            let held = self.last.map_or(parent, |last| last[bone.index()]);
            let (head, tail) = bone.kinect_joints();
            let Some(direction) = (seen(head) && seen(tail))
                .then(|| (p(tail) - p(head)).try_normalize())
                .flatten()
            else {
                world[bone.index()] = held;
                continue;
            };
            // The sensor's roll axis of this bone, perpendicular to the observed direction.
            let sensor_z = orientations[tail.index()]
                .filter(|_| seen(tail))
                .and_then(|q| perpendicular(q * Vec3::Z, direction));
            // The roll the sensor drives (arms), kept from its reversals.
            let last_z = self.last.map(|last| last[bone.index()] * Vec3::Z);
            let reversed = &mut self.sensor_reversed_frames[bone.index()];
            let mut continuous = |v: Vec3| sensor_roll(v, last_z, direction, reversed);
            let (rest_secondary, observed) =
                secondary_axis(bone, joints, direction, sensor_z, &mut continuous);
            // Without an observed secondary axis, carry the parent's twist over (or, for a
            // bone that had one, its last).
            let reference = if bone.parent().is_some() && observed.is_none() {
                match bone {
                    LeftUpperArm | RightUpperArm | LeftLowerArm | RightLowerArm | LeftHand
                    | RightHand => held,
                    _ => parent,
                }
            } else {
                parent
            };
            let observed = observed.unwrap_or(reference * rest_secondary);
            let rotation = rotation_between_frames(
                (bone.rest_direction(), rest_secondary),
                (direction, observed),
            )
            .unwrap_or(held);
            world[bone.index()] = rotation;
        }

        if let Some(face) = face.filter(|q| q.is_finite()) {
            world[Head.index()] = head_toward(world[Neck.index()], face);
        }
        if let Some(last) = self.last {
            smooth(&mut world, &last, self.smoothing);
        }
        self.last = Some(world);
        HumanoidPose {
            bone_rotations: world,
            ..HumanoidPose::rest(p(J::SpineBase))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A T-pose facing +Z, built from the rest directions.
    fn t_pose() -> [StageJoint; JointId::COUNT] {
        use JointId::*;
        let mut joints = [StageJoint {
            position_m: Vec3::ZERO,
            state: TrackingState::Tracked,
        }; JointId::COUNT];
        let mut set = |j: JointId, p: Vec3| joints[j.index()].position_m = p;
        set(SpineBase, Vec3::new(0.0, 1.0, 0.0));
        set(SpineMid, Vec3::new(0.0, 1.25, 0.0));
        set(SpineShoulder, Vec3::new(0.0, 1.45, 0.0));
        set(Neck, Vec3::new(0.0, 1.52, 0.0));
        set(Head, Vec3::new(0.0, 1.65, 0.0));
        for side in [1.0f32, -1.0] {
            let (sh, el, wr, ha, tip, th, hip, kn, an, ft) = if side > 0.0 {
                (
                    ShoulderLeft,
                    ElbowLeft,
                    WristLeft,
                    HandLeft,
                    HandTipLeft,
                    ThumbLeft,
                    HipLeft,
                    KneeLeft,
                    AnkleLeft,
                    FootLeft,
                )
            } else {
                (
                    ShoulderRight,
                    ElbowRight,
                    WristRight,
                    HandRight,
                    HandTipRight,
                    ThumbRight,
                    HipRight,
                    KneeRight,
                    AnkleRight,
                    FootRight,
                )
            };
            set(sh, Vec3::new(side * 0.18, 1.45, 0.0));
            set(el, Vec3::new(side * 0.46, 1.45, 0.0));
            set(wr, Vec3::new(side * 0.71, 1.45, 0.0));
            set(ha, Vec3::new(side * 0.78, 1.45, 0.0));
            set(tip, Vec3::new(side * 0.86, 1.45, 0.0));
            set(th, Vec3::new(side * 0.74, 1.45, 0.05));
            set(hip, Vec3::new(side * 0.09, 0.96, 0.0));
            set(kn, Vec3::new(side * 0.09, 0.52, 0.0));
            set(an, Vec3::new(side * 0.09, 0.10, 0.0));
            // The foot at rest: its ball lower than the ankle.
            let foot = HumanoidBone::LeftFoot.rest_direction();
            set(ft, Vec3::new(side * 0.09, 0.10, 0.0) + 0.13 * foot);
        }
        joints
    }

    #[test]
    fn the_t_pose_is_identity() {
        let pose = PoseSolver::new().solve(&t_pose());
        for bone in HumanoidBone::ALL {
            let angle = pose.bone_rotations[bone.index()].angle_between(Quat::IDENTITY);
            assert!(angle < 1e-3, "{}: {angle}", bone.vrm_name());
        }
    }

    #[test]
    fn a_performer_facing_the_other_way_turns_every_bone_half_round() {
        let turn = Quat::from_rotation_y(std::f32::consts::PI);
        let joints = t_pose().map(|j| StageJoint {
            position_m: turn * j.position_m,
            ..j
        });
        let pose = PoseSolver::new().solve(&joints);
        for bone in HumanoidBone::ALL {
            let q = pose.bone_rotations[bone.index()];
            assert!(q.angle_between(turn) < 1e-3, "{}", bone.vrm_name());
        }
    }

    #[test]
    fn an_unseen_bone_holds_its_last_rotation() {
        let mut solver = PoseSolver::new();
        let mut joints = t_pose();
        joints[JointId::ElbowLeft.index()].position_m = Vec3::new(0.18, 1.17, 0.0); // Arm down.
        joints[JointId::WristLeft.index()].position_m = Vec3::new(0.18, 0.92, 0.05);
        let first = solver.solve(&joints);
        joints[JointId::ElbowLeft.index()].state = TrackingState::NotTracked;
        let second = solver.solve(&joints);
        let bone = HumanoidBone::LeftUpperArm.index();
        assert!(second.bone_rotations[bone].angle_between(first.bone_rotations[bone]) < 1e-4);
    }
}

#[cfg(test)]
mod sensor_twist_tests {
    use super::*;
    use crate::calibrate::{Calibration, StageFromSensor};

    #[test]
    fn the_sensors_arm_twist_agrees_with_the_positions_on_the_real_take() {
        let Some(path) =
            crate::take::import::shared_data("skeletons/kinectron/recorded_skeleton.json")
        else {
            return;
        };
        let frames = crate::take::load_any(&path).unwrap();
        let transform = StageFromSensor::new(None, &Calibration::default());
        let mut positions_only = PoseSolver::with_smoothing(0.0);
        let mut with_sensor = PoseSolver::with_smoothing(0.0);
        let bones = [
            HumanoidBone::LeftUpperArm,
            HumanoidBone::RightUpperArm,
            HumanoidBone::LeftLowerArm,
            HumanoidBone::RightLowerArm,
        ];
        let (mut total, mut count) = (0.0f32, 0u32);
        for frame in &frames {
            let Some(body) = frame.bodies.first() else {
                continue;
            };
            let raw = transform.transform_body(body);
            let joints = raw.map(|j| StageJoint {
                position_m: j.position_m,
                state: j.state,
            });
            let orientations = raw.map(|j| j.orientation);
            let a = positions_only.solve(&joints);
            let b = with_sensor.solve_with_orientations(&joints, &orientations);
            for bone in bones {
                // Both solutions share the swing; any difference is twist about the bone.
                total += a.bone_rotations[bone.index()]
                    .angle_between(b.bone_rotations[bone.index()])
                    .to_degrees();
                count += 1;
            }
        }
        let mean = total / count as f32;
        eprintln!("sensor vs position twist on the arms: mean {mean:.1} deg over {count}");
        assert!(count > 1000);
        assert!(mean < 20.0, "{mean}");
    }

    #[test]
    fn a_straight_arm_takes_its_twist_from_the_sensor() {
        let mut joints = [StageJoint {
            position_m: Vec3::ZERO,
            state: TrackingState::Tracked,
        }; JointId::COUNT];
        // A straight left arm along +X: positions say nothing about its roll.
        for (joint, x) in [
            (JointId::ShoulderLeft, 0.18),
            (JointId::ElbowLeft, 0.46),
            (JointId::WristLeft, 0.71),
        ] {
            joints[joint.index()].position_m = Vec3::new(x, 1.45, 0.0);
        }
        joints[JointId::SpineShoulder.index()].position_m = Vec3::new(0.0, 1.45, 0.0);
        // The sensor says the elbow's fold plane is rolled 90° about the arm.
        let roll = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        let bone_frame = Quat::from_rotation_arc(Vec3::Y, Vec3::X); // Sensor +Y along the bone.
        let mut orientations = [None; JointId::COUNT];
        orientations[JointId::ElbowLeft.index()] = Some(roll * bone_frame);
        let pose = PoseSolver::with_smoothing(0.0).solve_with_orientations(&joints, &orientations);
        let upper_arm = pose.bone_rotations[HumanoidBone::LeftUpperArm.index()];
        assert!(
            (upper_arm * Vec3::X).distance(Vec3::X) < 1e-4,
            "swing unchanged"
        );
        assert!(
            upper_arm.angle_between(Quat::IDENTITY) > 1.0,
            "twisted by the sensor"
        );
    }
}
