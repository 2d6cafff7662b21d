//! The "stand still for 3 s" helper, pure: a person of known height stands still on a floor
//! mark at a known distance; where the eyes and ankles are in the picture gives the camera's
//! tilt and vertical field of view (its height is the operator's, measured with a tape).
//!
//! In the camera's vertical plane a point `h − y` below the lens at distance `d` is
//! `atan((h − y) / d)` below level, and `tilt + β` with `β = atan((v − ½) · 2 · tan(fov/2))` its
//! angle below the lens's axis from its picture row `v`. The eyes and ankles give two such
//! equations; their difference holds no tilt, and grows with the field of view, so one bisection
//! finds the field of view, then either equation the tilt.

use shared::camera::{CameraMount, CameraPose, MountMeasure, landmark as lm, mount_limits};

/// How long the person stands still, seconds.
pub const MEASURE_S: f32 = 3.0;
/// Pictures with the person in them the helper needs.
pub const MIN_PICTURES: usize = 5;
/// Eyes and ankles at least this visible count.
const VISIBILITY: f32 = 0.5;
/// Eye height over body height (Drillis and Contini's body segment proportions).
pub const EYES_OF_HEIGHT: f32 = 0.936;
/// Ankle height over body height (the same table).
pub const ANKLES_OF_HEIGHT: f32 = 0.039;
/// How far the ankles may wander over the seconds, in picture heights: more is not still.
const STILL: f32 = 0.03;
/// How far from the picture's middle the person may stand, in picture widths: the vertical
/// plane through the axis is where the equations hold.
const MIDDLE: f32 = 0.2;

/// Where the eyes and the ankles are in one picture (0..1 across and down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sighting {
    /// The eyes' row.
    pub eyes_v: f32,
    /// The ankles' row.
    pub ankles_v: f32,
    /// The ankles' column.
    pub ankles_u: f32,
}

/// The eyes and ankles of a picture, when both eyes and both ankles are seen well enough.
pub fn sighting(pose: &CameraPose) -> Option<Sighting> {
    let both = |a: usize, b: usize| {
        let (a, b) = (pose.landmarks.get(a)?, pose.landmarks.get(b)?);
        (a.visibility >= VISIBILITY && b.visibility >= VISIBILITY).then(|| {
            [
                (a.image[0] + b.image[0]) / 2.0,
                (a.image[1] + b.image[1]) / 2.0,
            ]
        })
    };
    let eyes = both(lm::LEFT_EYE, lm::RIGHT_EYE)?;
    let ankles = both(lm::LEFT_ANKLE, lm::RIGHT_ANKLE)?;
    Some(Sighting {
        eyes_v: eyes[1],
        ankles_v: ankles[1],
        ankles_u: ankles[0],
    })
}

fn median(mut values: Vec<f32>) -> f32 {
    values.sort_by(f32::total_cmp);
    values[values.len() / 2]
}

