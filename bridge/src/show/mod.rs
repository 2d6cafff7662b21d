//! The show service: one task owns the [`ShowState`]. It takes commands and uploads through a
//! bounded queue, validates and applies them, saves the show atomically, and publishes each new
//! state to every session (a latest-value channel). What the pipeline must do beyond reading the
//! state (swap performers, start or stop a take) goes to it as a [`PipelineControl`].

pub mod checks;
pub mod fuse_again;
pub mod history;
pub mod libraries;
pub mod library;
pub mod library_files;
pub mod store;
pub mod token;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use shared::camera::{CameraMount, MeasureStatus};
use shared::history::Change;
use shared::library_files::LibraryName;
use shared::nodes::{FuseAgainStatus, WalkOutcome, WalkStatus};
use shared::said;
use shared::show::{Command, CommandError, Effect, RecordingStatus, ShowState};
use shared::show_mode::ShowMode;
use shared::source::{SourceChoice, Transport};
use tokio::sync::{mpsc, oneshot, watch};

use self::checks::Checks;
use self::history::VersionStore;
use self::libraries::{Libraries, Listing, Stored};
use self::library::{LibraryKind, Models, SetLibrary, Sets, Takes, UploadError};
use self::store::{SavedShow, ShowFile};
use crate::source::camera::feed::CameraFeeds;
use crate::source::camera::measure;
use crate::take::{Recorder, RecorderHandle, RecordingWatch};
use crate::time::unix_time_micros;

/// How often the library folders are looked at for files copied in by hand.
const RESCAN_EVERY: Duration = Duration::from_secs(2);
/// Commands waiting for the service; a dashboard waits for its reply, so this never fills in use.
const REQUEST_QUEUE: usize = 64;

/// What the pipeline task is told to do.
#[derive(Debug)]
pub enum PipelineControl {
    /// Exchange the performers of two slots.
    Swap(usize, usize),
    /// Record raw frames into this take from now on (`None` stops and closes the take).
    Record(Option<RecorderHandle>),
    /// Play, pause or seek the replay that feeds the stage.
    Transport(Transport),
}

/// Why the show service could not start.
#[derive(Debug, thiserror::Error)]
pub enum ShowError {
    /// No randomness for a token. (The show file and the disk never stop a start.)
    #[error("could not make an operator token: {0}")]
    Random(getrandom::Error),
}

/// Where the show keeps its files: `show.json`, `models/`, `takes/`, `sets/`.
#[derive(Clone, Debug)]
pub struct DataDir(pub PathBuf);

impl DataDir {
    /// The show file.
    pub fn show_file(&self) -> PathBuf {
        self.0.join("show.json")
    }
    /// The model library.
    pub fn models(&self) -> PathBuf {
        self.0.join(Models::FOLDER)
    }
    /// Where takes recorded from the dashboard go.
    pub fn takes(&self) -> PathBuf {
        self.0.join(Takes::FOLDER)
    }
    /// The sets (scenery) library.
    pub fn sets(&self) -> PathBuf {
        self.0.join(Sets::FOLDER)
    }
    /// The show's kept versions, for undo.
    pub fn history(&self) -> PathBuf {
        self.0.join("history")
    }
    /// Where the libraries' deleted files go.
    pub fn deleted(&self) -> PathBuf {
        self.0.join("deleted")
    }
}

enum Request {
    Command(Command, oneshot::Sender<Result<(), CommandError>>),
    /// A file for the library in the folder named.
    Upload {
        folder: &'static str,
        name: String,
        bytes: Vec<u8>,
        reply: oneshot::Sender<Result<serde_json::Value, UploadError>>,
    },
}

impl std::fmt::Debug for Request {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Command(command, _) => write!(f, "Command({command:?})"),
            Self::Upload {
                folder,
                name,
                bytes,
                ..
            } => write!(f, "Upload({folder}/{name}, {} bytes)", bytes.len()),
        }
    }
}

