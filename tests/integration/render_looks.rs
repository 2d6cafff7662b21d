//! The show's looks rendered offscreen on lavapipe through the stage's own `StageRenderer`,
//! `Look` and `SlotDraw` (what the stage page and the film use), each compared with its
//! reference in `tests/reference/` at the tolerance of the mannequin's render: a gradient with
//! a key and a fill light and a contact shadow, a set (the built-in studio) lit and shadowed, a
//! flat (orthographic) and a mirrored camera, a scaled and tinted avatar. Beside each reference, what must hold whatever it shows: the
//! mirror is the plain picture flipped, the flat view keeps sizes, the scaled avatar is
//! smaller and the tint its colour.
//!
//! To accept a deliberate change: `KEHASTUS_UPDATE_REFERENCE=1 cargo test render_looks`.

use glam::{Mat4, Vec3};
use image::RgbaImage;
use shared::avatar::mannequin::{SLOT_COLORS, mannequin_glb};
use shared::avatar::model::AvatarModel;
use shared::avatar::scenery::SetScene;
use shared::avatar::studio_set::{STUDIO_SET_NAME, studio_set_glb};
use shared::look::{Background, FramingPreset, Light, Lights, StageOutput};
use shared::show::ShowState;
use web::draw_plan::SlotDraw;
use web::render::{RowOrder, StageView};
use web::stage_look::{Look, TargetLook};

use crate::render::{SIZE, differing_pixels, lavapipe, matches_reference, pose, render_look};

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

/// Renders the mannequin in slot 1 as `show`'s main output shows it.
fn render_show(
    device: wgpu::Device,
    queue: wgpu::Queue,
    show: &ShowState,
) -> anyhow::Result<RgbaImage> {
    render_show_into(device, queue, show, RowOrder::TopDown)
}

