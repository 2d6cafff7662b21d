//! `kehastus render`: a recorded take as a film — every frame drawn offscreen by the stage's
//! own `StageRenderer` (on a GPU, or lavapipe on a machine without one) from the stage's own
//! camera, with the show's models, visibility, looks and set, written as a PNG sequence, and as a video
//! where an `ffmpeg` binary is installed. The same take, settings and driver give the same
//! pixels: nothing depends on a clock.

use std::path::{Path, PathBuf};

use shared::SLOT_COUNT;
use shared::avatar::mannequin::mannequin_glb;
use shared::avatar::model::AvatarModel;
use shared::avatar::scenery::SetScene;
use shared::show::ShowState;
use web::draw_plan::SlotDraw;
use web::render::{
    AvatarDraw, Dissolve, MeshId, OFFSCREEN_FORMAT, PosedMesh, StageRenderer, StageView,
};
use web::scene::SceneDraw;
use web::slot_pose::{Colours, Footing, pose_slot_model};
use web::stage_look::{Look, TargetLook};

use crate::export::timeline;

/// The largest film side, pixels (8K).
pub const MAX_SIDE_PX: u32 = 7680;
/// The frame rates a film may have.
pub const FPS: std::ops::RangeInclusive<u32> = 1..=120;

/// What a film is to be.
#[derive(Clone, Debug)]
pub struct FilmSettings {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Frames a second.
    pub fps: u32,
    /// The model for every slot (its name and bytes); `None`: each slot's model from the show,
    /// the mannequin in the slot's colour where it has none.
    pub model: Option<(String, Vec<u8>)>,
    /// Where the show's library models are.
    pub models_dir: PathBuf,
    /// Where the show's sets are (the main output's is drawn).
    pub sets_dir: PathBuf,
}

