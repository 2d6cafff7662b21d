//! What the caller asks of one drawn frame beyond the scene: the camera's matrix, where the
//! picture sits, the background, the light, the grid and the shadows; and the uniform block
//! every stage shader reads (`Globals` in `shaders/common.wgsl`).

use glam::Mat4;
use shared::look::Lights;

pub use crate::draw_plan::ContactShadow;
use crate::stage_look::Look;

/// Which way a target's rows run as wgpu's backend fills it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RowOrder {
    /// Row 0 is the picture's top: every texture, a WebGPU canvas.
    #[default]
    TopDown,
    /// Row 0 is the picture's bottom: a WebGL2 canvas's own framebuffer drawn into directly.
    /// wgpu's GL backend draws its textures upside down (and blits them back over when it
    /// presents one); into the canvas's framebuffer the stage must turn the picture itself.
    BottomUp,
}

/// How a frame is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct StageView {
    /// Stage space to clip space (mirrored already when `mirror`).
    pub clip_from_world: Mat4,
    /// Left and right exchanged: the winding of every triangle turns over with it.
    pub mirror: bool,
    /// Where the picture goes on the target, pixels from the top left: `[x, y, width, height]`;
    /// the rest is black (letterbox, safe area).
    pub viewport: [f32; 4],
    /// Linear RGB at the top and the bottom of the picture.
    pub background: [[f32; 3]; 2],
    /// Key, fill, ambient.
    pub lights: Lights,
    /// The floor grid.
    pub grid: bool,
    /// Soft shadows on the floor.
    pub shadows: Vec<ContactShadow>,
}

impl StageView {
    /// How `look` draws on a target of `size` pixels, with these shadows: its camera (mirrored
    /// if it is) for the picture inside the letterbox and safe area.
    pub fn from_look(look: &Look, size: (u32, u32), shadows: Vec<ContactShadow>) -> Self {
        let viewport = look.framing.viewport(size.0, size.1);
        Self {
            clip_from_world: look
                .camera
                .clip_from_world_mirrored(viewport[2] / viewport[3].max(1.0), look.mirror),
            mirror: look.mirror,
            viewport,
            background: look.background,
            lights: look.lights,
            grid: look.grid,
            shadows,
        }
    }

    /// The stage's view since the start for a target of this size: the front camera, the
    /// blue-black background, the one light, the grid, no shadows.
    pub fn plain(clip_from_world: Mat4, (width, height): (u32, u32)) -> Self {
        let background = shared::look::Background::default();
        let linear = |c: [u8; 3]| c.map(shared::look::linear_from_srgb);
        Self {
            clip_from_world,
            mirror: false,
            viewport: [0.0, 0.0, width as f32, height as f32],
            background: [linear(background.top), linear(background.bottom)],
            lights: Lights::default(),
            grid: true,
            shadows: Vec::new(),
        }
    }
}

/// The uniform block every stage shader reads (`Globals` in `shaders/common.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Globals {
    /// Stage space to clip space.
    pub clip_from_world: [[f32; 4]; 4],
    /// xyz: toward the key light, stage space; w: its intensity.
    pub key_light: [f32; 4],
    /// xyz: toward the fill light; w: its intensity.
    pub fill_light: [f32; 4],
    /// rgb: the background at the picture's top (linear); a: the ambient light.
    pub background_top: [f32; 4],
    /// rgb: at its bottom; a: 1 when the target is not sRGB and the shaders must encode.
    pub background_bottom: [f32; 4],
    /// The picture on the target, pixels: x, y, width, height.
    pub viewport: [f32; 4],
}

impl Globals {
    /// The block for `view` on a target that is sRGB or not.
    pub fn new(view: &StageView, encode_srgb: bool) -> Self {
        let light = |l: shared::look::Light| {
            let [x, y, z] = l.toward_light();
            [x, y, z, l.intensity]
        };
        let [top, bottom] = view.background;
        Self {
            clip_from_world: view.clip_from_world.to_cols_array_2d(),
            key_light: light(view.lights.key),
            fill_light: light(view.lights.fill),
            background_top: [top[0], top[1], top[2], view.lights.ambient],
            background_bottom: [
                bottom[0],
                bottom[1],
                bottom[2],
                if encode_srgb { 1.0 } else { 0.0 },
            ],
            viewport: view.viewport,
        }
    }

    /// The block for a target of `target_height` pixels whose rows run `rows`: on a bottom-up
    /// one, clip space turned upside down and the picture's top edge measured from the bottom,
    /// its height negative (the background's gradient runs from that edge, downwards).
    pub fn with_rows(mut self, rows: RowOrder, target_height: f32) -> Self {
        if rows == RowOrder::BottomUp {
            let clip_from_world = Mat4::from_cols_array_2d(&self.clip_from_world);
            let upside_down = Mat4::from_scale(glam::Vec3::new(1.0, -1.0, 1.0));
            self.clip_from_world = (upside_down * clip_from_world).to_cols_array_2d();
            let [x, y, w, h] = self.viewport;
            self.viewport = [x, target_height - y, w, -h];
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_block_is_laid_out_as_the_shaders_read_it() {
        // A mat4x4 and five vec4s, no padding: WGSL's uniform layout for `Globals`.
        assert_eq!(size_of::<Globals>(), 64 + 5 * 16);
        let view = StageView::plain(Mat4::IDENTITY, (640, 480));
        let globals = Globals::new(&view, true);
        assert_eq!(globals.viewport, [0.0, 0.0, 640.0, 480.0]);
        assert_eq!(globals.background_bottom[3], 1.0);
        assert!((globals.background_top[3] - 0.35).abs() < 1e-6);
    }

    #[test]
    fn a_bottom_up_target_turns_clip_space_and_the_picture_edge_over() {
        let clip_from_world = Mat4::from_translation(glam::Vec3::new(0.1, 0.2, 0.3));
        let mut view = StageView::plain(clip_from_world, (640, 480));
        view.viewport = [10.0, 40.0, 600.0, 400.0];
        let top_down = Globals::new(&view, true);
        assert_eq!(top_down.with_rows(RowOrder::TopDown, 480.0), top_down);
        let bottom_up = top_down.with_rows(RowOrder::BottomUp, 480.0);
        // The picture's top edge is 40 px below the target's top: 440 px above its bottom.
        assert_eq!(bottom_up.viewport, [10.0, 440.0, 600.0, -400.0]);
        let point = glam::Vec4::new(1.0, 2.0, 3.0, 1.0);
        let turned = Mat4::from_cols_array_2d(&bottom_up.clip_from_world) * point;
        let plain = clip_from_world * point;
        assert_eq!(turned, glam::Vec4::new(plain.x, -plain.y, plain.z, plain.w));
    }
}
