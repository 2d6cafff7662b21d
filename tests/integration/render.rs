//! An offscreen render of the posed default avatar on lavapipe (Mesa's CPU Vulkan), through the
//! same `StageRenderer` the stage page uses, compared with a small reference image in
//! `tests/reference/`. Skips with a message when no Vulkan adapter is there, unless
//! `KEHASTUS_REQUIRE_GPU=1` (set by `cargo xtask test`, which installs mesa-vulkan-drivers).
//!
//! To accept a deliberate change of the picture: `KEHASTUS_UPDATE_REFERENCE=1 cargo test render`.

use std::f32::consts::PI;

use glam::{Quat, Vec3};
use image::RgbaImage;
use integration_tests::{repo_root, test_output_dir};
use shared::avatar::mannequin::{SLOT_COLORS, mannequin_glb};
use shared::avatar::model::AvatarModel;
use shared::avatar::scenery::SetScene;
use shared::humanoid::{HandShape, HumanoidBone, HumanoidPose};
use web::camera::StageCamera;
use web::render::{AvatarDraw, OFFSCREEN_FORMAT, RowOrder, StageRenderer, StageView};
use web::scene::SceneDraw;

pub(crate) const SIZE: (u32, u32) = (160, 120);
/// A pixel differs when a channel is off by more than this (lavapipe versions round differently).
const CHANNEL_TOLERANCE: u8 = 24;
/// The render matches when at most this share of its pixels differ.
const MAX_DIFFERING: f64 = 0.01;

pub(crate) async fn lavapipe() -> anyhow::Result<Option<(wgpu::Device, wgpu::Queue, String)>> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let adapter = match instance
        .request_adapter(&wgpu::RequestAdapterOptions::default())
        .await
    {
        Ok(adapter) => adapter,
        Err(err) => {
            let required = std::env::var("KEHASTUS_REQUIRE_GPU").is_ok_and(|v| v == "1");
            anyhow::ensure!(
                !required,
                "the render test must run, but there is no Vulkan adapter: {err}"
            );
            eprintln!(
                "skipping the offscreen render: no Vulkan adapter ({err}); apt-get install mesa-vulkan-drivers"
            );
            return Ok(None);
        }
    };
    let name = adapter.get_info().name;
    let (device, queue) = adapter
        .request_device(&wgpu::DeviceDescriptor {
            label: Some("render test"),
            // What the stage asks of a browser: WebGL2's limits.
            required_limits: wgpu::Limits::downlevel_webgl2_defaults(),
            ..Default::default()
        })
        .await?;
    Ok(Some((device, queue, name)))
}

/// The mannequin facing the audience, its left arm lowered 60° and its right forearm raised.
pub(crate) fn pose() -> HumanoidPose {
    let mut pose = HumanoidPose::rest(Vec3::new(0.0, 0.95, -2.0));
    let down = Quat::from_rotation_z(-PI / 3.0);
    for bone in [
        HumanoidBone::LeftUpperArm,
        HumanoidBone::LeftLowerArm,
        HumanoidBone::LeftHand,
    ] {
        pose.bone_rotations[bone.index()] = down;
    }
    let up = Quat::from_rotation_z(-PI / 2.0);
    for bone in [HumanoidBone::RightLowerArm, HumanoidBone::RightHand] {
        pose.bone_rotations[bone.index()] = up;
    }
    pose
}

/// The camera of the reference picture: the whole figure.
fn full_figure() -> StageCamera {
    StageCamera {
        eye_m: Vec3::new(0.0, 1.3, 0.6),
        target_m: Vec3::new(0.0, 0.95, -2.0),
        projection: web::camera::CameraProjection::Perspective {
            fov_y_rad: 45f32.to_radians(),
        },
    }
}

/// Renders `model` posed, in `color` times its own textures if `textured`.
fn render(
    device: wgpu::Device,
    queue: wgpu::Queue,
    model: &AvatarModel,
    textured: bool,
    color: [f32; 3],
) -> anyhow::Result<RgbaImage> {
    render_posed(
        device,
        queue,
        model,
        textured,
        color,
        &pose(),
        &full_figure(),
    )
}