/// The mount that puts the person's eyes and ankles where the pictures saw them, keeping
/// `mount`'s height; or why the sightings do not allow it (for the operator, as a sentence).
pub fn measure(
    sightings: &[Sighting],
    ask: &MountMeasure,
    mount: &CameraMount,
) -> Result<CameraMount, String> {
    if sightings.len() < MIN_PICTURES {
        return Err(format!(
            "the camera saw the person's eyes and both ankles in {} pictures, it needs \
             {MIN_PICTURES}: stand in full view, lit, facing the camera",
            sightings.len()
        ));
    }
    let ankles: Vec<f32> = sightings.iter().map(|s| s.ankles_v).collect();
    let (low, high) = ankles
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if high - low > STILL {
        return Err("the person moved: stand still on the mark for the whole time".to_owned());
    }
    let eyes_v = median(sightings.iter().map(|s| s.eyes_v).collect());
    let ankles_v = median(ankles);
    let ankles_u = median(sightings.iter().map(|s| s.ankles_u).collect());
    if (ankles_u - 0.5).abs() > MIDDLE {
        return Err("stand on a mark near the middle of the picture".to_owned());
    }
    if ankles_v - eyes_v < 0.05 {
        return Err("the person is too small in the picture (or upside down)".to_owned());
    }
    let height = mount.height_m;
    let below_level = |y: f32| ((height - y) / ask.distance_m).atan();
    let eyes_below = below_level(EYES_OF_HEIGHT * ask.person_height_m);
    let ankles_below = below_level(ANKLES_OF_HEIGHT * ask.person_height_m);
    let below_axis = |v: f32, fov: f32| ((v - 0.5) * 2.0 * (fov.to_radians() / 2.0).tan()).atan();
    // The angle between eyes and ankles as the picture shows it, for a field of view; it grows
    // with the field of view.
    let spread = |fov: f32| below_axis(ankles_v, fov) - below_axis(eyes_v, fov);
    let wanted = ankles_below - eyes_below;
    let (mut lo, mut hi) = (
        *mount_limits::VERTICAL_FOV_DEG.start(),
        *mount_limits::VERTICAL_FOV_DEG.end(),
    );
    if !(spread(lo) <= wanted && wanted <= spread(hi)) {
        return Err(format!(
            "no camera at {height:.2} m sees a {:.2} m person {:.1} m away like this: check \
             the camera's height, the person's height and the mark's distance",
            ask.person_height_m, ask.distance_m
        ));
    }
    for _ in 0..60 {
        let mid = (lo + hi) / 2.0;
        if spread(mid) < wanted {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let fov = (lo + hi) / 2.0;
    let tilt = (ankles_below - below_axis(ankles_v, fov)).to_degrees();
    let measured = CameraMount {
        height_m: height,
        tilt_down_deg: tilt,
        vertical_fov_deg: fov,
    };
    measured.validate().map_err(|why| {
        format!("the measurement is outside what a camera can be ({why}): check the figures")
    })?;
    Ok(measured)
}

/// [`measure`] on what the cameras sent while the person stood still: the one camera that saw
/// them (the cameras share one mount).
pub fn measure_pictures(
    pictures: &[(u64, CameraPose)],
    ask: &MountMeasure,
    mount: &CameraMount,
) -> Result<CameraMount, String> {
    let mut by_camera: std::collections::BTreeMap<u64, Vec<Sighting>> = Default::default();
    for (camera, pose) in pictures {
        if let Some(seen) = sighting(pose) {
            by_camera.entry(*camera).or_default().push(seen);
        }
    }
    if by_camera.len() > 1 {
        return Err(format!(
            "{} cameras saw a person: measure with one camera page open",
            by_camera.len()
        ));
    }
    let sightings = by_camera.into_values().next().unwrap_or_default();
    measure(&sightings, ask, mount)
}

#[cfg(test)]
mod tests {
    use glam::{Quat, Vec3};
    use shared::camera::Landmark;

    use super::*;
    use crate::source::camera::placement::View;

    /// The pictures a camera on `mount` takes of a `height_m` person standing on a mark
    /// `distance_m` away, `across_m` to the side.
    fn pictures(mount: CameraMount, height_m: f32, distance_m: f32, across_m: f32) -> CameraPose {
        let view = View {
            mount,
            aspect: 16.0 / 9.0,
        };
        let camera_from_level = Quat::from_rotation_x(mount.tilt_down_deg.to_radians()).inverse();
        let seen = |up_m: f32, side_m: f32| {
            let point =
                camera_from_level * Vec3::new(across_m + side_m, up_m - mount.height_m, distance_m);
            Landmark {
                image: view.project(point).unwrap(),
                world_m: [0.0; 3],
                visibility: 0.9,
            }
        };
        let mut landmarks = vec![seen(1.0, 0.0); 33];
        landmarks[lm::LEFT_EYE] = seen(EYES_OF_HEIGHT * height_m, 0.03);
        landmarks[lm::RIGHT_EYE] = seen(EYES_OF_HEIGHT * height_m, -0.03);
        landmarks[lm::LEFT_ANKLE] = seen(ANKLES_OF_HEIGHT * height_m, 0.1);
        landmarks[lm::RIGHT_ANKLE] = seen(ANKLES_OF_HEIGHT * height_m, -0.1);
        CameraPose {
            t_micros: 0,
            aspect: view.aspect,
            landmarks,
        }
    }

    fn ask() -> MountMeasure {
        MountMeasure {
            person_height_m: 1.8,
            distance_m: 3.5,
        }
    }

    /// What the operator had set before: the right height, tilt and field of view wrong.
    fn guessed(height_m: f32) -> CameraMount {
        CameraMount {
            height_m,
            tilt_down_deg: 0.0,
            vertical_fov_deg: 60.0,
        }
    }

    #[test]
    fn a_person_on_the_mark_gives_back_the_tilt_and_field_of_view() {
        for truth in [
            CameraMount {
                height_m: 1.1,
                tilt_down_deg: 5.0,
                vertical_fov_deg: 50.0,
            },
            CameraMount {
                height_m: 2.5,
                tilt_down_deg: 25.0,
                vertical_fov_deg: 70.0,
            },
            CameraMount {
                height_m: 0.6,
                tilt_down_deg: -8.0,
                vertical_fov_deg: 42.0,
            },
        ] {
            let seen = sighting(&pictures(truth, 1.8, 3.5, 0.0)).unwrap();
            let measured = measure(&[seen; 8], &ask(), &guessed(truth.height_m)).unwrap();
            assert!(
                (measured.tilt_down_deg - truth.tilt_down_deg).abs() < 0.05
                    && (measured.vertical_fov_deg - truth.vertical_fov_deg).abs() < 0.05
                    && measured.height_m == truth.height_m,
                "{measured:?} ≠ {truth:?}"
            );
        }
    }

    #[test]
    fn a_person_a_little_off_the_middle_still_measures_within_a_degree() {
        let truth = CameraMount {
            height_m: 1.2,
            tilt_down_deg: 10.0,
            vertical_fov_deg: 55.0,
        };
        // 0.5 m to the side at 3.5 m: 8° off the axis.
        let seen = sighting(&pictures(truth, 1.8, 3.5, 0.5)).unwrap();
        let measured = measure(&[seen; 8], &ask(), &guessed(1.2)).unwrap();
        assert!(
            (measured.tilt_down_deg - truth.tilt_down_deg).abs() < 1.0
                && (measured.vertical_fov_deg - truth.vertical_fov_deg).abs() < 1.0,
            "{measured:?}"
        );
    }

    #[test]
    fn what_cannot_be_measured_is_said() {
        let truth = CameraMount::default();
        let seen = sighting(&pictures(truth, 1.8, 3.5, 0.0)).unwrap();
        let err = |sightings: &[Sighting], ask: MountMeasure| {
            measure(sightings, &ask, &guessed(truth.height_m)).unwrap_err()
        };
        assert!(err(&[seen; 3], ask()).contains("3 pictures"));
        let mut moving = vec![seen; 8];
        moving[4].ankles_v += 0.1;
        assert!(err(&moving, ask()).contains("moved"));
        let aside = Sighting {
            ankles_u: 0.9,
            ..seen
        };
        assert!(err(&[aside; 8], ask()).contains("middle"));
        // A mark much further than where the picture shows the person: no lens is that narrow.
        let far = MountMeasure {
            distance_m: 10.0,
            ..ask()
        };
        assert!(err(&[seen; 8], far).contains("check the camera's height"));
        // Nobody seen well: a hidden ankle.
        let mut hidden = pictures(truth, 1.8, 3.5, 0.0);
        hidden.landmarks[lm::LEFT_ANKLE].visibility = 0.2;
        assert_eq!(sighting(&hidden), None);
    }
}
