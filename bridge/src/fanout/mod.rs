//! The fan-out: one task writes every frame to every streaming client. The hub encodes a frame
//! once per form; this task frames it as a WebSocket message once and writes the same bytes
//! straight to each client's TCP socket with one non-blocking `write` ([`socket`]), without
//! waking the client's session: 30 frames a second to 200 clients are 6 000 writes from one
//! task, no task wake-up, no lock shared with a reader, no copy per client.
//!
//! Latest value per client: a client whose socket has not taken its last write skips frames
//! (counted, and shown on the dashboard) until it has, so nothing waits for it but the rest of
//! one frame; one that takes nothing for [`SEND_TIMEOUT`] is let go. Sessions write their own
//! messages (show, status, replies, pongs) into the same socket's outbox, in order and never
//! dropped (bounded: [`socket::MAX_QUEUED`]), so every byte a client gets goes out one way.

pub mod socket;
pub mod wire;

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use bytes::Bytes;
use serde::Deserialize;
use tokio::net::TcpStream;
use tokio::sync::{Notify, mpsc, oneshot, watch};

use crate::clients::Clients;
use crate::door::Ticket;
use crate::hub::{EncodedFrame, Hub};
use shared::ServerMsg;
use shared::protocol::Message as _;
use socket::{ClientIo, ClientSocket, Offer};
use wire::Opcode;

/// A client that cannot take one write in this long is gone (its TCP buffers are full).
pub const SEND_TIMEOUT: Duration = Duration::from_secs(10);
/// How long a client whose session ended may take to read what still waits for it (a refusal,
/// the answer to its Close) before its socket is closed.
const CLOSE_TIMEOUT: Duration = Duration::from_secs(1);
/// Events from all sessions to the task.
const EVENTS: usize = 1_024;
/// The WebSocket close code for "going away".
const CLOSE_AWAY: u16 = 1001;

/// The form a client asked for (`/ws?format=json`).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Protocol messages in binary, frames in the compact form.
    #[default]
    Binary,
    /// The same messages as JSON text, full precision.
    Json,
}

/// A protocol message's data in a client's form, before any WebSocket framing.
#[derive(Debug)]
pub enum Encoded {
    /// The binary form.
    Binary(Vec<u8>),
    /// The JSON form.
    Text(String),
}

impl Format {
    /// `msg`'s data in this client's form.
    pub fn encode(self, msg: &ServerMsg) -> Encoded {
        match self {
            Self::Binary => Encoded::Binary(msg.encode()),
            Self::Json => Encoded::Text(msg.to_json()),
        }
    }

    /// `msg` as this client reads it: one whole WebSocket frame.
    pub fn message(self, msg: &ServerMsg) -> Bytes {
        match self.encode(msg) {
            Encoded::Binary(data) => wire::frame(Opcode::Binary, &data),
            Encoded::Text(text) => wire::frame(Opcode::Text, text.as_bytes()),
        }
    }

    /// A stage frame as this client reads it, from the hub's encodings (made once per frame).
    fn frame(self, frame: &EncodedFrame) -> Bytes {
        match self {
            Self::Binary => wire::frame(Opcode::Binary, &frame.binary()),
            Self::Json => wire::frame(Opcode::Text, &frame.json()),
        }
    }
}

enum Event {
    /// A connection upgraded to a WebSocket: what waits for it is written from now on.
    Adopt {
        key: u64,
        socket: Arc<ClientSocket>,
        gone: oneshot::Sender<String>,
    },
    /// Its session said Hello and was let in: frames go to it from now on.
    Stream {
        key: u64,
        client_id: u64,
        format: Format,
        skipped: Arc<AtomicU64>,
    },
    /// Its session ended: what waits is written, then the socket is closed.
    Left { key: u64 },
}

impl std::fmt::Debug for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Adopt { key, .. } => write!(f, "Adopt({key})"),
            Self::Stream { key, .. } => write!(f, "Stream({key})"),
            Self::Left { key } => write!(f, "Left({key})"),
        }
    }
}

/// The handle sessions join through. Cheap to clone.
#[derive(Clone, Debug)]
pub struct Fanout {
    events: mpsc::Sender<Event>,
    /// Rung when something waits in an outbox.
    waiting: Arc<Notify>,
    next_key: Arc<AtomicU64>,
}

/// A session's tie to the fan-out: its messages go out through it, and dropping it lets the
/// socket go (once what waits is written).
#[derive(Debug)]
pub struct ClientLink {
    key: u64,
    socket: Arc<ClientSocket>,
    events: mpsc::Sender<Event>,
    /// Frames this client skipped so far.
    pub skipped: Arc<AtomicU64>,
}

impl ClientLink {
    /// Writes `framed` (one of [`Format::message`]'s) after everything before it; `Err` when
    /// too much waits for the client or its socket failed.
    pub fn send(&self, framed: Bytes) -> Result<(), String> {
        self.socket.send(framed).map_err(|err| err.to_string())
    }