/// The handle sessions use. Cheap to clone.
#[derive(Clone, Debug)]
pub struct ShowService {
    requests: mpsc::Sender<Request>,
    state: watch::Receiver<Arc<ShowState>>,
    token: Arc<str>,
    libraries: Libraries,
    takes_dir: PathBuf,
    saves: Arc<SaveCounters>,
}

impl ShowService {
    /// Loads the show from `data` (or starts a new one with a new token), scans the models and
    /// takes and starts the service task. `source`, the command line's, replaces the show's
    /// own; `record` starts a take at once (the command line's `--record`).
    pub fn start(
        data: &DataDir,
        source: Option<SourceChoice>,
        record: Option<&Path>,
        control: mpsc::Sender<PipelineControl>,
        cameras: CameraFeeds,
        nodes: crate::node::receive::Nodes,
    ) -> Result<Self, ShowError> {
        let file = ShowFile::new(data.show_file());
        let loaded = match file.load() {
            Ok(loaded) => loaded,
            Err(err) => {
                // Never lose what a user made, and never fail to start over it: the file is
                // kept beside (if it can be moved), and the show starts anew.
                match file.set_aside() {
                    Ok(aside) => tracing::error!(
                        "{err}; kept as {} and starting a new show",
                        aside.display()
                    ),
                    Err(move_err) => tracing::error!(
                        "{err}; it cannot be moved aside either ({move_err}); starting a new \
                         show, which is saved once the file can be replaced"
                    ),
                }
                None
            }
        };
        let (token, mut show) = match loaded {
            Some(saved) => (saved.token, saved.show),
            None => (
                token::generate().map_err(ShowError::Random)?,
                ShowState::default(),
            ),
        };
        // The folders are scanned beside the service task as soon as it runs, off the start: a
        // large or broken library never delays or stops the bridge from listening.
        let libraries = Libraries::open(data);
        seed_sets(libraries.sets());
        for library in libraries.all() {
            std::fs::create_dir_all(library.dir()).ok();
        }
        if let Some(source) = source {
            show.source = source;
        }
        // A show opens on the stage, never on a test pattern left on at the last set-up.
        show.stage_outputs = show.stage_outputs.without_test_patterns();
        // A full disk or a show file in the way never stops a start: the show runs, every
        // dashboard says it is not saved, and the service keeps trying.
        if let Err(err) = file.save(&SavedShow::new(token.clone(), show.clone())) {
            tracing::error!("the show could not be saved: {err}; trying again every few seconds");
            show.unsaved = Some(err.to_string());
        }

        let mut recording = None;
        if let Some(path) = record {
            match Recorder::start(path) {
                Ok(handle) => {
                    show.recording = Some(RecordingStatus {
                        file: path.display().to_string(),
                        started_unix_micros: unix_time_micros(),
                    });
                    recording = Some(handle.watch());
                    // The channel is new and empty: this cannot be full.
                    control.try_send(PipelineControl::Record(Some(handle))).ok();
                }
                Err(err) => {
                    // The show comes up; the dashboards say it is not being recorded.
                    let failure = format!("cannot record to {}: {err}", path.display());
                    tracing::error!("{failure}");
                    show.recording_failed = Some(failure);
                }
            }
        }

        let versions = VersionStore::new(data.history());
        versions.prune(&show.history);
        let (state_tx, state_rx) = watch::channel(Arc::new(show));
        let (requests, requests_rx) = mpsc::channel(REQUEST_QUEUE);
        let (measured, measured_rx) = mpsc::channel(1);
        let (walked, walked_rx) = mpsc::channel(1);
        let (fused_again, fused_again_rx) = mpsc::channel(1);
        let saves = Arc::new(SaveCounters::default());
        let task = ShowTask {
            state: state_tx,
            file,
            token: token.clone(),
            libraries: libraries.clone(),
            checks: Checks::default(),
            takes_dir: data.takes(),
            control,
            recording,
            cameras,
            measured,
            nodes,
            walked,
            fused_again,
            saves: saves.clone(),
            versions,
            deleted_dir: data.deleted(),
        };
        tokio::spawn(task.run(requests_rx, measured_rx, walked_rx, fused_again_rx));
        Ok(Self {
            requests,
            state: state_rx,
            token: token.into(),
            libraries,
            takes_dir: data.takes(),
            saves,
        })
    }

