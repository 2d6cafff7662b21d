//! The model library: the files of one folder, served under `/models/`. Uploads are checked
//! the way the stage will load them (a glTF with a humanoid skeleton) before they appear, and a
//! refused upload leaves nothing behind.

use std::collections::HashMap;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::SystemTime;

use shared::avatar::model::AvatarModel;
use shared::show::{ModelInfo, validate_model_name};

use super::store::sync_dir;

/// The largest model file accepted, bytes.
pub const MAX_MODEL_BYTES: usize = 64 * 1024 * 1024;

/// Why an upload was refused.
#[derive(Debug, thiserror::Error)]
pub enum UploadError {
    /// The name cannot be a library file.
    #[error("{0}")]
    BadName(String),
    /// Too big.
    #[error("the file is {size} bytes, at most {MAX_MODEL_BYTES} are accepted")]
    TooLarge {
        /// Its size.
        size: usize,
    },
    /// Not a model the stage can drive.
    #[error("{name} was refused: {reason}")]
    NotAModel {
        /// The file name.
        name: String,
        /// Why.
        reason: String,
    },
    /// Writing it failed.
    #[error("could not store {name}: {source}")]
    Io {
        /// The file name.
        name: String,
        /// What the system said.
        source: std::io::Error,
    },
}

/// What a file was found to be, and the size and time it had then.
type Checked = HashMap<String, (u64, Option<SystemTime>, Option<String>)>;

/// The library folder. Cheap to clone.
#[derive(Clone, Debug)]
pub struct ModelLibrary {
    dir: PathBuf,
    /// Files are checked once per version, not on every scan.
    checked: Arc<Mutex<Checked>>,
}

impl ModelLibrary {
    /// The library in `dir` (created on first use).
    pub fn new(dir: PathBuf) -> Self {
        Self {
            dir,
            checked: Arc::default(),
        }
    }

