//! The stage camera: where the audience's eye is, and how stage space maps to the screen.

use glam::{Mat4, Vec2, Vec3};

/// How the camera makes a picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraProjection {
    /// As an eye sees.
    Perspective {
        /// Vertical field of view, radians.
        fov_y_rad: f32,
    },
    /// Flat: the stage height the picture shows, metres.
    Orthographic {
        /// Metres.
        height_m: f32,
    },
}

/// A camera looking at the stage from the audience.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageCamera {
    /// Eye position in stage space, metres.
    pub eye_m: Vec3,
    /// The point looked at, stage space.
    pub target_m: Vec3,
    /// Perspective or flat.
    pub projection: CameraProjection,
}

impl Default for StageCamera {
    fn default() -> Self {
        // From the front row, a little above head height, framing the tracked area
        // (0.5–4.5 m upstage of the sensor at the stage's front edge): the show's `Front`.
        Self::from_framing(&shared::look::Framing::default())
    }
}

impl StageCamera {
    /// The view-projection matrix for a viewport of this aspect ratio (width / height), with
    /// wgpu's clip space (depth 0..1).
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        let aspect = aspect.max(1e-3);
        let clip_from_view = match self.projection {
            CameraProjection::Perspective { fov_y_rad } => {
                Mat4::perspective_rh(fov_y_rad, aspect, 0.05, 60.0)
            }
            CameraProjection::Orthographic { height_m } => {
                let (half_h, half_w) = (height_m / 2.0, height_m / 2.0 * aspect);
                Mat4::orthographic_rh(-half_w, half_w, -half_h, half_h, 0.05, 120.0)
            }
        };
        let view_from_world = Mat4::look_at_rh(self.eye_m, self.target_m, Vec3::Y);
        clip_from_view * view_from_world
    }

    /// The same, mirrored left to right (for a projector behind the screen) when `mirror`.
    pub fn clip_from_world_mirrored(&self, aspect: f32, mirror: bool) -> Mat4 {
        let flip = if mirror {
            Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0))
        } else {
            Mat4::IDENTITY
        };
        flip * self.clip_from_world(aspect)
    }

    /// Where a stage-space point lands on a viewport of `size_px` (origin top left, y down),
    /// or `None` when it is behind the camera.
    pub fn project(&self, point_in_world: Vec3, size_px: Vec2) -> Option<Vec2> {
        let clip =
            self.clip_from_world(size_px.x / size_px.y.max(1.0)) * point_in_world.extend(1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(Vec2::new(
            (ndc.x * 0.5 + 0.5) * size_px.x,
            (0.5 - ndc.y * 0.5) * size_px.y,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_is_in_the_middle_of_the_screen() {
        let camera = StageCamera::default();
        let size = Vec2::new(1280.0, 720.0);
        let p = camera.project(camera.target_m, size).unwrap_or(Vec2::NAN);
        assert!(p.distance(size / 2.0) < 0.5, "{p}");
    }

    #[test]
    fn stage_right_is_screen_right_and_up_is_up() {
        let camera = StageCamera::default();
        let size = Vec2::new(1000.0, 1000.0);
        let centre = camera
            .project(Vec3::new(0.0, 1.0, -2.5), size)
            .unwrap_or(Vec2::NAN);
        let right = camera
            .project(Vec3::new(1.0, 1.0, -2.5), size)
            .unwrap_or(Vec2::NAN);
        let up = camera
            .project(Vec3::new(0.0, 2.0, -2.5), size)
            .unwrap_or(Vec2::NAN);
        assert!(right.x > centre.x + 50.0);
        assert!(up.y < centre.y - 50.0);
        assert_eq!(camera.project(Vec3::new(0.0, 1.7, 10.0), size), None);
    }

    #[test]
    fn a_flat_camera_keeps_sizes_whatever_the_distance() {
        let camera = StageCamera::from_framing(&shared::look::FramingPreset::Flat.framing());
        let size = Vec2::new(1000.0, 1000.0);
        let height_px = |z: f32| {
            let foot = camera.project(Vec3::new(0.0, 0.0, z), size);
            let head = camera.project(Vec3::new(0.0, 1.0, z), size);
            foot.zip(head).map_or(f32::NAN, |(f, h)| f.y - h.y)
        };
        // The preset shows 2.6 m of stage height on the whole picture.
        assert!(
            (height_px(-1.0) - 1000.0 / 2.6).abs() < 0.5,
            "{}",
            height_px(-1.0)
        );
        assert!((height_px(-1.0) - height_px(-4.0)).abs() < 0.01);
    }

    #[test]
    fn a_mirrored_camera_swaps_left_and_right_only() {
        let camera = StageCamera::default();
        let point = Vec3::new(1.0, 1.5, -2.0).extend(1.0);
        let plain = camera.clip_from_world_mirrored(1.5, false) * point;
        let mirrored = camera.clip_from_world_mirrored(1.5, true) * point;
        assert!((plain.x + mirrored.x).abs() < 1e-5);
        assert!((plain.y - mirrored.y).abs() < 1e-5 && (plain.w - mirrored.w).abs() < 1e-5);
    }
}