    /// The show now and every change after.
    pub fn subscribe(&self) -> watch::Receiver<Arc<ShowState>> {
        self.state.clone()
    }

    /// The show now.
    pub fn current(&self) -> Arc<ShowState> {
        self.state.borrow().clone()
    }

    /// Whether `given` is the operator token (constant time).
    pub fn token_matches(&self, given: &str) -> bool {
        token::matches(&self.token, given)
    }

    /// The operator token, for the URL the bridge prints.
    pub fn token(&self) -> &str {
        &self.token
    }

    /// How the show file's saves go.
    pub fn save_figures(&self) -> SaveFigures {
        self.saves.figures()
    }

    /// The takes folder.
    pub fn takes_dir(&self) -> &Path {
        &self.takes_dir
    }

    /// The models folder, served under `/models/`.
    pub fn models_dir(&self) -> &Path {
        self.libraries.models().dir()
    }

    /// The show's libraries.
    pub fn libraries(&self) -> &Libraries {
        &self.libraries
    }

    /// Validates and applies a command; the new state is saved and published before this
    /// returns.
    pub async fn command(&self, command: Command) -> Result<(), CommandError> {
        let (reply, answer) = oneshot::channel();
        self.requests
            .send(Request::Command(command, reply))
            .await
            .map_err(|_| stopped())?;
        answer.await.map_err(|_| stopped())?
    }

    /// Checks an upload for the library in `folder` and keeps it if it is usable; it is in the
    /// published state's listing when this returns.
    pub async fn upload(
        &self,
        folder: &'static str,
        name: String,
        bytes: Vec<u8>,
    ) -> Result<serde_json::Value, UploadError> {
        let (reply, answer) = oneshot::channel();
        let gone = |name: &str| UploadError::Io {
            name: name.to_owned(),
            source: std::io::Error::other("the bridge is shutting down"),
        };
        let for_error = name.clone();
        self.requests
            .send(Request::Upload {
                folder,
                name,
                bytes,
                reply,
            })
            .await
            .map_err(|_| gone(&for_error))?;
        answer.await.map_err(|_| gone(&for_error))?
    }
}

/// A new show's sets folder gets the built-in studio set, so a set can be tried at once. Only
/// when the folder is new: a set the operator removed stays removed.
fn seed_sets(sets: &SetLibrary) {
    if sets.dir().exists() {
        return;
    }
    let studio = shared::avatar::studio_set::studio_set_glb();
    let name = shared::avatar::studio_set::STUDIO_SET_NAME;
    let seeded = SetLibrary::check_upload(name, &studio, &|| false)
        .and_then(|triangles| sets.keep(name, &studio, triangles));
    if let Err(err) = seeded {
        tracing::warn!("the sets folder has no studio set: {err}");
    }
    std::fs::create_dir_all(sets.dir()).ok();
}

fn stopped() -> CommandError {
    CommandError::NotNow(said!("bridge-shutting-down"))
}

/// Where the folder scan that runs beside the service stands.
#[derive(Debug, Default)]
struct Scan {
    /// One is running.
    running: bool,
    /// An upload was kept since it began: its listing may lack the file.
    stale: bool,
}

