//! Turning a recorded take into files other tools read: a BVH per performer (Blender,
//! MotionBuilder, three.js), and a library model carrying each performer's motion as a glTF
//! animation (`.glb`). `kehastus export TAKE -o DIR [--glb MODEL]` runs it.
//!
//! [`timeline`] runs the take through the pipeline with the show's settings and puts each
//! slot on a steady clock, [`skeleton`] measures each performer, [`bvh`] and [`glb`] write the
//! files; this module is the shell that reads the take and the model and writes the files.

pub mod bvh;
pub mod glb;
pub mod skeleton;
pub mod timeline;

use std::fs;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use shared::humanoid::HumanoidBone;
use shared::show::ShowState;

use crate::take::TakeError;

/// Why an export wrote nothing.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The model cannot carry the motion.
    #[error("{0}")]
    Model(#[from] glb::GlbError),
    /// The take could not be read.
    #[error("cannot read the take: {0}")]
    Take(#[from] TakeError),
    /// Nobody was ever tracked in the take.
    #[error("nobody is tracked in this take, so there is nothing to export")]
    Empty,
    /// Nobody was in this slot in the take.
    #[error("nobody was in slot {} in this take", .0 + 1)]
    EmptySlot(usize),
    /// A file to write is there already.
    #[error("{} exists already; exports never overwrite a file", .0.display())]
    Exists(PathBuf),
    /// Writing failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// What to write for each performer.
#[derive(Clone, Debug)]
pub enum Format {
    /// A BVH file.
    Bvh,
    /// The model (a file's bytes, and its name for the output's) carrying the motion.
    Glb {
        /// The model file's name without its extension.
        model_name: String,
        /// Its bytes.
        model: Vec<u8>,
    },
}

/// One file written.
#[derive(Clone, Debug)]
pub struct Exported {
    /// Where.
    pub path: PathBuf,
    /// The slot, `0..SLOT_COUNT`.
    pub slot: usize,
    /// Frames in the file.
    pub frames: usize,
    /// Seconds per frame.
    pub frame_time_s: f64,
    /// Of those, how many had the performer seen (the rest are held or interpolated).
    pub seen_frames: usize,
    /// Bones never seen, placed as the default mannequin's.
    pub unseen: Vec<HumanoidBone>,
}

/// The file a slot's export goes to: `DIR/<take>-slot<N>.bvh` or
/// `DIR/<take>-slot<N>-<model>.glb`, N counted from 1 as on the stage.
pub fn output_path(take: &Path, out_dir: &Path, slot: usize, format: &Format) -> PathBuf {
    let stem = take_stem(take);
    let n = slot + 1;
    out_dir.join(match format {
        Format::Bvh => format!("{stem}-slot{n}.bvh"),
        Format::Glb { model_name, .. } => format!("{stem}-slot{n}-{model_name}.glb"),
    })
}

/// Exports every performer of `take` (a take, or any recording the bridge imports) as a BVH
/// into `out_dir`, solved with `show`'s calibration, tracking and filter.
pub fn export_bvh(
    take: &Path,
    show: &ShowState,
    out_dir: &Path,
) -> Result<Vec<Exported>, ExportError> {
    export(take, show, out_dir, &[Format::Bvh])
}

/// Exports every performer of `take` in each of `formats` into `out_dir`, solved with `show`'s
/// calibration, tracking and filter. Writes nothing if the take or a model cannot be used or any
/// file exists already; each file appears whole or not at all.
pub fn export(
    take: &Path,
    show: &ShowState,
    out_dir: &Path,
    formats: &[Format],
) -> Result<Vec<Exported>, ExportError> {
    for format in formats {
        if let Format::Glb { model, .. } = format {
            glb::check(model)?;
        }
    }
    let frames = crate::take::load_any(take)?;
    let motions = timeline::slot_motions(&timeline::solve(&frames, show));
    if motions.is_empty() {
        return Err(ExportError::Empty);
    }
    let jobs: Vec<(&timeline::SlotMotion, &Format, PathBuf)> = motions
        .iter()
        .flat_map(|m| {
            formats
                .iter()
                .map(move |f| (m, f, output_path(take, out_dir, m.slot, f)))
        })
        .collect();
    if let Some((.., existing)) = jobs.iter().find(|(.., p)| p.exists()) {
        return Err(ExportError::Exists(existing.clone()));
    }
    fs::create_dir_all(out_dir).map_err(|source| ExportError::Io {
        path: out_dir.to_owned(),
        source,
    })?;
    let stem = take_stem(take);
    let mut written = Vec::with_capacity(jobs.len());
    for (motion, format, path) in jobs {
        match format {
            Format::Bvh => write_whole(&path, |out| {
                bvh::write(out, &motion.skeleton, motion.frame_time_s, &motion.poses)
            })?,
            Format::Glb { model, .. } => {
                let name = format!("{stem} slot {}", motion.slot + 1);
                let bytes = glb::animate(
                    model,
                    &motion.poses,
                    motion.frame_time_s,
                    motion.leg_m,
                    &name,
                )?;
                write_whole(&path, |out| out.write_all(&bytes))?;
            }
        }
        written.push(Exported {
            path,
            slot: motion.slot,
            frames: motion.poses.len(),
            frame_time_s: motion.frame_time_s,
            seen_frames: motion.seen_frames,
            unseen: motion.skeleton.unseen.clone(),
        });
    }
    crate::show::store::sync_dir(out_dir);
    Ok(written)
}

/// A take's file name without its extension, which names its exports.
fn take_stem(take: &Path) -> String {
    take.file_stem()
        .map_or_else(|| "take".to_owned(), |s| s.to_string_lossy().into_owned())
}

/// Slot `slot`'s performer of `take` on the take's steady clock.
fn slot_motion(
    take: &Path,
    show: &ShowState,
    slot: usize,
) -> Result<timeline::SlotMotion, ExportError> {
    let frames = crate::take::load_any(take)?;
    timeline::slot_motions(&timeline::solve(&frames, show))
        .into_iter()
        .find(|m| m.slot == slot)
        .ok_or(ExportError::EmptySlot(slot))
}

/// One slot's BVH of `take`, in memory (for a download), solved with `show`'s settings.
pub fn bvh_of_slot(take: &Path, show: &ShowState, slot: usize) -> Result<Vec<u8>, ExportError> {
    let motion = slot_motion(take, show, slot)?;
    let mut bytes = Vec::new();
    bvh::write(
        &mut bytes,
        &motion.skeleton,
        motion.frame_time_s,
        &motion.poses,
    )
    .map_err(|source| ExportError::Io {
        path: take.to_owned(),
        source,
    })?;
    Ok(bytes)
}

/// One slot's performer on `model` as an animated GLB of `take`, in memory (for a download).
pub fn glb_of_slot(
    take: &Path,
    show: &ShowState,
    slot: usize,
    model: &[u8],
) -> Result<Vec<u8>, ExportError> {
    glb::check(model)?;
    let motion = slot_motion(take, show, slot)?;
    let stem = take_stem(take);
    let name = format!("{stem} slot {}", slot + 1);
    Ok(glb::animate(
        model,
        &motion.poses,
        motion.frame_time_s,
        motion.leg_m,
        &name,
    )?)
}

/// A file for the dashboard to save.
#[derive(Clone, Debug)]
pub struct Download {
    /// Its bytes.
    pub bytes: Vec<u8>,
    /// The name to save it under.
    pub file_name: String,
    /// Its media type.
    pub content_type: &'static str,
}

/// Slot `slot`'s performer of `take` as a BVH, or (`glb`) on the slot's model as the show has
/// it (a name in `models_dir`; the mannequin in the slot's colour where it has none) as an
/// animated GLB.
pub fn download(
    take: &Path,
    show: &ShowState,
    slot: usize,
    glb: bool,
    models_dir: &Path,
) -> Result<Download, ExportError> {
    let stem = take_stem(take);
    let n = slot + 1;
    if !glb {
        return Ok(Download {
            bytes: bvh_of_slot(take, show, slot)?,
            file_name: format!("{stem}-slot{n}.bvh"),
            content_type: "text/plain; charset=utf-8",
        });
    }
    let (name, model) = match show.slots.get(slot).and_then(|s| s.model.as_ref()) {
        Some(name) => {
            let path = models_dir.join(name);
            let bytes = fs::read(&path).map_err(|source| ExportError::Io { path, source })?;
            let stem = Path::new(name)
                .file_stem()
                .map_or_else(|| name.clone(), |s| s.to_string_lossy().into_owned());
            (stem, bytes)
        }
        None => (
            "mannequin".to_owned(),
            shared::avatar::mannequin::mannequin_glb(
                shared::avatar::mannequin::SLOT_COLORS
                    [slot % shared::avatar::mannequin::SLOT_COLORS.len()],
            ),
        ),
    };
    Ok(Download {
        bytes: glb_of_slot(take, show, slot, &model)?,
        file_name: format!("{stem}-slot{n}-{name}.glb"),
        content_type: "model/gltf-binary",
    })
}

/// Writes `path` through a temporary file beside it, synced and renamed into place, so a
/// crash or a full disk never leaves half a file under the real name; refuses to replace one.
fn write_whole(
    path: &Path,
    contents: impl FnOnce(&mut BufWriter<fs::File>) -> std::io::Result<()>,
) -> Result<(), ExportError> {
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let io = |source| ExportError::Io {
        path: path.to_owned(),
        source,
    };
    let result = (|| {
        let file = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&partial)?;
        let mut out = BufWriter::new(file);
        contents(&mut out)?;
        out.flush()?;
        out.get_ref().sync_all()?;
        if path.exists() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "the file appeared while it was being written",
            ));
        }
        fs::rename(&partial, path)
    })();
    if result.is_err() {
        // Nothing half-written stays behind; the error is the one reported.
        let _ = fs::remove_file(&partial);
    }
    result.map_err(io)
}