    /// The socket for the session's WebSocket reader (whose answers to pings and closes go
    /// out through the same outbox).
    pub fn io(&self) -> ClientIo {
        ClientIo(self.socket.clone())
    }

    /// Starts the stream: every frame from now on, the current one at once. `client_id` is the
    /// client's in [`Clients`], where its skipped frames are shown.
    pub async fn stream(&self, client_id: u64, format: Format) -> Result<(), String> {
        self.events
            .send(Event::Stream {
                key: self.key,
                client_id,
                format,
                skipped: self.skipped.clone(),
            })
            .await
            .map_err(|_| "the bridge is shutting down".to_owned())
    }
}

impl Drop for ClientLink {
    fn drop(&mut self) {
        // When the queue is full, the task sees the session's end at the next frame instead.
        self.events.try_send(Event::Left { key: self.key }).ok();
    }
}

impl Fanout {
    /// Starts the task: frames from `hub`, skips reported to `clients`, everyone told goodbye
    /// when `shutdown` turns true.
    pub fn spawn(hub: Hub, clients: Clients, shutdown: watch::Receiver<bool>) -> Self {
        let (events, rx) = mpsc::channel(EVENTS);
        let waiting = Arc::new(Notify::new());
        tokio::spawn(run(hub, clients, shutdown, rx, waiting.clone()));
        Self {
            events,
            waiting,
            next_key: Arc::new(AtomicU64::new(0)),
        }
    }

    /// Takes an upgraded connection's socket (and its place at the door). The receiver says why
    /// the fan-out let the client go (it did not read; too much waited for it).
    pub async fn adopt(
        &self,
        stream: TcpStream,
        place: Ticket,
    ) -> Result<(ClientLink, oneshot::Receiver<String>), String> {
        let key = self.next_key.fetch_add(1, Ordering::Relaxed);
        let socket = ClientSocket::new(stream, place, self.waiting.clone());
        let (gone_tx, gone) = oneshot::channel();
        self.events
            .send(Event::Adopt {
                key,
                socket: socket.clone(),
                gone: gone_tx,
            })
            .await
            .map_err(|_| "the bridge is shutting down".to_owned())?;
        let link = ClientLink {
            key,
            socket,
            events: self.events.clone(),
            skipped: Arc::new(AtomicU64::new(0)),
        };
        Ok((link, gone))
    }
}

/// A streaming client's place in the stream.
struct Streaming {
    client_id: u64,
    format: Format,
    last_seq: Option<u64>,
    skipped: Arc<AtomicU64>,
}

/// One client as the task sees it.
struct Client {
    socket: Arc<ClientSocket>,
    /// Set once its session streams.
    streaming: Option<Streaming>,
    /// Since when the client has taken nothing while something was offered or waited.
    stuck_since: Option<Instant>,
    /// Its socket took nothing of the last frame offered.
    last_offer_busy: bool,
    /// Since when its session has ended; the socket closes when nothing waits or at
    /// [`CLOSE_TIMEOUT`].
    leaving_since: Option<Instant>,
    gone: Option<oneshot::Sender<String>>,
}

impl Client {
    /// Finishes what waits, asking to be woken when the socket can take more; notes whether it
    /// is stuck. `Ok(false)`: the client is done with (left, and nothing waits or too late).
    fn push_on(&mut self, now: Instant, cx: &mut Context<'_>) -> Result<bool, String> {
        self.left(now);
        let drained = match self.socket.poll_flush(cx) {
            Poll::Ready(Ok(())) => true,
            Poll::Ready(Err(err)) => return Err(format!("send failed: {err}")),
            Poll::Pending => false,
        };
        if let Some(since) = self.leaving_since {
            return Ok(!drained && now.duration_since(since) < CLOSE_TIMEOUT);
        }
        self.check_stuck(!drained || self.last_offer_busy, now)?;
        Ok(true)
    }

    /// Offers one frame to a streaming client; `Some(n)`: it got through after `n` skipped.
    fn deliver(
        &mut self,
        framed: &Bytes,
        seq: u64,
        now: Instant,
        cx: &mut Context<'_>,
    ) -> Result<Option<u64>, String> {
        let offer = self
            .socket
            .offer(framed)
            .map_err(|err| format!("send failed: {err}"))?;
        self.last_offer_busy = offer == Offer::Busy;
        self.push_on(now, cx)?;
        let Some(streaming) = self.streaming.as_mut() else {
            return Ok(None);
        };
        if offer == Offer::Busy {
            return Ok(None); // Counted as a gap when the next frame gets through.
        }
        let gap = streaming
            .last_seq
            .map_or(0, |last| seq.saturating_sub(last).saturating_sub(1));
        streaming.last_seq = Some(seq);
        Ok((gap > 0).then_some(gap))
    }

    /// Whether its session has ended (it said so, or dropped its end of `gone`).
    fn left(&mut self, now: Instant) -> bool {
        if self.leaving_since.is_none() && self.gone.as_ref().is_none_or(oneshot::Sender::is_closed)
        {
            self.leaving_since = Some(now);
        }
        self.leaving_since.is_some()
    }

