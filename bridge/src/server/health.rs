//! How the bridge is doing: `/healthz` (for a watchdog: 200 while frames flow, 503 when they
//! stall), `/metrics` (Prometheus' text format), `/api/state` (the show as JSON), and the
//! status the dashboards get every second.

use std::sync::atomic::Ordering;
use std::time::Duration;

use axum::Json;
use axum::extract::State;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use shared::nodes::{NodePlaced, NodeReport, NodesStatus};
use shared::protocol::{Access, BridgeStatus, DoorStatus, PROTOCOL_VERSION};
use shared::said;
use shared::said::decimal;
use shared::source::SourceChoice;

use super::AppState;

/// A node whose bodies lie this far from the others' is flagged to the operator, millimetres.
const DISAGREEMENT_WARNING_MM: f32 = 80.0;

/// The bridge reports itself stalled when the newest frame is older than this.
const STALL_AFTER: Duration = Duration::from_secs(2);

impl AppState {
    /// What a dashboard with `access` is told of the bridge every second: the clients are
    /// listed only to those with the token (the others get their count).
    pub(super) fn status_for(&self, access: Access) -> BridgeStatus {
        let mut status = self.status();
        if access != Access::Control {
            status.clients.clear();
        } else if let Some(nodes) = &mut status.nodes {
            nodes.key = Some(self.node_key.to_hex());
        }
        status
    }

    /// The door's figures for the dashboards.
    fn door_status(&self) -> DoorStatus {
        let door = self.door.figures();
        DoorStatus {
            open: u32::try_from(door.open).unwrap_or(u32::MAX),
            limit: u32::try_from(self.door_limits.total).unwrap_or(u32::MAX),
            connections_refused: door.refused_full + door.refused_per_address,
            commands_refused: self.commands_refused.load(Ordering::Relaxed),
        }
    }

    /// Everything the bridge can say of itself, the clients' list with it.
    pub(super) fn status(&self) -> BridgeStatus {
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
            outputs: self.outputs.health(),
            door: self.door_status(),
            nodes: self.nodes_status(),
        }
    }

    /// The nodes, while they feed the stage (the key is added for token holders).
    fn nodes_status(&self) -> Option<Box<NodesStatus>> {
        let show = self.show.current();
        if show.source != SourceChoice::Nodes {
            return None;
        }
        let nodes = self.nodes.snapshot();
        let reference = crate::fusion::source::reference(&show.nodes, &nodes);
        let places = crate::fusion::source::places(&show.nodes, &nodes);
        let calibration = crate::calibrate::Calibration::from(&show.calibration);
        let disagreements = self
            .disagreements
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clone();
        let now = std::time::Instant::now();
        let mut warnings = Vec::new();
        let reports = nodes
            .iter()
            .take(shared::nodes::MAX_NODE_PLACEMENTS)
            .map(|(name, state)| {
                let placed = if Some(name.as_str()) == reference {
                    NodePlaced::Reference
                } else if let Some(place) = show.nodes.placement(name) {
                    NodePlaced::Placed {
                        residual_mm: place.residual_mm,
                    }
                } else {
                    NodePlaced::NotPlaced
                };
                let disagreement_mm = disagreements.get(name).map(|m| m * 1000.0);
                if let Some(mm) = disagreement_mm
                    && mm > DISAGREEMENT_WARNING_MM
                {
                    warnings.push(said!(
                        "bridge-node-moved",
                        name = name,
                        cm = decimal(mm / 10.0, 0)
                    ));
                }
                if !state.present {
                    warnings.push(said!(
                        "bridge-node-lost",
                        name = name,
                        seconds = decimal(now.duration_since(state.since).as_secs_f32(), 0)
                    ));
                }
                NodeReport {
                    name: name.clone(),
                    present: state.present,
                    frames_per_s: state.frames_per_s(now),
                    clock_offset_ms: state.wall_offset_micros as f32 / 1e3,
                    lost: state.lost,
                    bodies: state
                        .newest
                        .as_ref()
                        .map_or(0, |f| f.message.frame.bodies.len() as u8),
                    since_s: now.duration_since(state.since).as_secs_f32(),
                    placed,
                    disagreement_mm,
                    view: state.newest.as_ref().map(|f| f.message.view),
                    on_stage: places.get(name.as_str()).map(|place| {
                        let floor_plane = state
                            .newest
                            .as_ref()
                            .and_then(|f| f.message.frame.floor_plane);
                        crate::fusion::live::node_on_stage(place, floor_plane, &calibration)
                    }),
                }
            })
            .collect();
        Some(Box::new(NodesStatus {
            nodes: reports,
            refused: self.nodes.refused(),
            last_refusal: self.nodes.last_refusal(),
            key: None,
            warnings,
        }))
    }

    /// The rate frames come at, for the Hello (30 Hz until the source says).
    pub(super) fn frame_rate_hz(&self) -> f32 {
        let rate = self.pipeline_status.borrow().frame_rate_hz;
        if rate > 0.0 { rate } else { 30.0 }
    }
}

/// `GET /metrics`: the figures in Prometheus' text format, for anyone on the network (like
/// `/api/state`, it shows nothing a preview cannot see).
pub(super) async fn metrics(State(state): State<AppState>) -> impl IntoResponse {
    let snapshot = crate::metrics::Snapshot {
        status: state.status(),
        frames_out: state.hub.latest().map_or(0, |f| f.seq + 1),
        outputs: state.outputs.totals(),
        saves: state.show.save_figures(),
        door: state.door.figures(),
        trusted_addresses: state.trusted.len(),
    };
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        crate::metrics::render(&snapshot),
    )
}

pub(super) async fn healthz(State(state): State<AppState>) -> Response {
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
        // The count, not the list: the list is the dashboards' (with the token), and what
        // clients say of themselves does not belong in a watchdog's answer.
        "clients_total": state.clients.count(),
    });
    let status = if healthy {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    (status, Json(body)).into_response()
}

pub(super) async fn api_state(State(state): State<AppState>) -> Response {
    Json(state.show.current().as_ref().clone()).into_response()
}
