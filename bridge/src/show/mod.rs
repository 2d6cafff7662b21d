//! The show service: one task owns the [`ShowState`]. It takes commands and uploads through a
//! bounded queue, validates and applies them, saves the show atomically, and publishes each new
//! state to every session (a latest-value channel). What the pipeline must do beyond reading the
//! state (swap performers, start or stop a take) goes to it as a [`PipelineControl`].

pub mod library;
pub mod store;
pub mod token;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use shared::camera::{CameraMount, MeasureStatus};
use shared::show::{Command, CommandError, Effect, ModelInfo, RecordingStatus, SetInfo, ShowState};
use shared::source::{SourceChoice, TakeInfo, Transport};
use tokio::sync::{mpsc, oneshot, watch};

use self::library::{ModelLibrary, SetLibrary, TakeLibrary, UploadError};
use self::store::{SavedShow, ShowFile};
use crate::source::camera::feed::CameraFeeds;
use crate::source::camera::measure;
use crate::take::{Recorder, RecorderHandle, RecordingWatch};
use crate::unix_time_micros;

/// How often the library folders are looked at for files copied in by hand.
const RESCAN_EVERY: Duration = Duration::from_secs(2);
/// Commands waiting for the service; a dashboard waits for its reply, so this never fills in use.
const REQUEST_QUEUE: usize = 64;
/// Uploads checked at once (each on a blocking thread); more wait their turn.
const UPLOADS_AT_ONCE: usize = 2;
/// The longest an upload's check may take. The limits keep checks far shorter (here: real
/// avatars 1–13 ms, the hostile models refused in at most 0.12 s), so only a file
/// nobody has thought of reaches it.
const CHECK_TIME_LIMIT: Duration = Duration::from_secs(20);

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
        self.0.join("models")
    }
    /// Where takes recorded from the dashboard go.
    pub fn takes(&self) -> PathBuf {
        self.0.join("takes")
    }
    /// The sets (scenery) library.
    pub fn sets(&self) -> PathBuf {
        self.0.join("sets")
    }
}

enum Request {
    Command(Command, oneshot::Sender<Result<(), CommandError>>),
    UploadModel(
        String,
        Vec<u8>,
        oneshot::Sender<Result<ModelInfo, UploadError>>,
    ),
    UploadTake(
        String,
        Vec<u8>,
        oneshot::Sender<Result<TakeInfo, UploadError>>,
    ),
    UploadSet(
        String,
        Vec<u8>,
        oneshot::Sender<Result<SetInfo, UploadError>>,
    ),
}

/// An upload checked (and kept, if it passed), for the service to list and answer.
enum Uploaded {
    Model(
        Result<ModelInfo, UploadError>,
        oneshot::Sender<Result<ModelInfo, UploadError>>,
    ),
    Take(
        Result<TakeInfo, UploadError>,
        oneshot::Sender<Result<TakeInfo, UploadError>>,
    ),
    Set(
        Result<SetInfo, UploadError>,
        oneshot::Sender<Result<SetInfo, UploadError>>,
    ),
}

impl std::fmt::Debug for Request {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Command(command, _) => write!(f, "Command({command:?})"),
            Self::UploadModel(name, bytes, _) => {
                write!(f, "UploadModel({name}, {} bytes)", bytes.len())
            }
            Self::UploadTake(name, bytes, _) => {
                write!(f, "UploadTake({name}, {} bytes)", bytes.len())
            }
            Self::UploadSet(name, bytes, _) => {
                write!(f, "UploadSet({name}, {} bytes)", bytes.len())
            }
        }
    }
}

/// The handle sessions use. Cheap to clone.
#[derive(Clone, Debug)]
pub struct ShowService {
    requests: mpsc::Sender<Request>,
    state: watch::Receiver<Arc<ShowState>>,
    token: Arc<str>,
    models_dir: PathBuf,
    takes_dir: PathBuf,
    sets_dir: PathBuf,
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
        // The folders are scanned by the service task as soon as it runs, off the start: a
        // large or broken library never delays or stops the bridge from listening.
        let library = ModelLibrary::new(data.models());
        std::fs::create_dir_all(library.dir()).ok();
        let takes = TakeLibrary::new(data.takes());
        std::fs::create_dir_all(takes.dir()).ok();
        let sets = SetLibrary::new(data.sets());
        seed_sets(&sets);
        if let Some(source) = source {
            show.source = source;
        }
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

