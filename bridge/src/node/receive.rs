//! The bridge's side of the node link: every node of the show, discovered by its presence
//! token, its newest frame kept (a latest-value slot each: a node never queues), and what was
//! refused counted. At most [`MAX_NODES`] nodes; a message is read only within its bound and
//! only if signed with the show's node key.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use super::clock::{Followed, NodeClock};
#[cfg(feature = "nodes")]
use super::link::{self, LinkOptions};
use super::wire::{self, NodeKey, NodeMessage};
use crate::source::RawFrame;
use crate::take::{Recorder, RecorderHandle};

/// The most nodes one show takes.
pub const MAX_NODES: usize = 16;

/// One frame from a node, on the bridge's clock.
#[derive(Clone, Debug)]
pub struct TimedFrame {
    /// The message.
    pub message: NodeMessage,
    /// When it came.
    pub arrived: Instant,
    /// When its sensor took it, on [`Nodes::now_micros`]'s clock: the sensor's own time plus
    /// the node's clock offset, so frames of several nodes can be put side by side.
    pub captured_micros: i64,
}

/// One node as the bridge knows it.
#[derive(Clone, Debug)]
pub struct NodeState {
    /// Its newest frame.
    pub newest: Option<TimedFrame>,
    /// The one before, for moving a body to a common time.
    pub previous: Option<TimedFrame>,
    /// Frames taken from it.
    pub frames: u64,
    /// Frames it numbered that never came.
    pub lost: u64,
    /// Whether its presence token is there now.
    pub present: bool,
    /// When it was last seen to come or go.
    pub since: Instant,
    /// Its sensor's clock on the bridge's, once a frame came.
    pub clock: Option<NodeClock>,
    /// Its wall clock minus the bridge's when the newest frame came, microseconds (what the
    /// dashboard shows; frames are put on the bridge's clock by the sensor's time either way).
    pub wall_offset_micros: i64,
    /// The time between its frames, smoothed, microseconds.
    pub interval_micros: f32,
}

impl NodeState {
    fn new(present: bool, now: Instant) -> Self {
        Self {
            newest: None,
            previous: None,
            frames: 0,
            lost: 0,
            present,
            since: now,
            clock: None,
            wall_offset_micros: 0,
            interval_micros: 0.0,
        }
    }

    /// Frames a second lately (0 when it has been quiet for a second).
    pub fn frames_per_s(&self, now: Instant) -> f32 {
        let fresh = self
            .newest
            .as_ref()
            .is_some_and(|f| now.duration_since(f.arrived).as_secs_f32() < 1.0);
        if fresh && self.interval_micros > 0.0 {
            1e6 / self.interval_micros
        } else {
            0.0
        }
    }
}

/// What the bridge hears from the show's nodes. Cheap to clone.
#[derive(Clone, Debug)]
pub struct Nodes {
    inner: Arc<Mutex<BTreeMap<String, NodeState>>>,
    refused: Arc<AtomicU64>,
    last_refusal: Arc<Mutex<Option<String>>>,
    streams: Arc<Mutex<Option<StreamTakes>>>,
    epoch: Instant,
}

impl Default for Nodes {
    fn default() -> Self {
        Self {
            inner: Arc::default(),
            refused: Arc::default(),
            last_refusal: Arc::default(),
            streams: Arc::default(),
            epoch: Instant::now(),
        }
    }
}

/// Every node's own stream being kept beside a take: one take per node in a folder, each
/// opened when its node's first frame comes, each frame timed on the bridge's clock so the
/// streams line up with each other and with the fused take.
#[derive(Debug)]
struct StreamTakes {
    dir: PathBuf,
    takes: BTreeMap<String, RecorderHandle>,
    /// Each node's last frame kept, on the bridge's clock.
    last_micros: BTreeMap<String, i64>,
    /// Nodes whose stream could not be kept, and why.
    failed: BTreeMap<String, String>,
}

/// A node's frames kept at most this often, microseconds (120 a second: a sensor's rate with
/// room to spare, so a node sending far faster cannot fill the disk faster).
const STREAM_MIN_INTERVAL_MICROS: i64 = 8_333;

