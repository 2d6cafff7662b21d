//! The camera page's wasm side: the link to the bridge as a camera (with the page's token),
//! and each picture's pose, from the page's script, checked and sent. The camera itself and
//! BlazePose are the script's (`www/camera.js`): they are browser and JavaScript-only APIs.

use std::cell::RefCell;

use shared::Role;
use shared::protocol::{Access, ClientStats};
use wasm_bindgen::prelude::*;

use super::link::Link;
use super::page;

struct CameraPage {
    link: Link,
    sent: u64,
    refused: u64,
    last_refusal: Option<String>,
    last_stats_ms: f64,
    last_ping_ms: f64,
}

thread_local! {
    static PAGE: RefCell<Option<CameraPage>> = const { RefCell::new(None) };
}

/// Connects to the bridge as a camera named by the page's `?name=` (or "camera").
#[wasm_bindgen]
pub fn start_camera() {
    page::init_logging();
    let name = page::query_param("name")
        .map(|n| n.chars().take(60).collect())
        // not words: the bridge's name for an unnamed camera.
        .unwrap_or_else(|| "camera".to_owned());
    let link = Link::new(Role::Camera, name, page::query_param("token"), None);
    PAGE.with(|p| {
        *p.borrow_mut() = Some(CameraPage {
            link,
            sent: 0,
            refused: 0,
            last_refusal: None,
            last_stats_ms: 0.0,
            last_ping_ms: 0.0,
        });
    });
}

/// One picture's result: `t_ms` when it was taken (`performance.now()`; sent on the bridge's
/// clock once the page knows it), `image` x, y per landmark, `world` x, y, z, `visibility` one
/// each, all empty when nobody was found. Whether it was sent (not when the link is down or the result
/// breaks a rule; the reason is in [`camera_status`]).
#[wasm_bindgen]
pub fn camera_pose(
    t_ms: f64,
    aspect: f32,
    image: &[f32],
    world: &[f32],
    visibility: &[f32],
) -> bool {
    PAGE.with(|p| {
        let mut guard = p.borrow_mut();
        let Some(page) = guard.as_mut() else {
            return false;
        };
        match crate::picture::pose_from_arrays(t_ms, aspect, image, world, visibility) {
            Ok(mut pose) => {
                pose.t_micros = page.link.clock.to_remote(pose.t_micros).unwrap_or(0);
                let went = page.link.send_camera(pose);
                page.sent += u64::from(went);
                went
            }
            Err(reason) => {
                page.refused += 1;
                page.last_refusal = Some(reason);
                false
            }
        }
    })
}

/// Polls the link and reports the page's figures (BlazePose's pictures per second, the model);
/// returns what the page shows: `{link, access, note, sent, refused, clockRoundTripMs,
/// refusal}` (the round trip the bridge's clock is known within half of; null before).
#[wasm_bindgen]
pub fn camera_status(pictures_per_s: f32, model: &str) -> JsValue {
    PAGE.with(|p| {
        let mut guard = p.borrow_mut();
        let Some(page) = guard.as_mut() else {
            return JsValue::NULL;
        };
        let now = page::now_ms();
        page.link.poll(now);
        if now - page.last_ping_ms >= 1000.0 {
            page.last_ping_ms = now;
            page.link.send_ping();
        }
        if now - page.last_stats_ms >= 1000.0 {
            page.last_stats_ms = now;
            page.link.send_stats(ClientStats {
                frames_drawn_per_s: if pictures_per_s.is_finite() {
                    pictures_per_s.max(0.0)
                } else {
                    0.0
                },
                backend: Some(format!(
                    // not words: the model's name, for the bridge.
                    "BlazePose {}",
                    model.chars().take(12).collect::<String>()
                )),
                ..ClientStats::default()
            });
        }
        // not words, below: codes and figures, which the page's script says in the device's
        // language.
        let link = crate::stage_figures::StageFigures::status_of(&page.link.status);
        let (access, note) = match &page.link.access {
            Some((Access::Control, note)) => ("control", note.clone()),
            Some((Access::Watch, note)) => ("watch", note.clone()),
            None => ("", None),
        };
        let status = js_sys::Object::new();
        for (key, value) in [
            ("link", JsValue::from_str(&link)),
            ("access", JsValue::from_str(access)),
            (
                "note",
                note.map_or(JsValue::NULL, |n| JsValue::from_str(&n)),
            ),
            ("sent", JsValue::from_f64(page.sent as f64)),
            ("refused", JsValue::from_f64(page.refused as f64)),
            (
                "clockRoundTripMs",
                page.link
                    .clock
                    .round_trip_micros()
                    .map_or(JsValue::NULL, |us| JsValue::from_f64(us as f64 / 1000.0)),
            ),
            (
                "refusal",
                page.last_refusal
                    .as_deref()
                    .map_or(JsValue::NULL, JsValue::from_str),
            ),
        ] {
            js_sys::Reflect::set(&status, &JsValue::from_str(key), &value).ok();
        }
        // words again
        status.into()
    })
}
