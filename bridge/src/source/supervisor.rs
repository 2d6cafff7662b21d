//! Runs a source on its own named thread and keeps it running: frames go to the pipeline through
//! a bounded channel, the source's health to whoever asks through a latest-value channel, and a
//! source that fails to open or fails while running (a sensor unplugged mid-show) is reported and
//! opened again with backoff, until the handle is dropped.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use shared::source::{SourceHealth, SourceState, Transport};
use tokio::sync::{mpsc, watch};

use super::{Backend, Poll, RawFrame, Source, SourceError};

/// How many frames may wait between the source thread and the pipeline: enough to ride out a
/// hiccup, few enough that a stalled pipeline never builds seconds of latency.
const SOURCE_QUEUE: usize = 4;
/// Operator controls waiting for the source thread; more are dropped (with a log line).
const CONTROL_QUEUE: usize = 8;
/// The first wait before opening a failed source again; doubled after each failure.
const FIRST_RETRY: Duration = Duration::from_millis(250);
/// The longest wait: a replugged sensor is back within this of being ready, plus its opening.
const LONGEST_RETRY: Duration = Duration::from_secs(1);
/// How often a waiting thread looks whether it should stop.
/// Dropped frames are logged a few times a minute, with a count of the rest.
static INVALID_FRAME_LOG: crate::rate_log::RateLimited =
    crate::rate_log::RateLimited::new(Duration::from_secs(20), 3);

const STOP_CHECK: Duration = Duration::from_millis(50);

/// What the operator asks of a running source.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Control {
    Transport(Transport),
    Playback { speed: f32, looped: bool },
}

/// A supervised source. Dropping it stops the source (its thread ends within a frame period).
#[derive(Debug)]
pub struct SourceHandle {
    /// The frames, in order.
    pub frames: mpsc::Receiver<RawFrame>,
    health: watch::Receiver<SourceHealth>,
    controls: std::sync::mpsc::SyncSender<Control>,
    stop: Arc<AtomicBool>,
    rate_hz: f32,
}

impl SourceHandle {
    /// The source's health now.
    pub fn health(&self) -> SourceHealth {
        self.health.borrow().clone()
    }

    /// The source's health, as it changes.
    pub fn subscribe_health(&self) -> watch::Receiver<SourceHealth> {
        self.health.clone()
    }

    /// The rate frames come at, Hz.
    pub fn rate_hz(&self) -> f32 {
        self.rate_hz
    }

    /// Play, pause or seek a replay.
    pub fn transport(&self, transport: Transport) {
        self.control(Control::Transport(transport));
    }

    /// A replay's new speed and loop.
    pub fn set_playback(&self, speed: f32, looped: bool) {
        self.control(Control::Playback { speed, looped });
    }

    fn control(&self, control: Control) {
        if self.controls.try_send(control).is_err() {
            tracing::warn!("the source is not taking controls; {control:?} was dropped");
        }
    }
}

impl Drop for SourceHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Runs `backend`'s source on a named thread, supervised.
pub fn spawn(backend: impl Backend) -> std::io::Result<SourceHandle> {
    let (frames_tx, frames) = mpsc::channel(SOURCE_QUEUE);
    let name = backend.name();
    let (health_tx, health) = watch::channel(SourceHealth {
        name: name.clone(),
        ..SourceHealth::default()
    });
    let (controls, controls_rx) = std::sync::mpsc::sync_channel(CONTROL_QUEUE);
    let stop = Arc::new(AtomicBool::new(false));
    let rate_hz = backend.rate_hz();
    let supervisor = Supervisor {
        backend,
        frames: frames_tx,
        health: health_tx,
        controls: controls_rx,
        stop: stop.clone(),
    };
    // Thread names are cut at 15 bytes on Linux: keep the start of the source's name.
    let thread_name: String = format!("source-{name}").chars().take(15).collect();
    std::thread::Builder::new()
        .name(thread_name)
        .spawn(move || supervisor.run())?;
    Ok(SourceHandle {
        frames,
        health,
        controls,
        stop,
        rate_hz,
    })
}