/// The same into a target whose rows run `rows` (the image in the target's memory order).
fn render_show_into(
    device: wgpu::Device,
    queue: wgpu::Queue,
    show: &ShowState,
    rows: RowOrder,
) -> anyhow::Result<RgbaImage> {
    let model = AvatarModel::load(&mannequin_glb([0.5; 3]), &|_| None)?;
    let (main, _) = show.stage_outputs.for_page("main");
    let look = Look::reached(&TargetLook::of(show, &main));
    let drawn = SlotDraw::avatar(0, look.slots[0], 1.0);
    let shadows = drawn.shadow(HIPS_M, look.shadows).into_iter().collect();
    let stage_view = StageView::from_look(&look, SIZE, shadows);
    let stage_from_performer: Mat4 = drawn.stage_from_performer(HIPS_M);
    // The one set these tests know, read from its GLB as the stage reads a library file.
    let set = match look.set.as_deref() {
        None => None,
        Some(STUDIO_SET_NAME) => Some(SetScene::load(&studio_set_glb(), &|_| None)?),
        Some(other) => anyhow::bail!("no test set {other}"),
    };
    render_look(
        device,
        queue,
        &model,
        false,
        &pose(),
        &stage_view,
        rows,
        set.as_ref(),
        &|_| (stage_from_performer, drawn.tinted(SLOT_COLORS[0])),
    )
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
async fn a_set_with_lights_and_a_shadow_renders_as_the_reference() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, adapter)) = lavapipe().await? else {
        return Ok(());
    };
    let mut bare = StageOutput::named("main");
    // Wide enough for the wall, the table and the tree around the figure.
    bare.framing.eye_m = [0.3, 1.7, 1.6];
    bare.framing.target_m = [0.0, 1.0, -3.5];
    bare.framing.projection = shared::look::Projection::Perspective { fov_y_deg: 62.0 };
    // A pale sky, so that every pixel of the dark set tells.
    bare.background = Background {
        top: [210, 220, 235],
        bottom: [190, 200, 215],
    };
    bare.lights.key = Light {
        azimuth_deg: 40.0,
        elevation_deg: 45.0,
        intensity: 1.0,
    };
    bare.shadows = true;
    let dressed = StageOutput {
        set: Some(STUDIO_SET_NAME.to_owned()),
        ..bare.clone()
    };
    let without = render_show(device.clone(), queue.clone(), &show_with(bare))?;
    let image = render_show(device, queue, &show_with(dressed))?;
    let luma = |p: [u8; 4]| i32::from(p[0]) + i32::from(p[1]) + i32::from(p[2]);
    // The set hides the pale sky: most of the picture is darker with it than without.
    let darker = image
        .pixels()
        .zip(without.pixels())
        .filter(|(a, b)| luma(a.0) + 90 < luma(b.0))
        .count();
    let share = darker as f64 / f64::from(SIZE.0 * SIZE.1);
    assert!(
        share > 0.6,
        "the set covers only {:.0} % of the picture",
        share * 100.0
    );
    // The figure stands in front of it, the same size (counted where it stands without the
    // set: the table's wood is reddish too).
    let (count_without, [left, top, right, feet_y]) = red_figure(&without);
    let figure = image::imageops::crop_imm(&image, left, top, right - left + 1, feet_y - top + 1);
    let (count, _) = red_figure(&figure.to_image());
    assert!(
        count > 200 && count.abs_diff(count_without) * 10 < count_without,
        "{count} figure pixels in the set against {count_without} without"
    );
    // The shadow falls on the set's floor: around the feet the floor is darker than the floor
    // beside the figure on the same row.
    let is_red = |p: [u8; 4]| {
        let [r, g, b, _] = p.map(i16::from);
        r > 60 && r > g + 30 && r > b + 30
    };
    let mut shaded = 0;
    for y in feet_y.saturating_sub(3)..=(feet_y + 3).min(SIZE.1 - 1) {
        let beside = luma(image.get_pixel((right + 30).min(SIZE.0 - 1), y).0);
        for x in left.saturating_sub(6)..(right + 6).min(SIZE.0) {
            let p = image.get_pixel(x, y).0;
            if !is_red(p) && luma(p) * 10 < beside * 8 {
                shaded += 1;
            }
        }
    }
    assert!(
        shaded >= 10,
        "only {shaded} shaded floor pixels around the feet"
    );
    println!(
        "set: {:.0} % of the picture is the set, {count} figure pixels ({count_without} without), {shaded} shaded floor pixels around the feet",
        share * 100.0
    );
    matches_reference(&image, "look-set.png", &adapter)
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
    let differing = differing_pixels(&mirrored, &flipped);
    let changed = differing_pixels(&mirrored, &plain);
    assert!(
        differing * 100 <= (SIZE.0 * SIZE.1) as usize && changed > 300,
        "mirrored against the plain picture flipped: {differing} pixels differ; against it unflipped {changed}"
    );
    println!(
        "mirrored camera: {differing} pixels differ from the plain picture flipped, {changed} from it unflipped"
    );
    matches_reference(&mirrored, "look-mirrored.png", &adapter)
}

/// WebGL2's canvas framebuffer is drawn into bottom-up: the same look there must be the plain
/// picture upside down, gradient, letterbox, lights, shadow and mirror included.
#[tokio::test]
async fn a_bottom_up_target_holds_the_picture_upside_down() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, _)) = lavapipe().await? else {
        return Ok(());
    };
    let mut look = output(FramingPreset::Front);
    look.framing.mirror = true;
    // Letterboxed: the picture narrower than the target, so its viewport is not all of it.
    look.framing.aspect = Some(1.0);
    look.background = Background {
        top: [30, 40, 90],
        bottom: [200, 120, 80],
    };
    look.shadows = true;
    look.set = Some(STUDIO_SET_NAME.to_owned());
    let show = show_with(look);
    let top_down = render_show_into(device.clone(), queue.clone(), &show, RowOrder::TopDown)?;
    let bottom_up = render_show_into(device, queue, &show, RowOrder::BottomUp)?;
    let turned = image::imageops::flip_vertical(&bottom_up);
    let differing = differing_pixels(&turned, &top_down);
    let unturned = differing_pixels(&bottom_up, &top_down);
    if differing * 100 > (SIZE.0 * SIZE.1) as usize {
        let dir = integration_tests::test_output_dir();
        top_down.save(dir.join("rows-top-down.png"))?;
        turned.save(dir.join("rows-bottom-up-turned.png"))?;
    }
    assert!(
        differing * 100 <= (SIZE.0 * SIZE.1) as usize && unturned > 1000,
        "bottom-up, turned over: {differing} pixels differ from the top-down picture; not turned {unturned}"
    );
    println!(
        "bottom-up target: {differing} pixels differ from the top-down picture once turned over, {unturned} before"
    );
    Ok(())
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
