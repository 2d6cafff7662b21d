//! A model's crossfade drawn offscreen on lavapipe through the stage's `StageRenderer`: a blue
//! mannequin leaving and a red one coming in, at the same place, in the same pose. Halfway each
//! covers half of the figure and together they cover it once (the screen door's two halves are
//! each other's complement); at the start only the old one is seen, at the end only the new.

use image::RgbaImage;
use shared::avatar::mannequin::mannequin_glb;
use shared::avatar::model::AvatarModel;
use web::model_fade::Dissolve;
use web::render::{OFFSCREEN_FORMAT, PosedMesh, StageRenderer, StageView};
use web::scene::SceneDraw;

use crate::render::{SIZE, lavapipe, pose};

const RED: [f32; 3] = [0.8, 0.1, 0.1];
const BLUE: [f32; 3] = [0.1, 0.2, 0.9];

/// The two mannequins, the red one `In(t)` and the blue one `Out(t)`.
fn render_crossfade(renderer: &mut StageRenderer, model: &AvatarModel, t: f32) -> RgbaImage {
    let target = renderer.offscreen_target();
    let view = target.create_view(&wgpu::TextureViewDescriptor::default());
    let camera = web::camera::StageCamera {
        eye_m: glam::Vec3::new(0.0, 1.3, 0.6),
        target_m: glam::Vec3::new(0.0, 0.95, -2.0),
        projection: web::camera::CameraProjection::Perspective {
            fov_y_rad: 45f32.to_radians(),
        },
    };
    let stage_view = StageView::plain(camera.clip_from_world(SIZE.0 as f32 / SIZE.1 as f32), SIZE);
    let meshes = renderer.upload_meshes(&model.meshes, &[]);
    let palettes = model.palettes(&pose(), 0.9);
    let mut posed = Vec::new();
    for (color, dissolve) in [(RED, Dissolve::In(t)), (BLUE, Dissolve::Out(t))] {
        for (palette, mesh) in palettes.iter().zip(&meshes) {
            posed.push(PosedMesh {
                mesh: *mesh,
                palette: palette.clone(),
                color,
                visibility: 1.0,
                dissolve,
            });
        }
    }
    let avatars: Vec<_> = posed.iter().map(PosedMesh::draw).collect();
    renderer.draw(&view, &stage_view, &SceneDraw::default(), &[], &avatars);
    for mesh in meshes {
        renderer.release_mesh(mesh);
    }
    let pixels = renderer.read_pixels(&target).unwrap_or_default();
    RgbaImage::from_raw(SIZE.0, SIZE.1, pixels).unwrap_or_default()
}

/// Pixels mostly red and mostly blue.
fn red_and_blue(image: &RgbaImage) -> (usize, usize) {
    let dominant = |p: &image::Rgba<u8>, c: usize| {
        let [r, g, b, _] = p.0.map(i16::from);
        let channels = [r, g, b];
        (0..3).all(|i| i == c || channels[c] > channels[i] + 40)
    };
    let red = image.pixels().filter(|p| dominant(p, 0)).count();
    let blue = image.pixels().filter(|p| dominant(p, 2)).count();
    (red, blue)
}

#[tokio::test]
async fn a_crossfade_covers_the_figure_once_half_by_each_model() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, _)) = lavapipe().await? else {
        return Ok(());
    };
    let model = AvatarModel::load(&mannequin_glb([1.0; 3]), &|_| None)?;
    let mut renderer = StageRenderer::new(device, queue, OFFSCREEN_FORMAT, SIZE);
    let (start_red, start_blue) = red_and_blue(&render_crossfade(&mut renderer, &model, 0.0));
    let (half_red, half_blue) = red_and_blue(&render_crossfade(&mut renderer, &model, 0.5));
    let (end_red, end_blue) = red_and_blue(&render_crossfade(&mut renderer, &model, 1.0));
    println!(
        "crossfade: start {start_red} red / {start_blue} blue, halfway {half_red} / {half_blue}, end {end_red} / {end_blue} pixels"
    );
    assert!(
        start_red == 0 && start_blue > 400,
        "start: {start_red} red, {start_blue} blue"
    );
    assert!(
        end_blue == 0 && end_red.abs_diff(start_blue) * 50 < start_blue,
        "end: {end_red} red"
    );
    let whole = start_blue;
    // Halfway: each about half, and together the whole figure once.
    for half in [half_red, half_blue] {
        assert!(
            (whole * 2 / 5..=whole * 3 / 5).contains(&half),
            "{half} of {whole}"
        );
    }
    assert!(
        (half_red + half_blue).abs_diff(whole) * 50 < whole,
        "halfway the two cover {} pixels of a {whole}-pixel figure",
        half_red + half_blue
    );
    Ok(())
}
