//! Importers for other people's Kinect recordings, each to raw frames in Kinect v2 camera space.

pub mod azure;
pub mod kinect_csv;
pub mod kinectron;
pub mod ntu;

use std::path::Path;

use super::TakeError;
use crate::source::RawFrame;

/// Recognises the format of `bytes` (read from `path`) and imports it.
pub fn import(path: &Path, bytes: &[u8]) -> Result<Vec<RawFrame>, TakeError> {
    let text = std::str::from_utf8(bytes).map_err(|err| {
        TakeError::UnknownFormat(format!(
            "{} is neither a take nor text (invalid UTF-8 at byte {})",
            path.display(),
            err.valid_up_to()
        ))
    })?;
    let trimmed = text.trim_start();
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let json_array_of_objects = trimmed
        .strip_prefix('[')
        .is_some_and(|rest| rest.trim_start().starts_with(['{', ']']));
    let (format, frames) = if json_array_of_objects {
        ("Kinectron JSON", kinectron::parse(text)?)
    } else if trimmed.starts_with('{') {
        ("Azure Kinect offline_processor JSON", azure::parse(text)?)
    } else if extension == "skeleton" {
        ("NTU RGB+D skeleton", ntu::parse(text)?)
    } else if extension == "csv"
        || trimmed
            .lines()
            .next()
            .is_some_and(|l| l.matches(',').count() >= 100)
    {
        ("KinectReader CSV", kinect_csv::parse(text)?)
    } else {
        return Err(TakeError::UnknownFormat(format!(
            "{}: not a take, nor Kinectron JSON, Azure Kinect offline_processor JSON, \
             NTU RGB+D .skeleton or KinectReader CSV",
            path.display()
        )));
    };
    for (frame, raw) in frames.iter().enumerate() {
        raw.check().map_err(|reason| TakeError::Invalid {
            format,
            frame,
            reason,
        })?;
    }
    if frames.is_empty() {
        return Err(TakeError::Empty {
            path: path.display().to_string(),
        });
    }
    Ok(frames)
}

/// The shared test data folder (`../shared/data` beside the checkout), if present.
#[cfg(test)]
pub(crate) fn shared_data(relative: &str) -> Option<std::path::PathBuf> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data")
        .join(relative);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("skipping: {} is not here", path.display());
        None
    }
}
