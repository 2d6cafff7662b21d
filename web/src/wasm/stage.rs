//! The stage page: draws the newest frame on every animation frame, with the slot numbers as
//! HTML labels over the heads, and reports its figures to the bridge and to `window.kehastusStage`.

use std::cell::RefCell;
use std::rc::Rc;

use glam::Vec2;
use shared::Role;
use shared::protocol::ClientStats;
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

use crate::avatar::mannequin::{SLOT_COLORS, mannequin_glb};
use crate::avatar::model::AvatarModel;
use crate::avatar::retarget::performer_leg_m;
use crate::camera::StageCamera;
use crate::interpolate::FrameHistory;
use crate::operator::LinkStatus;
use crate::scene;

use super::gpu::{AvatarDraw, BACKEND_NAME, Renderer};
use super::link::Link;
use super::page;

/// Starts the stage in the canvas with id `canvas_id`; labels go into the element `labels_id`.
#[wasm_bindgen]
pub async fn start_stage(canvas_id: String, labels_id: String) -> Result<(), JsValue> {
    page::init_logging();
    let (document, canvas) = page::canvas(&canvas_id)?;
    let labels_root = document
        .get_element_by_id(&labels_id)
        .ok_or_else(|| format!("no element #{labels_id}"))?;
    let (width, height) = canvas_pixel_size(&canvas);
    canvas.set_width(width);
    canvas.set_height(height);
    // The default avatar, generated and read back through the same loader as any model.
    let avatar =
        AvatarModel::load(&mannequin_glb([0.5; 3]), &|_| None).map_err(|e| e.to_string())?;
    let Some(avatar_mesh) = avatar.meshes.first() else {
        return Err("the default avatar has no mesh".into());
    };
    let renderer = Renderer::new(canvas.clone(), avatar_mesh).await?;
    log::info!("stage drawing with {BACKEND_NAME}");

    let mut labels = Vec::new();
    for index in 0..shared::SLOT_COUNT {
        let label = document.create_element("div")?;
        label.set_class_name(&format!("slot-label slot-{}", index + 1));
        label.set_text_content(Some(&(index + 1).to_string()));
        labels_root.append_child(&label)?;
        labels.push(label.dyn_into::<web_sys::HtmlElement>()?);
    }

    let name = page::query_param("name").unwrap_or_else(|| "stage".to_owned());
    let role = if page::query_param("preview").is_some() {
        Role::Preview
    } else {
        Role::Stage
    };
    // ?view=avatars (default), skeleton, or both.
    let view = page::query_param("view").unwrap_or_default();
    let app = Rc::new(RefCell::new(StageApp {
        avatar,
        show_avatars: view != "skeleton",
        show_skeleton: view == "skeleton" || view == "both",
        renderer,
        canvas,
        labels,
        link: Link::new(role, name, None),
        history: FrameHistory::default(),
        camera: StageCamera::default(),
        counters: Counters::default(),
    }));
    run_animation_loop(move |now_ms| app.borrow_mut().frame(now_ms));
    Ok(())
}

struct StageApp {
    avatar: AvatarModel,
    show_avatars: bool,
    show_skeleton: bool,
    renderer: Renderer,
    canvas: web_sys::HtmlCanvasElement,
    labels: Vec<web_sys::HtmlElement>,
    link: Link,
    history: FrameHistory,
    camera: StageCamera,
    counters: Counters,
}

/// Rates measured over the last whole second.
#[derive(Default)]
struct Counters {
    frames_drawn: u64,
    window_start_ms: f64,
    drawn_in_window: u32,
    received_at_window_start: u64,
    drawn_per_s: f32,
    received_per_s: f32,
    newest_frame_at_ms: f64,
    newest_frame_age_ms: f32,
    last_stats_sent_ms: f64,
    last_export_ms: f64,
    avatars_drawn: usize,
}

impl StageApp {
    fn frame(&mut self, now_ms: f64) {
        if self.link.poll(now_ms) {
            self.counters.newest_frame_at_ms = now_ms;
            if let Some(frame) = self.link.latest.clone() {
                self.history.push(frame, now_ms);
            }
        }
        // What to draw now: one frame period late, blended between the two frames around it.
        let shown = self.history.sample(now_ms);
        let (width, height) = canvas_pixel_size(&self.canvas);
        if (width, height) != self.renderer.size() {
            self.canvas.set_width(width);
            self.canvas.set_height(height);
            self.renderer.resize(width, height);
        }
        let draw = shown
            .as_ref()
            .map(scene::skeleton_scene)
            .unwrap_or_default();
        let mut palettes: Vec<(usize, Vec<glam::Mat4>, f32)> = Vec::new();
        if self.show_avatars {
            for slot in shown.iter().flat_map(|f| &f.slots) {
                let (Some(pose), Some(joints)) = (slot.pose.as_ref(), slot.joints.as_ref()) else {
                    continue;
                };
                if slot.visibility <= 0.0 {
                    continue;
                }
                let mut per_mesh = self.avatar.palettes(pose, performer_leg_m(joints));
                if !per_mesh.is_empty() {
                    palettes.push((
                        usize::from(slot.index),
                        per_mesh.swap_remove(0),
                        slot.visibility,
                    ));
                }
            }
        }
        let avatars: Vec<AvatarDraw<'_>> = palettes
            .iter()
            .map(|(slot, palette, visibility)| AvatarDraw {
                slot: *slot,
                palette,
                color: SLOT_COLORS[*slot % SLOT_COLORS.len()],
                visibility: *visibility,
            })
            .collect();
        let skeleton = if self.show_skeleton {
            draw.clone()
        } else {
            scene::SceneDraw {
                labels: draw.labels.clone(),
                ..Default::default()
            }
        };
        let aspect = width as f32 / height.max(1) as f32;
        if self
            .renderer
            .render(self.camera.clip_from_world(aspect), &skeleton, &avatars)
        {
            self.counters.avatars_drawn = avatars.len();
            self.counters.frames_drawn += 1;
            self.counters.drawn_in_window += 1;
            self.counters.newest_frame_age_ms = (now_ms - self.counters.newest_frame_at_ms) as f32;
        }
        self.place_labels(&draw);
        self.tick_counters(now_ms, &draw);
    }