struct ShowTask {
    state: watch::Sender<Arc<ShowState>>,
    file: ShowFile,
    token: String,
    libraries: Libraries,
    /// Where uploads and scans are checked, two at a time.
    checks: Checks,
    takes_dir: PathBuf,
    control: mpsc::Sender<PipelineControl>,
    /// The take being recorded, watched for a disk that fails.
    recording: Option<RecordingWatch>,
    /// The camera pages' pictures, for the "stand still" helper.
    cameras: CameraFeeds,
    /// Where a measurement of the cameras' mount ends.
    measured: mpsc::Sender<Result<CameraMount, String>>,
    /// The sensor nodes, for the walk calibration.
    nodes: crate::node::receive::Nodes,
    /// Where a walk calibration ends.
    walked: mpsc::Sender<Walked>,
    /// Where a take fused again ends.
    fused_again: mpsc::Sender<FuseAgainStatus>,
    /// How saving goes.
    saves: Arc<SaveCounters>,
    /// The show's kept versions.
    versions: VersionStore,
    /// Where deleted library files go.
    deleted_dir: PathBuf,
}

/// How the show file's saves go, for `/metrics`: every change is saved before it is answered,
/// so a slow disk is a slow dashboard.
#[derive(Debug, Default)]
pub struct SaveCounters {
    saves: AtomicU64,
    failures: AtomicU64,
    last_micros: AtomicU64,
    max_micros: AtomicU64,
}

/// A reading of [`SaveCounters`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SaveFigures {
    /// Saves attempted since the bridge started.
    pub saves: u64,
    /// Of those, how many failed.
    pub failures: u64,
    /// How long the last one took, microseconds.
    pub last_micros: u64,
    /// The longest, microseconds.
    pub max_micros: u64,
}

impl SaveCounters {
    fn record(&self, took: Duration, failed: bool) {
        let micros = u64::try_from(took.as_micros()).unwrap_or(u64::MAX);
        self.saves.fetch_add(1, Ordering::Relaxed);
        if failed {
            self.failures.fetch_add(1, Ordering::Relaxed);
        }
        self.last_micros.store(micros, Ordering::Relaxed);
        self.max_micros.fetch_max(micros, Ordering::Relaxed);
    }

    /// The figures now.
    pub fn figures(&self) -> SaveFigures {
        SaveFigures {
            saves: self.saves.load(Ordering::Relaxed),
            failures: self.failures.load(Ordering::Relaxed),
            last_micros: self.last_micros.load(Ordering::Relaxed),
            max_micros: self.max_micros.load(Ordering::Relaxed),
        }
    }
}

/// How a walk calibration came out: the reference and each other node, or why nothing.
type Walked = Result<(String, Vec<WalkOutcome>), String>;