struct Supervisor<B> {
    backend: B,
    frames: mpsc::Sender<RawFrame>,
    health: watch::Sender<SourceHealth>,
    controls: std::sync::mpsc::Receiver<Control>,
    stop: Arc<AtomicBool>,
}

/// Why a run of the source ended.
enum RunEnd {
    /// The handle was dropped, or the pipeline is gone.
    Stopped,
    /// The source failed; open it again.
    Failed(SourceError),
}

impl<B: Backend> Supervisor<B> {
    fn run(mut self) {
        let mut wait = FIRST_RETRY;
        let mut attempt = 0u32;
        while !self.stopped() {
            let reason = match self.backend.open() {
                Ok(source) => {
                    attempt = 0;
                    wait = FIRST_RETRY;
                    self.health.send_modify(|h| h.state = SourceState::Running);
                    tracing::info!("{} is running", self.backend.name());
                    match self.run_source(source) {
                        RunEnd::Stopped => return,
                        RunEnd::Failed(err) => {
                            self.health.send_modify(|h| h.restarts += 1);
                            tracing::error!(
                                "{} failed: {err}; opening it again",
                                self.backend.name()
                            );
                            err.to_string()
                        }
                    }
                }
                Err(err) => {
                    if attempt == 0 {
                        tracing::error!(
                            "{} cannot start: {err}; trying again",
                            self.backend.name()
                        );
                    }
                    err.to_string()
                }
            };
            attempt += 1;
            self.health.send_modify(|h| {
                h.state = SourceState::Retrying {
                    reason: reason.clone(),
                    attempt,
                };
                h.replay = None;
            });
            self.sleep(wait);
            wait = (wait * 2).min(LONGEST_RETRY);
        }
    }

