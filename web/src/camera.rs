//! The stage camera: where the audience's eye is, and how stage space maps to the screen.

use glam::{Mat4, Vec2, Vec3};

/// A perspective camera looking at the stage from the audience.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageCamera {
    /// Eye position in stage space, metres.
    pub eye_m: Vec3,
    /// The point looked at, stage space.
    pub target_m: Vec3,
    /// Vertical field of view, radians.
    pub fov_y_rad: f32,
}

impl Default for StageCamera {
    fn default() -> Self {
        // From the front row, a little above head height, framing the tracked area
        // (0.5–4.5 m upstage of the sensor at the stage's front edge).
        Self {
            eye_m: Vec3::new(0.0, 1.7, 3.2),
            target_m: Vec3::new(0.0, 0.95, -2.6),
            fov_y_rad: 48f32.to_radians(),
        }
    }
}

impl StageCamera {
    /// The view-projection matrix for a viewport of this aspect ratio (width / height), with
    /// wgpu's clip space (depth 0..1).
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        let clip_from_view = Mat4::perspective_rh(self.fov_y_rad, aspect.max(1e-3), 0.05, 60.0);
        let view_from_world = Mat4::look_at_rh(self.eye_m, self.target_m, Vec3::Y);
        clip_from_view * view_from_world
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
}