impl ShowTask {
    async fn run(
        mut self,
        mut requests: mpsc::Receiver<Request>,
        mut measured: mpsc::Receiver<Result<CameraMount, String>>,
        mut walked: mpsc::Receiver<Walked>,
        mut fused_again: mpsc::Receiver<FuseAgainStatus>,
    ) {
        let mut rescan = tokio::time::interval(RESCAN_EVERY);
        rescan.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        // Uploads and scans are checked beside this loop, so no command waits for a file.
        let (uploaded_tx, mut uploaded) = mpsc::channel(REQUEST_QUEUE);
        let (scanned_tx, mut scanned) = mpsc::channel::<Vec<Listing>>(1);
        let mut scan = Scan::default();
        loop {
            tokio::select! {
                request = requests.recv() => match request {
                    None => break,
                    Some(Request::Command(command, reply)) => {
                        let moves_files = matches!(
                            command,
                            Command::DeleteFile { .. } | Command::RenameFile { .. }
                        );
                        let result = self.command(command).await;
                        // A scan that read the folder before the file moved would list it
                        // as it was: its result is not used.
                        if moves_files && result.is_ok() {
                            scan.stale = true;
                        }
                        reply.send(result).ok();
                    }
                    Some(Request::Upload { folder, name, bytes, reply }) => {
                        if self.state.borrow().mode == ShowMode::Show {
                            reply.send(Err(UploadError::Locked)).ok();
                            continue;
                        }
                        let Some(library) = self.libraries.get(folder).cloned() else {
                            reply.send(Err(UploadError::BadName(format!(
                                "there is no library {folder:?}"
                            )))).ok();
                            continue;
                        };
                        let (checks, done) = (self.checks.clone(), uploaded_tx.clone());
                        tokio::spawn(async move {
                            let stored = library.upload(&checks, name, bytes).await;
                            done.send((stored, reply)).await.ok();
                        });
                    }
                },
                // An upload checked and kept: listed before its reply, so the uploader can
                // choose it at once.
                Some((stored, reply)) = uploaded.recv() => {
                    let stored: Result<Stored, UploadError> = stored;
                    let answer = stored.map(|Stored { info, log, listing }| {
                        tracing::info!("{log}");
                        self.publish_listings(vec![listing]);
                        // A scan that read the folder before this file was kept would list
                        // it without: its result is not used.
                        scan.stale = true;
                        info
                    });
                    reply.send(answer).ok();
                }
                Some(listings) = scanned.recv() => {
                    scan.running = false;
                    if !std::mem::take(&mut scan.stale) {
                        self.publish_listings(listings);
                    }
                }
                Some(result) = measured.recv() => self.camera_measured(result).await,
                Some(result) = walked.recv() => self.nodes_walked(result).await,
                Some(status) = fused_again.recv() => self.take_fused_again(status),
                _ = rescan.tick() => {
                    self.check_recording().await;
                    if !scan.running {
                        scan = Scan { running: true, stale: false };
                        let (libraries, checks, done) =
                            (self.libraries.clone(), self.checks.clone(), scanned_tx.clone());
                        tokio::spawn(async move {
                            let mut listings = Vec::with_capacity(libraries.all().len());
                            for library in libraries.all() {
                                listings.push(library.scan(&checks).await);
                            }
                            done.send(listings).await.ok();
                        });
                    }
                    self.retry_save().await;
                }
            }
        }
    }

    /// Writes libraries' listings into the show, and publishes it if that changed it.
    fn publish_listings(&mut self, listings: Vec<Listing>) {
        let mut next = ShowState::clone(&self.state.borrow());
        let mut changed = false;
        for listing in listings {
            changed |= listing.apply(&mut next);
        }
        if changed {
            next.revision = next.revision.wrapping_add(1);
            self.state.send_replace(Arc::new(next));
        }
    }

    /// The helper's seconds are over: the measured mount feeds the cameras (if they still feed
    /// the stage), and every dashboard says what came of it.
    async fn camera_measured(&mut self, result: Result<CameraMount, String>) {
        let before = self.state.borrow().clone();
        let mut next = ShowState::clone(&before);
        let status = match (result, &mut next.source) {
            (Ok(measured), SourceChoice::Cameras { mount, .. }) => {
                tracing::info!("the cameras' mount measured: {measured:?}");
                *mount = measured;
                let mount = measured;
                MeasureStatus::Measured(mount)
            }
            (Ok(_), _) => MeasureStatus::Failed(
                "the cameras stopped feeding the stage while they were measured".to_owned(),
            ),
            (Err(why), _) => {
                tracing::info!("the cameras' mount was not measured: {why}");
                MeasureStatus::Failed(why)
            }
        };
        next.camera_measure = Some(status);
        next.revision = next.revision.wrapping_add(1);
        let mut next = self
            .keep_version(before, next, Change::CamerasMeasured)
            .await;
        next.unsaved = self.save(&next).await.err();
        self.state.send_replace(Arc::new(next));
    }

    /// A take fused again, or not: every dashboard says so; the new take is listed by the next
    /// scan.
    fn take_fused_again(&mut self, status: FuseAgainStatus) {
        let mut next = ShowState::clone(&self.state.borrow());
        next.fuse_again = Some(status);
        next.revision = next.revision.wrapping_add(1);
        self.state.send_replace(Arc::new(next));
    }

