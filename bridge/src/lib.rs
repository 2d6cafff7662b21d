//! The Kehastus bridge: reads a body-tracking source, runs every frame through the pipeline
//! (calibrate → track), and streams the result to the stage, the operator dashboards and any
//! preview over WebSocket, next to the HTTP server for the pages.
//!
//! [`start`] runs it in-process (tests use `127.0.0.1:0`); the `kehastus` binary wraps it.

pub mod calibrate;
pub mod clients;
pub mod config;
pub mod door;
pub mod eval;
pub mod export;
pub mod fanout;
pub mod feet;
pub mod files;
#[cfg(feature = "film")]
pub mod film;
pub mod filter;
pub mod hands;
pub mod hub;
pub mod metrics;
pub mod osc_in;
pub mod output;
pub mod pipeline;
pub mod pose;
pub mod rate_log;
pub mod server;
pub mod show;
pub mod source;
pub mod take;
pub mod track;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::Context as _;
use shared::protocol::FilterReadout;
use shared::show::ShowState;
use tokio::sync::{mpsc, oneshot, watch};
use tokio::task::JoinHandle;

use shared::source::{SourceChoice, SourceHealth, Transport};

use crate::calibrate::Calibration;
use crate::config::Config;
use crate::pipeline::Pipeline;
use crate::show::{DataDir, PipelineControl, ShowService};
use crate::source::SourceHandle;
use crate::source::choose::SensorOptions;

/// A running bridge.
#[derive(Debug)]
pub struct Bridge {
    local_addr: SocketAddr,
    shutdown: Option<oneshot::Sender<()>>,
    sessions_shutdown: watch::Sender<bool>,
    server: JoinHandle<std::io::Result<()>>,
    pipeline: JoinHandle<()>,
    show: ShowService,
}

/// What the pipeline task reports about itself, once a second.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PipelineStatus {
    /// Frames the source delivered over the last second.
    pub source_frames_per_s: f32,
    /// The filter's live jitter and lag.
    pub filter: Option<FilterReadout>,
    /// The sensor's height and tilt from the floor it sees.
    pub sensor: Option<shared::protocol::SensorPlacement>,
    /// The running source's health.
    pub source: SourceHealth,
    /// The rate the source produces frames at, Hz.
    pub frame_rate_hz: f32,
}

impl Bridge {
    /// The address the HTTP server listens on (with the real port when 0 was asked for).
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// The operator token (for the URL the binary prints).
    pub fn token(&self) -> &str {
        self.show.token()
    }

    /// The show service.
    pub fn show(&self) -> &ShowService {
        &self.show
    }

    /// Stops accepting connections, ends the pipeline and waits for both.
    pub async fn shutdown(mut self) -> anyhow::Result<()> {
        if let Some(tx) = self.shutdown.take() {
            tx.send(()).ok();
        }
        self.sessions_shutdown.send_replace(true);
        self.pipeline.abort();
        self.server.await.context("the server task failed")??;
        Ok(())
    }

    /// Runs until the server stops by itself (it does not, unless it fails).
    pub async fn wait(mut self) -> anyhow::Result<()> {
        (&mut self.server)
            .await
            .context("the server task failed")?
            .context("the server stopped")
    }
}

