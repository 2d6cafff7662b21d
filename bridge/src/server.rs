//! The HTTP surface: `/` stage, `/operator` dashboard, `/ws` stream and commands, `/models/…`
//! the model library, `/sets/…` the sets, `/api/state` the show as JSON, `POST /api/models` (and
//! `/api/takes`, `/api/sets`) uploads, `/healthz`, and
//! the static files of `www/`. The file servers cannot leave their folders.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use axum::Json;
use axum::Router;
use axum::body::Bytes;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade, close_code};
use axum::extract::{DefaultBodyLimit, Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::Deserialize;
use shared::protocol::{
    Access, BridgeStatus, ClientHello, ClientMsg, Message as _, PROTOCOL_VERSION, ServerHello,
};
use shared::show::CommandError;
use shared::{Role, ServerMsg};

use crate::PipelineStatus;
use crate::clients::Clients;
use crate::fanout::{ClientLink, Fanout, Format, SEND_TIMEOUT};
use crate::files;
use crate::hub::Hub;
use crate::rate_log::{RateLimited, suppressed_note};
use crate::show::ShowService;
use crate::show::library::{MAX_MODEL_BYTES, MAX_TAKE_BYTES, UploadError};

/// Log lines clients can cause: a few every ten seconds each.
static IGNORED_MESSAGES: RateLimited = RateLimited::new(Duration::from_secs(10), 5);
static REFUSED_CLIENTS: RateLimited = RateLimited::new(Duration::from_secs(10), 5);
static COMINGS_AND_GOINGS: RateLimited = RateLimited::new(Duration::from_secs(10), 20);

/// The OSC output's name in the status.
const OSC_OUT_NAME: &str = "OSC";

/// How long a client may take to say Hello.
const HELLO_TIMEOUT: Duration = Duration::from_secs(5);
/// No client message is anywhere near this; larger ones are refused by the socket.
const MAX_CLIENT_MESSAGE_BYTES: usize = 64 * 1024;
/// The bridge reports itself stalled when the newest frame is older than this.
const STALL_AFTER: Duration = Duration::from_secs(2);
/// How often dashboards get the bridge's status.
const STATUS_EVERY: Duration = Duration::from_secs(1);
/// What a client with a wrong token is told.
const WRONG_TOKEN: &str = "the operator token is wrong: this client can watch but not change \
    anything. Open the operator address the bridge printed (it ends in ?token=…)";

/// What every handler can reach.
#[derive(Clone, Debug)]
pub struct AppState {
    /// The newest frame.
    pub hub: Hub,
    /// The VMC output's health.
    pub vmc: std::sync::Arc<crate::output::OutputCounters>,
    /// The OSC output's health.
    pub osc_out: std::sync::Arc<crate::output::OutputCounters>,
    /// One take export at a time (each reads a whole take and runs the pipeline over it).
    pub exports: std::sync::Arc<tokio::sync::Semaphore>,
    /// How the OSC cues in are doing.
    pub osc_in: std::sync::Arc<crate::output::OutputCounters>,
    /// Writes every frame, and every message after the handshake, to the streaming clients.
    pub fanout: Fanout,
    /// Who is connected.
    pub clients: Clients,
    /// Camera pages' pictures, for the camera source.
    pub cameras: crate::source::camera::feed::CameraFeeds,
    /// The sensors found, refreshed every ten seconds.
    pub sensors: tokio::sync::watch::Receiver<Vec<shared::source::SensorReport>>,
    /// When the bridge started.
    pub started_at: Instant,
    /// Becomes `true` when the bridge shuts down: every session says goodbye and closes.
    pub shutdown: tokio::sync::watch::Receiver<bool>,
    /// The show state and its commands.
    pub show: ShowService,
    /// The pipeline's figures.
    pub pipeline_status: tokio::sync::watch::Receiver<PipelineStatus>,
}

impl AppState {
    fn status(&self) -> BridgeStatus {
        let pipeline = self.pipeline_status.borrow().clone();
        BridgeStatus {
            source: pipeline.source,
            sensors: self.sensors.borrow().clone(),
            source_frames_per_s: pipeline.source_frames_per_s,
            newest_frame_age_ms: self
                .hub
                .latest()
                .map_or(f32::MAX, |f| f.published_at.elapsed().as_secs_f32() * 1e3),
            uptime_s: self.started_at.elapsed().as_secs_f32(),
            clients: self.clients.summaries(),
            clients_total: u32::try_from(self.clients.count()).unwrap_or(u32::MAX),
            filter: pipeline.filter,
            sensor: pipeline.sensor,
            outputs: vec![
                self.vmc.health("VMC"),
                self.osc_out.health(OSC_OUT_NAME),
                self.osc_in.health(shared::control::OSC_IN_NAME),
            ],
        }
    }

    /// The rate frames come at, for the Hello (30 Hz until the source says).
    fn frame_rate_hz(&self) -> f32 {
        let rate = self.pipeline_status.borrow().frame_rate_hz;
        if rate > 0.0 { rate } else { 30.0 }
    }
}

/// The whole HTTP router, serving static files from `www_dir`.
pub fn router(state: AppState, www_dir: PathBuf) -> Router {
    let static_files = files::pages(&www_dir);
    let models = files::plain_files(state.show.models_dir());
    let sets = files::plain_files(state.show.sets_dir());
    Router::new()
        .route_service("/", files::page(&www_dir.join("stage.html")))
        .route_service("/operator", files::page(&www_dir.join("operator.html")))
        .route_service("/camera", files::page(&www_dir.join("camera.html")))
        .route("/ws", get(ws_upgrade))
        .route("/healthz", get(healthz))
        .route("/metrics", get(metrics))
        .route("/api/state", get(api_state))
        .route(
            "/api/models",
            // One byte over the limit, so that the handler, not the extractor, words the error.
            post(upload_model).layer(DefaultBodyLimit::max(MAX_MODEL_BYTES + 1)),
        )
        .route(
            "/api/takes",
            post(upload_take).layer(DefaultBodyLimit::max(MAX_TAKE_BYTES + 1)),
        )
        .route(
            "/api/sets",
            post(upload_set).layer(DefaultBodyLimit::max(MAX_MODEL_BYTES + 1)),
        )
        .route("/api/takes/{take}/{file}", get(export_take))
        .nest_service("/models", models)
        .nest_service("/sets", sets)
        .fallback_service(static_files)
        .with_state(state)
}

/// A session's WebSocket read buffer.
const READ_BUFFER_BYTES: usize = 4 * 1024;

/// Pings answered at most this often per client.
const PONG_EVERY: Duration = Duration::from_millis(200);
/// A picture older than this on arrival says the page's clock estimate is wrong, not its age.
const MAX_PICTURE_AGE_MS: f32 = 10_000.0;

/// How old a picture taken at `taken_micros` (the bridge's clock, as the page reckons it; 0:
/// not known) is at `now_micros`, milliseconds; `None` when unknown or not believable.
fn picture_age(taken_micros: u64, now_micros: u64) -> Option<f32> {
    if taken_micros == 0 {
        return None;
    }
    // Within half a round trip a picture may seem to come from a moment ahead.
    let age_ms = (now_micros as f64 - taken_micros as f64) / 1000.0;
    let age_ms = age_ms as f32;
    (-50.0..=MAX_PICTURE_AGE_MS)
        .contains(&age_ms)
        .then_some(age_ms.max(0.0))
}

/// `GET /metrics`: the figures in Prometheus' text format, for anyone on the network (like
/// `/api/state`, it shows nothing a preview cannot see).
async fn metrics(State(state): State<AppState>) -> impl IntoResponse {
    let snapshot = crate::metrics::Snapshot {
        status: state.status(),
        frames_out: state.hub.latest().map_or(0, |f| f.seq + 1),
        outputs: [
            ("VMC", &state.vmc),
            (shared::control::OSC_IN_NAME, &state.osc_in),
        ]
        .into_iter()
        .map(|(name, counters)| crate::metrics::OutputTotals {
            name: name.to_owned(),
            packets: counters.packets(),
            errors: counters.errors(),
        })
        .collect(),
        saves: state.show.save_figures(),
    };
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        crate::metrics::render(&snapshot),
    )
}