/// Renders `model` in `pose`, seen by `camera`.
fn render_posed(
    device: wgpu::Device,
    queue: wgpu::Queue,
    model: &AvatarModel,
    textured: bool,
    color: [f32; 3],
    pose: &HumanoidPose,
    camera: &StageCamera,
) -> anyhow::Result<RgbaImage> {
    let aspect = SIZE.0 as f32 / SIZE.1 as f32;
    let stage_view = StageView::plain(camera.clip_from_world(aspect), SIZE);
    render_look(
        device,
        queue,
        model,
        textured,
        pose,
        &stage_view,
        RowOrder::TopDown,
        None,
        &|_| (glam::Mat4::IDENTITY, color),
    )
}

/// Renders `model` in `pose` as `stage_view` asks into a target whose rows run `rows`, in
/// `set` (all of it seen), each mesh placed and coloured by `place` (given the mesh's base
/// colour). The image is the target's rows in memory order.
#[expect(
    clippy::too_many_arguments,
    reason = "a test helper: each argument is one thing the picture is of"
)]
pub(crate) fn render_look(
    device: wgpu::Device,
    queue: wgpu::Queue,
    model: &AvatarModel,
    textured: bool,
    pose: &HumanoidPose,
    stage_view: &StageView,
    rows: RowOrder,
    set: Option<&SetScene>,
    place: &dyn Fn([f32; 3]) -> (glam::Mat4, [f32; 3]),
) -> anyhow::Result<RgbaImage> {
    let mut renderer = StageRenderer::new(device, queue, OFFSCREEN_FORMAT, SIZE);
    renderer.set_row_order(rows);
    let target = renderer.offscreen_target();
    let view = target.create_view(&wgpu::TextureViewDescriptor::default());

    // Natively the loader decodes textures (feature decode-textures).
    let textures: Vec<_> = model
        .textures
        .iter()
        .filter_map(shared::avatar::texture::TextureData::rgba)
        .map(|t| renderer.upload_texture(t))
        .collect();
    let meshes: Vec<_> = model
        .meshes
        .iter()
        .map(|m| {
            let texture = m
                .texture
                .filter(|_| textured)
                .and_then(|t| textures.get(t).copied());
            renderer.upload_mesh(m, texture)
        })
        .collect();
    let placed: Vec<(Vec<glam::Mat4>, [f32; 3])> = model
        .palettes(pose, 0.9)
        .into_iter()
        .zip(&model.meshes)
        .map(|(palette, mesh)| {
            let [r, g, b, _] = mesh.base_color;
            let (stage_from_performer, color) = place([r, g, b]);
            let palette = palette.iter().map(|m| stage_from_performer * *m).collect();
            (palette, color)
        })
        .collect();
    let avatars: Vec<AvatarDraw<'_>> = placed
        .iter()
        .zip(&meshes)
        .map(|((palette, color), mesh)| AvatarDraw {
            mesh: *mesh,
            palette,
            color: *color,
            visibility: 1.0,
            dissolve: web::render::Dissolve::Whole,
        })
        .collect();
    let set_meshes = set
        .map(|set| renderer.upload_meshes(&set.meshes, &[]))
        .unwrap_or_default();
    let scenery = set
        .map(|set| web::render::scenery_draws(set, &set_meshes, 1.0))
        .unwrap_or_default();
    renderer.draw(&view, stage_view, &SceneDraw::default(), &scenery, &avatars);

    let pixels = renderer
        .read_pixels(&target)
        .map_err(|err| anyhow::anyhow!(err))?;
    RgbaImage::from_raw(SIZE.0, SIZE.1, pixels).ok_or_else(|| anyhow::anyhow!("bad image size"))
}