/// Starts the show, the source, the pipeline and the server; returns once the server listens.
pub async fn start(config: Config) -> anyhow::Result<Bridge> {
    if let Some(SourceChoice::File { path, .. }) = &config.source {
        // A recording named on the command line is read now: a typo ends the start with the
        // reason, instead of a source that keeps retrying.
        take::load_any(std::path::Path::new(path))
            .with_context(|| format!("cannot replay {path}"))?;
    }
    let (control_tx, control_rx) = mpsc::channel(16);
    let cameras = source::camera::feed::CameraFeeds::default();
    let data = DataDir(config.data_dir.clone());
    let show = ShowService::start(
        &data,
        config.source.clone(),
        config.record.as_deref(),
        control_tx,
        cameras.clone(),
    )
    .with_context(|| format!("cannot open the show in {}", config.data_dir.display()))?;
    tracing::info!(
        "show file {}, models in {}, takes in {}",
        data.show_file().display(),
        data.models().display(),
        data.takes().display()
    );

    let hub = hub::Hub::new();
    let frames = output::FrameBus::default();
    let clients = clients::Clients::default();
    let (sessions_shutdown, shutdown_rx) = watch::channel(false);
    let (status_tx, status_rx) = watch::channel(PipelineStatus::default());
    let feeds = Feeds {
        takes_dir: data.takes(),
        sensors: config.sensors.clone(),
        cameras: cameras.clone(),
        start_at_s: config.start_at_s,
    };
    let pipeline = tokio::spawn(run_pipeline(
        Pipeline::default(),
        frames.clone(),
        PipelineLinks {
            show: show.subscribe(),
            control: control_rx,
            status: status_tx,
        },
        feeds,
    ));
    let sensors = source::probe::spawn_prober(
        config.sensors.clone(),
        show.subscribe(),
        shutdown_rx.clone(),
    )
    .context("could not start looking for sensors")?;

    // The outputs, each fed the newest frame: the stage's stream, VMC, OSC.
    output::websocket::spawn(&frames, hub.clone(), shutdown_rx.clone());
    let vmc = Arc::new(output::OutputCounters::default());
    output::spawn_vmc(&frames, show.subscribe(), vmc.clone(), shutdown_rx.clone());
    let osc_out = Arc::new(output::OutputCounters::default());
    output::spawn_osc(
        &frames,
        show.subscribe(),
        osc_out.clone(),
        shutdown_rx.clone(),
    );
    // Cues from QLab and other OSC senders, when the operator turns them on.
    let osc_in = Arc::new(output::OutputCounters::default());
    osc_in::spawn_osc_in(
        config.listen.ip(),
        show.clone(),
        osc_in.clone(),
        shutdown_rx.clone(),
    );
    let fanout = fanout::Fanout::spawn(hub.clone(), clients.clone(), shutdown_rx.clone());
    let state = server::AppState {
        fanout,
        show: show.clone(),
        pipeline_status: status_rx,
        sensors,
        hub,
        vmc,
        osc_out,
        osc_in,
        exports: Arc::new(tokio::sync::Semaphore::new(1)),
        clients,
        cameras,
        started_at: Instant::now(),
        shutdown: shutdown_rx,
    };
    let listener = tokio::net::TcpListener::bind(config.listen)
        .await
        .with_context(|| format!("could not listen on {}", config.listen))?;
    let local_addr = listener.local_addr()?;
    let listener = door::Door::new(listener, door::Limits::default());
    let app = server::router(state, config.www_dir);
    let (shutdown_tx, shutdown_rx) = oneshot::channel::<()>();
    let server = tokio::spawn(async move {
        axum::serve(listener, app)
            .with_graceful_shutdown(async move {
                shutdown_rx.await.ok();
            })
            .await
    });
    Ok(Bridge {
        local_addr,
        shutdown: Some(shutdown_tx),
        sessions_shutdown,
        server,
        pipeline,
        show,
    })
}

/// The pipeline task's ties to the rest of the bridge.
struct PipelineLinks {
    show: watch::Receiver<Arc<ShowState>>,
    control: mpsc::Receiver<PipelineControl>,
    status: watch::Sender<PipelineStatus>,
}

/// What starting a source needs besides the show's choice.
struct Feeds {
    takes_dir: std::path::PathBuf,
    sensors: SensorOptions,
    /// Camera pages' pictures, from their sessions.
    cameras: source::camera::feed::CameraFeeds,
    /// Where the first replay starts (the command line's `--from`), seconds.
    start_at_s: f32,
}

impl Feeds {
    /// Starts the source `choice` names; `None` if no thread could be made (logged).
    fn start(&mut self, choice: &SourceChoice) -> Option<SourceHandle> {
        let mut backend =
            source::choose::backend_for(choice, &self.takes_dir, &self.sensors, &self.cameras);
        if self.start_at_s > 0.0 {
            if let SourceChoice::File {
                path,
                speed,
                looped,
            } = choice
            {
                backend = Box::new(source::replay::ReplayBackend {
                    path: path.into(),
                    speed: *speed,
                    looped: *looped,
                    start_s: self.start_at_s,
                });
            }
            self.start_at_s = 0.0;
        }
        tracing::info!("the stage is fed by {}", choice.label());
        match source::spawn(backend) {
            Ok(handle) => Some(handle),
            Err(err) => {
                tracing::error!("could not start a thread for {}: {err}", choice.label());
                None
            }
        }
    }
}

/// With no frame for this long, the pipeline runs on empty frames: a lost source's avatars hold,
/// then fade, instead of freezing on the stage.
const SOURCE_SILENT: Duration = Duration::from_millis(200);