    /// Notes whether the client took nothing (`blocked`), and whether for too long.
    fn check_stuck(&mut self, blocked: bool, now: Instant) -> Result<(), String> {
        if !blocked {
            self.stuck_since = None;
            return Ok(());
        }
        let since = *self.stuck_since.get_or_insert(now);
        if now.duration_since(since) >= SEND_TIMEOUT {
            return Err(format!(
                "client did not read for {} s",
                SEND_TIMEOUT.as_secs()
            ));
        }
        Ok(())
    }
}

async fn run(
    hub: Hub,
    clients: Clients,
    mut shutdown: watch::Receiver<bool>,
    mut events: mpsc::Receiver<Event>,
    waiting: Arc<Notify>,
) {
    let mut frames = hub.subscribe();
    let mut all: HashMap<u64, Client> = HashMap::new();
    // Writes never wait: a socket that cannot take one now rings `waiting` when it can, as
    // does a session whose message had to wait, and every client is pushed on then. (A context
    // is made in each branch: it cannot be held across the `select!`.)
    let waker = std::task::Waker::from(Arc::new(Ring(waiting.clone())));
    loop {
        tokio::select! {
            biased;
            () = waiting.notified() => {
                let mut cx = Context::from_waker(&waker);
                let now = Instant::now();
                all.retain(|_, client| {
                    let result = client.push_on(now, &mut cx);
                    keep(client, result)
                });
            }
            _ = shutdown.changed() => {
                let close = wire::close(CLOSE_AWAY, "the bridge is shutting down");
                for client in all.values() {
                    client.socket.send(close.clone()).ok();
                }
                return;
            }
            event = events.recv() => {
                let Some(event) = event else { return };
                let mut cx = Context::from_waker(&waker);
                let now = Instant::now();
                match event {
                    Event::Adopt { key, socket, gone } => {
                        let mut client = Client {
                            socket,
                            streaming: None,
                            stuck_since: None,
                            last_offer_busy: false,
                            leaving_since: None,
                            gone: Some(gone),
                        };
                        let result = client.push_on(now, &mut cx);
                        if keep(&mut client, result) {
                            all.insert(key, client);
                        }
                    }
                    Event::Stream { key, client_id, format, skipped } => {
                        let Some(client) = all.get_mut(&key) else { continue };
                        client.streaming = Some(Streaming {
                            client_id,
                            format,
                            last_seq: None,
                            skipped,
                        });
                        // The current frame at once, not only the next one.
                        let result = match hub.latest() {
                            Some(frame) => client
                                .deliver(&format.frame(&frame), frame.seq, now, &mut cx)
                                .map(|_| true),
                            None => Ok(true),
                        };
                        if !keep(client, result) {
                            all.remove(&key);
                        }
                    }
                    Event::Left { key } => {
                        let Some(client) = all.get_mut(&key) else { continue };
                        client.leaving_since.get_or_insert(now);
                        let result = client.push_on(now, &mut cx);
                        if !keep(client, result) {
                            all.remove(&key);
                        }
                    }
                }
            }
            changed = frames.changed() => {
                if changed.is_err() {
                    return;
                }
                let Some(frame) = frames.borrow_and_update().clone() else { continue };
                let mut cx = Context::from_waker(&waker);
                let now = Instant::now();
                // One message per form, shared by every client of that form.
                let (mut binary, mut json) = (None, None);
                all.retain(|_, client| {
                    let left = client.left(now);
                    let format = match &client.streaming {
                        Some(streaming) if !left => streaming.format,
                        _ => {
                            let result = client.push_on(now, &mut cx);
                            return keep(client, result);
                        }
                    };
                    let framed = match format {
                        Format::Binary => &mut binary,
                        Format::Json => &mut json,
                    }
                    .get_or_insert_with(|| format.frame(&frame));
                    let result = client.deliver(framed, frame.seq, now, &mut cx);
                    if let (Ok(Some(skipped)), Some(streaming)) = (&result, &client.streaming) {
                        hub.counters().frames_skipped.fetch_add(*skipped, Ordering::Relaxed);
                        let total =
                            streaming.skipped.fetch_add(*skipped, Ordering::Relaxed) + skipped;
                        clients.update(streaming.client_id, None, total);
                    }
                    keep(client, result.map(|_| true))
                });
            }
        }
    }
}

/// Rings the task's bell when a socket that was full can take more.
struct Ring(Arc<Notify>);

impl std::task::Wake for Ring {
    fn wake(self: Arc<Self>) {
        self.0.notify_one();
    }

    fn wake_by_ref(self: &Arc<Self>) {
        self.0.notify_one();
    }
}

/// Whether `client` stays, after `result`; one that fails is told why it is let go (dropping
/// the fan-out's hold on its socket closes it once its session has ended too).
fn keep(client: &mut Client, result: Result<bool, String>) -> bool {
    match result {
        Ok(stays) => stays,
        Err(reason) => {
            if let Some(gone) = client.gone.take() {
                gone.send(reason).ok();
            }
            false
        }
    }
}
