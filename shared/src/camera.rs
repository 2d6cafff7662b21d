//! What a camera page finds in one picture (issue 10): BlazePose's 33 landmarks, as
//! `@mediapipe/pose` gives them, checked once here so every later step can rely on them.
//!
//! Two sets per landmark: where it is in the picture (`image`, 0..1 across and down, the way
//! the page's video shows it, not mirrored) and where it is in metres around the middle of the
//! hips (`world_m`, MediaPipe's axes: +X to the picture's right, +Y down, +Z away from the
//! camera). `visibility` is MediaPipe's 0..1 estimate that the landmark is in view and not
//! hidden.

use serde::{Deserialize, Serialize};

/// Landmarks in a BlazePose body.
pub const BLAZEPOSE_LANDMARKS: usize = 33;

/// How far from the hips a world landmark may be, metres: a person is under 2.5 m tall.
pub const MAX_WORLD_REACH_M: f32 = 3.0;

/// How far outside the picture an image landmark may be guessed (BlazePose guesses hidden
/// limbs beyond the edges), in picture widths or heights.
pub const MAX_IMAGE_OVERSHOOT: f32 = 1.0;

/// BlazePose landmark numbers (the `@mediapipe/pose` `POSE_LANDMARKS` table).
#[expect(missing_docs, reason = "the names are MediaPipe's, one per landmark")]
pub mod landmark {
    pub const NOSE: usize = 0;
    pub const LEFT_EYE: usize = 2;
    pub const RIGHT_EYE: usize = 5;
    pub const LEFT_EAR: usize = 7;
    pub const RIGHT_EAR: usize = 8;
    pub const LEFT_SHOULDER: usize = 11;
    pub const RIGHT_SHOULDER: usize = 12;
    pub const LEFT_ELBOW: usize = 13;
    pub const RIGHT_ELBOW: usize = 14;
    pub const LEFT_WRIST: usize = 15;
    pub const RIGHT_WRIST: usize = 16;
    pub const LEFT_PINKY: usize = 17;
    pub const RIGHT_PINKY: usize = 18;
    pub const LEFT_INDEX: usize = 19;
    pub const RIGHT_INDEX: usize = 20;
    pub const LEFT_THUMB: usize = 21;
    pub const RIGHT_THUMB: usize = 22;
    pub const LEFT_HIP: usize = 23;
    pub const RIGHT_HIP: usize = 24;
    pub const LEFT_KNEE: usize = 25;
    pub const RIGHT_KNEE: usize = 26;
    pub const LEFT_ANKLE: usize = 27;
    pub const RIGHT_ANKLE: usize = 28;
    pub const LEFT_HEEL: usize = 29;
    pub const RIGHT_HEEL: usize = 30;
    pub const LEFT_FOOT_INDEX: usize = 31;
    pub const RIGHT_FOOT_INDEX: usize = 32;
}

/// One landmark.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Landmark {
    /// In the picture: 0..1 from the left edge, 0..1 from the top.
    pub image: [f32; 2],
    /// Metres from the middle of the hips, MediaPipe's axes (+X right, +Y down, +Z away).
    pub world_m: [f32; 3],
    /// 0..1: how likely it is in view and not hidden.
    pub visibility: f32,
}

/// The picture widths over heights a camera may have (portrait phones to wide webcams).
pub const ASPECTS: std::ops::RangeInclusive<f32> = 0.25..=4.0;

/// What one picture showed: one body, or nobody (no landmarks).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraPose {
    /// When the picture was taken, on the bridge's clock (microseconds since the Unix epoch)
    /// as the page reckons it from [`crate::protocol::ClientMsg::Ping`]; 0 before the page
    /// knows the bridge's clock.
    pub t_micros: u64,
    /// The picture's width over its height.
    pub aspect: f32,
    /// The 33 landmarks, in BlazePose order; none when nobody was found.
    pub landmarks: Vec<Landmark>,
}

