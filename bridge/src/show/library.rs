//! The show's file libraries: the files of one folder each, checked the way they will be used
//! before they are listed or accepted. Models (served under `/models/`) are loaded as the stage
//! loads them; takes are read as a replay reads them. A refused upload leaves nothing behind,
//! and each file is checked once per version, not on every scan.

use std::collections::HashMap;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::SystemTime;

use shared::avatar::model::AvatarModel;
use shared::avatar::scenery::SetScene;
use shared::names::{validate_model_name, validate_set_name, validate_take_name};
use shared::show::{ModelInfo, SetInfo, ShowState};
use shared::source::TakeInfo;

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
    #[error("the file is {size} bytes, at most {max} are accepted")]
    TooLarge {
        /// Its size.
        size: usize,
        /// The limit.
        max: usize,
    },
    /// Not a file of the library's kind.
    #[error("{name} was refused: {reason}")]
    Refused {
        /// The file name.
        name: String,
        /// Why.
        reason: String,
    },
    /// Show mode: the libraries are locked with the rest of the setup.
    #[error("{}", shared::show::CommandError::Locked)]
    Locked,
    /// Writing it failed.
    #[error("could not store {name}: {source}")]
    Io {
        /// The file name.
        name: String,
        /// What the system said.
        source: std::io::Error,
    },
}

pub use shared::avatar::Stop;

/// What a library holds: how its files are named, checked and listed, and where it lives.
///
/// To add a library: a type implementing this, a field for its listing in
/// [`ShowState`], and a line in [`super::libraries::Libraries::open`].
pub trait LibraryKind: Clone + Send + Sync + 'static {
    /// What the check learns of a good file.
    type Summary: Clone + Send + 'static;
    /// What the show lists for a file.
    type Info: Clone + PartialEq + serde::Serialize + Send + 'static;
    /// The largest file accepted, bytes.
    const MAX_BYTES: usize;
    /// Its folder in the data folder, and its name in addresses: uploads go to `/api/FOLDER`
    /// and, when [`LibraryKind::SERVED`], its files are served under `/FOLDER/`.
    const FOLDER: &'static str;
    /// What one file is called in the log ("model").
    const NOUN: &'static str;
    /// Whether the pages fetch its files.
    const SERVED: bool;
    /// Whether `name` could be a file of this library.
    fn validate_name(name: &str) -> Result<(), String>;
    /// Reads the file as it will be used; `Err` says why it cannot be. A reader that has the
    /// time for it asks `stop` between its costly steps and gives up when it says so.
    fn check(name: &str, bytes: &[u8], stop: Stop<'_>) -> Result<Self::Summary, String>;
    /// The listing of a file in `dir`.
    fn info(
        dir: &Path,
        name: String,
        size_bytes: u64,
        checked: Result<Self::Summary, String>,
    ) -> Self::Info;
    /// Where the show lists the library.
    fn listing(show: &mut ShowState) -> &mut Vec<Self::Info>;
    /// A file's name in its listing.
    fn name_of(info: &Self::Info) -> &str;
    /// What the log says of a file kept ("(12 345 bytes)").
    fn describe(info: &Self::Info) -> String;
}

/// Avatar models: glTF, GLB or VRM files the stage can drive.
#[derive(Clone, Debug)]
pub struct Models;

impl LibraryKind for Models {
    type Summary = ();
    type Info = ModelInfo;
    const MAX_BYTES: usize = MAX_MODEL_BYTES;
    const FOLDER: &'static str = "models";
    const NOUN: &'static str = "model";
    const SERVED: bool = true;

    fn validate_name(name: &str) -> Result<(), String> {
        validate_model_name(name)
    }

    fn check(_name: &str, bytes: &[u8], stop: Stop<'_>) -> Result<(), String> {
        check_model(bytes, stop)
    }

    fn info(_dir: &Path, name: String, size_bytes: u64, checked: Result<(), String>) -> ModelInfo {
        ModelInfo {
            name,
            size_bytes,
            problem: checked.err(),
        }
    }

    fn listing(show: &mut ShowState) -> &mut Vec<ModelInfo> {
        &mut show.models
    }

    fn name_of(info: &ModelInfo) -> &str {
        &info.name
    }

    fn describe(info: &ModelInfo) -> String {
        format!("({} bytes)", info.size_bytes)
    }
}

/// Sets: glTF or GLB scenes the stage draws around the performers.
#[derive(Clone, Debug)]
pub struct Sets;

