//! The HTTP surface: `/` stage, `/operator` dashboard, `/ws` stream, `/healthz`, and the static
//! files of `www/` (which the server cannot leave).

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use axum::Json;
use axum::Router;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade, close_code};
use axum::extract::{Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use serde::Deserialize;
use shared::protocol::{ClientHello, ClientMsg, Message as _, PROTOCOL_VERSION, ServerHello};
use shared::{Role, ServerMsg};
use tower_http::services::{ServeDir, ServeFile};

use crate::clients::Clients;
use crate::hub::Hub;

/// How long a client may take to say Hello.
const HELLO_TIMEOUT: Duration = Duration::from_secs(5);
/// A client that cannot take one frame in this long is gone (its TCP buffers are full).
const SEND_TIMEOUT: Duration = Duration::from_secs(10);
/// No client message is anywhere near this; larger ones are refused by the socket.
const MAX_CLIENT_MESSAGE_BYTES: usize = 64 * 1024;
/// The bridge reports itself stalled when the newest frame is older than this.
const STALL_AFTER: Duration = Duration::from_secs(2);

/// What every handler can reach.
#[derive(Clone, Debug)]
pub struct AppState {
    /// The frame fan-out.
    pub hub: Hub,
    /// Who is connected.
    pub clients: Clients,
    /// The source's name, for health checks.
    pub source_name: String,
    /// The rate the source produces frames at.
    pub frame_rate_hz: f32,
    /// When the bridge started.
    pub started_at: Instant,
    /// Becomes `true` when the bridge shuts down: every session says goodbye and closes.
    pub shutdown: tokio::sync::watch::Receiver<bool>,
}

/// The whole HTTP router, serving static files from `www_dir`.
pub fn router(state: AppState, www_dir: PathBuf) -> Router {
    let static_files = ServeDir::new(&www_dir).append_index_html_on_directories(false);
    Router::new()
        .route_service("/", ServeFile::new(www_dir.join("stage.html")))
        .route_service("/operator", ServeFile::new(www_dir.join("operator.html")))
        .route("/ws", get(ws_upgrade))
        .route("/healthz", get(healthz))
        .fallback_service(static_files)
        .with_state(state)
}

async fn healthz(State(state): State<AppState>) -> Response {
    let latest = state.hub.latest();
    let frame_age = latest.as_ref().map(|f| f.published_at.elapsed());
    let healthy = frame_age.is_some_and(|age| age < STALL_AFTER);
    let body = serde_json::json!({
        "status": if healthy { "ok" } else { "stalled" },
        "version": env!("CARGO_PKG_VERSION"),
        "protocol_version": PROTOCOL_VERSION,
        "source": state.source_name,
        "seq": latest.as_ref().map(|f| f.seq),
        "frame_age_ms": frame_age.map(|age| age.as_secs_f64() * 1e3),
        "frames_published": state.hub.counters().frames_published.load(Ordering::Relaxed),
        "frames_skipped_by_clients": state.hub.counters().frames_skipped.load(Ordering::Relaxed),
        "uptime_s": state.started_at.elapsed().as_secs_f64(),
        "clients": state.clients.summaries(),
    });
    let status = if healthy {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    (status, Json(body)).into_response()
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum Format {
    #[default]
    Binary,
    Json,
}

#[derive(Debug, Deserialize)]
struct WsQuery {
    #[serde(default)]
    format: Format,
}

async fn ws_upgrade(
    ws: WebSocketUpgrade,
    Query(query): Query<WsQuery>,
    State(state): State<AppState>,
) -> Response {
    ws.max_message_size(MAX_CLIENT_MESSAGE_BYTES)
        .on_upgrade(move |socket| async move {
            let mut session = Session {
                socket,
                format: query.format,
            };
            if let Err(reason) = session.run(&state).await {
                tracing::debug!("client session ended: {reason}");
            }
        })
}

struct Session {
    socket: WebSocket,
    format: Format,
}

impl Session {
    fn message(&self, msg: &ServerMsg) -> Message {
        match self.format {
            Format::Binary => Message::Binary(msg.encode().into()),
            Format::Json => Message::Text(msg.to_json().into()),
        }
    }

    fn decode(&self, message: Message) -> Option<Result<ClientMsg, String>> {
        match message {
            Message::Binary(bytes) => Some(ClientMsg::decode(&bytes).map_err(|e| e.to_string())),
            Message::Text(text) => Some(ClientMsg::from_json(&text).map_err(|e| e.to_string())),
            Message::Ping(_) | Message::Pong(_) | Message::Close(_) => None,
        }
    }

    async fn send(&mut self, message: Message) -> Result<(), String> {
        match tokio::time::timeout(SEND_TIMEOUT, self.socket.send(message)).await {
            Ok(Ok(())) => Ok(()),
            Ok(Err(err)) => Err(format!("send failed: {err}")),
            Err(_) => Err("client did not read for 10 s".to_owned()),
        }
    }

    /// Tells the client why it is refused, closes, and gives the reason back for the caller's
    /// `Err`.
    async fn refuse(&mut self, reason: String) -> String {
        tracing::info!("refusing a client: {reason}");
        let refused = self.message(&ServerMsg::Refused {
            reason: reason.clone(),
        });
        self.send(refused).await.ok();
        // A close reason is at most 123 bytes; cut on a character boundary.
        let mut short = reason.clone();
        while short.len() > 120 {
            short.pop();
        }
        let close = Message::Close(Some(CloseFrame {
            code: close_code::PROTOCOL,
            reason: short.into(),
        }));
        self.send(close).await.ok();
        reason
    }

    async fn hello(&mut self, state: &AppState) -> Result<ClientHello, String> {
        let hello = self.message(&ServerMsg::Hello(ServerHello {
            protocol_version: PROTOCOL_VERSION,
            bridge_version: env!("CARGO_PKG_VERSION").to_owned(),
            frame_rate_hz: state.frame_rate_hz,
        }));
        self.send(hello).await?;
        let deadline = Instant::now() + HELLO_TIMEOUT;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let incoming = match tokio::time::timeout(left, self.socket.recv()).await {
                Err(_) => return Err(self.refuse("no Hello within 5 s".to_owned()).await),
                Ok(None | Some(Err(_))) => return Err("closed before Hello".to_owned()),
                Ok(Some(Ok(message))) => message,
            };
            match self.decode(incoming) {
                None => continue,
                Some(Ok(ClientMsg::Hello(hello))) if hello.protocol_version == PROTOCOL_VERSION => {
                    return Ok(hello);
                }
                Some(Ok(ClientMsg::Hello(hello))) => {
                    let reason = format!(
                        "protocol version {} is not supported (this bridge speaks version {PROTOCOL_VERSION})",
                        hello.protocol_version
                    );
                    return Err(self.refuse(reason).await);
                }
                Some(Ok(_)) => {
                    let reason = "the first message must be a Hello".to_owned();
                    return Err(self.refuse(reason).await);
                }
                Some(Err(reason)) => {
                    return Err(self.refuse(reason).await);
                }
            }
        }
    }

    async fn run(&mut self, state: &AppState) -> Result<(), String> {
        let hello = self.hello(state).await?;
        let id = state.clients.add(hello.role, hello.name.clone());
        tracing::info!(
            "client {id} connected: {} {:?}",
            hello.role.name(),
            hello.name
        );
        let result = self.stream(state, id, hello.role).await;
        state.clients.remove(id);
        tracing::info!("client {id} left");
        result
    }

    async fn stream(&mut self, state: &AppState, id: u64, _role: Role) -> Result<(), String> {
        let mut frames = state.hub.subscribe();
        frames.mark_changed(); // Send the current frame at once, not only the next one.
        let mut last_seq: Option<u64> = None;
        let mut skipped = 0u64;
        let mut shutdown = state.shutdown.clone();
        loop {
            tokio::select! {
                _ = shutdown.changed() => {
                    // Tell the page at once, so it starts reconnecting to the next bridge.
                    let close = Message::Close(Some(CloseFrame {
                        code: close_code::AWAY,
                        reason: "the bridge is shutting down".into(),
                    }));
                    self.send(close).await.ok();
                    return Ok(());
                }
                changed = frames.changed() => {
                    if changed.is_err() {
                        return Ok(()); // The bridge is shutting down.
                    }
                    let Some(frame) = frames.borrow_and_update().clone() else { continue };
                    if let Some(last) = last_seq {
                        let gap = frame.seq.saturating_sub(last).saturating_sub(1);
                        if gap > 0 {
                            skipped += gap;
                            state.hub.counters().frames_skipped.fetch_add(gap, Ordering::Relaxed);
                            state.clients.update(id, None, skipped);
                        }
                    }
                    last_seq = Some(frame.seq);
                    let message = match self.format {
                        Format::Binary => Message::Binary(frame.binary()),
                        Format::Json => Message::Text(frame.json()),
                    };
                    self.send(message).await?;
                }
                incoming = self.socket.recv() => {
                    let message = match incoming {
                        None | Some(Err(_)) => return Ok(()),
                        Some(Ok(Message::Close(_))) => return Ok(()),
                        Some(Ok(message)) => message,
                    };
                    match self.decode(message) {
                        Some(Ok(ClientMsg::Stats(stats))) => state.clients.update(id, Some(stats), skipped),
                        Some(Ok(ClientMsg::Hello(_))) => {
                            tracing::debug!("client {id} said Hello twice; ignored");
                        }
                        Some(Err(reason)) => {
                            // Bad input changes nothing; the client keeps its stream.
                            tracing::warn!("client {id} sent a message that was ignored: {reason}");
                        }
                        None => {}
                    }
                }
            }
        }
    }
}