    fn place_labels(&self, draw: &scene::SceneDraw) {
        let css_size = Vec2::new(
            self.canvas.client_width() as f32,
            self.canvas.client_height() as f32,
        );
        for (index, label) in self.labels.iter().enumerate() {
            let style = label.style();
            let placed = draw
                .labels
                .iter()
                .find(|l| usize::from(l.slot_index) == index)
                .and_then(|l| Some((self.camera.project(l.anchor_m, css_size)?, l.opacity)));
            match placed {
                Some((at, opacity)) => {
                    style.set_property("display", "block").ok();
                    style
                        .set_property("transform", &format!("translate({}px, {}px)", at.x, at.y))
                        .ok();
                    style.set_property("opacity", &opacity.to_string()).ok();
                }
                None => {
                    style.set_property("display", "none").ok();
                }
            }
        }
    }

    fn tick_counters(&mut self, now_ms: f64, draw: &scene::SceneDraw) {
        let c = &mut self.counters;
        let window_ms = now_ms - c.window_start_ms;
        if window_ms >= 1000.0 {
            c.drawn_per_s = (f64::from(c.drawn_in_window) * 1000.0 / window_ms) as f32;
            // Counted from the link: several frames may arrive between two animation frames.
            let received = self.link.frames_received - c.received_at_window_start;
            c.received_per_s = (received as f64 * 1000.0 / window_ms) as f32;
            c.drawn_in_window = 0;
            c.received_at_window_start = self.link.frames_received;
            c.window_start_ms = now_ms;
        }
        if now_ms - c.last_stats_sent_ms >= 2000.0 {
            c.last_stats_sent_ms = now_ms;
            let stats = ClientStats {
                frames_drawn_per_s: c.drawn_per_s,
                frames_received_per_s: c.received_per_s,
                newest_frame_age_ms: c.newest_frame_age_ms.max(0.0),
                reconnects: self.link.reconnects,
                backend: Some(BACKEND_NAME.to_owned()),
            };
            self.link.send_stats(stats);
        }
        if now_ms - c.last_export_ms >= 250.0 {
            c.last_export_ms = now_ms;
            let status = match &self.link.status {
                LinkStatus::Connecting => "connecting".to_owned(),
                LinkStatus::Connected => "connected".to_owned(),
                LinkStatus::Lost { reason } => format!("lost: {reason}"),
                LinkStatus::Refused { reason } => format!("refused: {reason}"),
            };
            let occupied = self.link.latest.as_ref().map_or(0, |frame| {
                frame.slots.iter().filter(|s| s.joints.is_some()).count()
            });
            let seq = self.link.latest.as_ref().map_or(-1.0, |f| f.seq as f64);
            page::export(
                "kehastusStage",
                &[
                    ("backend", JsValue::from_str(BACKEND_NAME)),
                    ("status", JsValue::from_str(&status)),
                    ("framesDrawn", JsValue::from_f64(c.frames_drawn as f64)),
                    (
                        "framesReceived",
                        JsValue::from_f64(self.link.frames_received as f64),
                    ),
                    ("drawnPerS", JsValue::from_f64(f64::from(c.drawn_per_s))),
                    (
                        "receivedPerS",
                        JsValue::from_f64(f64::from(c.received_per_s)),
                    ),
                    ("lastSeq", JsValue::from_f64(seq)),
                    ("occupiedSlots", JsValue::from_f64(occupied as f64)),
                    ("cubes", JsValue::from_f64(draw.cubes.len() as f64)),
                    (
                        "avatars",
                        JsValue::from_f64(self.counters.avatars_drawn as f64),
                    ),
                    (
                        "reconnects",
                        JsValue::from_f64(f64::from(self.link.reconnects)),
                    ),
                ],
            );
        }
    }
}

/// The canvas's size in device pixels, from its CSS size.
fn canvas_pixel_size(canvas: &web_sys::HtmlCanvasElement) -> (u32, u32) {
    let ratio = web_sys::window().map_or(1.0, |w| w.device_pixel_ratio());
    let width = (f64::from(canvas.client_width()) * ratio).round().max(1.0) as u32;
    let height = (f64::from(canvas.client_height()) * ratio).round().max(1.0) as u32;
    (width, height)
}

/// Calls `frame(now_ms)` on every animation frame, forever.
fn run_animation_loop(mut frame: impl FnMut(f64) + 'static) {
    type Callback = Closure<dyn FnMut(f64)>;
    let slot: Rc<RefCell<Option<Callback>>> = Rc::new(RefCell::new(None));
    let next = slot.clone();
    *slot.borrow_mut() = Some(Closure::new(move |now_ms: f64| {
        frame(now_ms);
        if let Some(callback) = next.borrow().as_ref() {
            request_animation_frame(callback);
        }
    }));
    if let Some(callback) = slot.borrow().as_ref() {
        request_animation_frame(callback);
    };
}

fn request_animation_frame(callback: &Closure<dyn FnMut(f64)>) {
    if let Some(window) = web_sys::window() {
        window
            .request_animation_frame(callback.as_ref().unchecked_ref())
            .ok();
    }
}