impl LibraryKind for Sets {
    /// Triangles.
    type Summary = u32;
    type Info = SetInfo;
    const MAX_BYTES: usize = MAX_MODEL_BYTES;
    const FOLDER: &'static str = "sets";
    const NOUN: &'static str = "set";
    const SERVED: bool = true;

    fn validate_name(name: &str) -> Result<(), String> {
        validate_set_name(name)
    }

    /// Loads the set as the stage will: every buffer inside the file, at least one triangle.
    fn check(_name: &str, bytes: &[u8], stop: Stop<'_>) -> Result<u32, String> {
        let set = SetScene::load_stoppable(bytes, &|_| None, stop).map_err(|e| e.to_string())?;
        Ok(set.triangles().try_into().unwrap_or(u32::MAX))
    }

    fn info(_dir: &Path, name: String, size_bytes: u64, checked: Result<u32, String>) -> SetInfo {
        SetInfo {
            name,
            size_bytes,
            triangles: *checked.as_ref().unwrap_or(&0),
            problem: checked.err(),
        }
    }

    fn listing(show: &mut ShowState) -> &mut Vec<SetInfo> {
        &mut show.sets
    }

    fn name_of(info: &SetInfo) -> &str {
        &info.name
    }

    fn describe(info: &SetInfo) -> String {
        format!("({} triangles)", info.triangles)
    }
}

/// Recordings the bridge can replay: takes and the formats it imports.
#[derive(Clone, Debug)]
pub struct Takes;

impl LibraryKind for Takes {
    /// Frames and seconds.
    type Summary = (u32, f32);
    type Info = TakeInfo;
    const MAX_BYTES: usize = crate::take::MAX_TAKE_BYTES;
    const FOLDER: &'static str = "takes";
    const NOUN: &'static str = "recording";
    const SERVED: bool = false;

    fn validate_name(name: &str) -> Result<(), String> {
        validate_take_name(name)
    }

    /// Reads every frame as a replay does (linear in the file; no step worth stopping in).
    fn check(name: &str, bytes: &[u8], _stop: Stop<'_>) -> Result<(u32, f32), String> {
        let frames = crate::take::load_bytes(Path::new(name), bytes).map_err(|e| e.to_string())?;
        let (Some(first), Some(last)) = (frames.first(), frames.last()) else {
            return Err("it holds no frames".to_owned());
        };
        let duration_s = last
            .sensor_time_micros
            .saturating_sub(first.sensor_time_micros) as f32
            * 1e-6;
        Ok((frames.len().try_into().unwrap_or(u32::MAX), duration_s))
    }

    /// With the nodes whose streams it kept.
    fn info(
        dir: &Path,
        name: String,
        size_bytes: u64,
        checked: Result<(u32, f32), String>,
    ) -> TakeInfo {
        let (frames, duration_s) = checked.as_ref().map_or((0, 0.0), |summary| *summary);
        TakeInfo {
            node_streams: node_streams(&dir.join(node_streams_dir(&name))),
            name,
            size_bytes,
            frames,
            duration_s,
            problem: checked.err(),
        }
    }

    fn listing(show: &mut ShowState) -> &mut Vec<TakeInfo> {
        &mut show.takes
    }

    fn name_of(info: &TakeInfo) -> &str {
        &info.name
    }

    fn describe(info: &TakeInfo) -> String {
        format!("({} frames)", info.frames)
    }
}

/// The folder beside take `take` that keeps its nodes' own streams: `show.take` →
/// `show.nodes`.
pub fn node_streams_dir(take: &str) -> String {
    let stem = take.rsplit_once('.').map_or(take, |(stem, _)| stem);
    format!("{stem}.nodes")
}

/// The nodes whose streams `dir` keeps (`<node>.take`, the name a node name), sorted, at most
/// [`crate::node::receive::MAX_NODES`].
pub fn node_streams(dir: &Path) -> Vec<String> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut nodes: Vec<String> = entries
        .filter_map(Result::ok)
        .filter(|entry| entry.metadata().is_ok_and(|meta| meta.is_file()))
        .filter_map(|entry| {
            let name = entry.file_name().into_string().ok()?;
            let node = name.strip_suffix(".take")?;
            shared::names::validate_node_name(node).ok()?;
            Some(node.to_owned())
        })
        .take(crate::node::receive::MAX_NODES)
        .collect();
    nodes.sort();
    nodes
}

