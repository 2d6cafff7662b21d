//! The pipeline's task: runs the source the show names (stopping the old one first when the
//! show changes it), puts every raw frame through the [`Pipeline`], records it when a take is
//! being recorded, publishes each stage frame for the outputs, and reports itself once a second.
//! With no frame for [`SOURCE_SILENT`] it runs on empty frames, so a lost sensor's avatars hold
//! and fade instead of freezing.

use std::sync::Arc;
use std::time::{Duration, Instant};

use shared::protocol::FilterReadout;
use shared::show::ShowState;
use shared::source::{SourceChoice, SourceHealth, Transport};
use tokio::sync::{mpsc, watch};

use crate::calibrate::{self, Calibration};
use crate::hub::Hub;
use crate::pipeline::Pipeline;
use crate::show::PipelineControl;
use crate::source::{self, SensorOptions, SourceHandle};
use crate::take;
use crate::time::unix_time_micros;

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

/// The pipeline task's ties to the rest of the bridge.
pub struct PipelineLinks {
    /// The show, for its source and settings.
    pub show: watch::Receiver<Arc<ShowState>>,
    /// What the show service asks beyond the state (swaps, takes, transport).
    pub control: mpsc::Receiver<PipelineControl>,
    /// Where the task reports itself.
    pub status: watch::Sender<PipelineStatus>,
}

/// What starting a source needs besides the show's choice.
pub struct Feeds {
    /// Where the takes are.
    pub takes_dir: std::path::PathBuf,
    /// Where the sensors' libraries are.
    pub sensors: SensorOptions,
    /// Camera pages' pictures, from their sessions.
    pub cameras: source::camera::feed::CameraFeeds,
    /// Where the first replay starts (the command line's `--from`), seconds.
    pub start_at_s: f32,
    /// The sensor nodes, for "Sensors (fused)".
    #[cfg(feature = "nodes")]
    pub nodes: crate::fusion::source::NodeFeed,
}

impl Feeds {
    /// Starts the source `choice` names; `None` if no thread could be made (logged).
    fn start(&mut self, choice: &SourceChoice) -> Option<SourceHandle> {
        let mut backend = match choice {
            #[cfg(feature = "nodes")]
            SourceChoice::Nodes => Box::new(crate::fusion::source::FusedBackend {
                feed: self.nodes.clone(),
            }),
            #[cfg(not(feature = "nodes"))]
            SourceChoice::Nodes => Box::new(source::choose::Unsupported {
                name: "sensors (fused)",
                why: "this bridge was built without sensor nodes: start it with `cargo xtask show \
                      -- nodes` (or from a package of `cargo xtask dist`)",
            }),
            _ => source::choose::backend_for(choice, &self.takes_dir, &self.sensors, &self.cameras),
        };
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
                    in_step: false,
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

/// Runs the pipeline until the show service is gone.
pub async fn run(mut pipeline: Pipeline, frames: Hub, mut links: PipelineLinks, mut feeds: Feeds) {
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