    /// The walk is over: every node it placed keeps its new place in the show (the others keep
    /// theirs), and every dashboard says how each came out.
    async fn nodes_walked(&mut self, walked: Walked) {
        let before = self.state.borrow().clone();
        let mut next = ShowState::clone(&before);
        let status = match walked {
            Ok((reference, outcomes)) => {
                if next.nodes.reference.as_deref() != Some(reference.as_str()) {
                    // Placed against another node: the old places were measured from elsewhere.
                    next.nodes.placements.clear();
                    next.nodes.reference = Some(reference.clone());
                }
                for outcome in &outcomes {
                    match &outcome.result {
                        Ok(placement) => {
                            tracing::info!(
                                "node {:?} placed: {:.1}°, {:?} m, {:.1} mm",
                                placement.node,
                                placement.yaw_deg,
                                placement.offset_m,
                                placement.residual_mm
                            );
                            next.nodes.placements.retain(|p| p.node != placement.node);
                            if next.nodes.placements.len() < shared::nodes::MAX_NODE_PLACEMENTS {
                                next.nodes.placements.push(placement.clone());
                            }
                        }
                        Err(why) => tracing::info!("node {:?} not placed: {why}", outcome.node),
                    }
                }
                next.nodes.placements.sort_by(|a, b| a.node.cmp(&b.node));
                WalkStatus::Done {
                    reference,
                    nodes: outcomes,
                }
            }
            Err(why) => {
                tracing::info!("the walk placed no node: {why}");
                WalkStatus::Failed(why)
            }
        };
        next.node_walk = Some(status);
        next.revision = next.revision.wrapping_add(1);
        let mut next = self.keep_version(before, next, Change::NodesWalked).await;
        next.unsaved = self.save(&next).await.err();
        self.state.send_replace(Arc::new(next));
    }

    /// A take whose disk failed: the pipeline stops feeding it, and every dashboard says why
    /// and what the take keeps (within one rescan, 2 s).
    async fn check_recording(&mut self) {
        let Some(failure) = self.recording.as_ref().and_then(RecordingWatch::failure) else {
            // The fused take goes on; a node's stream that could not be kept is said.
            let streams = self.nodes.stream_failures().join("; ");
            if self.recording.is_some()
                && !streams.is_empty()
                && self.state.borrow().recording_failed.as_deref() != Some(streams.as_str())
            {
                let mut next = ShowState::clone(&self.state.borrow());
                next.recording_failed = Some(streams);
                next.revision = next.revision.wrapping_add(1);
                self.state.send_replace(Arc::new(next));
            }
            return;
        };
        self.recording = None;
        self.nodes.keep_streams(None);
        self.tell_pipeline(PipelineControl::Record(None)).await.ok();
        let mut next = ShowState::clone(&self.state.borrow());
        next.recording = None;
        next.recording_failed = Some(failure);
        next.revision = next.revision.wrapping_add(1);
        next.unsaved = self.save(&next).await.err();
        self.state.send_replace(Arc::new(next));
    }