async fn run_pipeline(
    mut pipeline: Pipeline,
    frames: output::FrameBus,
    mut links: PipelineLinks,
    mut feeds: Feeds,
) {
    let mut recorder: Option<take::RecorderHandle> = None;
    let mut show = links.show.borrow_and_update().clone();
    apply_show(&mut pipeline, &show);
    let mut feed = feeds.start(&show.source);
    let mut health = feed.as_ref().map(SourceHandle::subscribe_health);
    let mut frames_this_second = 0u32;
    let mut second_started = Instant::now();
    let mut last_frame_at = Instant::now();
    let mut clock = source::clock::SensorClock::default();
    // While no frame comes, empty ones go out at the usual rate: the stage's fades stay smooth.
    let mut tick = tokio::time::interval(Duration::from_micros(33_333));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        let raw = tokio::select! {
            raw = next_frame(&mut feed) => match raw {
                Some(mut raw) => {
                    last_frame_at = Instant::now();
                    raw.sensor_time_micros = clock.source(raw.sensor_time_micros);
                    Some((raw, true))
                }
                None => {
                    // The source's thread is gone (it cannot end by itself): start it again.
                    tokio::time::sleep(Duration::from_millis(250)).await;
                    feed = feeds.start(&show.source);
                    health = feed.as_ref().map(SourceHandle::subscribe_health);
                    None
                }
            },
            Ok(()) = health_changed(&mut health) => {
                // The dashboards and /healthz see a source fail or come back at once.
                if let Some(health) = &mut health {
                    let now = health.borrow_and_update().clone();
                    links.status.send_modify(|status| status.source = now);
                }
                None
            }
            changed = links.show.changed() => {
                if changed.is_err() {
                    break; // The show service is gone: shutting down.
                }
                let next = links.show.borrow_and_update().clone();
                apply_show(&mut pipeline, &next);
                if !next.source.same_source(&show.source) {
                    pipeline.reset_tracking();
                    // The old source stops before the new one opens its device.
                    drop(feed.take());
                    feed = feeds.start(&next.source);
                    health = feed.as_ref().map(SourceHandle::subscribe_health);
                } else if let SourceChoice::Cameras { mount, slots } = &next.source {
                    feeds.cameras.set_setup(source::camera::feed::CameraSetup {
                        mount: *mount,
                        slots: slots.clone(),
                    });
                } else if next.source.playback() != show.source.playback()
                    && let (Some(feed), Some((speed, looped))) = (&feed, next.source.playback())
                {
                    feed.set_playback(speed, looped);
                }
                show = next;
                None
            }
            Some(control) = links.control.recv() => {
                match control {
                    PipelineControl::Swap(a, b) => pipeline.swap(a, b),
                    // Dropping the old handle closes its take (the writer thread flushes and ends).
                    PipelineControl::Record(handle) => recorder = handle,
                    PipelineControl::Transport(transport) => {
                        if let Some(feed) = &feed {
                            feed.transport(transport);
                        }
                        if matches!(transport, Transport::Seek { .. }) {
                            pipeline.reset_tracking(); // A jump: the performers did not move there.
                        }
                    }
                }
                None
            }
            _ = tick.tick() => {
                let silent = last_frame_at.elapsed();
                (silent >= SOURCE_SILENT).then(|| (source::RawFrame {
                    sensor_time_micros: clock.idle(silent),
                    bodies: Vec::new(),
                    floor_plane: None,
                }, false))
            }
        };
        if let Some((raw, from_source)) = raw {
            if from_source {
                if let Some(recorder) = &recorder {
                    recorder.record(&raw);
                }
                frames_this_second += 1;
            }
            let frame = pipeline.process(&raw, unix_time_micros());
            frames.publish(frame);
        }
        let elapsed = second_started.elapsed();
        if elapsed >= Duration::from_secs(1) {
            links.status.send_replace(PipelineStatus {
                source_frames_per_s: frames_this_second as f32 / elapsed.as_secs_f32(),
                filter: pipeline.take_filter_readout(),
                sensor: pipeline.floor_plane().and_then(calibrate::sensor_placement),
                source: feed.as_ref().map(SourceHandle::health).unwrap_or_default(),
                frame_rate_hz: feed.as_ref().map_or(30.0, SourceHandle::rate_hz),
            });
            frames_this_second = 0;
            second_started = Instant::now();
        }
    }
    tracing::warn!("the pipeline stopped");
}

/// When the running source's health changes; pending forever while there is none.
async fn health_changed(
    health: &mut Option<watch::Receiver<SourceHealth>>,
) -> Result<(), watch::error::RecvError> {
    match health {
        Some(health) => health.changed().await,
        None => std::future::pending().await,
    }
}

/// The next frame of the running source; pending forever while there is none.
async fn next_frame(feed: &mut Option<SourceHandle>) -> Option<source::RawFrame> {
    match feed {
        Some(feed) => feed.frames.recv().await,
        None => std::future::pending().await,
    }
}

/// The operator's settings into the pipeline (they were validated when they were set).
fn apply_show(pipeline: &mut Pipeline, show: &ShowState) {
    pipeline.set_filter_settings(show.filter);
    pipeline.set_track_settings(show.track);
    pipeline.set_calibration(Calibration::from(&show.calibration));
    // A camera the operator put on a slot is pinned there (over a pin of the slot's own).
    let cameras = match &show.source {
        SourceChoice::Cameras { slots, .. } => slots.clone(),
        _ => Default::default(),
    };
    pipeline.set_pins(std::array::from_fn(|i| match cameras[i] {
        Some(_) => Some(source::camera::source::assigned_id(i)),
        None => show.slots[i].pinned_tracking_id,
    }));
}

/// The bridge's clock, microseconds since the Unix epoch: frames, takes and camera pictures.
pub(crate) fn unix_time_micros() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX))
}