async fn healthz(State(state): State<AppState>) -> Response {
    let pipeline = state.pipeline_status.borrow().clone();
    let latest = state.hub.latest();
    let frame_age = latest.as_ref().map(|f| f.published_at.elapsed());
    let healthy = frame_age.is_some_and(|age| age < STALL_AFTER);
    let body = serde_json::json!({
        "status": if healthy { "ok" } else { "stalled" },
        "version": env!("CARGO_PKG_VERSION"),
        "protocol_version": PROTOCOL_VERSION,
        "source": pipeline.source.name,
        "source_state": pipeline.source.state,
        "seq": latest.as_ref().map(|f| f.seq),
        "frame_age_ms": frame_age.map(|age| age.as_secs_f64() * 1e3),
        "frames_published": state.hub.counters().frames_published.load(Ordering::Relaxed),
        "frames_skipped_by_clients": state.hub.counters().frames_skipped.load(Ordering::Relaxed),
        "uptime_s": state.started_at.elapsed().as_secs_f64(),
        "clients": state.clients.summaries(),
        "clients_total": state.clients.count(),
    });
    let status = if healthy {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    (status, Json(body)).into_response()
}

async fn api_state(State(state): State<AppState>) -> Response {
    Json(state.show.current().as_ref().clone()).into_response()
}

#[derive(Debug, Deserialize)]
struct UploadQuery {
    name: String,
    token: Option<String>,
}

/// `POST /api/models?name=robot.glb` with the file as the body and the operator token as
/// `Authorization: Bearer …` (or `&token=…`).
async fn upload_model(
    State(state): State<AppState>,
    Query(query): Query<UploadQuery>,
    headers: HeaderMap,
    body: axum::body::Body,
) -> Response {
    let body = match authorized_body(&state, &query, &headers, body, MAX_MODEL_BYTES).await {
        Ok(body) => body,
        Err(refused) => return refused,
    };
    let stored = state.show.upload(query.name, body.to_vec()).await;
    upload_response(stored)
}

/// `POST /api/takes?name=rehearsal.take`: a recording for the takes folder (a take, Kinectron
/// or Azure Kinect JSON, KinectReader CSV, NTU RGB+D `.skeleton`), as for models.
async fn upload_take(
    State(state): State<AppState>,
    Query(query): Query<UploadQuery>,
    headers: HeaderMap,
    body: axum::body::Body,
) -> Response {
    let body = match authorized_body(&state, &query, &headers, body, MAX_TAKE_BYTES).await {
        Ok(body) => body,
        Err(refused) => return refused,
    };
    let stored = state.show.upload_take(query.name, body.to_vec()).await;
    upload_response(stored)
}

/// `POST /api/sets?name=studio.glb`: a set (a glTF or GLB scene) for the sets library, as for
/// models.
async fn upload_set(
    State(state): State<AppState>,
    Query(query): Query<UploadQuery>,
    headers: HeaderMap,
    body: axum::body::Body,
) -> Response {
    let body = match authorized_body(&state, &query, &headers, body, MAX_MODEL_BYTES).await {
        Ok(body) => body,
        Err(refused) => return refused,
    };
    let stored = state.show.upload_set(query.name, body.to_vec()).await;
    upload_response(stored)
}

/// The operator token from `Authorization: Bearer …` or `?token=`, checked; the refusal to
/// send if it is missing or wrong (`what` names the request in it).
fn check_token(
    state: &AppState,
    query_token: Option<&str>,
    headers: &HeaderMap,
    what: &str,
) -> Result<(), Response> {
    let bearer = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    let authorized = bearer
        .or(query_token)
        .is_some_and(|token| state.show.token_matches(token));
    if authorized {
        return Ok(());
    }
    let reason = if bearer.is_some() || query_token.is_some() {
        format!("{what} refused: the operator token is wrong")
    } else {
        format!("{what} refused: {what}s need the operator token")
    };
    Err((StatusCode::UNAUTHORIZED, reason).into_response())
}

/// The query of a download: the token, if not in a header.
#[derive(Debug, serde::Deserialize)]
struct TokenQuery {
    token: Option<String>,
}

/// `GET /api/takes/{take}/slot{N}.bvh` (or `.glb`) with the operator token: one performer of a
/// take in the takes folder as a BVH, or on the slot's model as an animated GLB, solved with the
/// show's settings (what `kehastus export` writes). One export at a time: a second while one
/// runs is told to wait.
async fn export_take(
    State(state): State<AppState>,
    axum::extract::Path((take, file)): axum::extract::Path<(String, String)>,
    Query(query): Query<TokenQuery>,
    headers: HeaderMap,
) -> Response {
    if let Err(refused) = check_token(&state, query.token.as_deref(), &headers, "export") {
        return refused;
    }
    if let Err(why) = shared::source::validate_take_name(&take) {
        return (StatusCode::BAD_REQUEST, why).into_response();
    }
    let parsed = file.strip_prefix("slot").and_then(|rest| {
        let (n, kind) = rest.split_once('.')?;
        let n = n
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=shared::SLOT_COUNT).contains(n))?;
        matches!(kind, "bvh" | "glb").then_some((n, kind == "glb"))
    });
    let Some((slot, glb)) = parsed else {
        return (
            StatusCode::NOT_FOUND,
            format!(
                "{file:?}: a take's exports are slot1.bvh to slot{n}.bvh and slot1.glb to \
                 slot{n}.glb",
                n = shared::SLOT_COUNT
            ),
        )
            .into_response();
    };
    let path = state.show.takes_dir().join(&take);
    if !path.is_file() {
        return (
            StatusCode::NOT_FOUND,
            format!("there is no take {take:?} in the takes folder"),
        )
            .into_response();
    }
    let Ok(_one_at_a_time) = state.exports.clone().try_acquire_owned() else {
        return (
            StatusCode::SERVICE_UNAVAILABLE,
            "another export is running; try again when it is done",
        )
            .into_response();
    };
    let show = state.show.current();
    let models_dir = state.show.models_dir().to_owned();
    let solved = tokio::task::spawn_blocking(move || {
        crate::export::download(&path, &show, slot - 1, glb, &models_dir)
    })
    .await;
    match solved {
        Ok(Ok(download)) => {
            let disposition = format!("attachment; filename=\"{}\"", download.file_name);
            (
                [
                    (header::CONTENT_TYPE, download.content_type.to_owned()),
                    (header::CONTENT_DISPOSITION, disposition),
                ],
                download.bytes,
            )
                .into_response()
        }
        Ok(Err(crate::export::ExportError::EmptySlot(_) | crate::export::ExportError::Empty)) => (
            StatusCode::NOT_FOUND,
            format!("nobody was in slot {slot} in {take}"),
        )
            .into_response(),
        Ok(Err(err)) => (StatusCode::UNPROCESSABLE_ENTITY, err.to_string()).into_response(),
        Err(err) => (
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the export failed: {err}"),
        )
            .into_response(),
    }
}