#[tokio::test]
async fn the_posed_default_avatar_renders_as_the_reference() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, adapter)) = lavapipe().await? else {
        return Ok(());
    };
    let model = AvatarModel::load(&mannequin_glb([0.5; 3]), &|_| None)?;
    let image = render(device, queue, &model, false, SLOT_COLORS[0])?;
    // Whatever the reference says: the avatar is there, in its colour, standing up.
    let red: Vec<(u32, u32)> = image
        .enumerate_pixels()
        .filter(|(_, _, p)| {
            let [r, g, b, _] = p.0.map(i16::from);
            r > 90 && r > g + 40 && r > b + 40
        })
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(
        red.len() > 400,
        "only {} avatar pixels on {adapter}",
        red.len()
    );
    let (xs, ys): (Vec<u32>, Vec<u32>) = red.iter().copied().unzip();
    let width = xs.iter().max().unwrap_or(&0) - xs.iter().min().unwrap_or(&0);
    let height = ys.iter().max().unwrap_or(&0) - ys.iter().min().unwrap_or(&0);
    assert!(
        height > width,
        "{width}×{height}: not a standing figure with a lowered arm"
    );

    matches_reference(&image, "render-mannequin.png", &adapter)
}

/// Checks `image` against `tests/reference/{name}` (written instead with
/// `KEHASTUS_UPDATE_REFERENCE=1`); the render itself is in `target/test-output/{name}`.
/// How many pixels of `a` and `b` (one size) differ by more than [`CHANNEL_TOLERANCE`] in
/// some channel.
pub(crate) fn differing_pixels(a: &RgbaImage, b: &RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(a, b)| {
            a.0.iter()
                .zip(b.0)
                .any(|(x, y)| x.abs_diff(y) > CHANNEL_TOLERANCE)
        })
        .count()
}

pub(crate) fn matches_reference(
    image: &RgbaImage,
    name: &str,
    adapter: &str,
) -> anyhow::Result<()> {
    let out = test_output_dir().join(name);
    image.save(&out)?;
    let reference_path = repo_root().join("tests/reference").join(name);
    if std::env::var("KEHASTUS_UPDATE_REFERENCE").is_ok_and(|v| v == "1") {
        image.save(&reference_path)?;
        println!("reference written: {}", reference_path.display());
        return Ok(());
    }
    let reference = image::open(&reference_path)
        .map_err(|err| {
            anyhow::anyhow!(
                "no reference image {} ({err}); look at {} and run with KEHASTUS_UPDATE_REFERENCE=1",
                reference_path.display(),
                out.display()
            )
        })?
        .to_rgba8();
    anyhow::ensure!(
        reference.dimensions() == image.dimensions(),
        "the reference has another size"
    );
    let differing = differing_pixels(image, &reference);
    let (width, height) = image.dimensions();
    let share = differing as f64 / f64::from(width * height);
    println!(
        "{name} on {adapter}: {differing} of {} pixels differ from the reference",
        width * height
    );
    anyhow::ensure!(
        share <= MAX_DIFFERING,
        "{differing} pixels ({:.1} %) differ from {}: see {}",
        share * 100.0,
        reference_path.display(),
        out.display()
    );
    Ok(())
}