        let (state_tx, state_rx) = watch::channel(Arc::new(show));
        let (requests, requests_rx) = mpsc::channel(REQUEST_QUEUE);
        let (measured, measured_rx) = mpsc::channel(1);
        let saves = Arc::new(SaveCounters::default());
        let task = ShowTask {
            state: state_tx,
            file,
            token: token.clone(),
            library: library.clone(),
            takes,
            sets: sets.clone(),
            control,
            recording,
            cameras,
            measured,
            saves: saves.clone(),
        };
        tokio::spawn(task.run(requests_rx, measured_rx));
        Ok(Self {
            requests,
            state: state_rx,
            token: token.into(),
            models_dir: library.dir().to_owned(),
            takes_dir: data.takes(),
            sets_dir: sets.dir().to_owned(),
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
        &self.models_dir
    }

    /// The sets folder, served under `/sets/`.
    pub fn sets_dir(&self) -> &Path {
        &self.sets_dir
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

    /// Checks and stores an uploaded model; it is in the published state's library when this
    /// returns.
    pub async fn upload(&self, name: String, bytes: Vec<u8>) -> Result<ModelInfo, UploadError> {
        self.send_upload(name, |name, reply| Request::UploadModel(name, bytes, reply))
            .await
    }

    /// Checks and stores an uploaded recording (a take or an importable format); it is in the
    /// published state's takes when this returns.
    pub async fn upload_take(&self, name: String, bytes: Vec<u8>) -> Result<TakeInfo, UploadError> {
        self.send_upload(name, |name, reply| Request::UploadTake(name, bytes, reply))
            .await
    }

    /// Checks and stores an uploaded set; it is in the published state's sets when this returns.
    pub async fn upload_set(&self, name: String, bytes: Vec<u8>) -> Result<SetInfo, UploadError> {
        self.send_upload(name, |name, reply| Request::UploadSet(name, bytes, reply))
            .await
    }

    async fn send_upload<T>(
        &self,
        name: String,
        request: impl FnOnce(String, oneshot::Sender<Result<T, UploadError>>) -> Request,
    ) -> Result<T, UploadError> {
        let (reply, answer) = oneshot::channel();
        let gone = |name: &str| UploadError::Io {
            name: name.to_owned(),
            source: std::io::Error::other("the bridge is shutting down"),
        };
        let for_error = name.clone();
        self.requests
            .send(request(name, reply))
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
    let seeded = SetLibrary::check_upload(name, &studio)
        .and_then(|triangles| sets.keep(name, &studio, triangles));
    if let Err(err) = seeded {
        tracing::warn!("the sets folder has no studio set: {err}");
    }
    std::fs::create_dir_all(sets.dir()).ok();
}

fn stopped() -> CommandError {
    CommandError::NotNow("the bridge is shutting down".to_owned())
}

struct ShowTask {
    state: watch::Sender<Arc<ShowState>>,
    file: ShowFile,
    token: String,
    library: ModelLibrary,
    takes: TakeLibrary,
    sets: SetLibrary,
    control: mpsc::Sender<PipelineControl>,
    /// The take being recorded, watched for a disk that fails.
    recording: Option<RecordingWatch>,
    /// The camera pages' pictures, for the "stand still" helper.
    cameras: CameraFeeds,
    /// Where a measurement of the cameras' mount ends.
    measured: mpsc::Sender<Result<CameraMount, String>>,
    /// How saving goes.
    saves: Arc<SaveCounters>,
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

impl ShowTask {
    async fn run(
        mut self,
        mut requests: mpsc::Receiver<Request>,
        mut measured: mpsc::Receiver<Result<CameraMount, String>>,
    ) {
        let mut rescan = tokio::time::interval(RESCAN_EVERY);
        rescan.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let (uploaded_tx, mut uploaded) = mpsc::channel(UPLOADS_AT_ONCE);
        let checks = Arc::new(tokio::sync::Semaphore::new(UPLOADS_AT_ONCE));
        loop {
            tokio::select! {
                request = requests.recv() => match request {
                    None => break,
                    Some(Request::Command(command, reply)) => {
                        let result = self.command(command).await;
                        reply.send(result).ok();
                    }
                    Some(Request::UploadModel(name, bytes, reply)) => {
                        let (library, done) = (self.library.clone(), uploaded_tx.clone());
                        let checks = checks.clone();
                        tokio::spawn(async move {
                            let stored = store(library, checks, CHECK_TIME_LIMIT, name, bytes).await;
                            done.send(Uploaded::Model(stored, reply)).await.ok();
                        });
                    }
                    Some(Request::UploadTake(name, bytes, reply)) => {
                        let (takes, done) = (self.takes.clone(), uploaded_tx.clone());
                        let checks = checks.clone();
                        tokio::spawn(async move {
                            let stored = store(takes, checks, CHECK_TIME_LIMIT, name, bytes).await;
                            done.send(Uploaded::Take(stored, reply)).await.ok();
                        });
                    }
                    Some(Request::UploadSet(name, bytes, reply)) => {
                        let (sets, done) = (self.sets.clone(), uploaded_tx.clone());
                        let checks = checks.clone();
                        tokio::spawn(async move {
                            let stored = store(sets, checks, CHECK_TIME_LIMIT, name, bytes).await;
                            done.send(Uploaded::Set(stored, reply)).await.ok();
                        });
                    }
                },
                // An upload checked (beside this loop, so no command waits for it): listed
                // before its reply, so the uploader can choose it at once.
                Some(uploaded) = uploaded.recv() => match uploaded {
                    Uploaded::Model(stored, reply) => {
                        if let Ok(info) = &stored {
                            tracing::info!("model {} uploaded ({} bytes)", info.name, info.size_bytes);
                            self.rescan().await;
                        }
                        reply.send(stored).ok();
                    }
                    Uploaded::Take(stored, reply) => {
                        if let Ok(info) = &stored {
                            tracing::info!("recording {} uploaded ({} frames)", info.name, info.frames);
                            self.rescan().await;
                        }
                        reply.send(stored).ok();
                    }
                    Uploaded::Set(stored, reply) => {
                        if let Ok(info) = &stored {
                            tracing::info!("set {} uploaded ({} triangles)", info.name, info.triangles);
                            self.rescan().await;
                        }
                        reply.send(stored).ok();
                    }
                },
                Some(result) = measured.recv() => self.camera_measured(result).await,
                _ = rescan.tick() => {
                    self.check_recording().await;
                    self.rescan().await;
                    self.retry_save().await;
                }
            }
        }
    }

    async fn rescan(&mut self) {
        let (library, takes, sets) = (self.library.clone(), self.takes.clone(), self.sets.clone());
        let Ok((models, takes, sets)) =
            tokio::task::spawn_blocking(move || (library.scan(), takes.scan(), sets.scan())).await
        else {
            return;
        };
        let current = self.state.borrow().clone();
        if models != current.models || takes != current.takes || sets != current.sets {
            let mut next = ShowState::clone(&current);
            next.models = models;
            next.takes = takes;
            next.sets = sets;
            next.revision = next.revision.wrapping_add(1);
            self.state.send_replace(Arc::new(next));
        }
    }

    /// The helper's seconds are over: the measured mount feeds the cameras (if they still feed
    /// the stage), and every dashboard says what came of it.
    async fn camera_measured(&mut self, result: Result<CameraMount, String>) {
        let mut next = ShowState::clone(&self.state.borrow());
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
        next.unsaved = self.save(&next).await.err();
        self.state.send_replace(Arc::new(next));
    }

    /// A take whose disk failed: the pipeline stops feeding it, and every dashboard says why
    /// and what the take keeps (within one rescan, 2 s).
    async fn check_recording(&mut self) {
        let Some(failure) = self.recording.as_ref().and_then(RecordingWatch::failure) else {
            return;
        };
        self.recording = None;
        self.tell_pipeline(PipelineControl::Record(None)).await.ok();
        let mut next = ShowState::clone(&self.state.borrow());
        next.recording = None;
        next.recording_failed = Some(failure);
        next.revision = next.revision.wrapping_add(1);
        next.unsaved = self.save(&next).await.err();
        self.state.send_replace(Arc::new(next));
    }

    async fn command(&mut self, command: Command) -> Result<(), CommandError> {
        let mut next = ShowState::clone(&self.state.borrow());
        let effect = next.apply(&command)?;
        match effect {
            Effect::None => {}
            Effect::Swap(a, b) => self.tell_pipeline(PipelineControl::Swap(a, b)).await?,
            Effect::Transport(transport) => {
                self.tell_pipeline(PipelineControl::Transport(transport))
                    .await?;
            }
            Effect::StartRecording => {
                let path = new_take_path(self.takes.dir());
                let handle = std::fs::create_dir_all(self.takes.dir())
                    .and_then(|()| Recorder::start(&path))
                    .map_err(|err| {
                        CommandError::NotNow(format!("cannot record to {}: {err}", path.display()))
                    })?;
                next.recording = Some(RecordingStatus {
                    file: path
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    started_unix_micros: unix_time_micros(),
                });
                tracing::info!("recording to {}", path.display());
                self.recording = Some(handle.watch());
                self.tell_pipeline(PipelineControl::Record(Some(handle)))
                    .await?;
            }
            Effect::StopRecording => {
                self.recording = None;
                self.tell_pipeline(PipelineControl::Record(None)).await?;
                tracing::info!("recording stopped");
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

/// Checks an upload off the async runtime, at most [`UPLOADS_AT_ONCE`] at a time and for at
/// most `time_limit` ([`CHECK_TIME_LIMIT`]), then keeps it. A check that runs out of time keeps nothing (its
/// thread finishes on its own, bounded by the limits, and its answer is dropped).
async fn store<K: library::LibraryKind>(
    library: library::Library<K>,
    checks: Arc<tokio::sync::Semaphore>,
    time_limit: Duration,
    name: String,
    bytes: Vec<u8>,
) -> Result<K::Info, UploadError> {
    let failed = |name: &str, err: std::io::Error| UploadError::Io {
        name: name.to_owned(),
        source: err,
    };
    let Ok(_turn) = checks.acquire_owned().await else {
        return Err(failed(
            &name,
            std::io::Error::other("the bridge is shutting down"),
        ));
    };
    let bytes = Arc::new(bytes);
    let checking = tokio::task::spawn_blocking({
        let (name, bytes) = (name.clone(), bytes.clone());
        move || library::Library::<K>::check_upload(&name, &bytes)
    });
    let summary = match tokio::time::timeout(time_limit, checking).await {
        Ok(Ok(checked)) => checked?,
        Ok(Err(join)) => return Err(failed(&name, std::io::Error::other(join))),
        Err(_) => {
            return Err(UploadError::Refused {
                name,
                reason: format!(
                    "checking it took longer than {:.1} s, so it is not kept",
                    time_limit.as_secs_f64()
                ),
            });
        }
    };
    let for_error = name.clone();
    tokio::task::spawn_blocking(move || library.keep(&name, &bytes, summary))
        .await
        .unwrap_or_else(|join| Err(failed(&for_error, std::io::Error::other(join))))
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

    /// A library whose check takes 600 ms.
    #[derive(Clone)]
    struct Slow;

    impl library::LibraryKind for Slow {
        type Summary = ();
        type Info = ();
        const MAX_BYTES: usize = 100;
        fn validate_name(_: &str) -> Result<(), String> {
            Ok(())
        }
        fn check(_: &str, _: &[u8]) -> Result<(), String> {
            std::thread::sleep(Duration::from_millis(600));
            Ok(())
        }
        fn info(_: String, _: u64, _: Result<(), String>) {}
    }

    #[tokio::test]
    async fn an_upload_whose_check_runs_out_of_time_is_refused_and_never_kept() {
        let dir = std::env::temp_dir().join(format!("kehastus-slow-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        let library = library::Library::<Slow>::new(dir.clone());
        let checks = Arc::new(tokio::sync::Semaphore::new(UPLOADS_AT_ONCE));
        let short = Duration::from_millis(100);
        let refused = store(library.clone(), checks.clone(), short, "a".into(), vec![1])
            .await
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(refused.contains("longer than 0.1 s"), "{refused}");
        // The check finishes on its own thread afterwards: still nothing is kept.
        tokio::time::sleep(Duration::from_millis(900)).await;
        assert!(!dir.join("a").exists());
        // With time enough, the same upload is kept.
        let long = Duration::from_secs(5);
        assert!(
            store(library, checks, long, "a".into(), vec![1])
                .await
                .is_ok()
        );
        assert!(dir.join("a").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