impl StreamTakes {
    fn record(&mut self, node: &str, frame: &RawFrame, captured_micros: i64) {
        if self.failed.contains_key(node)
            || self
                .last_micros
                .get(node)
                .is_some_and(|last| (captured_micros - last).abs() < STREAM_MIN_INTERVAL_MICROS)
        {
            return;
        }
        if !self.takes.contains_key(node) {
            let path = self.dir.join(format!("{node}.take"));
            match std::fs::create_dir_all(&self.dir).and_then(|()| Recorder::start(&path)) {
                Ok(take) => {
                    tracing::info!("keeping node {node}'s stream in {}", path.display());
                    self.takes.insert(node.to_owned(), take);
                }
                Err(err) => {
                    let why = format!(
                        "cannot keep node {node}'s stream in {}: {err}",
                        path.display()
                    );
                    tracing::error!("{why}");
                    self.failed.insert(node.to_owned(), why);
                    return;
                }
            }
        }
        let Some(take) = self.takes.get(node) else {
            return;
        };
        if let Some(failure) = take.watch().failure() {
            self.failed.insert(node.to_owned(), failure);
            self.takes.remove(node);
            return;
        }
        self.last_micros.insert(node.to_owned(), captured_micros);
        let mut frame = frame.clone();
        frame.sensor_time_micros = u64::try_from(captured_micros).unwrap_or(0);
        take.record(&frame);
    }
}

impl Nodes {
    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, NodeState>> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The clock frames are put on: microseconds since these nodes were first listened for.
    pub fn now_micros(&self) -> i64 {
        self.micros_at(Instant::now())
    }

    /// `at` on [`Self::now_micros`]'s clock.
    pub fn micros_at(&self, at: Instant) -> i64 {
        i64::try_from(at.saturating_duration_since(self.epoch).as_micros()).unwrap_or(i64::MAX)
    }

    /// Starts keeping every node's own stream in `dir` (one take per node), or with `None`
    /// stops and closes them. Each node's file is a take like any other: the frames as the
    /// node sent them, timed on the bridge's clock.
    pub fn keep_streams(&self, dir: Option<PathBuf>) {
        *self.streams.lock().unwrap_or_else(PoisonError::into_inner) = dir.map(|dir| StreamTakes {
            dir,
            takes: BTreeMap::new(),
            last_micros: BTreeMap::new(),
            failed: BTreeMap::new(),
        });
    }

    /// Why a node's stream is not being kept, for each node whose stream failed (a full disk).
    pub fn stream_failures(&self) -> Vec<String> {
        self.streams
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .as_ref()
            .map(|streams| streams.failed.values().cloned().collect())
            .unwrap_or_default()
    }

    /// Every node now, by name.
    pub fn snapshot(&self) -> BTreeMap<String, NodeState> {
        self.lock().clone()
    }

    /// Messages refused: unsigned, signed with another key, broken, too long, or from a node
    /// beyond [`MAX_NODES`].
    pub fn refused(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }

