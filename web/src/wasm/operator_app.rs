//! The operator page: an eframe app around the dashboard panels.

use std::sync::Arc;

use shared::Role;
use shared::protocol::ClientStats;
use wasm_bindgen::prelude::*;

use crate::operator::{self, LinkStatus, OperatorView};

use super::link::Link;
use super::page;

/// Starts the dashboard in the canvas with id `canvas_id`.
#[wasm_bindgen]
pub async fn start_operator(canvas_id: String) -> Result<(), JsValue> {
    page::init_logging();
    let (_, canvas) = page::canvas(&canvas_id)?;
    let name = page::query_param("name").unwrap_or_else(|| "operator".to_owned());
    eframe::WebRunner::new()
        .start(
            canvas,
            eframe::WebOptions::default(),
            Box::new(move |cc| {
                // A dark dashboard: it sits beside a dark stage and must not glare.
                cc.egui_ctx.set_theme(egui::Theme::Dark);
                let ctx = cc.egui_ctx.clone();
                let wake_up: Arc<dyn Fn() + Send + Sync> = Arc::new(move || ctx.request_repaint());
                Ok(Box::new(OperatorApp {
                    link: Link::new(Role::Operator, name, Some(wake_up)),
                    view: OperatorView::default(),
                    window_start_ms: 0.0,
                    frames_at_window_start: 0,
                    last_stats_sent_ms: 0.0,
                }))
            }),
        )
        .await
}

struct OperatorApp {
    link: Link,
    view: OperatorView,
    window_start_ms: f64,
    frames_at_window_start: u64,
    last_stats_sent_ms: f64,
}

impl eframe::App for OperatorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let now_ms = page::now_ms();
        self.link.poll(now_ms);
        if now_ms - self.window_start_ms >= 1000.0 {
            // Counted from the link, not per repaint: several frames may arrive between two.
            let frames = self.link.frames_received - self.frames_at_window_start;
            self.view.frames_per_s =
                (frames as f64 * 1000.0 / (now_ms - self.window_start_ms)) as f32;
            self.frames_at_window_start = self.link.frames_received;
            self.window_start_ms = now_ms;
            self.export();
        }
        if now_ms - self.last_stats_sent_ms >= 2000.0 {
            self.last_stats_sent_ms = now_ms;
            self.link.send_stats(ClientStats {
                frames_drawn_per_s: self.view.frames_per_s,
                frames_received_per_s: self.view.frames_per_s,
                reconnects: self.link.reconnects,
                ..ClientStats::default()
            });
        }
        self.view.link = self.link.status.clone();
        self.view.bridge_version = self.link.bridge_version.clone();
        self.view.latest = self.link.latest.clone();
        egui::CentralPanel::default().show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| operator::operator_ui(ui, &self.view));
        });
        // Repaint on every message (wake-up) and at least a few times a second, so a lost
        // bridge shows even when nothing arrives.
        ui.ctx()
            .request_repaint_after(std::time::Duration::from_millis(250));
    }
}

impl OperatorApp {
    fn export(&self) {
        let tracking: Vec<&str> = self
            .view
            .tracking()
            .iter()
            .map(|&t| if t { "Tracking" } else { "Not Tracking" })
            .collect();
        let status = match &self.view.link {
            LinkStatus::Connecting => "connecting".to_owned(),
            LinkStatus::Connected => "connected".to_owned(),
            LinkStatus::Lost { reason } => format!("lost: {reason}"),
            LinkStatus::Refused { reason } => format!("refused: {reason}"),
        };
        page::export(
            "kehastusOperator",
            &[
                ("status", JsValue::from_str(&status)),
                ("slots", JsValue::from_str(&tracking.join(","))),
                (
                    "framesPerS",
                    JsValue::from_f64(f64::from(self.view.frames_per_s)),
                ),
                (
                    "reconnects",
                    JsValue::from_f64(f64::from(self.link.reconnects)),
                ),
            ],
        );
    }
}
