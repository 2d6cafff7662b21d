//! The operator page: an eframe app around the dashboard panels. It turns the panels' actions
//! into commands on the link and shows the bridge's replies.

use std::sync::Arc;

use shared::Role;
use shared::protocol::ClientStats;
use wasm_bindgen::prelude::*;

use crate::operator::{self, Action, LinkStatus, OperatorView, Panel};

use super::link::Link;
use super::{page, words};

/// Starts the dashboard in the canvas with id `canvas_id`.
#[wasm_bindgen]
pub async fn start_operator(canvas_id: String) -> Result<(), JsValue> {
    page::init_logging();
    let (_, canvas) = page::canvas(&canvas_id)?;
    // not words: the bridge's name for an unnamed dashboard.
    let name = page::query_param("name").unwrap_or_else(|| "operator".to_owned());
    let token = page::query_param("token");
    let app_canvas = canvas.clone();
    eframe::WebRunner::new()
        .start(
            canvas,
            eframe::WebOptions::default(),
            Box::new(move |cc| {
                // A dark dashboard: it sits beside a dark stage and must not glare.
                cc.egui_ctx.set_theme(egui::Theme::Dark);
                cc.egui_ctx.set_fonts(operator::fonts::definitions());
                let ctx = cc.egui_ctx.clone();
                let wake_up: Arc<dyn Fn() + Send + Sync> = Arc::new(move || ctx.request_repaint());
                Ok(Box::new(OperatorApp {
                    canvas: app_canvas,
                    link: Link::new(Role::Operator, name, token, Some(wake_up)),
                    view: OperatorView {
                        texts: words::texts(),
                        ..OperatorView::default()
                    },
                    panel: Panel::default(),
                    window_start_ms: 0.0,
                    frames_at_window_start: 0,
                    last_stats_sent_ms: 0.0,
                    last_upload_message: None,
                    commands_sent: 0,
                }))
            }),
        )
        .await
}

struct OperatorApp {
    canvas: web_sys::HtmlCanvasElement,
    link: Link,
    view: OperatorView,
    panel: Panel,
    window_start_ms: f64,
    frames_at_window_start: u64,
    last_stats_sent_ms: f64,
    last_upload_message: Option<String>,
    commands_sent: u32,
}

impl eframe::App for OperatorApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        // Sharp at any pixel ratio, and egui's points are CSS pixels: when the backing store was
        // wrong this frame was laid out for the old size, so lay out again at once.
        if page::fit_backing_store(&self.canvas) {
            ui.ctx().request_repaint();
        }
        let now_ms = page::now_ms();
        self.link.poll(now_ms);
        if now_ms - self.window_start_ms >= 1000.0 {
            // Counted from the link, not per repaint: several frames may arrive between two.
            let frames = self.link.frames_received - self.frames_at_window_start;
            self.view.frames_per_s =
                (frames as f64 * 1000.0 / (now_ms - self.window_start_ms)) as f32;
            self.frames_at_window_start = self.link.frames_received;
            self.window_start_ms = now_ms;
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
        self.update_view();
        let actions = operator::dashboard_ui(ui, &self.view, &mut self.panel);
        for action in actions {
            match action {
                Action::Command(command) => {
                    if self.link.send_command(command).is_some() {
                        self.commands_sent += 1;
                    }
                }
                Action::UploadModel => page::call_global("kehastusPickModel"),
                Action::UploadTake => page::call_global("kehastusPickTake"),
                Action::UploadSet => page::call_global("kehastusPickSet"),
                Action::Download(path) => page::call_global_with("kehastusDownload", &path),
                Action::SetLanguage(language) => {
                    words::remember_language(language);
                    self.view.texts = words::texts();
                }
            }
        }
        self.export(ui.ctx(), frame.info().cpu_usage);
        // Repaint on every message (wake-up) and at least a few times a second, so a lost
        // bridge shows even when nothing arrives.
        ui.ctx()
            .request_repaint_after(std::time::Duration::from_millis(250));
    }
}