    /// Why the last refused message was refused.
    pub fn last_refusal(&self) -> Option<String> {
        self.last_refusal
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    fn refuse(&self, why: String) {
        self.refused.fetch_add(1, Ordering::Relaxed);
        *self
            .last_refusal
            .lock()
            .unwrap_or_else(PoisonError::into_inner) = Some(why);
    }

    /// A message as it came: taken if it is the show's, counted if not.
    pub fn receive(&self, bytes: &[u8], key: &NodeKey) {
        let now = Instant::now();
        let message = match wire::decode(bytes, key) {
            Ok(message) => message,
            Err(err) => return self.refuse(err.to_string()),
        };
        let arrived_micros = self.micros_at(now);
        let mut nodes = self.lock();
        if !nodes.contains_key(&message.node) && nodes.len() >= MAX_NODES {
            drop(nodes);
            return self.refuse(format!(
                "node {:?} refused: the show takes at most {MAX_NODES} nodes",
                message.node
            ));
        }
        let state = nodes
            .entry(message.node.clone())
            .or_insert_with(|| NodeState::new(true, now));
        let mut restarted = false;
        if let Some(previous) = &state.newest {
            let previous = &previous.message;
            if message.sequence <= previous.sequence {
                if message.sent_unix_micros <= previous.sent_unix_micros {
                    return; // Late or repeated: the newest stays.
                }
                // Numbered anew but sent later: the node started again. Taken at once.
                restarted = true;
            } else {
                state.lost += (message.sequence - previous.sequence - 1).min(1000);
            }
        }
        let sensor_micros = i64::try_from(message.frame.sensor_time_micros).unwrap_or(i64::MAX);
        let clock = match &mut state.clock {
            Some(clock) if !restarted => {
                if clock.follow(sensor_micros, arrived_micros) == Followed::Restarted {
                    state.previous = None;
                }
                *clock
            }
            _ => {
                state.previous = None;
                *state
                    .clock
                    .insert(NodeClock::start(sensor_micros, arrived_micros))
            }
        };
        state.wall_offset_micros = i64::try_from(message.sent_unix_micros)
            .unwrap_or(i64::MAX)
            .saturating_sub(i64::try_from(crate::time::unix_time_micros()).unwrap_or(i64::MAX));
        if let Some(newest) = &state.newest
            && !restarted
        {
            let interval = now.duration_since(newest.arrived).as_micros() as f32;
            state.interval_micros = if state.interval_micros > 0.0 {
                0.9 * state.interval_micros + 0.1 * interval
            } else {
                interval
            };
        }
        state.frames += 1;
        let frame = TimedFrame {
            message,
            arrived: now,
            captured_micros: clock.bridge_micros(sensor_micros),
        };
        if let Some(streams) = self
            .streams
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .as_mut()
        {
            streams.record(
                &frame.message.node,
                &frame.message.frame,
                frame.captured_micros,
            );
        }
        state.previous = state.newest.replace(frame);
        if restarted {
            state.previous = None;
        }
    }

    /// Each node's newest frame if it came since `seen` (frames counted per node) was last
    /// updated, with when it was taken: for a reader that must see every node's frames once.
    pub fn fresh(&self, seen: &mut BTreeMap<String, u64>) -> Vec<(String, TimedFrame)> {
        let nodes = self.lock();
        let mut fresh = Vec::new();
        for (name, state) in nodes.iter() {
            let Some(newest) = &state.newest else {
                continue;
            };
            if seen.get(name) != Some(&state.frames) {
                seen.insert(name.clone(), state.frames);
                fresh.push((name.clone(), newest.clone()));
            }
        }
        fresh
    }

    /// A node's presence came (`present`) or went.
    pub fn presence(&self, node: &str, present: bool) {
        if shared::names::validate_node_name(node).is_err() {
            return;
        }
        let mut nodes = self.lock();
        if let Some(state) = nodes.get_mut(node) {
            state.present = present;
            state.since = Instant::now();
        } else if present && nodes.len() < MAX_NODES {
            nodes.insert(node.to_owned(), NodeState::new(present, Instant::now()));
        }
    }
}

/// The link open: the session and its subscribers, which feed `nodes` until dropped.
#[cfg(feature = "nodes")]
pub struct Listening {
    _bodies: zenoh::pubsub::Subscriber<()>,
    _presence: zenoh::pubsub::Subscriber<()>,
    session: zenoh::Session,
}

#[cfg(feature = "nodes")]
impl std::fmt::Debug for Listening {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Listening").finish_non_exhaustive()
    }
}

#[cfg(feature = "nodes")]
impl Listening {
    /// Closes the session.
    pub async fn close(self) {
        self.session.close().await.ok();
    }

    /// Closes the session from a thread that is not async (Zenoh runs the close on its own
    /// runtime: this never needs the bridge's, which may be gone at shutdown).
    pub fn close_blocking(self) {
        use zenoh::Wait as _;
        self.session.close().wait().ok();
    }
}