/// What checking a file found: what it is, or why it cannot be used.
pub type Checked<S> = Result<S, String>;

/// What each file was found to be, and the size and time it had then.
type CheckedFiles<S> = HashMap<String, (u64, Option<SystemTime>, Checked<S>)>;

/// One version of a file in a library folder: what tells it from the next.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileVersion {
    /// Its name in the folder.
    pub name: String,
    /// Its size.
    pub size_bytes: u64,
    /// When it was last written, if the system says.
    pub modified: Option<SystemTime>,
}

/// A library folder. Cheap to clone.
#[derive(Clone, Debug)]
pub struct Library<K: LibraryKind> {
    dir: PathBuf,
    /// Files are checked once per version, not on every scan.
    checked: Arc<Mutex<CheckedFiles<K::Summary>>>,
    kind: std::marker::PhantomData<K>,
}

/// The model library.
pub type ModelLibrary = Library<Models>;
/// The takes folder.
pub type TakeLibrary = Library<Takes>;
/// The sets library.
pub type SetLibrary = Library<Sets>;

impl<K: LibraryKind> Library<K> {
    /// The library in `dir` (created on first use).
    pub fn new(dir: PathBuf) -> Self {
        Self {
            dir,
            checked: Arc::default(),
            kind: std::marker::PhantomData,
        }
    }

    /// What checking this version of a file found, if it was checked before.
    fn known(&self, file: &FileVersion) -> Option<Result<K::Summary, String>> {
        self.checked
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&file.name)
            .filter(|(s, m, _)| *s == file.size_bytes && *m == file.modified)
            .map(|(_, _, checked)| checked.clone())
    }

    /// Remembers what checking this version of a file found (a refusal is logged once).
    pub fn remember(&self, file: &FileVersion, checked: Result<K::Summary, String>) {
        if let Err(problem) = &checked {
            tracing::warn!(
                "{} in {} cannot be used: {problem}",
                file.name,
                self.dir.display()
            );
        }
        self.checked
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(file.name.clone(), (file.size_bytes, file.modified, checked));
    }

    /// Reads and checks one file as an upload is checked, without remembering it.
    pub fn check_file(&self, file: &FileVersion, stop: Stop<'_>) -> Result<K::Summary, String> {
        if file.size_bytes > K::MAX_BYTES as u64 {
            return Err(format!(
                "it is {} bytes, at most {} are accepted",
                file.size_bytes,
                K::MAX_BYTES
            ));
        }
        match fs::read(self.dir.join(&file.name)) {
            Ok(bytes) => check_guarded::<K>(&file.name, &bytes, stop),
            Err(err) => Err(format!("it cannot be read: {err}")),
        }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The library's files, sorted by name, each with what checking it found if this version
    /// was checked before. Files whose names could not be library names (hidden, temporary,
    /// other extensions) and anything but plain files are left out.
    pub fn files(&self) -> Vec<(FileVersion, Option<Checked<K::Summary>>)> {
        let Ok(entries) = fs::read_dir(&self.dir) else {
            return Vec::new();
        };
        let mut files: Vec<FileVersion> = entries
            .filter_map(Result::ok)
            .filter_map(|entry| {
                let name = entry.file_name().into_string().ok()?;
                K::validate_name(&name).ok()?;
                // A link's own metadata (not followed): it is not a plain file of the folder.
                let meta = entry.metadata().ok().filter(fs::Metadata::is_file)?;
                Some(FileVersion {
                    name,
                    size_bytes: meta.len(),
                    modified: meta.modified().ok(),
                })
            })
            .collect();
        files.sort_by(|a, b| a.name.cmp(&b.name));
        files
            .into_iter()
            .map(|file| {
                let known = self.known(&file);
                (file, known)
            })
            .collect()
    }

    /// The library's files as the show lists them, each checked now if this version was not
    /// checked before (with no time limit: for tests and tools; the show service checks files
    /// within its limits instead).
    pub fn scan(&self) -> Vec<K::Info> {
        self.files()
            .into_iter()
            .map(|(file, known)| {
                let checked = known.unwrap_or_else(|| {
                    let checked = self.check_file(&file, &|| false);
                    self.remember(&file, checked.clone());
                    checked
                });
                K::info(&self.dir, file.name, file.size_bytes, checked)
            })
            .collect()
    }

    /// Checks an upload and, if it is usable, stores it under `name` (replacing a file of that
    /// name). On any error nothing is left in the folder.
    pub fn store(&self, name: &str, bytes: &[u8]) -> Result<K::Info, UploadError> {
        let summary = Self::check_upload(name, bytes, &|| false)?;
        self.keep(name, bytes, summary)
    }

    /// Checks an upload as [`Library::store`] does, storing nothing.
    pub fn check_upload(
        name: &str,
        bytes: &[u8],
        stop: Stop<'_>,
    ) -> Result<K::Summary, UploadError> {
        K::validate_name(name).map_err(UploadError::BadName)?;
        if bytes.len() > K::MAX_BYTES {
            return Err(UploadError::TooLarge {
                size: bytes.len(),
                max: K::MAX_BYTES,
            });
        }
        check_guarded::<K>(name, bytes, stop).map_err(|reason| UploadError::Refused {
            name: name.to_owned(),
            reason,
        })
    }

    /// Stores an upload [`Library::check_upload`] passed, by rename; on any error nothing is
    /// left in the folder.
    pub fn keep(
        &self,
        name: &str,
        bytes: &[u8],
        summary: K::Summary,
    ) -> Result<K::Info, UploadError> {
        static UPLOADS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let io = |source| UploadError::Io {
            name: name.to_owned(),
            source,
        };
        fs::create_dir_all(&self.dir).map_err(io)?;
        // A hidden temporary name of its own (uploads are kept side by side): the scan skips
        // it, so a half-written file is never listed.
        let n = UPLOADS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = self
            .dir
            .join(format!(".upload-{}-{n}.tmp", std::process::id()));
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
        // Checked once: the next scan finds this version of the file known.
        if let Ok(meta) = fs::metadata(self.dir.join(name)) {
            self.checked
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .insert(
                    name.to_owned(),
                    (meta.len(), meta.modified().ok(), Ok(summary.clone())),
                );
        }
        Ok(K::info(
            &self.dir,
            name.to_owned(),
            bytes.len() as u64,
            Ok(summary),
        ))
    }
}

