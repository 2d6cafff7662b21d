//! The fan-out: one task writes every frame to every streaming client. The hub encodes a frame
//! once per form; this task hands the same bytes to each client's socket with one non-blocking
//! write, without waking the client's session: 30 frames a second to 200 clients are 6 000
//! writes from one task instead of 6 000 task wake-ups, each with a `select!` of its own.
//!
//! Latest value per client: a client whose socket has not taken its last write skips frames
//! (counted, and shown on the dashboard) until it has, so nothing queues for it but that one
//! frame; one that takes nothing for [`SEND_TIMEOUT`] is told to go. Sessions send their own
//! messages (show, status, replies, pongs) through this task too, in order and never dropped
//! (at most [`MAX_QUEUED`] wait per client), so that nothing else writes to a client's socket.

use std::collections::{HashMap, VecDeque};
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::extract::ws::{CloseFrame, Message, WebSocket, close_code};
use futures_util::Sink;
use futures_util::stream::SplitSink;
use serde::Deserialize;
use tokio::sync::{mpsc, oneshot, watch};

use crate::clients::Clients;
use crate::hub::{EncodedFrame, Hub};
use shared::ServerMsg;
use shared::protocol::Message as _;

/// A client that cannot take one write in this long is gone (its TCP buffers are full).
pub const SEND_TIMEOUT: Duration = Duration::from_secs(10);
/// A session's own messages that may wait for a slow client's socket; more and it is gone.
pub const MAX_QUEUED: usize = 64;
/// Events from all sessions to the task.
const EVENTS: usize = 1_024;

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

impl Format {
    /// `msg` as this client reads it.
    pub fn message(self, msg: &ServerMsg) -> Message {
        match self {
            Self::Binary => Message::Binary(msg.encode().into()),
            Self::Json => Message::Text(msg.to_json().into()),
        }
    }

    /// A frame as this client reads it, from the hub's encodings (made once per frame).
    fn frame(self, frame: &EncodedFrame) -> Message {
        match self {
            Self::Binary => Message::Binary(frame.binary()),
            Self::Json => Message::Text(frame.json()),
        }
    }
}

/// The writer half of a client's socket.
pub type ClientSink = SplitSink<WebSocket, Message>;

enum Event {
    Join {
        id: u64,
        sink: ClientSink,
        format: Format,
        skipped: Arc<AtomicU64>,
        gone: oneshot::Sender<String>,
    },
    Send {
        id: u64,
        message: Message,
    },
    /// The client sent a Close: its socket answers it and is closed.
    Closed {
        id: u64,
    },
}

/// The handle sessions join through. Cheap to clone.
#[derive(Clone, Debug)]
pub struct Fanout {
    events: mpsc::Sender<Event>,
}

impl std::fmt::Debug for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Join { id, .. } => write!(f, "Join({id})"),
            Self::Send { id, .. } => write!(f, "Send({id})"),
            Self::Closed { id } => write!(f, "Closed({id})"),
        }
    }
}

/// A session's tie to the fan-out: its messages go out through it.
#[derive(Debug)]
pub struct ClientLink {
    id: u64,
    events: mpsc::Sender<Event>,
    /// Frames this client skipped so far.
    pub skipped: Arc<AtomicU64>,
}

impl ClientLink {
    /// Queues `message` for the client, after everything queued before; `Err` when the bridge
    /// is shutting down.
    pub async fn send(&self, message: Message) -> Result<(), String> {
        self.events
            .send(Event::Send {
                id: self.id,
                message,
            })
            .await
            .map_err(|_| "the bridge is shutting down".to_owned())
    }

    /// The client closed: the socket sends the Close handshake's answer and closes, instead of
    /// being dropped mid-stream.
    pub async fn closed(self) {
        self.events.send(Event::Closed { id: self.id }).await.ok();
    }
}

/// How long a closing client's socket may take to send the Close answer.
const CLOSE_TIMEOUT: Duration = Duration::from_secs(1);

impl Fanout {
    /// Starts the task: frames from `hub`, skips reported to `clients`, everyone told goodbye
    /// when `shutdown` turns true.
    pub fn spawn(hub: Hub, clients: Clients, shutdown: watch::Receiver<bool>) -> Self {
        let (events, rx) = mpsc::channel(EVENTS);
        tokio::spawn(run(hub, clients, shutdown, rx));
        Self { events }
    }