/// The upload's body, read only once the operator token is checked (a request without it is
/// answered before a byte of its body is kept), and only up to `max` bytes.
async fn authorized_body(
    state: &AppState,
    query: &UploadQuery,
    headers: &HeaderMap,
    body: axum::body::Body,
    max: usize,
) -> Result<Bytes, Response> {
    check_token(state, query.token.as_deref(), headers, "upload")?;
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    let too_large = |detail: String| {
        let reason = format!("upload refused: the file is larger than {max} bytes{detail}");
        (StatusCode::PAYLOAD_TOO_LARGE, reason).into_response()
    };
    if declared.is_some_and(|len| len > max as u64) {
        return Err(too_large(String::new()));
    }
    axum::body::to_bytes(body, max)
        .await
        .map_err(|err| too_large(format!(" or was cut off ({err})")))
}

fn upload_response<T: serde::Serialize>(stored: Result<T, UploadError>) -> Response {
    match stored {
        Ok(info) => (StatusCode::CREATED, Json(info)).into_response(),
        Err(err @ UploadError::TooLarge { .. }) => {
            (StatusCode::PAYLOAD_TOO_LARGE, err.to_string()).into_response()
        }
        Err(err @ UploadError::Io { .. }) => {
            tracing::error!("{err}");
            (StatusCode::INTERNAL_SERVER_ERROR, err.to_string()).into_response()
        }
        Err(err) => (StatusCode::UNPROCESSABLE_ENTITY, err.to_string()).into_response(),
    }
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
    // A frame is refused as soon as its header says it is too long, before anything is kept.
    // The read buffer is small: the library clears it every time a session polls for input,
    // once per frame sent, and at 128 KiB (its default) that was half the bridge's CPU at 200
    // clients. Clients send small messages; a longer one is read in several chunks.
    ws.max_message_size(MAX_CLIENT_MESSAGE_BYTES)
        .max_frame_size(MAX_CLIENT_MESSAGE_BYTES)
        .read_buffer_size(READ_BUFFER_BYTES)
        .on_upgrade(move |socket| async move {
            let session = Session {
                socket,
                format: query.format,
            };
            if let Err(reason) = session.run(&state).await {
                tracing::debug!("client session ended: {reason}");
            }
        })
}

