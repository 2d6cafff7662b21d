//! The show file: the show state and the operator token, written atomically (a temporary file,
//! flushed to disk, renamed over the old one, the folder flushed), so a crash or `kill -9` at any
//! moment leaves either the old state or the new one, never half of either.

use std::fs::{self, File};
use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use shared::show::ShowState;

/// The first field of every show file, so a stray JSON file is not taken for one.
const FORMAT: &str = "kehastus-show";
const FORMAT_VERSION: u32 = 1;
/// No show file is anywhere near this (a show with full libraries is a few hundred kB); a
/// larger one is not read into memory.
const MAX_SHOW_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// Why the show file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file is there but is not a show file this bridge can read.
    #[error("{path} is not a readable show file: {reason}")]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// What the show file holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SavedShow {
    format: String,
    format_version: u32,
    /// The operator token.
    pub token: String,
    /// The show (its recording is not kept: the moment decides; the libraries as last seen).
    pub show: ShowState,
}

impl SavedShow {
    /// A show file's content.
    pub fn new(token: String, show: ShowState) -> Self {
        Self {
            format: FORMAT.to_owned(),
            format_version: FORMAT_VERSION,
            token,
            show,
        }
    }

    /// The show file's text: what [`ShowFile::save`] writes and [`ShowFile::parse`] reads.
    pub fn to_json(&self) -> serde_json::Result<String> {
        // The libraries are kept as last seen, so a restarted bridge serves them at once; its
        // first scan, right after it listens, corrects them.
        let mut saved = self.clone();
        saved.show.recording = None;
        saved.show.unsaved = None;
        saved.show.recording_failed = None;
        saved.show.camera_measure = None;
        saved.show.node_walk = None;
        saved.show.fuse_again = None;
        // Pretty, so that a person can read it in an emergency.
        serde_json::to_string_pretty(&saved)
    }
}

/// Where the show lives on disk.
#[derive(Clone, Debug)]
pub struct ShowFile {
    path: PathBuf,
}