/// Why no film was made.
#[derive(Debug, thiserror::Error)]
pub enum FilmError {
    /// A setting out of range.
    #[error("{0}")]
    Settings(String),
    /// The take could not be read.
    #[error("cannot read the take: {0}")]
    Take(#[from] crate::take::TakeError),
    /// A model could not be loaded.
    #[error("cannot use the model {name}: {reason}")]
    Model {
        /// Which.
        name: String,
        /// Why.
        reason: String,
    },
    /// The main output's set could not be loaded.
    #[error("cannot use the set {name}: {reason}")]
    Set {
        /// Which.
        name: String,
        /// Why.
        reason: String,
    },
    /// No GPU and no lavapipe.
    #[error("no graphics adapter (install mesa-vulkan-drivers for lavapipe): {0}")]
    Adapter(String),
    /// The folder has frames in it already.
    #[error("{} has files in it already; films are never written over", .0.display())]
    NotEmpty(PathBuf),
    /// Writing failed.
    #[error("cannot write {}: {reason}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// What was made.
#[derive(Clone, Debug)]
pub struct Film {
    /// The PNG files, in order.
    pub frames: Vec<PathBuf>,
    /// The video, if ffmpeg made one.
    pub video: Option<PathBuf>,
    /// Why there is no video, if there is none.
    pub no_video: Option<String>,
    /// The adapter it was drawn on.
    pub adapter: String,
}

impl FilmSettings {
    fn validate(&self) -> Result<(), FilmError> {
        let sides = 16..=MAX_SIDE_PX;
        if !sides.contains(&self.width) || !sides.contains(&self.height) {
            return Err(FilmError::Settings(format!(
                "a film of {}×{} pixels: each side 16 to {MAX_SIDE_PX}",
                self.width, self.height
            )));
        }
        if !FPS.contains(&self.fps) {
            return Err(FilmError::Settings(format!(
                "a film at {} frames a second: choose {} to {}",
                self.fps,
                FPS.start(),
                FPS.end()
            )));
        }
        Ok(())
    }
}

/// A slot's model on the GPU: its meshes, and whose colours it is drawn in.
struct SlotModel {
    model: AvatarModel,
    meshes: Vec<MeshId>,
    colours: Colours,
}

fn load_model(name: &str, bytes: &[u8]) -> Result<AvatarModel, FilmError> {
    AvatarModel::load(bytes, &|_| None).map_err(|err| FilmError::Model {
        name: name.to_owned(),
        reason: err.to_string(),
    })
}

/// The set `name` from `dir`, read as the stage reads it.
fn load_set(dir: &Path, name: &str) -> Result<SetScene, FilmError> {
    let failed = |reason: String| FilmError::Set {
        name: name.to_owned(),
        reason,
    };
    let bytes = std::fs::read(dir.join(name)).map_err(|err| failed(err.to_string()))?;
    SetScene::load(&bytes, &|_| None).map_err(|err| failed(err.to_string()))
}

/// Uploads meshes and their (natively decoded) textures.
fn upload_meshes(
    renderer: &mut StageRenderer,
    meshes: &[shared::avatar::mesh::SkinnedMesh],
    textures: &[shared::avatar::texture::TextureData],
) -> Vec<MeshId> {
    let textures: Vec<_> = textures
        .iter()
        .map(|t| t.rgba().map(|t| renderer.upload_texture(t)))
        .collect();
    renderer.upload_meshes(meshes, &textures)
}

fn upload(renderer: &mut StageRenderer, model: AvatarModel, colours: Colours) -> SlotModel {
    let meshes = upload_meshes(renderer, &model.meshes, &model.textures);
    SlotModel {
        model,
        meshes,
        colours,
    }
}

/// Draws every frame of `take` into `out_dir` (made if missing; it must hold no files), calling
/// `progress(done, total)` after each.
pub async fn render(
    take: &Path,
    show: &ShowState,
    settings: &FilmSettings,
    out_dir: &Path,
    mut progress: impl FnMut(usize, usize),
) -> Result<Film, FilmError> {
    settings.validate()?;
    let write_error = |path: &Path, reason: String| FilmError::Write {
        path: path.to_owned(),
        reason,
    };
    if std::fs::read_dir(out_dir).is_ok_and(|mut entries| entries.next().is_some()) {
        return Err(FilmError::NotEmpty(out_dir.to_owned()));
    }
    // Every model before the first frame: a broken one stops nothing half-way.
    let mut models: Vec<(AvatarModel, Colours)> = Vec::with_capacity(SLOT_COUNT);
    for slot in &show.slots {
        models.push(match (&settings.model, &slot.model) {
            (Some((name, bytes)), _) => (load_model(name, bytes)?, Colours::Own),
            (None, Some(name)) => {
                let bytes = std::fs::read(settings.models_dir.join(name)).map_err(|err| {
                    FilmError::Model {
                        name: name.clone(),
                        reason: err.to_string(),
                    }
                })?;
                (load_model(name, &bytes)?, Colours::Own)
            }
            (None, None) => (
                load_model("mannequin", &mannequin_glb([1.0; 3]))?,
                Colours::Slot,
            ),
        });
    }
    // Drawn as the stage's main output shows the show: its framing, background, light,
    // shadows and set, each slot's look.
    let (output, _) = show.stage_outputs.for_page(shared::look::MAIN_OUTPUT);
    // A film is the picture, not one projector's share of it: the output's projection
    // (pin, warp, soft edges, masks, trim) is left out, and said to be.
    if !output.projection.is_identity() {
        tracing::info!(
            "the film shows output {}'s picture before its projection: the pin, warp, soft \
             edges, masks and trim are its projector's, not the film's",
            output.name
        );
    }
    let look = Look::reached(&TargetLook::of(show, &output));
    let set = look
        .set
        .as_deref()
        .map(|name| load_set(&settings.sets_dir, name))
        .transpose()?;
    let frames = crate::take::load_any(take)?;
    let solved = timeline::solve(&frames, show);
    let period_micros = (1e6 / f64::from(settings.fps)).round() as u64;
    let motions = timeline::slot_motions_every(&solved, period_micros);
    let count = motions.first().map_or(0, |m| m.poses.len());

    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::PRIMARY,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions::default())
        .await
        .map_err(|err| FilmError::Adapter(err.to_string()))?;
    let adapter_name = adapter.get_info().name;
    let (device, queue) = adapter
        .request_device(&wgpu::DeviceDescriptor {
            label: Some("film"),
            required_limits: wgpu::Limits::downlevel_webgl2_defaults()
                .using_resolution(adapter.limits()),
            ..Default::default()
        })
        .await
        .map_err(|err| FilmError::Adapter(err.to_string()))?;
    let size = (settings.width, settings.height);
    let mut renderer = StageRenderer::new(device, queue, OFFSCREEN_FORMAT, size);
    let target = renderer.offscreen_target();
    let view = target.create_view(&wgpu::TextureViewDescriptor::default());
    let slots: Vec<SlotModel> = models
        .into_iter()
        .map(|(model, colours)| upload(&mut renderer, model, colours))
        .collect();
    let set = set.map(|set| {
        let meshes = upload_meshes(&mut renderer, &set.meshes, &set.textures);
        (set, meshes)
    });
    let scenery = set
        .as_ref()
        .map(|(set, meshes)| web::render::scenery_draws(set, meshes, look.set_weight))
        .unwrap_or_default();

    std::fs::create_dir_all(out_dir).map_err(|err| write_error(out_dir, err.to_string()))?;
    let mut written = Vec::with_capacity(count);
    // Each slot's foot lock, as the stage keeps one (a slot holds one performer in a take's
    // motion).
    let mut locks: [shared::avatar::feet::FootLock; SLOT_COUNT] = Default::default();
    for k in 0..count {
        let mut palettes = Vec::new();
        let mut shadows = Vec::new();
        for motion in &motions {
            let drawn =
                SlotDraw::avatar(motion.slot, look.slots[motion.slot], motion.visibility[k]);
            if drawn.visibility <= 0.0 {
                continue;
            }
            let hips_m = motion.poses[k].hips_position_m;
            shadows.extend(drawn.shadow(hips_m, look.shadows));
            let slot = &slots[motion.slot];
            let footing = Footing {
                leg_m: motion.leg_m,
                sole_m: motion.soles_m.get(k).copied().unwrap_or(0.0),
                lock: Some((
                    &mut locks[motion.slot],
                    k as u64 * period_micros,
                    motion.planted.get(k).copied().unwrap_or_default(),
                )),
            };
            let parts =
                pose_slot_model(&slot.model, &drawn, &motion.poses[k], footing, slot.colours);
            palettes.extend(PosedMesh::of_parts(
                parts,
                &slot.meshes,
                drawn.visibility,
                Dissolve::Whole,
            ));
        }
        let avatars: Vec<AvatarDraw<'_>> = palettes.iter().map(PosedMesh::draw).collect();
        let stage_view = StageView::from_look(&look, size, shadows);
        renderer.draw(
            &view,
            &stage_view,
            &SceneDraw::default(),
            &scenery,
            &avatars,
        );
        let pixels = renderer
            .read_pixels(&target)
            .map_err(|reason| write_error(out_dir, reason))?;
        let path = out_dir.join(format!("frame_{:05}.png", k + 1));
        image::save_buffer_with_format(
            &path,
            &pixels,
            size.0,
            size.1,
            image::ExtendedColorType::Rgba8,
            image::ImageFormat::Png,
        )
        .map_err(|err| write_error(&path, err.to_string()))?;
        written.push(path);
        progress(k + 1, count);
    }
    let (video, no_video) = encode_video(take, out_dir, settings.fps);
    Ok(Film {
        frames: written,
        video,
        no_video,
        adapter: adapter_name,
    })
}

/// `DIR/<take>.mp4` from the frames, with ffmpeg (H.264, yuv420p: what every player plays) if
/// one is installed; otherwise why not.
fn encode_video(take: &Path, out_dir: &Path, fps: u32) -> (Option<PathBuf>, Option<String>) {
    let stem = take
        .file_stem()
        .map_or_else(|| "film".into(), |s| s.to_string_lossy());
    let video = out_dir.join(format!("{stem}.mp4"));
    let result = std::process::Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-n", "-framerate"])
        .arg(fps.to_string())
        .arg("-i")
        .arg(out_dir.join("frame_%05d.png"))
        // yuv420p wants even sides: an odd one gets a black line.
        .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
        .args(["-c:v", "libx264", "-pix_fmt", "yuv420p"])
        .arg(&video)
        .output();
    match result {
        Ok(out) if out.status.success() => (Some(video), None),
        Ok(out) => (
            None,
            Some(format!(
                "ffmpeg failed: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            )),
        ),
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => (
            None,
            Some("no ffmpeg installed (apt-get install ffmpeg for a video)".to_owned()),
        ),
        Err(err) => (None, Some(format!("cannot run ffmpeg: {err}"))),
    }
}