/// `K::check`, with a panic in a reader under it (a third-party decoder's bug: fuzzing found
/// three in gltf) turned into the file's problem, so the file is listed as broken once instead
/// of failing every scan and every upload without a word.
fn check_guarded<K: LibraryKind>(
    name: &str,
    bytes: &[u8],
    stop: Stop<'_>,
) -> Result<K::Summary, String> {
    // Nothing the check leaves behind is used after a panic: it only reads its inputs.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| K::check(name, bytes, stop)))
        .unwrap_or_else(|_| {
            Err(
                "reading it failed inside a decoder (a bug there, not in the file alone)"
                    .to_owned(),
            )
        })
}

/// Loads the file as the stage will: glTF or GLB, every buffer inside the file, a humanoid
/// skeleton, at least one skinned mesh.
pub fn check_model(bytes: &[u8], stop: Stop<'_>) -> Result<(), String> {
    // An upload is one file: buffers beside a .gltf cannot come along, so none are offered.
    let model = AvatarModel::load_stoppable(bytes, &|_| None, stop).map_err(|e| e.to_string())?;
    if model.meshes.is_empty() {
        return Err("it has no skinned mesh, so nothing would be drawn".to_owned());
    }
    Ok(())
}

/// A library for tests whose reader acts as its file says: `boom` panics (a decoder's bug),
/// `slow` takes 600 ms and never asks whether to stop; anything else passes.
#[cfg(test)]
#[derive(Clone, Debug)]
pub(crate) struct Testing;

