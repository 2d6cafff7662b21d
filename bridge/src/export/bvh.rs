//! A performer's motion as a BVH file (Biovision hierarchy): what Blender, MotionBuilder, Maya
//! and three.js's `BVHLoader` read. Pure: it writes into any `io::Write`.
//!
//! The file is in metres with +Y up and the performer facing +Z at rest, so Blender's importer
//! with its defaults (Y up, −Z forward, scale 1) stands it upright at its real size. The
//! hierarchy is the humanoid's, with Unity's bone names; the rest pose is the T-pose (every
//! channel zero). Every joint has all three rotation channels in the order Z, X, Y — the
//! rotation is `Rz · Rx · Ry`, first listed outermost, as Blender and `bvhio` read it — and the
//! hips also their position. A joint's rotation is local: its parent's world rotation undone,
//! then its own (`parent⁻¹ · bone`). Angles are unwrapped from frame to frame, so a turn past
//! 180° does not jump by 360° in a curve editor.

use std::io;

use glam::{DQuat, EulerRot, Quat};
use shared::humanoid::{HumanoidBone, HumanoidPose};

use super::skeleton::Skeleton;

/// The bones in the file's order: depth first from the hips, children in [`HumanoidBone`]
/// order. The motion lines list channels in this order.
pub fn hierarchy_order() -> Vec<HumanoidBone> {
    fn visit(bone: HumanoidBone, order: &mut Vec<HumanoidBone>) {
        order.push(bone);
        for child in HumanoidBone::ALL {
            if child.parent() == Some(bone) {
                visit(child, order);
            }
        }
    }
    let mut order = Vec::with_capacity(HumanoidBone::COUNT);
    visit(HumanoidBone::Hips, &mut order);
    order
}

/// A local rotation as the file's Z, X, Y angles, radians: `q = Rz(z) · Rx(x) · Ry(y)`.
pub fn zxy_angles(q: Quat) -> [f64; 3] {
    let q = DQuat::from_xyzw(q.x.into(), q.y.into(), q.z.into(), q.w.into()).normalize();
    let (z, x, y) = q.to_euler(EulerRot::ZXY);
    [z, x, y]
}

/// Each bone's rotation local to its parent (the hips' is their world rotation).
pub fn local_rotations(pose: &HumanoidPose) -> [Quat; HumanoidBone::COUNT] {
    std::array::from_fn(|i| {
        let bone = HumanoidBone::ALL[i];
        let world = pose.bone_rotations[i];
        match bone.parent() {
            None => world,
            Some(parent) => (pose.bone_rotations[parent.index()].inverse() * world).normalize(),
        }
    })
}

/// `angle` plus the whole turns that bring it nearest to `previous`, degrees.
fn unwrap_deg(angle: f64, previous: f64) -> f64 {
    angle - 360.0 * ((angle - previous) / 360.0).round()
}