/// A client's message, if it is one of the protocol's (pings, pongs and closes are the socket's).
fn decode(message: Message) -> Option<Result<ClientMsg, String>> {
    match message {
        Message::Binary(bytes) => Some(ClientMsg::decode(&bytes).map_err(|e| e.to_string())),
        Message::Text(text) => Some(ClientMsg::from_json(&text).map_err(|e| e.to_string())),
        Message::Ping(_) | Message::Pong(_) | Message::Close(_) => None,
    }
}

struct Session {
    socket: WebSocket,
    format: Format,
}

impl Session {
    fn message(&self, msg: &ServerMsg) -> Message {
        self.format.message(msg)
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
        if let Some(suppressed) = REFUSED_CLIENTS.allow() {
            tracing::info!("refusing a client: {reason}{}", suppressed_note(suppressed));
        }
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
            frame_rate_hz: state.frame_rate_hz(),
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
            match decode(incoming) {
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

    async fn run(mut self, state: &AppState) -> Result<(), String> {
        let hello = self.hello(state).await?;
        let (access, note) = match &hello.token {
            Some(token) if state.show.token_matches(token) => (Access::Control, None),
            Some(_) => (Access::Watch, Some(WRONG_TOKEN.to_owned())),
            None if hello.role == Role::Operator => (
                Access::Watch,
                Some(
                    "no operator token: this dashboard can watch but not change anything. \
                     Open the operator address the bridge printed (it ends in ?token=…)"
                        .to_owned(),
                ),
            ),
            None if hello.role == Role::Camera => (
                Access::Watch,
                Some(
                    "no operator token: this camera's pictures are not used. Open the camera \
                     page from the operator address (it ends in ?token=…)"
                        .to_owned(),
                ),
            ),
            None => (Access::Watch, None),
        };
        // A camera with the token feeds the show, six at most.
        let (access, note, camera) = if hello.role == Role::Camera && access == Access::Control {
            match state.cameras.connect(&hello.name) {
                Ok(camera) => (access, note, Some(camera)),
                Err(full) => (
                    Access::Watch,
                    Some(format!("this camera's pictures are not used: {full}")),
                    None,
                ),
            }
        } else {
            (access, note, None)
        };
        let welcome = self.message(&ServerMsg::Access { access, note });
        self.send(welcome).await?;
        let id = state.clients.add(hello.role, hello.name.clone(), access);
        if let Some(suppressed) = COMINGS_AND_GOINGS.allow() {
            tracing::info!(
                "client {id} connected: {} {:?}, may {}{}",
                hello.role.name(),
                hello.name,
                if access == Access::Control {
                    "control"
                } else {
                    "watch"
                },
                suppressed_note(suppressed)
            );
        }
        let result = self.stream(state, id, hello.role, access, camera).await;
        if let Some(camera) = camera {
            state.cameras.disconnect(camera);
        }
        state.clients.remove(id);
        if let Some(suppressed) = COMINGS_AND_GOINGS.allow() {
            tracing::info!("client {id} left{}", suppressed_note(suppressed));
        }
        result
    }

    /// After the handshake: the socket's writer goes to the fan-out, which sends the frames;
    /// this task reads the client and queues its own messages (show, status, replies) there.
    async fn stream(
        self,
        state: &AppState,
        id: u64,
        role: Role,
        access: Access,
        camera: Option<u64>,
    ) -> Result<(), String> {
        use futures_util::StreamExt as _;
        let format = self.format;
        let message = |msg: &ServerMsg| format.message(msg);
        let (sink, mut incoming) = self.socket.split();
        let (link, mut gone): (ClientLink, _) = state.fanout.join(id, sink, format).await?;
        let mut show = state.show.subscribe();
        show.mark_changed(); // The show as it is now.
        let mut status = tokio::time::interval(STATUS_EVERY);
        status.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut shutdown = state.shutdown.clone();
        // A camera's newest picture's age on arrival, for its figures on the dashboard.
        let mut picture_age_ms: Option<f32> = None;
        let mut last_pong: Option<Instant> = None;
        loop {
            tokio::select! {
                reason = &mut gone => {
                    return Err(reason.unwrap_or_else(|_| "the bridge is shutting down".to_owned()));
                }
                // The fan-out says goodbye to every client.
                _ = shutdown.changed() => return Ok(()),
                changed = show.changed() => {
                    if changed.is_err() {
                        return Ok(());
                    }
                    let current = show.borrow_and_update().clone();
                    link.send(message(&ServerMsg::Show(Box::new(current.as_ref().clone())))).await?;
                }
                _ = status.tick(), if role == Role::Operator => {
                    link.send(message(&ServerMsg::Status(state.status()))).await?;
                }
                incoming = incoming.next() => {
                    let received = match incoming {
                        None | Some(Err(_)) => return Ok(()),
                        Some(Ok(Message::Close(_))) => return Ok(()),
                        Some(Ok(received)) => received,
                    };
                    match decode(received) {
                        Some(Ok(ClientMsg::Stats(mut stats))) => {
                            // A camera's "newest frame age" is how old its newest picture was
                            // when it reached the bridge (the bridge's clock says; the page
                            // cannot know).
                            if let Some(age_ms) = picture_age_ms {
                                stats.newest_frame_age_ms = age_ms;
                            }
                            // A page's clock can be off; a figure no stage could measure is
                            // dropped rather than shown.
                            stats.sensor_to_screen_ms = stats
                                .sensor_to_screen_ms
                                .filter(|ms| ms.is_finite() && (-1000.0..=60_000.0).contains(ms));
                            // So is an output name no page could have been given.
                            stats.output = stats.output.filter(|name| {
                                shared::look::validate_output_name(name).is_ok()
                            });
                            state.clients.update(id, Some(stats), link.skipped.load(Ordering::Relaxed));
                        }
                        // Bounded: about five answers a second; more pings are dropped.
                        Some(Ok(ClientMsg::Ping { sent_micros }))
                            if last_pong.is_none_or(|at| at.elapsed() >= PONG_EVERY) =>
                        {
                            last_pong = Some(Instant::now());
                            let pong = message(&ServerMsg::Pong {
                                sent_micros,
                                bridge_micros: crate::unix_time_micros(),
                            });
                            link.send(pong).await?;
                        }
                        Some(Ok(ClientMsg::Ping { .. })) => {}
                        Some(Ok(ClientMsg::Command { id: command_id, command })) => {
                            let result = if access == Access::Control {
                                state.show.command(command).await
                            } else {
                                Err(CommandError::NotAllowed(
                                    "it connected without the operator token".to_owned(),
                                ))
                            };
                            if let Err(err) = &result {
                                tracing::info!("client {id}: command refused: {err}");
                            }
                            let reply = message(&ServerMsg::Reply {
                                id: command_id,
                                result: result.map_err(|e| e.to_string()),
                            });
                            link.send(reply).await?;
                        }
                        Some(Ok(ClientMsg::Hello(_))) => {
                            tracing::debug!("client {id} said Hello twice; ignored");
                        }
                        Some(Ok(ClientMsg::Camera(pose))) => match camera {
                            Some(camera) => {
                                picture_age_ms = picture_age(pose.t_micros, crate::unix_time_micros());
                                state.cameras.publish(camera, pose);
                            }
                            None => {
                                if let Some(suppressed) = IGNORED_MESSAGES.allow() {
                                    tracing::warn!(
                                        "client {id} sent a camera picture, ignored: it is not a \
                                         camera with the operator token{}",
                                        suppressed_note(suppressed)
                                    );
                                }
                            }
                        },
                        Some(Err(reason)) => {
                            // Bad input changes nothing; the client keeps its stream, and a
                            // flood of it does not flood the log.
                            if let Some(suppressed) = IGNORED_MESSAGES.allow() {
                                tracing::warn!(
                                    "client {id} sent a message that was ignored: {reason}{}",
                                    suppressed_note(suppressed)
                                );
                            }
                        }
                        None => {}
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_picture_age_is_believed_only_within_reason() {
        let now = 1_797_000_000_000_000;
        assert_eq!(
            picture_age(0, now),
            None,
            "the page does not know the clock yet"
        );
        assert_eq!(picture_age(now - 80_000, now), Some(80.0));
        assert_eq!(
            picture_age(now + 20_000, now),
            Some(0.0),
            "within a round trip"
        );
        assert_eq!(picture_age(now + 200_000, now), None, "from the future");
        assert_eq!(picture_age(now - 60_000_000, now), None, "a minute old");
    }
}