impl CameraPose {
    /// Checks what the conversion relies on: 33 landmarks (or none), finite numbers,
    /// visibilities in 0..1, image positions near the picture and world positions within a
    /// person's reach, a picture shape a camera has.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.aspect.is_finite() && ASPECTS.contains(&self.aspect)) {
            return Err(format!(
                "a picture's width over height is between {} and {}, not {}",
                ASPECTS.start(),
                ASPECTS.end(),
                self.aspect
            ));
        }
        if !self.landmarks.is_empty() && self.landmarks.len() != BLAZEPOSE_LANDMARKS {
            return Err(format!(
                "a BlazePose body has {BLAZEPOSE_LANDMARKS} landmarks, not {}",
                self.landmarks.len()
            ));
        }
        for (index, landmark) in self.landmarks.iter().enumerate() {
            let finite = landmark.image.iter().all(|v| v.is_finite())
                && landmark.world_m.iter().all(|v| v.is_finite())
                && landmark.visibility.is_finite();
            if !finite {
                return Err(format!("landmark {index} is not a finite number"));
            }
            if !(0.0..=1.0).contains(&landmark.visibility) {
                return Err(format!(
                    "landmark {index}'s visibility is {}, not between 0 and 1",
                    landmark.visibility
                ));
            }
            let image_range = -MAX_IMAGE_OVERSHOOT..=1.0 + MAX_IMAGE_OVERSHOOT;
            if !landmark.image.iter().all(|v| image_range.contains(v)) {
                return Err(format!(
                    "landmark {index} is at {:?} in the picture, far outside it",
                    landmark.image
                ));
            }
            if landmark.world_m.iter().any(|v| v.abs() > MAX_WORLD_REACH_M) {
                return Err(format!(
                    "landmark {index} is {:?} m from the hips, beyond a person's reach",
                    landmark.world_m
                ));
            }
        }
        Ok(())
    }
}

/// How a camera is mounted: measured by the operator and kept in the show.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraMount {
    /// The lens above the floor, metres.
    pub height_m: f32,
    /// How far the camera looks down from level, degrees (negative: up).
    pub tilt_down_deg: f32,
    /// The picture's vertical field of view, degrees (a laptop camera: about 45–55).
    pub vertical_fov_deg: f32,
}

impl Default for CameraMount {
    /// A laptop on a table, or a webcam on a tripod at chest height, looking slightly down.
    fn default() -> Self {
        Self {
            height_m: 1.1,
            tilt_down_deg: 5.0,
            vertical_fov_deg: 50.0,
        }
    }
}

/// The mounts the dashboard may set.
pub mod mount_limits {
    use std::ops::RangeInclusive;
    /// Lens height, metres.
    pub const HEIGHT_M: RangeInclusive<f32> = 0.2..=5.0;
    /// Tilt down, degrees.
    pub const TILT_DOWN_DEG: RangeInclusive<f32> = -30.0..=80.0;
    /// Vertical field of view, degrees.
    pub const VERTICAL_FOV_DEG: RangeInclusive<f32> = 20.0..=120.0;
}

impl CameraMount {
    /// Checks the values against [`mount_limits`].
    pub fn validate(&self) -> Result<(), String> {
        for (what, value, range) in [
            ("height", self.height_m, mount_limits::HEIGHT_M),
            ("tilt", self.tilt_down_deg, mount_limits::TILT_DOWN_DEG),
            (
                "field of view",
                self.vertical_fov_deg,
                mount_limits::VERTICAL_FOV_DEG,
            ),
        ] {
            if !(value.is_finite() && range.contains(&value)) {
                return Err(format!(
                    "a camera's {what} is between {} and {}, not {value}",
                    range.start(),
                    range.end()
                ));
            }
        }
        Ok(())
    }
}

/// The longest camera page name (`/camera?name=…`), characters.
pub const MAX_CAMERA_NAME_CHARS: usize = 60;

/// Which camera page, by name, feeds each slot; a slot with none is the tracker's to fill
/// (with the cameras not named here, or any other body).
pub type CameraSlots = [Option<String>; crate::SLOT_COUNT];

/// Puts the camera `name` on `slot` (`None`: back to the tracker's choice), taking it off any
/// other slot: a camera feeds one slot at most.
pub fn assign_camera(slots: &CameraSlots, name: &str, slot: Option<usize>) -> CameraSlots {
    let mut next: CameraSlots =
        std::array::from_fn(|i| slots[i].clone().filter(|assigned| assigned != name));
    if let Some(at) = slot.and_then(|i| next.get_mut(i)) {
        *at = Some(name.to_owned());
    }
    next
}

/// Checks what a dashboard may send: names of 1 to [`MAX_CAMERA_NAME_CHARS`] characters, each on
/// one slot at most.
pub fn validate_camera_slots(slots: &CameraSlots) -> Result<(), String> {
    for (i, name) in slots.iter().enumerate() {
        let Some(name) = name else { continue };
        let chars = name.chars().count();
        if chars == 0 || chars > MAX_CAMERA_NAME_CHARS {
            return Err(format!(
                "a camera's name has 1 to {MAX_CAMERA_NAME_CHARS} characters, not {chars}"
            ));
        }
        if slots[..i].iter().flatten().any(|other| other == name) {
            return Err(format!("the camera {name:?} can feed one slot only"));
        }
    }
    Ok(())
}

/// What the "stand still for 3 s" helper is told: a person of known height stands still on a
/// floor mark at a known distance; with the camera's height (in the mount) the bridge measures
/// its tilt and field of view from where the person's eyes and ankles are in the picture.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MountMeasure {
    /// The person's height, metres.
    pub person_height_m: f32,
    /// Along the floor from the point under the camera to the mark the person stands on, metres.
    pub distance_m: f32,
}