    /// Whether a file of this size and time was checked, and what was found.
    fn problem_of(&self, name: &str, size: u64, modified: Option<SystemTime>) -> Option<String> {
        let known = self
            .checked
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(name)
            .filter(|(s, m, _)| *s == size && *m == modified)
            .map(|(_, _, problem)| problem.clone());
        if let Some(problem) = known {
            return problem;
        }
        let problem = if size > MAX_MODEL_BYTES as u64 {
            Some(format!(
                "it is {size} bytes, at most {MAX_MODEL_BYTES} are accepted"
            ))
        } else {
            match fs::read(self.dir.join(name)) {
                Ok(bytes) => check_model(&bytes).err(),
                Err(err) => Some(format!("it cannot be read: {err}")),
            }
        };
        if let Some(problem) = &problem {
            tracing::warn!("model {name} in the library cannot be used: {problem}");
        }
        self.checked
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(name.to_owned(), (size, modified, problem.clone()));
        problem
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The model files in the folder, sorted by name, each checked as an upload is (once per
    /// version of the file). Files whose names could not be library names (hidden, temporary,
    /// other extensions) are left out.
    pub fn scan(&self) -> Vec<ModelInfo> {
        let Ok(entries) = fs::read_dir(&self.dir) else {
            return Vec::new();
        };
        let mut models: Vec<ModelInfo> = entries
            .filter_map(Result::ok)
            .filter_map(|entry| {
                let name = entry.file_name().into_string().ok()?;
                validate_model_name(&name).ok()?;
                let meta = entry.metadata().ok().filter(fs::Metadata::is_file)?;
                let problem = self.problem_of(&name, meta.len(), meta.modified().ok());
                Some(ModelInfo {
                    name,
                    size_bytes: meta.len(),
                    problem,
                })
            })
            .collect();
        models.sort_by(|a, b| a.name.cmp(&b.name));
        models
    }

    /// Checks an upload and, if it is a usable model, stores it under `name` (replacing a file
    /// of that name). On any error nothing is left in the folder.
    pub fn store(&self, name: &str, bytes: &[u8]) -> Result<ModelInfo, UploadError> {
        validate_model_name(name).map_err(|e| UploadError::BadName(e.to_string()))?;
        if bytes.len() > MAX_MODEL_BYTES {
            return Err(UploadError::TooLarge { size: bytes.len() });
        }
        check_model(bytes).map_err(|reason| UploadError::NotAModel {
            name: name.to_owned(),
            reason,
        })?;
        let io = |source| UploadError::Io {
            name: name.to_owned(),
            source,
        };
        fs::create_dir_all(&self.dir).map_err(io)?;
        // A hidden temporary name: the scan skips it, so a half-written file is never listed.
        let tmp = self.dir.join(format!(".upload-{}.tmp", std::process::id()));
        let written = (|| {
            let mut file = fs::File::create(&tmp)?;
            file.write_all(bytes)?;
            file.sync_all()?;
            fs::rename(&tmp, self.dir.join(name))
        })();
        if let Err(err) = written {
            fs::remove_file(&tmp).ok();
            return Err(io(err));
        }
        sync_dir(&self.dir);
        Ok(ModelInfo {
            name: name.to_owned(),
            size_bytes: bytes.len() as u64,
            problem: None,
        })
    }
}

/// Loads the file as the stage will: glTF or GLB, every buffer inside the file, a humanoid
/// skeleton, at least one skinned mesh.
pub fn check_model(bytes: &[u8]) -> Result<(), String> {
    // An upload is one file: buffers beside a .gltf cannot come along, so none are offered.
    let model = AvatarModel::load(bytes, &|_| None).map_err(|e| e.to_string())?;
    if model.meshes.is_empty() {
        return Err("it has no skinned mesh, so nothing would be drawn".to_owned());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use shared::avatar::mannequin::mannequin_glb;

    use super::*;

    fn temp_library(name: &str) -> ModelLibrary {
        let dir = std::env::temp_dir().join(format!("kehastus-lib-{name}-{}", std::process::id()));
        fs::remove_dir_all(&dir).ok();
        ModelLibrary::new(dir)
    }

    #[test]
    fn a_real_model_is_stored_and_listed() {
        let library = temp_library("good");
        assert!(library.scan().is_empty());
        let glb = mannequin_glb([0.2, 0.4, 0.9]);
        let info = library.store("blue.glb", &glb).expect("accepted");
        assert_eq!(info.size_bytes, glb.len() as u64);
        assert_eq!(library.scan(), vec![info]);
        fs::write(library.dir().join("notes.txt"), "x").expect("write");
        fs::write(library.dir().join(".hidden.glb"), "x").expect("write");
        assert_eq!(library.scan().len(), 1, "only model files are listed");
        // A broken file copied in by hand is listed with what is wrong with it.
        fs::write(library.dir().join("copied.glb"), b"glTF junk").expect("write");
        let scanned = library.scan();
        assert_eq!(scanned.len(), 2);
        let problem = scanned[1].problem.as_deref().unwrap_or_default();
        assert!(problem.contains("not a readable"), "{problem}");
        fs::remove_dir_all(library.dir()).ok();
    }

    #[test]
    fn broken_files_and_bad_names_leave_nothing() {
        let library = temp_library("bad");
        let glb = mannequin_glb([0.2, 0.4, 0.9]);
        let cases: Vec<(&str, Vec<u8>, &str)> = vec![
            ("junk.glb", b"not a model at all".to_vec(), "not a readable"),
            ("cut.glb", glb[..glb.len() / 2].to_vec(), "refused"),
            ("../../etc/passwd.glb", glb.clone(), "model name"),
            ("x.exe", glb.clone(), "must end in"),
        ];
        for (name, bytes, expected) in cases {
            let err = library.store(name, &bytes).expect_err("refused");
            assert!(err.to_string().contains(expected), "{name}: {err}");
        }
        let leftovers = fs::read_dir(library.dir()).map_or(0, |d| d.count());
        assert_eq!(leftovers, 0, "a refused upload left a file");
        fs::remove_dir_all(library.dir()).ok();
    }
}