    /// Hands a client's socket to the fan-out: from now on it gets every frame. The receiver
    /// says why the fan-out let the client go (it did not read; too much waited for it);
    /// dropping it lets the client go.
    pub async fn join(
        &self,
        id: u64,
        sink: ClientSink,
        format: Format,
    ) -> Result<(ClientLink, oneshot::Receiver<String>), String> {
        let (gone_tx, gone) = oneshot::channel();
        let skipped = Arc::new(AtomicU64::new(0));
        self.events
            .send(Event::Join {
                id,
                sink,
                format,
                skipped: skipped.clone(),
                gone: gone_tx,
            })
            .await
            .map_err(|_| "the bridge is shutting down".to_owned())?;
        let link = ClientLink {
            id,
            events: self.events.clone(),
            skipped,
        };
        Ok((link, gone))
    }
}

/// One client as the task sees it.
struct Client {
    sink: ClientSink,
    format: Format,
    /// The last write has not all reached the socket; it is pushed on at every chance.
    flushing: bool,
    /// The session's messages not written yet, oldest first.
    queued: VecDeque<Message>,
    /// Since when the client has taken nothing while something waited for it.
    stuck_since: Option<Instant>,
    last_seq: Option<u64>,
    skipped: Arc<AtomicU64>,
    gone: Option<oneshot::Sender<String>>,
}

/// What came of offering a client a write.
enum Offer {
    Taken,
    Busy,
}

impl Client {
    /// Whether the socket can take a message now, finishing an earlier write first. Never
    /// waits: the task retries at the next frame or event.
    fn ready(&mut self, cx: &mut Context<'_>) -> Result<bool, String> {
        if self.flushing {
            match Pin::new(&mut self.sink).poll_flush(cx) {
                Poll::Ready(Ok(())) => self.flushing = false,
                Poll::Ready(Err(err)) => return Err(format!("send failed: {err}")),
                Poll::Pending => return Ok(false),
            }
        }
        match Pin::new(&mut self.sink).poll_ready(cx) {
            Poll::Ready(Ok(())) => Ok(true),
            Poll::Ready(Err(err)) => Err(format!("send failed: {err}")),
            Poll::Pending => Ok(false),
        }
    }

    /// Writes `message` if the socket can take it now.
    fn offer(&mut self, message: &Message, cx: &mut Context<'_>) -> Result<Offer, String> {
        if !self.ready(cx)? {
            return Ok(Offer::Busy);
        }
        Pin::new(&mut self.sink)
            .start_send(message.clone())
            .map_err(|err| format!("send failed: {err}"))?;
        match Pin::new(&mut self.sink).poll_flush(cx) {
            Poll::Ready(Ok(())) => self.flushing = false,
            Poll::Ready(Err(err)) => return Err(format!("send failed: {err}")),
            Poll::Pending => self.flushing = true,
        }
        Ok(Offer::Taken)
    }

    /// Writes what the session queued, oldest first, as far as the socket takes it.
    fn drain(&mut self, cx: &mut Context<'_>) -> Result<(), String> {
        while let Some(message) = self.queued.front().cloned() {
            match self.offer(&message, cx)? {
                Offer::Taken => {
                    self.queued.pop_front();
                }
                Offer::Busy => break,
            }
        }
        Ok(())
    }

    /// Notes whether anything waits, and whether it has waited too long.
    fn check_stuck(&mut self, now: Instant) -> Result<(), String> {
        if self.flushing || !self.queued.is_empty() {
            let since = *self.stuck_since.get_or_insert(now);
            if now.duration_since(since) >= SEND_TIMEOUT {
                return Err(format!(
                    "client did not read for {} s",
                    SEND_TIMEOUT.as_secs()
                ));
            }
        } else {
            self.stuck_since = None;
        }
        Ok(())
    }
}

