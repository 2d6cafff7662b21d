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

/// One body found in one picture.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraPose {
    /// When the picture was taken, on the page's clock, microseconds.
    pub t_micros: u64,
    /// The 33 landmarks, in BlazePose order.
    pub landmarks: Vec<Landmark>,
}

impl CameraPose {
    /// Checks what the conversion relies on: 33 landmarks, finite numbers, visibilities in
    /// 0..1, image positions near the picture and world positions within a person's reach.
    pub fn validate(&self) -> Result<(), String> {
        if self.landmarks.len() != BLAZEPOSE_LANDMARKS {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn standing() -> CameraPose {
        CameraPose {
            t_micros: 1,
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
    fn bad_landmarks_are_refused_with_a_reason() {
        assert_eq!(standing().validate(), Ok(()));
        let refused = |change: fn(&mut CameraPose), says: &str| {
            let mut pose = standing();
            change(&mut pose);
            let err = pose.validate().err().unwrap_or_default();
            assert!(err.contains(says), "{err} (wanted {says:?})");
        };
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
