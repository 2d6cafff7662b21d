//! The HTTP surface, one file a job: [`session`] (`/ws`: the stream, commands, camera
//! pictures), [`uploads`] (`POST /api/FOLDER` into a library), [`exports`] (a take's performers
//! as BVH or GLB), [`health`] (`/healthz`, `/metrics`, `/api/state`, the dashboards' status);
//! here the router, what every handler reaches, and the operator token's check. Besides them:
//! `/` the stage, `/operator` the dashboard, `/camera` a camera page, each served library's
//! files under `/FOLDER/` (`/models/…`, `/sets/…`) and the static files of `www/`. The file
//! servers cannot leave their folders.

mod exports;
mod health;
pub mod host;
pub mod listen;
pub(crate) mod session;
mod upgrade;
mod uploads;

use std::path::PathBuf;
use std::time::Instant;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};

use crate::clients::Clients;
use crate::fanout::Fanout;
use crate::files;
use crate::hub::Hub;
use crate::output::Outputs;
use crate::pipeline_task::PipelineStatus;
use crate::show::ShowService;

/// What every handler can reach.
#[derive(Clone, Debug)]
pub struct AppState {
    /// The newest frame.
    pub hub: Hub,
    /// The outputs that run, with their health.
    pub outputs: Outputs,
    /// One take export at a time (each reads a whole take and runs the pipeline over it).
    pub exports: std::sync::Arc<tokio::sync::Semaphore>,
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
    /// The names the bridge answers to.
    pub allowed_hosts: host::AllowedHosts,
    /// The show's own addresses, for the door's reserve.
    pub trusted: crate::door::Trusted,
    /// What the door let in and refused.
    pub door: crate::door::DoorCounts,
    /// The door's limits.
    pub door_limits: crate::door::Limits,
    /// Commands refused since the bridge started.
    pub commands_refused: std::sync::Arc<std::sync::atomic::AtomicU64>,
    /// The sensor nodes heard.
    pub nodes: crate::node::receive::Nodes,
    /// The show's node key (shown to dashboards with the token).
    pub node_key: crate::node::wire::NodeKey,
    /// How far each node's bodies lie from the others'.
    pub disagreements: crate::fusion::source::Disagreements,
}

/// The whole HTTP router, serving static files from `www_dir`.
pub fn router(state: AppState, www_dir: PathBuf) -> Router {
    let static_files = files::pages(&www_dir);
    // One byte over the largest library's limit, so that the handler, not the extractor,
    // words the error (each library's own limit is the handler's).
    let upload_limit = state.show.libraries().max_bytes() + 1;
    let mut router = Router::new()
        .route_service("/", files::page(&www_dir.join("stage.html")))
        .route_service("/operator", files::page(&www_dir.join("operator.html")))
        .route_service("/camera", files::page(&www_dir.join("camera.html")))
        .route("/ws", get(session::ws_upgrade))
        .route("/healthz", get(health::healthz))
        .route("/metrics", get(health::metrics))
        .route("/api/state", get(health::api_state))
        .route(
            "/api/{library}",
            post(uploads::upload).layer(DefaultBodyLimit::max(upload_limit)),
        )
        .route("/api/takes/{take}/{file}", get(exports::export_take));
    for library in state.show.libraries().all() {
        if library.served() {
            router = router.nest_service(
                &format!("/{}", library.folder()),
                files::plain_files(library.dir()),
            );
        }
    }
    let allowed_hosts = state.allowed_hosts.clone();
    router
        .fallback_service(static_files)
        .layer(axum::middleware::from_fn_with_state(
            allowed_hosts,
            host::check_host,
        ))
        .with_state(state)
}

/// The operator token from `Authorization: Bearer …` or `?token=`, checked; the refusal to
/// send if it is missing or wrong (`what` names the request in it).
pub(crate) fn check_token(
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
