//! The show's looks rendered offscreen on lavapipe through the stage's own `StageRenderer`,
//! `Look` and `SlotDraw` (what the stage page and the film use), each compared with its
//! reference in `tests/reference/` at the tolerance of the mannequin's render: a gradient with
//! a key and a fill light and a contact shadow, a flat (orthographic) and a mirrored camera, a
//! scaled and tinted avatar. Beside each reference, what must hold whatever it shows: the
//! mirror is the plain picture flipped, the flat view keeps sizes, the scaled avatar is
//! smaller and the tint its colour.
//!
//! To accept a deliberate change: `KEHASTUS_UPDATE_REFERENCE=1 cargo test render_looks`.

use glam::{Mat4, Vec3};
use image::RgbaImage;
use shared::avatar::mannequin::{SLOT_COLORS, mannequin_glb};
use shared::avatar::model::AvatarModel;
use shared::look::{Background, FramingPreset, Light, Lights, StageOutput};
use shared::show::ShowState;
use web::draw_plan::SlotDraw;
use web::render::StageView;
use web::stage_look::{Look, TargetLook};

use crate::render::{SIZE, lavapipe, matches_reference, pose, render_look};

/// The mannequin's hips in [`pose`].
const HIPS_M: Vec3 = Vec3::new(0.0, 0.95, -2.0);

/// The figure framed closer than the show's presets (the picture is 160 × 120).
fn output(framing: FramingPreset) -> StageOutput {
    let mut output = StageOutput::named("main");
    output.framing = framing.framing();
    if framing == FramingPreset::Front {
        output.framing.eye_m = [0.6, 1.4, 1.2];
        output.framing.target_m = [0.0, 0.8, -2.0];
    } else {
        output.framing.eye_m = [0.0, 1.0, 6.0];
        output.framing.target_m = [0.0, 1.0, -2.0];
    }
    output
}

/// Renders the mannequin in slot 1 as `show`'s main output shows it; returns the image and
/// what the slot drew.
fn render_show(
    device: wgpu::Device,
    queue: wgpu::Queue,
    show: &ShowState,
) -> anyhow::Result<RgbaImage> {
    let model = AvatarModel::load(&mannequin_glb([0.5; 3]), &|_| None)?;
    let (main, _) = show.stage_outputs.for_page("main");
    let look = Look::reached(&TargetLook::of(show, &main));
    let drawn = SlotDraw::avatar(0, look.slots[0], 1.0);
    let shadows = drawn.shadow(HIPS_M, look.shadows).into_iter().collect();
    let stage_view = StageView::from_look(&look, SIZE, shadows);
    let stage_from_performer: Mat4 = drawn.stage_from_performer(HIPS_M);
    render_look(device, queue, &model, false, &pose(), &stage_view, &|_| {
        (stage_from_performer, drawn.tinted(SLOT_COLORS[0]))
    })
}

/// The pixels that are the red mannequin: their count and bounding box.
fn red_figure(image: &RgbaImage) -> (usize, [u32; 4]) {
    let mut count = 0;
    let mut bounds = [u32::MAX, u32::MAX, 0, 0];
    for (x, y, p) in image.enumerate_pixels() {
        let [r, g, b, _] = p.0.map(i16::from);
        if r > 60 && r > g + 30 && r > b + 30 {
            count += 1;
            bounds = [
                bounds[0].min(x),
                bounds[1].min(y),
                bounds[2].max(x),
                bounds[3].max(y),
            ];
        }
    }
    (count, bounds)
}

fn show_with(output: StageOutput) -> ShowState {
    let mut show = ShowState::default();
    assert_eq!(show.stage_outputs.set(output), Ok(()));
    show
}

#[tokio::test]
async fn a_lit_gradient_with_a_contact_shadow_renders_as_the_reference() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, adapter)) = lavapipe().await? else {
        return Ok(());
    };
    let mut lit = output(FramingPreset::Front);
    // From higher up, so that the floor (and the shadow on it) is seen.
    lit.framing.eye_m = [0.6, 2.6, 1.0];
    lit.framing.target_m = [0.0, 0.6, -2.0];
    lit.background = Background {
        top: [40, 70, 140],
        bottom: [200, 170, 120],
    };
    lit.lights = Lights {
        key: Light {
            azimuth_deg: 60.0,
            elevation_deg: 40.0,
            intensity: 0.9,
        },
        fill: Light {
            azimuth_deg: -70.0,
            elevation_deg: 10.0,
            intensity: 0.35,
        },
        ambient: 0.15,
    };
    lit.shadows = true;
    let image = render_show(device, queue, &show_with(lit))?;
    // The gradient: blue at the top, sand at the bottom, whatever the reference says.
    let top = image.get_pixel(2, 2).0;
    let bottom = image.get_pixel(2, SIZE.1 - 3).0;
    assert!(
        top[2] > top[0] + 40 && bottom[0] > bottom[2] + 30,
        "{top:?} {bottom:?}"
    );
    // The shadow: around the feet the background is darker than at the picture's edge on the
    // same row.
    let (count, [left, _, right, feet_y]) = red_figure(&image);
    assert!(count > 300, "only {count} avatar pixels");
    let luma = |p: [u8; 4]| i32::from(p[0]) + i32::from(p[1]) + i32::from(p[2]);
    let is_red = |p: [u8; 4]| {
        let [r, g, b, _] = p.map(i16::from);
        r > 60 && r > g + 30 && r > b + 30
    };
    let mut shaded = 0;
    for y in feet_y.saturating_sub(6)..=(feet_y + 6).min(SIZE.1 - 1) {
        let edge = luma(image.get_pixel(1, y).0);
        for x in left.saturating_sub(8)..(right + 8).min(SIZE.0) {
            let p = image.get_pixel(x, y).0;
            if !is_red(p) && luma(p) < edge - 40 {
                shaded += 1;
            }
        }
    }
    assert!(shaded >= 40, "only {shaded} shaded pixels around the feet");
    println!("contact shadow: {shaded} darkened background pixels around the feet");
    matches_reference(&image, "look-lit-shadowed.png", &adapter)
}