impl ShowFile {
    /// The show file at `path`.
    pub fn new(path: PathBuf) -> Self {
        Self { path }
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Reads the show; `Ok(None)` when there is none yet.
    /// Only a regular file (or a link to one) is read: a FIFO or a device of that name would
    /// block the start for ever, a folder cannot be one.
    pub fn load(&self) -> Result<Option<SavedShow>, StoreError> {
        let io = |source| StoreError::Io {
            path: self.path.clone(),
            source,
        };
        let meta = match fs::metadata(&self.path) {
            Ok(meta) => meta,
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(io(source)),
        };
        let unreadable = |reason: String| StoreError::Unreadable {
            path: self.path.clone(),
            reason,
        };
        if !meta.is_file() {
            return Err(unreadable(
                "it is not a regular file (a folder, a FIFO or a device)".to_owned(),
            ));
        }
        if meta.len() > MAX_SHOW_FILE_BYTES {
            return Err(unreadable(format!(
                "it is {} bytes, more than a show file can be ({MAX_SHOW_FILE_BYTES})",
                meta.len()
            )));
        }
        let mut bytes = Vec::new();
        File::open(&self.path)
            .and_then(|file| file.take(MAX_SHOW_FILE_BYTES + 1).read_to_end(&mut bytes))
            .map_err(io)?;
        self.parse(bytes).map(Some)
    }

    /// Reads a show file's content (`bytes`, as read from this file's path).
    pub fn parse(&self, bytes: Vec<u8>) -> Result<SavedShow, StoreError> {
        let unreadable = |reason: String| StoreError::Unreadable {
            path: self.path.clone(),
            reason,
        };
        // Not UTF-8 is damage like any other: the caller sets the file aside.
        let text = String::from_utf8(bytes).map_err(|err| {
            unreadable(format!(
                "byte {} is not UTF-8",
                err.utf8_error().valid_up_to()
            ))
        })?;
        let saved: SavedShow =
            serde_json::from_str(&text).map_err(|e| unreadable(e.to_string()))?;
        if saved.format != FORMAT || saved.format_version != FORMAT_VERSION {
            return Err(unreadable(format!(
                "format {:?} version {}, expected {FORMAT:?} version {FORMAT_VERSION}",
                saved.format, saved.format_version
            )));
        }
        if saved.token.len() < 16 {
            return Err(unreadable("its operator token is too short".to_owned()));
        }
        saved.show.validate().map_err(unreadable)?;
        Ok(saved)
    }

    /// Writes the show atomically.
    pub fn save(&self, saved: &SavedShow) -> Result<(), StoreError> {
        let text = saved.to_json().map_err(|e| StoreError::Io {
            path: self.path.clone(),
            source: std::io::Error::other(e),
        })?;
        // The token is in it: for its owner's eyes only.
        write_atomically(&self.path, text.as_bytes())
    }

    /// Moves an unreadable show file aside (never deletes what a user made) and says where.
    pub fn set_aside(&self) -> std::io::Result<PathBuf> {
        let mut n = 1;
        loop {
            let aside = self.path.with_extension(format!("unreadable-{n}.json"));
            if !aside.exists() {
                fs::rename(&self.path, &aside)?;
                return Ok(aside);
            }
            n += 1;
        }
    }
}

/// Writes `bytes` to `path` atomically and durably, readable by its owner only: a temporary
/// file beside it, flushed, renamed over it, the folder flushed. A failure (a full disk) leaves
/// no half-written file behind and the old one standing.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    let io = |source| StoreError::Io {
        path: path.to_owned(),
        source,
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(io)?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let written = (|| {
        let mut file = create_private(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if let Err(err) = written {
        fs::remove_file(&tmp).ok();
        return Err(io(err));
    }
    sync_dir(dir);
    Ok(())
}

/// Creates (or truncates) a file only its owner may read and write.
#[cfg(unix)]
fn create_private(path: &Path) -> std::io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt as _;
    fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(path)
}

/// Creates (or truncates) a file; on Windows a user's data folder is private already.
#[cfg(not(unix))]
fn create_private(path: &Path) -> std::io::Result<File> {
    File::create(path)
}

/// Makes a rename durable. Best effort: not every platform can open a folder for this.
pub fn sync_dir(dir: &Path) {
    if let Ok(dir) = File::open(dir) {
        dir.sync_all().ok();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("kehastus-store-{name}-{}", std::process::id()));
        fs::remove_dir_all(&dir).ok();
        dir
    }

    #[test]
    fn saves_and_loads_and_refuses_what_is_not_a_show() {
        let dir = temp_dir("roundtrip");
        let file = ShowFile::new(dir.join("show.json"));
        assert!(file.load().expect("no file is fine").is_none());
        let mut show = ShowState::default();
        show.slots[1].visible = false;
        show.revision = 9;
        let saved = SavedShow::new("0123456789abcdef0123".to_owned(), show);
        file.save(&saved).expect("saved");
        assert_eq!(file.load().expect("loads"), Some(saved.clone()));
        assert!(!dir.join("show.json.tmp").exists());

        for bad in [
            "{",
            "{}",
            r#"{"format":"other","format_version":1,"token":"x","show":{}}"#,
        ] {
            fs::write(file.path(), bad).expect("write");
            let err = file.load().expect_err("refused");
            assert!(
                err.to_string().contains("not a readable show file"),
                "{err}"
            );
        }
        // A byte that is not UTF-8 is an unreadable file too, not an error that stops the start.
        let mut damaged = serde_json::to_vec(&saved).expect("json");
        damaged[20] = 0xFF;
        fs::write(file.path(), damaged).expect("write");
        let err = file.load().expect_err("refused");
        assert!(
            matches!(err, StoreError::Unreadable { .. }) && err.to_string().contains("UTF-8"),
            "{err}"
        );
        let aside = file.set_aside().expect("moved");
        assert!(aside.exists() && !file.path().exists());
        // Saved private to its owner.
        file.save(&saved).expect("saved");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            let mode = fs::metadata(file.path())
                .expect("meta")
                .permissions()
                .mode();
            assert_eq!(mode & 0o077, 0, "show.json is readable by others: {mode:o}");
        }
        fs::remove_dir_all(&dir).ok();
    }
}