    fn run_source(&mut self, mut source: Box<dyn Source>) -> RunEnd {
        let mut last_progress = Instant::now();
        loop {
            if self.stopped() {
                return RunEnd::Stopped;
            }
            while let Ok(control) = self.controls.try_recv() {
                match control {
                    Control::Transport(transport) => source.transport(transport),
                    Control::Playback { speed, looped } => source.set_playback(speed, looped),
                }
                self.health.send_modify(|h| {
                    if h.state == SourceState::Ended {
                        h.state = SourceState::Running;
                    }
                });
            }
            match source.next_frame() {
                Ok(Poll::Frame(frame)) => {
                    // A sensor's one bad frame (a NaN from its SDK) is dropped, never recorded
                    // into a take or drawn: the next frame is 33 ms away.
                    if let Err(reason) = frame.check() {
                        if let Some(suppressed) = INVALID_FRAME_LOG.allow() {
                            tracing::warn!(
                                "{} gave a frame that was dropped: {reason}{}",
                                self.backend.name(),
                                crate::rate_log::suppressed_note(suppressed)
                            );
                        }
                    } else if self.frames.blocking_send(frame).is_err() {
                        return RunEnd::Stopped; // The pipeline is gone: shutting down.
                    } else {
                        self.health.send_modify(|h| h.frames += 1);
                    }
                }
                Ok(Poll::Idle) => {}
                Ok(Poll::Ended) => {
                    self.health.send_if_modified(|h| {
                        let changed = h.state != SourceState::Ended;
                        h.state = SourceState::Ended;
                        changed
                    });
                    // A replay at its end may be sought or played again: keep it, wait.
                    std::thread::sleep(STOP_CHECK);
                }
                Err(err) => return RunEnd::Failed(err),
            }
            if last_progress.elapsed() >= Duration::from_millis(200) {
                last_progress = Instant::now();
                let progress = source.progress();
                self.health.send_if_modified(|h| {
                    let changed = h.replay != progress;
                    h.replay = progress;
                    changed
                });
            }
        }
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed) || self.frames.is_closed()
    }

    /// Sleeps for `duration`, or until stopped.
    fn sleep(&self, duration: Duration) {
        let until = Instant::now() + duration;
        while !self.stopped() {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return;
            }
            std::thread::sleep(left.min(STOP_CHECK));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A source that runs for `frames` frames, then fails; opening fails every other time.
    struct Flaky {
        opens: u32,
        frames: u32,
    }

    struct FlakySource {
        left: u32,
        time: u64,
    }

    impl Source for FlakySource {
        fn next_frame(&mut self) -> Result<Poll, SourceError> {
            std::thread::sleep(Duration::from_millis(5));
            if self.left == 0 {
                return Err(SourceError::Failed("the device was unplugged".to_owned()));
            }
            self.left -= 1;
            self.time += 33_333;
            Ok(Poll::Frame(RawFrame {
                sensor_time_micros: self.time,
                bodies: Vec::new(),
                floor_plane: None,
            }))
        }
    }

    impl Backend for Flaky {
        fn name(&self) -> String {
            "flaky".to_owned()
        }

        fn open(&mut self) -> Result<Box<dyn Source>, SourceError> {
            self.opens += 1;
            if self.opens.is_multiple_of(2) {
                return Err(SourceError::Unavailable("no device".to_owned()));
            }
            Ok(Box::new(FlakySource {
                left: self.frames,
                time: 0,
            }))
        }
    }

    #[tokio::test]
    async fn a_failing_source_is_reported_and_opened_again() {
        let mut handle = spawn(Flaky {
            opens: 0,
            frames: 10,
        })
        .unwrap();
        let mut health = handle.subscribe_health();
        let mut frames = 0;
        let mut saw_retrying = false;
        let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
        while frames < 35 && tokio::time::Instant::now() < deadline {
            tokio::select! {
                frame = handle.frames.recv() => {
                    assert!(frame.is_some());
                    frames += 1;
                }
                _ = health.changed() => {
                    if let SourceState::Retrying { reason, .. } = &health.borrow().state {
                        assert!(reason == "no device" || reason == "the device was unplugged");
                        saw_retrying = true;
                    }
                }
            }
        }
        assert!(frames >= 35, "only {frames} frames");
        assert!(saw_retrying);
        let restarts = handle.health().restarts;
        assert!(restarts >= 3, "{restarts} restarts");
    }

    /// Plays its frames once, then stays idle.
    struct Frames(Vec<RawFrame>);

    struct FramesSource(std::vec::IntoIter<RawFrame>);

    impl Source for FramesSource {
        fn next_frame(&mut self) -> Result<Poll, SourceError> {
            Ok(self.0.next().map_or(Poll::Idle, Poll::Frame))
        }
    }

    impl Backend for Frames {
        fn name(&self) -> String {
            "frames".to_owned()
        }

        fn open(&mut self) -> Result<Box<dyn Source>, SourceError> {
            Ok(Box::new(FramesSource(
                std::mem::take(&mut self.0).into_iter(),
            )))
        }
    }

    #[tokio::test]
    async fn a_frame_with_a_nan_is_dropped_and_the_rest_arrive() {
        let frames: Vec<RawFrame> = (1..=6)
            .map(|i| RawFrame {
                sensor_time_micros: i * 33_333,
                bodies: Vec::new(),
                floor_plane: Some(if i % 3 == 0 {
                    glam::Vec4::new(0.0, 1.0, 0.0, f32::NAN)
                } else {
                    glam::Vec4::new(0.0, 1.0, 0.0, 1.2)
                }),
            })
            .collect();
        let mut handle = spawn(Frames(frames)).unwrap();
        let mut times = Vec::new();
        while times.len() < 4 {
            let frame = tokio::time::timeout(Duration::from_secs(5), handle.frames.recv())
                .await
                .expect("frames arrive")
                .expect("the source runs");
            times.push(frame.sensor_time_micros / 33_333);
        }
        assert_eq!(times, [1, 2, 4, 5]);
        assert!(
            tokio::time::timeout(Duration::from_millis(300), handle.frames.recv())
                .await
                .is_err(),
            "frame 6 has a NaN and must not arrive"
        );
        assert_eq!(handle.health().frames, 4);
    }

    #[tokio::test]
    async fn dropping_the_handle_stops_the_thread() {
        let handle = spawn(Flaky {
            opens: 0,
            frames: u32::MAX,
        })
        .unwrap();
        let health = handle.subscribe_health();
        drop(handle);
        // The thread ends and drops its end of the health channel.
        let deadline = Instant::now() + Duration::from_secs(5);
        while health.has_changed().is_ok() && Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        assert!(
            health.has_changed().is_err(),
            "the source thread still runs"
        );
    }
}
