//! Turning a recorded take into files other tools read: a BVH per performer, for Blender,
//! MotionBuilder or three.js. `kehastus export TAKE -o DIR` runs it.
//!
//! [`timeline`] runs the take through the pipeline with the show's settings and puts each
//! slot on a steady clock, [`skeleton`] measures each performer, [`bvh`] writes the file; this
//! module is the shell that reads the take and writes the files.

pub mod bvh;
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
    /// The take could not be read.
    #[error("cannot read the take: {0}")]
    Take(#[from] TakeError),
    /// Nobody was ever tracked in the take.
    #[error("nobody is tracked in this take, so there is nothing to export")]
    Empty,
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

/// The file a slot's BVH goes to: `DIR/<take's name>-slot<N>.bvh`, N counted from 1 as on the
/// stage.
pub fn bvh_path(take: &Path, out_dir: &Path, slot: usize) -> PathBuf {
    let stem = take
        .file_stem()
        .map_or_else(|| "take".into(), |s| s.to_string_lossy());
    out_dir.join(format!("{stem}-slot{}.bvh", slot + 1))
}

/// Exports every performer of `take` (a take, or any recording the bridge imports) as a BVH
/// into `out_dir`, solved with `show`'s calibration, tracking and filter. Writes nothing if any
/// file exists already; each file appears whole or not at all.
pub fn export_bvh(
    take: &Path,
    show: &ShowState,
    out_dir: &Path,
) -> Result<Vec<Exported>, ExportError> {
    let frames = crate::take::load_any(take)?;
    let motions = timeline::slot_motions(&timeline::solve(&frames, show));
    if motions.is_empty() {
        return Err(ExportError::Empty);
    }
    let paths: Vec<PathBuf> = motions
        .iter()
        .map(|m| bvh_path(take, out_dir, m.slot))
        .collect();
    if let Some(existing) = paths.iter().find(|p| p.exists()) {
        return Err(ExportError::Exists(existing.clone()));
    }
    fs::create_dir_all(out_dir).map_err(|source| ExportError::Io {
        path: out_dir.to_owned(),
        source,
    })?;
    let mut written = Vec::with_capacity(motions.len());
    for (motion, path) in motions.into_iter().zip(paths) {
        write_whole(&path, |out| {
            bvh::write(out, &motion.skeleton, motion.frame_time_s, &motion.poses)
        })?;
        written.push(Exported {
            path,
            slot: motion.slot,
            frames: motion.poses.len(),
            frame_time_s: motion.frame_time_s,
            seen_frames: motion.seen_frames,
            unseen: motion.skeleton.unseen,
        });
    }
    crate::show::store::sync_dir(out_dir);
    Ok(written)
}

/// Writes `path` through a temporary file beside it, synced and renamed into place, so a
/// crash or a full disk never leaves half a file under the real name; refuses to replace one.
fn write_whole(
    path: &Path,
    contents: impl FnOnce(&mut BufWriter<fs::File>) -> std::io::Result<()>,
) -> Result<(), ExportError> {
    let partial = path.with_extension("bvh.partial");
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