    async fn command(&mut self, command: Command) -> Result<(), CommandError> {
        let before = self.state.borrow().clone();
        let mut next = ShowState::clone(&before);
        let effect = next.apply(&command)?;
        match effect {
            Effect::None => {}
            Effect::DeleteFile { library, name } => {
                let (dir, deleted) = (self.library_dir(library), self.deleted_dir.clone());
                let log = name.clone();
                let went = tokio::task::spawn_blocking(move || {
                    library_files::delete(library, &dir, &deleted, &name)
                })
                .await
                .map_err(|err| CommandError::NotNow(said!("bridge-failed", why = err.to_string())))?
                .map_err(|err| {
                    CommandError::NotNow(said!(
                        "bridge-not-deleted",
                        name = &log,
                        why = err.to_string()
                    ))
                })?;
                tracing::info!("{log} deleted: kept as {}", went.display());
            }
            Effect::RenameFile { library, from, to } => {
                let dir = self.library_dir(library);
                let log = format!("{from} → {to}");
                tokio::task::spawn_blocking(move || {
                    library_files::rename(library, &dir, &from, &to)
                })
                .await
                .map_err(|err| CommandError::NotNow(said!("bridge-failed", why = err.to_string())))?
                .map_err(|err| {
                    CommandError::NotNow(said!(
                        "bridge-not-renamed",
                        name = &log,
                        why = err.to_string()
                    ))
                })?;
                tracing::info!("renamed {log}");
            }
            Effect::Restore(id) => {
                let versions = self.versions.clone();
                let version = tokio::task::spawn_blocking(move || versions.read(id))
                    .await
                    .map_err(|err| {
                        CommandError::NotNow(said!("bridge-failed", why = err.to_string()))
                    })?
                    .map_err(|err| {
                        CommandError::NotNow(said!(
                            "bridge-version-unreadable",
                            id = id,
                            why = err.to_string()
                        ))
                    })?;
                next.restore(&version, id)?;
                tracing::info!(
                    "the show went to version {id}: {}",
                    next.history.current().map_or("", |v| v.what.as_str())
                );
            }
            Effect::Swap(a, b) => self.tell_pipeline(PipelineControl::Swap(a, b)).await?,
            Effect::Transport(transport) => {
                self.tell_pipeline(PipelineControl::Transport(transport))
                    .await?;
            }
            Effect::StartRecording => {
                let path = new_take_path(&self.takes_dir);
                let handle = std::fs::create_dir_all(&self.takes_dir)
                    .and_then(|()| Recorder::start(&path))
                    .map_err(|err| {
                        CommandError::NotNow(said!(
                            "bridge-cannot-record",
                            path = path.display().to_string(),
                            why = err.to_string()
                        ))
                    })?;
                next.recording = Some(RecordingStatus {
                    file: path
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    started_unix_micros: unix_time_micros(),
                });
                tracing::info!("recording to {}", path.display());
                if next.nodes.keep_streams
                    && let Some(name) = path.file_name().and_then(|n| n.to_str())
                {
                    self.nodes
                        .keep_streams(Some(self.takes_dir.join(library::node_streams_dir(name))));
                }
                self.recording = Some(handle.watch());
                self.tell_pipeline(PipelineControl::Record(Some(handle)))
                    .await?;
            }
            Effect::StopRecording => {
                self.recording = None;
                self.nodes.keep_streams(None);
                self.tell_pipeline(PipelineControl::Record(None)).await?;
                tracing::info!("recording stopped");
            }
            Effect::FuseAgain(take) => {
                let (takes, setup, done) = (
                    self.libraries.takes().clone(),
                    next.nodes.clone(),
                    self.fused_again.clone(),
                );
                tracing::info!("fusing {take} again with the places now");
                tokio::task::spawn_blocking(move || {
                    let status = fuse_again::fuse_take_again(&takes, &take, &setup);
                    done.blocking_send(status).ok();
                });
            }
            Effect::CalibrateNodes(ask) => {
                let (nodes, done) = (self.nodes.clone(), self.walked.clone());
                let until = unix_time_micros() + (f64::from(ask.seconds) * 1e6) as u64;
                next.node_walk = Some(WalkStatus::Walking {
                    until_unix_micros: until,
                });
                tracing::info!("the calibration walk: {} s", ask.seconds);
                tokio::spawn(async move {
                    let samples = crate::fusion::source::record_walk(&nodes, ask.seconds).await;
                    let placed = tokio::task::spawn_blocking(move || {
                        crate::fusion::placing::place_nodes(&samples, ask.reference.as_deref())
                    })
                    .await
                    .unwrap_or_else(|err| Err(format!("the placing failed: {err}")));
                    done.send(placed).await.ok();
                });
            }
            Effect::MeasureCameras { ask, mount } => {
                let (cameras, done) = (self.cameras.clone(), self.measured.clone());
                tracing::info!("measuring the cameras' mount: {ask:?}");
                tokio::task::spawn_blocking(move || {
                    let pictures = cameras.collect(Duration::from_secs_f32(measure::MEASURE_S));
                    done.blocking_send(measure::measure_pictures(&pictures, &ask, &mount))
                        .ok();
                });
            }
        }
        if let Some(change) = command.undo_change() {
            next = self.keep_version(before, next, change).await;
        }
        // The show goes on either way: the change is on stage; a save that failed is said in the
        // reply and in the state (every dashboard shows it) and tried again every rescan.
        next.unsaved = self.save(&next).await.err();
        let unsaved = next.unsaved.clone();
        self.state.send_replace(Arc::new(next));
        match unsaved {
            None => Ok(()),
            Some(reason) => Err(CommandError::NotSaved(reason)),
        }
    }