impl OperatorApp {
    fn update_view(&mut self) {
        self.view.link = self.link.status.clone();
        self.view.bridge_version = self.link.bridge_version.clone();
        self.view.latest = self.link.latest.clone();
        self.view.access = self.link.access.as_ref().map(|(access, _)| *access);
        self.view.access_note = self.link.access.as_ref().and_then(|(_, note)| note.clone());
        self.view.show = self.link.show.clone();
        self.view.status = self.link.status_report();
        self.view.now_unix_micros = (js_sys::Date::now() * 1e3) as u64;
        let now = self.view.now_unix_micros;
        for (_, result, said) in self.link.replies.drain(..) {
            self.view.notice = match result {
                Ok(()) => None,
                Err(text) => Some(operator::refusal(text, said, now)),
            };
        }
        // The page's upload script leaves its outcome in `window.kehastusUpload`.
        if let Some((state, message)) = page::upload_outcome()
            && self.last_upload_message.as_ref() != Some(&message)
        {
            self.last_upload_message = Some(message.clone());
            // not words: the page script's code.
            self.view.notice = Some(operator::notice(message, state == "error", now));
        }
    }

    /// Publishes what the page knows as `window.kehastusOperator`, so that a test waits for an
    /// event (a frame received, a repaint) instead of a state that is also true before it.
    /// `cpu_usage`: the seconds eframe spent on the last frame (its logic and its painting).
    fn export(&self, ctx: &egui::Context, cpu_usage: Option<f32>) {
        // not words, below: figures for tests and the console, in English whatever the language.
        let repaints = ctx.cumulative_frame_nr();
        let screen = ctx.content_rect().size();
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
        let access = match self.view.access {
            Some(shared::protocol::Access::Control) => "control",
            Some(shared::protocol::Access::Watch) => "watch",
            None => "",
        };
        let revision = self.view.show.as_ref().map_or(-1.0, |s| s.revision as f64);
        let notice = self.view.notice.as_ref().map_or("", |n| n.text.as_str());
        let notice_words = self.view.notice.as_ref().map_or(String::new(), |n| {
            operator::notice_words(&self.view.texts, n).0
        });
        let last_seq = self.link.latest.as_ref().map_or(-1.0, |f| f.seq as f64);
        page::export(
            "kehastusOperator",
            &[
                ("status", JsValue::from_str(&status)),
                ("access", JsValue::from_str(access)),
                ("slots", JsValue::from_str(&tracking.join(","))),
                (
                    "framesReceived",
                    JsValue::from_f64(self.link.frames_received as f64),
                ),
                (
                    "framesSinceConnect",
                    JsValue::from_f64(self.link.frames_since_connect as f64),
                ),
                ("lastSeq", JsValue::from_f64(last_seq)),
                ("repaints", JsValue::from_f64(repaints as f64)),
                (
                    "statusReceived",
                    JsValue::from_bool(self.view.status.is_some()),
                ),
                // The layout's scale and size: points must be CSS pixels at any pixel ratio.
                (
                    "pixelsPerPoint",
                    JsValue::from_f64(f64::from(ctx.pixels_per_point())),
                ),
                ("screenWidth", JsValue::from_f64(f64::from(screen.x))),
                ("screenHeight", JsValue::from_f64(f64::from(screen.y))),
                (
                    "framesPerS",
                    JsValue::from_f64(f64::from(self.view.frames_per_s)),
                ),
                (
                    "reconnects",
                    JsValue::from_f64(f64::from(self.link.reconnects)),
                ),
                ("showRevision", JsValue::from_f64(revision)),
                (
                    "commandsSent",
                    JsValue::from_f64(f64::from(self.commands_sent)),
                ),
                ("notice", JsValue::from_str(notice)),
                ("noticeWords", JsValue::from_str(&notice_words)),
                (
                    "language",
                    JsValue::from_str(self.view.texts.language().code()),
                ),
                ("panel", JsValue::from_str(&format!("{:?}", self.panel))),
                (
                    "frameCpuMs",
                    JsValue::from_f64(cpu_usage.map_or(f64::NAN, |s| f64::from(s) * 1e3)),
                ),
            ],
        );
        // words again
    }
}