impl Default for MountMeasure {
    fn default() -> Self {
        Self {
            person_height_m: 1.70,
            distance_m: 3.0,
        }
    }
}

/// The figures the helper accepts.
pub mod measure_limits {
    use std::ops::RangeInclusive;
    /// A person's height, metres: a child to a very tall adult.
    pub const PERSON_HEIGHT_M: RangeInclusive<f32> = 1.0..=2.3;
    /// The mark's distance, metres: nearer, the feet leave a laptop camera's picture; further,
    /// the person is too small in it.
    pub const DISTANCE_M: RangeInclusive<f32> = 1.0..=10.0;
}

impl MountMeasure {
    /// Checks the figures against [`measure_limits`].
    pub fn validate(&self) -> Result<(), String> {
        for (what, value, range) in [
            (
                "person's height",
                self.person_height_m,
                measure_limits::PERSON_HEIGHT_M,
            ),
            (
                "mark's distance",
                self.distance_m,
                measure_limits::DISTANCE_M,
            ),
        ] {
            if !(value.is_finite() && range.contains(&value)) {
                return Err(format!(
                    "the {what} is between {} and {} m, not {value}",
                    range.start(),
                    range.end()
                ));
            }
        }
        Ok(())
    }
}

/// Where the helper stands, for every dashboard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum MeasureStatus {
    /// The person should stand still now.
    Measuring,
    /// The mount measured (and now in use).
    Measured(CameraMount),
    /// Why nothing was measured; the mount is unchanged.
    Failed(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn standing() -> CameraPose {
        CameraPose {
            t_micros: 1,
            aspect: 16.0 / 9.0,
            landmarks: vec![
                Landmark {
                    image: [0.5, 0.5],
                    world_m: [0.0, -0.5, 0.0],
                    visibility: 0.9,
                };
                BLAZEPOSE_LANDMARKS
            ],
        }
    }

    #[test]
    fn a_camera_feeds_one_slot_at_most() {
        let none: CameraSlots = Default::default();
        let slots = assign_camera(&none, "left", Some(2));
        assert_eq!(slots[2].as_deref(), Some("left"));
        let moved = assign_camera(&slots, "left", Some(4));
        assert_eq!(
            (moved[2].as_deref(), moved[4].as_deref()),
            (None, Some("left"))
        );
        let both = assign_camera(&moved, "right", Some(0));
        assert_eq!(validate_camera_slots(&both), Ok(()));
        assert_eq!(assign_camera(&both, "left", None)[4], None);
        assert_eq!(
            assign_camera(&both, "left", Some(9)),
            assign_camera(&both, "left", None)
        );
        let mut twice = both.clone();
        twice[5] = Some("right".to_owned());
        assert!(
            validate_camera_slots(&twice)
                .unwrap_err()
                .contains("one slot only")
        );
        let mut long = none.clone();
        long[0] = Some("x".repeat(61));
        assert!(validate_camera_slots(&long).unwrap_err().contains("not 61"));
        long[0] = Some(String::new());
        assert!(validate_camera_slots(&long).unwrap_err().contains("not 0"));
    }

    #[test]
    fn bad_landmarks_are_refused_with_a_reason() {
        assert_eq!(standing().validate(), Ok(()));
        let refused = |change: fn(&mut CameraPose), says: &str| {
            let mut pose = standing();
            change(&mut pose);
            let err = pose.validate().err().unwrap_or_default();
            assert!(err.contains(says), "{err} (wanted {says:?})");
        };
        let nobody = CameraPose {
            landmarks: Vec::new(),
            ..standing()
        };
        assert_eq!(nobody.validate(), Ok(()), "nobody in the picture");
        refused(|p| p.aspect = 0.0, "not 0");
        refused(|p| p.aspect = f32::NAN, "not NaN");
        refused(|p| p.landmarks.truncate(17), "33 landmarks, not 17");
        refused(|p| p.landmarks.push(Landmark::default()), "not 34");
        refused(
            |p| p.landmarks[3].world_m[1] = f32::NAN,
            "landmark 3 is not a finite",
        );
        refused(
            |p| p.landmarks[4].image[0] = f32::INFINITY,
            "landmark 4 is not a finite",
        );
        refused(|p| p.landmarks[5].visibility = 1.5, "visibility is 1.5");
        refused(|p| p.landmarks[6].visibility = -0.1, "visibility is -0.1");
        refused(|p| p.landmarks[7].image = [0.5, 9.0], "far outside");
        refused(
            |p| p.landmarks[8].world_m = [40.0, 0.0, 0.0],
            "beyond a person's reach",
        );
    }
}