/// A closed hand makes a fist: the mannequin's raised right hand seen close up, open, closed
/// and in the Kinect's lasso (two fingers out). Screenshots in `target/test-output/`.
#[tokio::test]
async fn a_closed_hand_makes_a_fist() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let model = AvatarModel::load(&mannequin_glb([0.5; 3]), &|_| None)?;
    // The raised right forearm's hand is at about (-0.46, 1.7..1.9, -2) in this pose.
    let close_up = StageCamera {
        eye_m: Vec3::new(-0.46, 1.78, -1.55),
        target_m: Vec3::new(-0.46, 1.78, -2.0),
        projection: web::camera::CameraProjection::Perspective {
            fov_y_rad: 30f32.to_radians(),
        },
    };
    let mut images = Vec::new();
    for (name, shape) in [
        ("open", HandShape::OPEN),
        ("fist", HandShape::FIST),
        ("lasso", HandShape::LASSO),
    ] {
        let Some((device, queue, _)) = lavapipe().await? else {
            return Ok(());
        };
        let mut posed = pose();
        posed.hands = [shape; 2];
        let image = render_posed(
            device,
            queue,
            &model,
            false,
            SLOT_COLORS[0],
            &posed,
            &close_up,
        )?;
        image.save(test_output_dir().join(format!("render-hand-{name}.png")))?;
        images.push(image);
    }
    let figure = |image: &RgbaImage| -> Vec<(u32, u32)> {
        image
            .enumerate_pixels()
            .filter(|(_, _, p)| {
                let [r, g, b, _] = p.0.map(i16::from);
                r > 90 && r > g + 40 && r > b + 40
            })
            .map(|(x, y, _)| (x, y))
            .collect()
    };
    let top = |pixels: &[(u32, u32)]| pixels.iter().map(|p| p.1).min().unwrap_or(u32::MAX);
    let (open, fist, lasso) = (figure(&images[0]), figure(&images[1]), figure(&images[2]));
    // Open, the fingers reach up from the palm; closed they curl down onto it (turning
    // broadside to the camera): the hand's top comes down. The lasso's two fingers reach up
    // again.
    assert!(open.len() > 300, "only {} hand pixels", open.len());
    assert!(
        top(&fist) > top(&open) + 8,
        "the fist's top is at row {}, the open hand's at {}",
        top(&fist),
        top(&open)
    );
    assert!(top(&lasso) < top(&fist), "the lasso's fingers do not point");
    println!(
        "hand close-up: open {} px (top row {}), fist {} px (top row {}), lasso top row {}",
        open.len(),
        top(&open),
        fist.len(),
        top(&fist),
        top(&lasso)
    );
    Ok(())
}

/// A textured model (CesiumMan, a JPEG texture) drawn with its texture looks unlike the same
/// model drawn flat: the texture path (decode, upload, UVs, sampling) works on the GPU.
#[tokio::test]
async fn a_textured_model_is_drawn_with_its_texture() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let path = repo_root().join("../shared/data/avatars/CesiumMan/CesiumMan.glb");
    if !path.is_file() {
        eprintln!("skipping: {} is not there", path.display());
        return Ok(());
    }
    let model = AvatarModel::load(&std::fs::read(&path)?, &|_| None)?;
    anyhow::ensure!(!model.textures.is_empty(), "CesiumMan has no texture");
    let mut images = Vec::new();
    for textured in [false, true] {
        let Some((device, queue, _)) = lavapipe().await? else {
            return Ok(());
        };
        images.push(render(device, queue, &model, textured, [1.0; 3])?);
    }
    images[1].save(test_output_dir().join("render-cesiumman-textured.png"))?;
    images[0].save(test_output_dir().join("render-cesiumman-flat.png"))?;
    let figure: Vec<_> = images[0]
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[0] > 60) // The flat white figure, lit.
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(figure.len() > 300, "only {} figure pixels", figure.len());
    let changed = figure
        .iter()
        .filter(|&&(x, y)| {
            let (a, b) = (images[0].get_pixel(x, y).0, images[1].get_pixel(x, y).0);
            a.iter().zip(b).any(|(p, q)| p.abs_diff(q) > 30)
        })
        .count();
    // CesiumMan's texture is mostly white with green and blue bands: a fifth of the figure at
    // least must change, and saturated colour appear where the flat figure has none.
    assert!(
        changed * 5 > figure.len(),
        "the texture changed only {changed} of {} figure pixels",
        figure.len()
    );
    let saturated = |image: &RgbaImage| {
        image
            .pixels()
            .filter(|p| {
                let [r, g, b, _] = p.0.map(i16::from);
                r.max(g).max(b) - r.min(g).min(b) > 60
            })
            .count()
    };
    let (flat, textured) = (saturated(&images[0]), saturated(&images[1]));
    assert!(
        flat < 20 && textured > 200,
        "saturated pixels: flat {flat}, textured {textured}"
    );
    println!(
        "CesiumMan: the texture changed {changed} of {} figure pixels",
        figure.len()
    );
    Ok(())
}
