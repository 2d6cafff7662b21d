//! The camera page's part that is not the browser's: MediaPipe's results, handed over from the
//! page's script as flat arrays, made into the [`CameraPose`] the bridge takes (and checked the
//! same way before it is sent).

use shared::camera::{BLAZEPOSE_LANDMARKS, CameraPose, Landmark};

/// A picture's pose from `@mediapipe/pose`'s results: `image` holds x, y per landmark (0..1),
/// `world` x, y, z in metres, `visibility` one each; all empty when nobody was found.
pub fn pose_from_arrays(
    t_ms: f64,
    aspect: f32,
    image: &[f32],
    world: &[f32],
    visibility: &[f32],
) -> Result<CameraPose, String> {
    let landmarks = if image.is_empty() && world.is_empty() && visibility.is_empty() {
        Vec::new()
    } else {
        let n = BLAZEPOSE_LANDMARKS;
        if image.len() != 2 * n || world.len() != 3 * n || visibility.len() != n {
            return Err(format!(
                "MediaPipe gave {} picture, {} world and {} visibility numbers; {}, {} and {n} \
                 were expected",
                image.len(),
                world.len(),
                visibility.len(),
                2 * n,
                3 * n
            ));
        }
        (0..n)
            .map(|i| Landmark {
                image: [image[2 * i], image[2 * i + 1]],
                world_m: [world[3 * i], world[3 * i + 1], world[3 * i + 2]],
                visibility: visibility[i],
            })
            .collect()
    };
    let pose = CameraPose {
        t_micros: if t_ms.is_finite() && t_ms > 0.0 {
            (t_ms * 1000.0) as u64
        } else {
            0
        },
        aspect,
        landmarks,
    };
    pose.validate()?;
    Ok(pose)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_become_a_checked_pose() {
        let n = BLAZEPOSE_LANDMARKS;
        let image: Vec<f32> = (0..2 * n).map(|i| i as f32 / (2 * n) as f32).collect();
        let world: Vec<f32> = (0..3 * n).map(|i| i as f32 * 0.01).collect();
        let visibility = vec![0.8; n];
        let pose = pose_from_arrays(1500.5, 4.0 / 3.0, &image, &world, &visibility).unwrap();
        assert_eq!(pose.t_micros, 1_500_500);
        assert_eq!(pose.landmarks.len(), n);
        assert_eq!(pose.landmarks[2].image, [image[4], image[5]]);
        assert_eq!(pose.landmarks[2].world_m, [world[6], world[7], world[8]]);
        let nobody = pose_from_arrays(2.0, 1.5, &[], &[], &[]).unwrap();
        assert!(nobody.landmarks.is_empty());
        let short = pose_from_arrays(2.0, 1.5, &image[..10], &world, &visibility);
        assert!(short.unwrap_err().contains("10 picture"));
        let mut bad = visibility.clone();
        bad[5] = 2.0;
        let refused = pose_from_arrays(2.0, 1.5, &image, &world, &bad);
        assert!(refused.unwrap_err().contains("landmark 5"));
    }
}
