//! The Kehastus bridge: reads a body-tracking source, runs every frame through the pipeline
//! (calibrate → track), and streams the result to the stage, the operator dashboards and any
//! preview over WebSocket, next to the HTTP server for the pages.
//!
//! [`start`] runs it in-process (tests use `127.0.0.1:0`); the `kehastus` binary wraps it.

pub mod calibrate;
pub mod clients;
pub mod config;
pub mod filter;
pub mod hub;
pub mod pipeline;
pub mod pose;
pub mod server;
pub mod show;
pub mod source;
pub mod take;
pub mod track;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::Context as _;
use axum::serve::ListenerExt as _;
use shared::protocol::FilterReadout;
use shared::show::ShowState;
use tokio::sync::{mpsc, oneshot, watch};
use tokio::task::JoinHandle;

use crate::calibrate::Calibration;
use crate::config::{Config, SourceConfig};
use crate::pipeline::Pipeline;
use crate::show::{DataDir, PipelineControl, ShowService};
use crate::source::demo::{DEMO_RATE_HZ, DemoSource};
use crate::source::replay::ReplaySource;

/// Kernel send buffer per client: about a dozen binary frames of six bodies.
const CLIENT_SEND_BUFFER_BYTES: usize = 32 * 1024;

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
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PipelineStatus {
    /// Frames the source delivered over the last second.
    pub source_frames_per_s: f32,
    /// The filter's live jitter and lag.
    pub filter: Option<FilterReadout>,
    /// The sensor's height and tilt from the floor it sees.
    pub sensor: Option<shared::protocol::SensorPlacement>,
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

/// Starts the source, the pipeline and the server; returns once the server listens.
pub async fn start(config: Config) -> anyhow::Result<Bridge> {
    let (source_name, frame_rate_hz, frames) = match &config.source {
        SourceConfig::Demo { seed } => (
            "demo".to_owned(),
            DEMO_RATE_HZ as f32,
            source::spawn(DemoSource::new(*seed)).context("could not start the demo source")?,
        ),
        SourceConfig::Replay { path, options } => {
            let recording = take::load_any(path)
                .with_context(|| format!("cannot replay {}", path.display()))?;
            let name = format!("replay {}", path.display());
            let replay =
                ReplaySource::new(name.clone(), recording, *options).with_context(|| {
                    format!(
                        "{} has no frames after {} s",
                        path.display(),
                        options.from_s
                    )
                })?;
            let rate = replay.rate_hz();
            (
                name,
                rate,
                source::spawn(replay).context("could not start the replay")?,
            )
        }
    };
    let (control_tx, control_rx) = mpsc::channel(16);
    let data = DataDir(config.data_dir.clone());
    let show = ShowService::start(&data, config.record.as_deref(), control_tx)
        .with_context(|| format!("cannot open the show in {}", config.data_dir.display()))?;
    tracing::info!(
        "show file {}, models in {}",
        data.show_file().display(),
        data.models().display()
    );

    let hub = hub::Hub::new();
    let (sessions_shutdown, shutdown_rx) = watch::channel(false);
    let (status_tx, status_rx) = watch::channel(PipelineStatus::default());
    let pipeline = tokio::spawn(run_pipeline(
        frames,
        Pipeline::default(),
        hub.clone(),
        PipelineLinks {
            show: show.subscribe(),
            control: control_rx,
            status: status_tx,
        },
    ));

    let state = server::AppState {
        show: show.clone(),
        pipeline_status: status_rx,
        hub,
        clients: clients::Clients::default(),
        source_name,
        frame_rate_hz,
        started_at: Instant::now(),
        shutdown: shutdown_rx,
    };
    let listener = tokio::net::TcpListener::bind(config.listen)
        .await
        .with_context(|| format!("could not listen on {}", config.listen))?;
    let local_addr = listener.local_addr()?;
    let listener = listener.tap_io(|tcp| {
        // Small frames should leave at once, and a slow client's backlog must stay short: the
        // kernel's send buffer is a queue too, and grows to megabytes (seconds of frames) by
        // default. With it capped, a slow client's sends block and the hub skips frames for it.
        tcp.set_nodelay(true).ok();
        socket2::SockRef::from(&*tcp)
            .set_send_buffer_size(CLIENT_SEND_BUFFER_BYTES)
            .ok();
    });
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

async fn run_pipeline(
    mut frames: mpsc::Receiver<source::RawFrame>,
    mut pipeline: Pipeline,
    hub: hub::Hub,
    mut links: PipelineLinks,
) {
    let mut recorder: Option<take::RecorderHandle> = None;
    apply_show(&mut pipeline, &links.show.borrow_and_update());
    let mut frames_this_second = 0u32;
    let mut second_started = Instant::now();
    loop {
        tokio::select! {
            raw = frames.recv() => {
                let Some(raw) = raw else { break };
                if links.show.has_changed().unwrap_or(false) {
                    apply_show(&mut pipeline, &links.show.borrow_and_update());
                }
                if let Some(recorder) = &recorder {
                    recorder.record(&raw);
                }
                let frame = pipeline.process(&raw, unix_time_micros());
                hub.publish(frame);
                frames_this_second += 1;
                let elapsed = second_started.elapsed();
                if elapsed >= Duration::from_secs(1) {
                    links.status.send_replace(PipelineStatus {
                        source_frames_per_s: frames_this_second as f32 / elapsed.as_secs_f32(),
                        filter: pipeline.take_filter_readout(),
                        sensor: pipeline.floor_plane().and_then(calibrate::sensor_placement),
                    });
                    frames_this_second = 0;
                    second_started = Instant::now();
                }
            }
            Some(control) = links.control.recv() => match control {
                PipelineControl::Swap(a, b) => pipeline.swap(a, b),
                // Dropping the old handle closes its take (the writer thread flushes and ends).
                PipelineControl::Record(handle) => recorder = handle,
            },
        }
    }
    tracing::warn!("the source ended; no more frames");
}

/// The operator's settings into the pipeline (they were validated when they were set).
fn apply_show(pipeline: &mut Pipeline, show: &ShowState) {
    pipeline.set_filter_settings(show.filter);
    pipeline.set_track_settings(show.track);
    pipeline.set_calibration(Calibration::from(&show.calibration));
    pipeline.set_pins(std::array::from_fn(|i| show.slots[i].pinned_tracking_id));
}

fn unix_time_micros() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
}
