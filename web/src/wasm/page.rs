//! Small helpers over the page: the clock, the console logger, figures exported for tests.

use wasm_bindgen::{JsCast as _, JsValue};

/// The page's document and its canvas with id `canvas_id`; the error says what is missing.
pub fn canvas(canvas_id: &str) -> Result<(web_sys::Document, web_sys::HtmlCanvasElement), String> {
    let document = web_sys::window()
        .and_then(|window| window.document())
        .ok_or("no document")?;
    let canvas = document
        .get_element_by_id(canvas_id)
        .ok_or_else(|| format!("no element #{canvas_id}"))?
        .dyn_into()
        .map_err(|_| format!("#{canvas_id} is not a canvas"))?;
    Ok((document, canvas))
}

/// The backing-store size, device pixels, that makes `canvas` sharp: its CSS size (fractional,
/// as laid out) times the device's pixel ratio. A tablet's ratio is 2 or 3, and a browser zoom
/// changes it too.
pub fn backing_store_size(canvas: &web_sys::HtmlCanvasElement) -> (u32, u32) {
    let ratio = web_sys::window().map_or(1.0, |w| w.device_pixel_ratio());
    let rect = canvas.get_bounding_client_rect();
    let to_pixels = |css: f64| (css * ratio).round().max(1.0) as u32;
    (to_pixels(rect.width()), to_pixels(rect.height()))
}

/// Gives `canvas` the backing store [`backing_store_size`] asks for; `true` when it changed.
///
/// The dashboard calls this every frame: eframe sizes its canvas from the resize observer's
/// `devicePixelContentBoxSize`, which some browsers report in CSS pixels (headless Chromium
/// with an emulated ratio of 2 does), and egui then lays out for half the screen (issue 17).
pub fn fit_backing_store(canvas: &web_sys::HtmlCanvasElement) -> bool {
    let (width, height) = backing_store_size(canvas);
    if (canvas.width(), canvas.height()) == (width, height) {
        return false;
    }
    canvas.set_width(width);
    canvas.set_height(height);
    true
}

/// Milliseconds since the page loaded (`performance.now()`).
pub fn now_ms() -> f64 {
    web_sys::window()
        .and_then(|window| window.performance())
        .map_or(0.0, |performance| performance.now())
}

/// Routes `log` to the browser console and panics to `console.error`, once.
pub fn init_logging() {
    console_error_panic_hook::set_once();
    if log::set_logger(&ConsoleLogger).is_ok() {
        log::set_max_level(log::LevelFilter::Info);
    }
}

struct ConsoleLogger;

impl log::Log for ConsoleLogger {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        metadata.level() <= log::Level::Info
    }

    fn log(&self, record: &log::Record<'_>) {
        let text = JsValue::from_str(&format!("[kehastus] {}", record.args()));
        match record.level() {
            log::Level::Error => web_sys::console::error_1(&text),
            log::Level::Warn => web_sys::console::warn_1(&text),
            _ => web_sys::console::log_1(&text),
        }
    }

    fn flush(&self) {}
}

/// The bridge's WebSocket URL, on the host that served this page.
pub fn bridge_ws_url() -> String {
    let location = web_sys::window().map(|window| window.location());
    let host = location
        .as_ref()
        .and_then(|l| l.host().ok())
        .unwrap_or_else(|| "localhost:8420".to_owned());
    let secure = location
        .as_ref()
        .and_then(|l| l.protocol().ok())
        .is_some_and(|p| p == "https:");
    format!("{}://{host}/ws", if secure { "wss" } else { "ws" })
}

/// A query parameter of the page's URL.
pub fn query_param(name: &str) -> Option<String> {
    let search = web_sys::window()?.location().search().ok()?;
    search
        .trim_start_matches('?')
        .split('&')
        .filter_map(|pair| pair.split_once('='))
        .find(|(key, _)| *key == name)
        .map(|(_, value)| value.to_owned())
}

/// Publishes figures as `window[name]`, an object of numbers and strings that tests and the
/// curious can read from the console.
pub fn export(name: &str, fields: &[(&str, JsValue)]) {
    let Some(window) = web_sys::window() else {
        return;
    };
    let object = js_sys::Object::new();
    for (key, value) in fields {
        js_sys::Reflect::set(&object, &JsValue::from_str(key), value).ok();
    }
    js_sys::Reflect::set(&window, &JsValue::from_str(name), &object).ok();
}

/// `window[name]`, a function the page's own script defines; logged when it is missing.
fn global_function(name: &str) -> Option<(web_sys::Window, js_sys::Function)> {
    let window = web_sys::window()?;
    let function = js_sys::Reflect::get(&window, &JsValue::from_str(name))
        .ok()
        .and_then(|f| f.dyn_into::<js_sys::Function>().ok());
    if function.is_none() {
        log::error!("the page has no {name}()");
    }
    Some((window, function?))
}

/// Calls `window[name]()` (e.g. the file chooser).
pub fn call_global(name: &str) {
    if let Some((window, function)) = global_function(name)
        && let Err(err) = function.call0(&window)
    {
        log::error!("{name}() failed: {err:?}");
    }
}

/// Calls `window[name](argument)`.
pub fn call_global_with(name: &str, argument: &str) {
    if let Some((window, function)) = global_function(name)
        && let Err(err) = function.call1(&window, &JsValue::from_str(argument))
    {
        log::error!("{name}({argument}) failed: {err:?}");
    }
}

/// `window.kehastusUpload`: the state ("uploading", "done", "error") and message of the last
/// model upload, which the page's script performs.
pub fn upload_outcome() -> Option<(String, String)> {
    let window = web_sys::window()?;
    let outcome = js_sys::Reflect::get(&window, &JsValue::from_str("kehastusUpload")).ok()?;
    let field = |key: &str| {
        js_sys::Reflect::get(&outcome, &JsValue::from_str(key))
            .ok()
            .and_then(|v| v.as_string())
    };
    Some((field("state")?, field("message")?))
}
