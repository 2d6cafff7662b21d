//! The Kehastus bridge: reads a body-tracking source, runs every frame through the pipeline
//! (calibrate → track), and streams the result to the stage, the operator dashboards and any
//! preview over WebSocket, next to the HTTP server for the pages.
//!
//! [`start`] runs it in-process (tests use `127.0.0.1:0`); the `kehastus` binary wraps it.

pub mod browser;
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
pub mod fusion;
pub mod hands;
pub mod hub;
pub mod metrics;
pub mod node;
pub mod osc_in;
pub mod output;
pub mod pipeline;
pub mod pipeline_task;
pub mod pose;
pub mod rate_log;
pub mod restart;
pub mod server;
pub mod service;
pub mod show;
pub mod source;
pub mod take;
pub mod time;
pub mod track;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context as _;
use shared::source::SourceChoice;
use tokio::sync::{mpsc, oneshot, watch};
use tokio::task::JoinHandle;

use crate::config::Config;
use crate::pipeline::Pipeline;
use crate::pipeline_task::{Feeds, PipelineLinks, PipelineStatus};
use crate::show::{DataDir, ShowService};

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
    let nodes = node::receive::Nodes::default();
    let data = DataDir(config.data_dir.clone());
    let show = ShowService::start(
        &data,
        config.source.clone(),
        config.record.as_deref(),
        control_tx,
        cameras.clone(),
        nodes.clone(),
    )
    .with_context(|| format!("cannot open the show in {}", config.data_dir.display()))?;
    tracing::info!(
        "show file {}, models in {}, takes in {}",
        data.show_file().display(),
        data.models().display(),
        data.takes().display()
    );

    let hub = hub::Hub::new();
    let clients = clients::Clients::default();
    let (sessions_shutdown, shutdown_rx) = watch::channel(false);
    let (status_tx, status_rx) = watch::channel(PipelineStatus::default());
    let node_key = node::wire::NodeKey::of_show(show.token());
    let disagreements = fusion::source::Disagreements::default();
    let feeds = Feeds {
        takes_dir: data.takes(),
        sensors: config.sensors.clone(),
        cameras: cameras.clone(),
        start_at_s: config.start_at_s,
        #[cfg(feature = "nodes")]
        nodes: fusion::source::NodeFeed {
            nodes: nodes.clone(),
            key: node_key.clone(),
            link: config.nodes.clone(),
            show: show.subscribe(),
            disagreements: disagreements.clone(),
            runtime: tokio::runtime::Handle::current(),
        },
    };
    let pipeline = tokio::spawn(pipeline_task::run(
        Pipeline::default(),
        hub.clone(),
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

    // The outputs, each reading the newest frame from the hub: VMC, OSC, and the OSC cues in
    // from QLab and others; and the stage's stream, written to every client by the fan-out.
    let outputs = start_outputs(
        output::Links {
            frames: hub.clone(),
            show: show.subscribe(),
            shutdown: shutdown_rx.clone(),
        },
        config.listen.ip(),
        &show,
    );
    let fanout = fanout::Fanout::spawn(hub.clone(), clients.clone(), shutdown_rx.clone());
    let state = server::AppState {
        fanout,
        show: show.clone(),
        pipeline_status: status_rx,
        sensors,
        hub,
        outputs,
        exports: Arc::new(tokio::sync::Semaphore::new(1)),
        clients,
        cameras,
        started_at: Instant::now(),
        shutdown: shutdown_rx,
        allowed_hosts: server::host::AllowedHosts::new(&config.allowed_hosts),
        trusted: door::Trusted::default(),
        door: door::DoorCounts::default(),
        door_limits: door_limits(),
        commands_refused: Arc::default(),
        nodes,
        node_key,
        disagreements,
    };
    let listener = tokio::net::TcpListener::bind(config.listen)
        .await
        .with_context(|| format!("could not listen on {}", config.listen))?;
    let local_addr = listener.local_addr()?;
    let door = door::Door::new(
        listener,
        state.door_limits,
        state.trusted.clone(),
        state.door.clone(),
    );
    let app = server::router(state, config.www_dir);
    let (shutdown_tx, shutdown_rx) = oneshot::channel::<()>();
    let server = tokio::spawn(async move {
        server::listen::serve(door, app, async move {
            shutdown_rx.await.ok();
        })
        .await;
        Ok(())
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

/// The door's limits within the open files the process may have, raised to what the system
/// allows first (many systems start processes at 1 024, fewer than the door's connections and
/// the show's files together).
fn door_limits() -> door::Limits {
    let wanted = door::Limits::default();
    let room = u64::try_from(wanted.total).unwrap_or(u64::MAX) + 1024;
    match rlimit::increase_nofile_limit(room) {
        Ok(descriptors) => {
            let limits = wanted.within_descriptors(descriptors);
            if limits.total < wanted.total {
                tracing::warn!(
                    "this system lets the bridge open {descriptors} files: it takes {} \
                     connections instead of {} (raise the open-file limit, `ulimit -n`)",
                    limits.total,
                    wanted.total
                );
            }
            limits
        }
        Err(err) => {
            tracing::warn!("cannot read the open-file limit ({err}); the door keeps its limits");
            wanted
        }
    }
}

/// Starts every output, in the order the status lists them: VMC, OSC, and the OSC cues that
/// come in on `listen_ip` (they share the outputs' loop and health).
fn start_outputs(
    links: output::Links,
    listen_ip: std::net::IpAddr,
    show: &ShowService,
) -> output::Outputs {
    let mut outputs = output::task::Starter::new(links);
    outputs.start(output::VmcOut::default());
    outputs.start(output::OscOut::default());
    outputs.start(osc_in::OscIn::new(listen_ip, show.clone()));
    outputs.finish()
}