async fn run(
    hub: Hub,
    clients: Clients,
    mut shutdown: watch::Receiver<bool>,
    mut events: mpsc::Receiver<Event>,
) {
    let mut frames = hub.subscribe();
    let mut streaming: HashMap<u64, Client> = HashMap::new();
    // Writes never wait: a socket that cannot take one now wakes this task when it can, and
    // every client with something waiting is pushed on then. (A context is made in each
    // branch: it cannot be held across the `select!`.)
    let writable = Arc::new(Writable::default());
    let waker = std::task::Waker::from(writable.clone());
    let waker = || &waker;
    loop {
        tokio::select! {
            biased;
            () = writable.notify.notified() => {
                let mut cx = Context::from_waker(waker());
                let now = Instant::now();
                streaming.retain(|_, client| {
                    let pushed = client.drain(&mut cx).and_then(|()| {
                        if client.flushing && client.queued.is_empty() {
                            client.ready(&mut cx).map(|_| ())
                        } else {
                            Ok(())
                        }
                    });
                    match pushed.and_then(|()| client.check_stuck(now)) {
                        Ok(()) => true,
                        Err(reason) => {
                            let_go(client, reason);
                            false
                        }
                    }
                });
            }
            _ = shutdown.changed() => {
                let mut cx = Context::from_waker(waker());
                let close = Message::Close(Some(CloseFrame {
                    code: close_code::AWAY,
                    reason: "the bridge is shutting down".into(),
                }));
                for client in streaming.values_mut() {
                    client.queued.push_back(close.clone());
                    client.drain(&mut cx).ok();
                }
                return;
            }
            event = events.recv() => {
                let Some(event) = event else { return };
                let mut cx = Context::from_waker(waker());
                match event {
                    Event::Join { id, sink, format, skipped, gone } => {
                        let mut client = Client {
                            sink,
                            format,
                            flushing: false,
                            queued: VecDeque::new(),
                            stuck_since: None,
                            last_seq: None,
                            skipped,
                            gone: Some(gone),
                        };
                        // The current frame at once, not only the next one.
                        if let Some(frame) = hub.latest() {
                            client.last_seq = Some(frame.seq);
                            let message = format.frame(&frame);
                            if let Err(reason) = client.offer(&message, &mut cx) {
                                let_go(&mut client, reason);
                                continue;
                            }
                        }
                        streaming.insert(id, client);
                    }
                    Event::Send { id, message } => {
                        let Some(client) = streaming.get_mut(&id) else { continue };
                        if client.queued.len() >= MAX_QUEUED {
                            let reason = format!(
                                "{MAX_QUEUED} messages waited for it: it does not read"
                            );
                            if let Some(mut client) = streaming.remove(&id) {
                                let_go(&mut client, reason);
                            }
                            continue;
                        }
                        client.queued.push_back(message);
                        if let Err(reason) = client.drain(&mut cx)
                            && let Some(mut client) = streaming.remove(&id)
                        {
                            let_go(&mut client, reason);
                        }
                    }
                    Event::Closed { id } => {
                        // The library queued the answer when it read the Close; closing the
                        // writer sends it (bounded: a client that reads nothing is dropped).
                        if let Some(mut client) = streaming.remove(&id) {
                            tokio::spawn(async move {
                                use futures_util::SinkExt as _;
                                tokio::time::timeout(CLOSE_TIMEOUT, client.sink.close()).await.ok();
                            });
                        }
                    }
                }
            }
            changed = frames.changed() => {
                if changed.is_err() {
                    return;
                }
                let Some(frame) = frames.borrow_and_update().clone() else { continue };
                let mut cx = Context::from_waker(waker());
                let now = Instant::now();
                let (mut binary, mut json) = (None, None);
                streaming.retain(|&id, client| {
                    // A session that ended dropped its end of `gone`.
                    if client.gone.as_ref().is_none_or(oneshot::Sender::is_closed) {
                        return false;
                    }
                    // One message per form, shared by every client of that form.
                    let format = client.format;
                    let message = match format {
                        Format::Binary => &mut binary,
                        Format::Json => &mut json,
                    }
                    .get_or_insert_with(|| format.frame(&frame));
                    match deliver(client, message, frame.seq, now, &mut cx) {
                        Ok(None) => true,
                        Ok(Some(skipped)) => {
                            hub.counters().frames_skipped.fetch_add(skipped, Ordering::Relaxed);
                            let total = client.skipped.fetch_add(skipped, Ordering::Relaxed) + skipped;
                            clients.update(id, None, total);
                            true
                        }
                        Err(reason) => {
                            let_go(client, reason);
                            false
                        }
                    }
                });
            }
        }
    }
}

/// Wakes the task when a socket that was full can take more.
#[derive(Debug, Default)]
struct Writable {
    notify: tokio::sync::Notify,
}

impl std::task::Wake for Writable {
    fn wake(self: Arc<Self>) {
        self.notify.notify_one();
    }

    fn wake_by_ref(self: &Arc<Self>) {
        self.notify.notify_one();
    }
}

/// Offers one frame to a client; `Some(n)`: it skipped `n` frames since its last.
fn deliver(
    client: &mut Client,
    message: &Message,
    seq: u64,
    now: Instant,
    cx: &mut Context<'_>,
) -> Result<Option<u64>, String> {
    client.drain(cx)?;
    let taken = client.queued.is_empty() && matches!(client.offer(message, cx)?, Offer::Taken);
    client.check_stuck(now)?;
    if !taken {
        return Ok(None); // Counted as a gap when the next frame gets through.
    }
    let gap = client
        .last_seq
        .map_or(0, |last| seq.saturating_sub(last).saturating_sub(1));
    client.last_seq = Some(seq);
    Ok((gap > 0).then_some(gap))
}

/// Tells the session why its client is let go; dropping the client closes the writer half.
fn let_go(client: &mut Client, reason: String) {
    if let Some(gone) = client.gone.take() {
        gone.send(reason).ok();
    }
}