#[cfg(test)]
impl LibraryKind for Testing {
    type Summary = ();
    type Info = ModelInfo;
    const MAX_BYTES: usize = 1000;
    const FOLDER: &'static str = "testing";
    const NOUN: &'static str = "test file";
    const SERVED: bool = false;
    fn validate_name(_: &str) -> Result<(), String> {
        Ok(())
    }
    fn check(_: &str, bytes: &[u8], _: Stop<'_>) -> Result<(), String> {
        assert!(bytes != b"boom", "a decoder's bug");
        if bytes == b"slow" {
            std::thread::sleep(std::time::Duration::from_millis(600));
        }
        Ok(())
    }
    fn info(_dir: &Path, name: String, size_bytes: u64, checked: Result<(), String>) -> ModelInfo {
        Models::info(_dir, name, size_bytes, checked)
    }
    fn listing(show: &mut ShowState) -> &mut Vec<ModelInfo> {
        &mut show.models
    }
    fn name_of(info: &ModelInfo) -> &str {
        &info.name
    }
    fn describe(_: &ModelInfo) -> String {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use shared::avatar::mannequin::mannequin_glb;

    use super::*;

    #[test]
    fn a_reader_that_panics_makes_a_broken_file_not_a_failed_scan() {
        let dir = std::env::temp_dir().join(format!("kehastus-lib-fragile-{}", std::process::id()));
        fs::remove_dir_all(&dir).ok();
        let library = Library::<Testing>::new(dir.clone());
        assert!(library.store("fine", b"fine").is_ok());
        let refused = library.store("bad", b"boom").err().map(|e| e.to_string());
        assert!(refused.is_some_and(|e| e.contains("inside a decoder")));
        fs::write(dir.join("copied"), b"boom").unwrap();
        let listed = library.scan();
        assert_eq!(listed.len(), 2, "{listed:?}");
        assert!(
            listed[0]
                .problem
                .as_ref()
                .is_some_and(|e| e.contains("inside a decoder"))
        );
        assert!(listed[1].problem.is_none());
        fs::remove_dir_all(&dir).ok();
    }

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
            ("big.glb", vec![0; MAX_MODEL_BYTES + 1], "at most"),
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

    #[test]
    fn sets_are_loaded_as_the_stage_loads_them() {
        let dir = std::env::temp_dir().join(format!("kehastus-sets-{}", std::process::id()));
        fs::remove_dir_all(&dir).ok();
        let library = SetLibrary::new(dir);
        let studio = shared::avatar::studio_set::studio_set_glb();
        let info = library.store("studio.glb", &studio).expect("accepted");
        assert!(info.triangles > 50 && info.problem.is_none(), "{info:?}");
        // An avatar is a scene too: its meshes stand in their bind pose.
        assert!(library.store("man.glb", &mannequin_glb([1.0; 3])).is_ok());
        let empty = shared::avatar::mannequin::glb_bytes(
            &serde_json::json!({"asset": {"version": "2.0"}, "scenes": [{"nodes": []}]}),
            &[],
        );
        for (name, bytes, expected) in [
            ("empty.glb", empty, "no triangles"),
            ("cut.glb", studio[..studio.len() / 2].to_vec(), "refused"),
            ("studio.vrm", studio.clone(), "must end in"),
            ("../studio.glb", studio.clone(), "set name"),
        ] {
            let err = library.store(name, &bytes).expect_err("refused");
            assert!(err.to_string().contains(expected), "{name}: {err}");
        }
        fs::write(library.dir().join("copied.gltf"), "{}").expect("write");
        let scanned = library.scan();
        assert_eq!(scanned.len(), 3, "{scanned:?}");
        assert!(scanned[0].problem.is_some() && scanned[0].triangles == 0);
        assert_eq!(scanned[2], info);
        fs::remove_dir_all(library.dir()).ok();
    }

    #[test]
    fn takes_are_read_as_a_replay_reads_them() {
        let dir = std::env::temp_dir().join(format!("kehastus-takes-{}", std::process::id()));
        fs::remove_dir_all(&dir).ok();
        let library = TakeLibrary::new(dir);
        let scene = crate::source::demo::DemoScene::new(1);
        let frames: Vec<_> = (0..31).map(|i| scene.frame_at(i)).collect();
        let mut take = crate::take::header();
        for frame in &frames {
            take.extend(crate::take::encode_record(frame));
        }
        let info = library.store("rehearsal.take", &take).expect("accepted");
        assert_eq!(info.frames, 31);
        assert!((info.duration_s - 1.0).abs() < 0.01, "{info:?}");
        for (name, bytes, expected) in [
            ("junk.take", b"KHTAKE\x09\x00".to_vec(), "version 9"),
            (
                "notes.json",
                b"{\"not\": \"a recording\"}".to_vec(),
                "refused",
            ),
            ("../show.json", take.clone(), "take name"),
            ("x.glb", take.clone(), "must end in"),
        ] {
            let err = library.store(name, &bytes).expect_err("refused");
            assert!(err.to_string().contains(expected), "{name}: {err}");
        }
        fs::write(library.dir().join("copied.csv"), "1,2,3").expect("write");
        let scanned = library.scan();
        assert_eq!(scanned.len(), 2);
        assert!(
            scanned[0].problem.is_some() && scanned[1] == info,
            "{scanned:?}"
        );
        fs::remove_dir_all(library.dir()).ok();
    }
}