fn write_joint(
    out: &mut impl io::Write,
    skeleton: &Skeleton,
    bone: HumanoidBone,
    depth: usize,
) -> io::Result<()> {
    let indent = "\t".repeat(depth);
    let offset = skeleton.offsets_m[bone.index()];
    match bone.parent() {
        None => writeln!(out, "{indent}ROOT {}", bone.unity_name())?,
        Some(_) => writeln!(out, "{indent}JOINT {}", bone.unity_name())?,
    }
    writeln!(out, "{indent}{{")?;
    writeln!(
        out,
        "{indent}\tOFFSET {:.6} {:.6} {:.6}",
        offset.x, offset.y, offset.z
    )?;
    if bone.parent().is_none() {
        writeln!(
            out,
            "{indent}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        )?;
    } else {
        writeln!(out, "{indent}\tCHANNELS 3 Zrotation Xrotation Yrotation")?;
    }
    for child in HumanoidBone::ALL {
        if child.parent() == Some(bone) {
            write_joint(out, skeleton, child, depth + 1)?;
        }
    }
    if let Some(end) = skeleton.end_sites_m[bone.index()] {
        writeln!(out, "{indent}\tEnd Site")?;
        writeln!(out, "{indent}\t{{")?;
        writeln!(
            out,
            "{indent}\t\tOFFSET {:.6} {:.6} {:.6}",
            end.x, end.y, end.z
        )?;
        writeln!(out, "{indent}\t}}")?;
    }
    writeln!(out, "{indent}}}")
}

/// Writes the file: `skeleton`'s hierarchy, then one motion line per pose, `frame_time_s`
/// apart.
pub fn write(
    out: &mut impl io::Write,
    skeleton: &Skeleton,
    frame_time_s: f64,
    poses: &[HumanoidPose],
) -> io::Result<()> {
    writeln!(out, "HIERARCHY")?;
    write_joint(out, skeleton, HumanoidBone::Hips, 0)?;
    writeln!(out, "MOTION")?;
    writeln!(out, "Frames: {}", poses.len())?;
    writeln!(out, "Frame Time: {frame_time_s:.6}")?;
    let order = hierarchy_order();
    let mut previous = [[0.0f64; 3]; HumanoidBone::COUNT];
    let mut line = String::new();
    for pose in poses {
        line.clear();
        let hips = pose.hips_position_m;
        line.push_str(&format!("{:.6} {:.6} {:.6}", hips.x, hips.y, hips.z));
        let local = local_rotations(pose);
        for bone in &order {
            let i = bone.index();
            for (angle, last) in zxy_angles(local[i]).iter().zip(&mut previous[i]) {
                *last = unwrap_deg(angle.to_degrees(), *last);
                line.push_str(&format!(" {:.6}", *last));
            }
        }
        writeln!(out, "{line}")?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn the_order_is_depth_first_from_the_hips_with_every_bone_once() {
        let order = hierarchy_order();
        assert_eq!(order.len(), HumanoidBone::COUNT);
        assert_eq!(order[0], HumanoidBone::Hips);
        for (i, bone) in order.iter().enumerate() {
            let parent = bone.parent().map(|p| order.iter().position(|b| *b == p));
            assert!(parent.is_none_or(|p| p.is_some_and(|p| p < i)), "{bone:?}");
        }
    }

    #[test]
    fn the_angles_are_z_then_x_then_y_applied_outermost_first() {
        for (z, x, y) in [(0.3, -0.7, 1.2), (-2.5, 0.4, -0.1), (1.0, 1.2, 3.0)] {
            let q = Quat::from_rotation_z(z) * Quat::from_rotation_x(x) * Quat::from_rotation_y(y);
            let [az, ax, ay] = zxy_angles(q);
            let back = DQuat::from_rotation_z(az)
                * DQuat::from_rotation_x(ax)
                * DQuat::from_rotation_y(ay);
            let q = DQuat::from_xyzw(q.x.into(), q.y.into(), q.z.into(), q.w.into()).normalize();
            assert!(
                back.angle_between(q) < 1e-6,
                "{z} {x} {y}: {back} against {q}"
            );
            assert!(((az - f64::from(z)).abs()) < 1e-5 && (ax - f64::from(x)).abs() < 1e-5);
        }
    }

    #[test]
    fn a_t_pose_is_all_zeros_and_a_turn_is_unwrapped() {
        let skeleton = Skeleton::mannequin();
        let rest = HumanoidPose::rest(Vec3::new(0.5, 0.95, -1.0));
        // Turning round on the spot past 180°: the hips' Y angle runs on, it does not jump.
        let turned: Vec<HumanoidPose> = [170.0f32, 190.0, 210.0]
            .iter()
            .map(|deg| HumanoidPose {
                bone_rotations: [Quat::from_rotation_y(deg.to_radians()); HumanoidBone::COUNT],
                ..rest
            })
            .collect();
        let mut bytes = Vec::new();
        write(
            &mut bytes,
            &skeleton,
            1.0 / 30.0,
            &[&[rest][..], &turned].concat(),
        )
        .unwrap();
        let text = String::from_utf8(bytes).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let motion = lines.iter().position(|l| *l == "MOTION").unwrap();
        assert_eq!(lines[motion + 1], "Frames: 4");
        assert_eq!(lines[motion + 2], "Frame Time: 0.033333");
        let values =
            |line: &str| -> Vec<f64> { line.split(' ').map(|v| v.parse().unwrap()).collect() };
        let first = values(lines[motion + 3]);
        assert_eq!(first.len(), 3 + 3 * HumanoidBone::COUNT);
        assert_eq!(&first[..3], &[0.5, 0.95, -1.0]);
        assert!(first[3..].iter().all(|v| *v == 0.0), "{first:?}");
        let hips_y: Vec<f64> = (1..4).map(|k| values(lines[motion + 3 + k])[5]).collect();
        for (got, want) in hips_y.iter().zip([170.0, 190.0, 210.0]) {
            assert!((got - want).abs() < 1e-3, "{hips_y:?}");
        }
        // The children turn with the hips: nothing local.
        assert!(
            values(lines[motion + 5])[6..]
                .iter()
                .all(|v| v.abs() < 1e-3)
        );
        assert_eq!(text.matches("End Site").count(), 5);
        assert_eq!(text.matches("JOINT ").count(), HumanoidBone::COUNT - 1);
        assert!(text.starts_with("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0.000000 0.000000 0.000000\n"));
    }
}