/// Opens the link and listens for the show's nodes (those signing with `key`) into `nodes`.
#[cfg(feature = "nodes")]
pub async fn listen(
    options: &LinkOptions,
    key: NodeKey,
    nodes: Nodes,
) -> Result<Listening, String> {
    let session = zenoh::open(link::config(options)?)
        .await
        .map_err(|err| format!("cannot open the node link: {err}"))?;
    let frames_into = nodes.clone();
    let frames_key = key.clone();
    let bodies = session
        .declare_subscriber(link::all_bodies(&key))
        .callback(move |sample| {
            let bytes = sample.payload().to_bytes();
            frames_into.receive(&bytes, &frames_key);
        })
        .await
        .map_err(|err| format!("cannot listen for the nodes' frames: {err}"))?;
    let presence = session
        .liveliness()
        .declare_subscriber(link::all_presence(&key))
        .history(true)
        .callback(move |sample| {
            if let Some(node) = link::node_of(sample.key_expr().as_str()) {
                let present = sample.kind() == zenoh::sample::SampleKind::Put;
                nodes.presence(node, present);
            }
        })
        .await
        .map_err(|err| format!("cannot follow the nodes' presence: {err}"))?;
    Ok(Listening {
        _bodies: bodies,
        _presence: presence,
        session,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::demo::DemoScene;

    fn sent(sequence: u64, sent_unix_micros: u64, key: &NodeKey) -> Vec<u8> {
        let message = NodeMessage {
            node: "left".to_owned(),
            sequence,
            sent_unix_micros,
            view: shared::nodes::NodeSensor::Replay.typical_view(),
            frame: DemoScene::new(1).frame_at(sequence),
        };
        wire::encode(&message, key).unwrap()
    }

    #[test]
    fn late_frames_are_dropped_losses_counted_and_a_restarted_node_taken_at_once() {
        let key = NodeKey::of_show("a-show-token-of-some-length");
        let nodes = Nodes::default();
        let newest = |nodes: &Nodes| {
            let state = nodes.snapshot()["left"].clone();
            (
                state.newest.map(|f| f.message.sequence),
                state.frames,
                state.lost,
            )
        };
        nodes.receive(&sent(500, 1_000_500, &key), &key);
        nodes.receive(&sent(503, 1_000_503, &key), &key);
        assert_eq!(newest(&nodes), (Some(503), 2, 2), "two lost on the way");
        nodes.receive(&sent(501, 1_000_501, &key), &key);
        assert_eq!(newest(&nodes), (Some(503), 2, 2), "a late one is dropped");
        // The node's PC restarted it: numbered from 0 again, sent later.
        nodes.receive(&sent(0, 2_000_000, &key), &key);
        assert_eq!(newest(&nodes), (Some(0), 3, 2));
        nodes.receive(&sent(1, 2_000_001, &key), &key);
        assert_eq!(newest(&nodes), (Some(1), 4, 2));
        // Another show's node, and a seventeenth node: refused, counted.
        nodes.receive(&sent(2, 2_000_002, &NodeKey::of_show("another-show")), &key);
        assert_eq!(nodes.refused(), 1);
        for n in 0..MAX_NODES {
            nodes.presence(&format!("node-{n}"), true);
        }
        assert_eq!(nodes.snapshot().len(), MAX_NODES);
        nodes.presence("one-more", true);
        assert!(!nodes.snapshot().contains_key("one-more"));
    }

    #[test]
    fn a_node_s_stream_is_kept_on_the_bridge_s_clock_and_no_faster_than_120_a_second() {
        let key = NodeKey::of_show("a-show-token-of-some-length");
        let dir = std::env::temp_dir().join(format!("kehastus-streams-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        let nodes = Nodes::default();
        nodes.receive(&sent(1, 1_000_001, &key), &key); // Before the take: not kept.
        nodes.keep_streams(Some(dir.join("act.nodes")));
        // Ten frames as a sensor sends them, 33 ms apart.
        for sequence in 2..12 {
            std::thread::sleep(std::time::Duration::from_millis(33));
            nodes.receive(&sent(sequence, 1_000_000 + sequence, &key), &key);
        }
        // A node sending its frames 1 ms apart (the demo's frames are 33 ms apart in sensor
        // time, so these are numbered and timed past them).
        let burst = |sequence: u64| {
            let mut message =
                wire::decode(&sent(sequence, 2_000_000 + sequence, &key), &key).expect("decodes");
            message.frame.sensor_time_micros = 100_000_000 + sequence * 1_000;
            wire::encode(&message, &key).expect("encodes")
        };
        for sequence in 100..200 {
            std::thread::sleep(std::time::Duration::from_millis(1));
            nodes.receive(&burst(sequence), &key);
        }
        nodes.keep_streams(None);
        let path = dir.join("act.nodes").join("left.take");
        let deadline = Instant::now() + std::time::Duration::from_secs(5);
        // The recorder thread ends on its own: read until the take stops growing.
        let mut frames = Vec::new();
        loop {
            std::thread::sleep(std::time::Duration::from_millis(50));
            let now = crate::take::read(&path)
                .map(|c| c.frames)
                .unwrap_or_default();
            if (now.len() == frames.len() && now.len() >= 15) || Instant::now() > deadline {
                break;
            }
            frames = now;
        }
        // Ten frames, then the burst's 99 ms (its sensor's, and so the bridge's clock: the
        // clock model never lets frames lie further apart than their sensor says) at most one
        // in 8.3 ms: 12 or 13.
        assert!((22..=23).contains(&frames.len()), "{} frames", frames.len());
        let snapshot = nodes.snapshot()["left"].clone();
        let newest = snapshot.newest.expect("a frame");
        // Timed on the bridge's clock: the last kept is the newest, or one of the 8.3 ms before.
        let newest = u64::try_from(newest.captured_micros).unwrap_or(0);
        let last = frames.last().map_or(0, |f| f.sensor_time_micros);
        assert!(
            last <= newest && newest - last < 8_334,
            "{last} against {newest}"
        );
        assert!(
            frames
                .windows(2)
                .all(|w| w[0].sensor_time_micros < w[1].sensor_time_micros)
        );
        assert!(nodes.stream_failures().is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }
}
