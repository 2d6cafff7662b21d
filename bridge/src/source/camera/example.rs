//! A person as BlazePose would report them, for tests and benchmarks of the camera source
//! (here so the bridge's tests, the integration tests and the benchmarks share one).

use glam::Vec3;
use shared::camera::{BLAZEPOSE_LANDMARKS, CameraPose, Landmark, landmark as lm};

use super::placement::View;

/// A person standing upright, arms down, `distance_m` in front of a level camera, as BlazePose
/// would report them: world landmarks around the hips (MediaPipe axes) and picture positions.
pub fn standing(view: &View, distance_m: f32) -> CameraPose {
    // Person-centred, facing the camera: +X their left, +Y up, +Z toward the camera.
    let body: [(usize, [f32; 3]); 25] = [
        (lm::NOSE, [0.0, 0.62, 0.10]),
        (lm::LEFT_EYE, [0.03, 0.66, 0.08]),
        (lm::RIGHT_EYE, [-0.03, 0.66, 0.08]),
        (lm::LEFT_EAR, [0.075, 0.64, 0.0]),
        (lm::RIGHT_EAR, [-0.075, 0.64, 0.0]),
        (lm::LEFT_SHOULDER, [0.19, 0.45, 0.0]),
        (lm::RIGHT_SHOULDER, [-0.19, 0.45, 0.0]),
        (lm::LEFT_ELBOW, [0.22, 0.17, 0.0]),
        (lm::RIGHT_ELBOW, [-0.22, 0.17, 0.0]),
        (lm::LEFT_WRIST, [0.24, -0.08, 0.02]),
        (lm::RIGHT_WRIST, [-0.24, -0.08, 0.02]),
        (lm::LEFT_INDEX, [0.25, -0.17, 0.03]),
        (lm::RIGHT_INDEX, [-0.25, -0.17, 0.03]),
        (lm::LEFT_PINKY, [0.26, -0.16, 0.0]),
        (lm::RIGHT_PINKY, [-0.26, -0.16, 0.0]),
        (lm::LEFT_HIP, [0.10, 0.0, 0.0]),
        (lm::RIGHT_HIP, [-0.10, 0.0, 0.0]),
        (lm::LEFT_KNEE, [0.10, -0.45, 0.0]),
        (lm::RIGHT_KNEE, [-0.10, -0.45, 0.0]),
        (lm::LEFT_ANKLE, [0.10, -0.88, 0.0]),
        (lm::RIGHT_ANKLE, [-0.10, -0.88, 0.0]),
        (lm::LEFT_HEEL, [0.10, -0.93, -0.05]),
        (lm::RIGHT_HEEL, [-0.10, -0.93, -0.05]),
        (lm::LEFT_FOOT_INDEX, [0.10, -0.95, 0.15]),
        (lm::RIGHT_FOOT_INDEX, [-0.10, -0.95, 0.15]),
    ];
    let mut landmarks = vec![
        Landmark {
            image: [0.5, 0.5],
            world_m: [0.0, -0.62, -0.1],
            visibility: 0.95,
        };
        BLAZEPOSE_LANDMARKS
    ];
    // Hips in the camera's space (Kinect axes: +X the camera's left, +Y up, +Z ahead): the
    // feet on the floor below a level camera.
    let hips = Vec3::new(0.0, 0.94 - view.mount.height_m, distance_m);
    for (i, [x, y, z]) in body {
        landmarks[i].world_m = [x, -y, -z];
    }
    for mark in &mut landmarks {
        let [x, y, z] = mark.world_m;
        let in_camera = hips + Vec3::new(-x, -y, z);
        mark.image = view.project(in_camera).unwrap_or([0.5, 0.5]);
    }
    CameraPose {
        t_micros: 0,
        aspect: view.aspect,
        landmarks,
    }
}