    /// The folder of `library`.
    fn library_dir(&self, library: LibraryName) -> PathBuf {
        match library {
            LibraryName::Models => self.libraries.models().dir().to_owned(),
            LibraryName::Takes => self.libraries.takes().dir().to_owned(),
            LibraryName::Sets => self.libraries.sets().dir().to_owned(),
        }
    }

    /// Keeps the change from `before` to `next` as a version for undo, and returns `next` with
    /// its history so. Written before the show file that lists it: a crash between leaves an
    /// orphan file (pruned at the next start), never a listed version without its file.
    async fn keep_version(
        &self,
        before: Arc<ShowState>,
        next: ShowState,
        change: Change,
    ) -> ShowState {
        let versions = self.versions.clone();
        let now = unix_time_micros();
        let fallback = next.clone();
        tokio::task::spawn_blocking(move || {
            let mut next = next;
            versions.keep(&before, &mut next, change, now);
            next
        })
        .await
        .unwrap_or(fallback)
    }

    /// Writes `show` to the show file; the error says why not.
    async fn save(&self, show: &ShowState) -> Result<(), String> {
        let saved = SavedShow::new(self.token.clone(), show.clone());
        let file = self.file.clone();
        let started = std::time::Instant::now();
        let written = tokio::task::spawn_blocking(move || file.save(&saved))
            .await
            .map_err(|err| err.to_string())
            .and_then(|saved| saved.map_err(|err| err.to_string()));
        self.saves.record(started.elapsed(), written.is_err());
        if let Err(err) = &written {
            tracing::error!("the show could not be saved: {err}");
        }
        written
    }

    /// Tries again to save a change that could not be saved.
    async fn retry_save(&mut self) {
        let current = self.state.borrow().clone();
        if current.unsaved.is_none() {
            return;
        }
        let unsaved = self.save(&current).await.err();
        if unsaved.is_none() {
            tracing::info!("the show is saved again");
        }
        if unsaved != current.unsaved {
            let mut next = ShowState::clone(&current);
            next.unsaved = unsaved;
            self.state.send_replace(Arc::new(next));
        }
    }

    async fn tell_pipeline(&self, control: PipelineControl) -> Result<(), CommandError> {
        self.control.send(control).await.map_err(|_| stopped())
    }
}

/// `takes/take-2026-12-12-103144.take`, with a number added if that exists.
fn new_take_path(dir: &Path) -> PathBuf {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let stamp = utc_stamp(secs);
    let mut path = dir.join(format!("take-{stamp}.take"));
    let mut n = 2;
    while path.exists() {
        path = dir.join(format!("take-{stamp}-{n}.take"));
        n += 1;
    }
    path
}

/// `YYYY-MM-DD-hhmmss` in UTC (days to civil date: Howard Hinnant's algorithm).
fn utc_stamp(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let secs = unix_s % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}-{:02}{:02}{:02}",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn take_names_carry_the_utc_time() {
        assert_eq!(utc_stamp(0), "1970-01-01-000000");
        assert_eq!(utc_stamp(1_797_071_504), "2026-12-12-103144");
        assert_eq!(utc_stamp(951_782_400), "2000-02-29-000000");
    }
}