#[tokio::test]
async fn a_flat_and_a_mirrored_camera_render_as_their_references() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, adapter)) = lavapipe().await? else {
        return Ok(());
    };
    // Flat: the figure the same size seen from 4 m or 12 m away.
    let flat = output(FramingPreset::Flat);
    let near = render_show(device.clone(), queue.clone(), &show_with(flat))?;
    let mut far_output = output(FramingPreset::Flat);
    far_output.framing.eye_m[2] = 10.0;
    let far = render_show(device.clone(), queue.clone(), &show_with(far_output))?;
    let (_, [_, near_top, _, near_bottom]) = red_figure(&near);
    let (_, [_, far_top, _, far_bottom]) = red_figure(&far);
    assert!(
        (near_bottom - near_top).abs_diff(far_bottom - far_top) <= 1,
        "a flat view changed size with distance: {near_top}..{near_bottom} against {far_top}..{far_bottom}"
    );
    println!(
        "flat camera: the figure {} px tall from 4 m, {} px from 12 m",
        near_bottom - near_top,
        far_bottom - far_top
    );
    matches_reference(&near, "look-flat.png", &adapter)?;

    // Mirrored: the plain picture flipped left to right (off-centre camera, so it differs).
    let plain = render_show(
        device.clone(),
        queue.clone(),
        &show_with(output(FramingPreset::Front)),
    )?;
    let mut mirrored_output = output(FramingPreset::Front);
    mirrored_output.framing.mirror = true;
    let mirrored = render_show(device, queue, &show_with(mirrored_output))?;
    let flipped = image::imageops::flip_horizontal(&plain);
    let differing = mirrored
        .pixels()
        .zip(flipped.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0).any(|(x, y)| x.abs_diff(y) > 24))
        .count();
    let changed = mirrored
        .pixels()
        .zip(plain.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0).any(|(x, y)| x.abs_diff(y) > 24))
        .count();
    assert!(
        differing * 100 <= (SIZE.0 * SIZE.1) as usize && changed > 300,
        "mirrored against the plain picture flipped: {differing} pixels differ; against it unflipped {changed}"
    );
    println!(
        "mirrored camera: {differing} pixels differ from the plain picture flipped, {changed} from it unflipped"
    );
    matches_reference(&mirrored, "look-mirrored.png", &adapter)
}

#[tokio::test]
async fn a_scaled_and_tinted_avatar_renders_as_the_reference() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, adapter)) = lavapipe().await? else {
        return Ok(());
    };
    let plain_show = show_with(output(FramingPreset::Front));
    let plain = render_show(device.clone(), queue.clone(), &plain_show)?;
    let mut child = plain_show.clone();
    child.slots[0].look.scale = 0.6;
    // Tinted toward magenta: the red stays, any green goes.
    child.slots[0].look.tint = [255, 40, 255];
    let small = render_show(device, queue, &child)?;
    let (plain_count, [_, plain_top, _, plain_bottom]) = red_figure(&plain);
    let (small_count, [_, small_top, _, small_bottom]) = red_figure(&small);
    let ratio = f64::from(small_bottom - small_top) / f64::from(plain_bottom - plain_top);
    assert!(
        (0.45..0.75).contains(&ratio) && small_count < plain_count,
        "scaled 0.6: {ratio:.2} of the height, {small_count} pixels against {plain_count}"
    );
    // Its feet stay on the floor: the bottom moves by at most a few pixels.
    assert!(
        plain_bottom.abs_diff(small_bottom) <= 4,
        "{plain_bottom} against {small_bottom}"
    );
    println!(
        "scale 0.6: {ratio:.2} of the plain height, feet {plain_bottom} → {small_bottom} px, {small_count} pixels against {plain_count}"
    );
    matches_reference(&small, "look-scaled-tinted.png", &adapter)
}
