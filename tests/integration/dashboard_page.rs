//! The operator page in Chromium, driven where the native layout says its controls are: egui
//! draws into a canvas, so there is no DOM to click; the same dashboard is laid out natively
//! (egui_kittest) at the same size in points, which are the page's CSS pixels.

use std::net::SocketAddr;
use std::time::Duration;

use egui_kittest::Harness;
use integration_tests::api_state;
use integration_tests::chromium::Chromium;
use serde_json::json;
use shared::protocol::{Access, BridgeStatus};
use web::operator::{LinkStatus, OperatorView, Panel, dashboard_ui};
use web::texts::Texts;

/// The dashboard at `url` (with the operator token in it) in a new headless Chromium of
/// `tablet`'s size at pixel ratio 1, once it has control and a frame and `ready` (a further
/// page condition) holds.
pub(crate) async fn open_on_tablet(
    binary: &std::path::Path,
    url: &str,
    tablet: egui::Vec2,
    ready: &str,
) -> anyhow::Result<Chromium> {
    let mut operator = Chromium::launch(binary).await?;
    operator
        .call(
            "Emulation.setDeviceMetricsOverride",
            json!({"width": tablet.x, "height": tablet.y, "deviceScaleFactor": 1, "mobile": false}),
        )
        .await?;
    operator.navigate(url).await?;
    let condition = format!(
        "window.kehastusOperator && kehastusOperator.access === 'control' \
         && kehastusOperator.framesSinceConnect > 0 && {ready}"
    );
    operator
        .wait_for(&condition, Duration::from_secs(60))
        .await
        .map_err(|err| anyhow::anyhow!("{err:#}\ndashboard console:\n{}", operator.console()))?;
    Ok(operator)
}

/// The dashboard laid out as a connected page with the operator token shows it: the bridge's
/// own show, and `status` if the page has it.
pub(crate) async fn layout(
    addr: SocketAddr,
    size: egui::Vec2,
    status: Option<BridgeStatus>,
) -> anyhow::Result<Harness<'static, (OperatorView, Panel)>> {
    layout_in(addr, size, status, Texts::default()).await
}

/// As [`layout`], in the language of `texts`.
pub(crate) async fn layout_in(
    addr: SocketAddr,
    size: egui::Vec2,
    status: Option<BridgeStatus>,
    texts: Texts,
) -> anyhow::Result<Harness<'static, (OperatorView, Panel)>> {
    let view = OperatorView {
        texts,
        link: LinkStatus::Connected,
        access: Some(Access::Control),
        show: Some(api_state(addr).await?),
        status,
        bridge_version: Some(env!("CARGO_PKG_VERSION").to_owned()),
        frames_per_s: 30.0,
        ..OperatorView::default()
    };
    let mut harness = Harness::builder()
        .with_size(size)
        .with_context_setup(|ctx| ctx.set_fonts(web::operator::fonts::definitions()))
        .build_ui_state(
            |ui, (view, panel): &mut (OperatorView, Panel)| {
                dashboard_ui(ui, view, panel);
            },
            (view, Panel::Slots),
        );
    harness.run();
    Ok(harness)
}

/// Moves the mouse to `at` and clicks there: the move after the dashboard has repainted (egui
/// hovers on its next frame), press and release sent together (a press held longer than
/// egui's 0.8 s is no click, and a loaded machine can take that long for a repaint), then the
/// repaints that show the result.
pub(crate) async fn click(chromium: &mut Chromium, at: egui::Pos2) -> anyhow::Result<()> {
    let event = |kind: &str| json!({"type": kind, "x": at.x, "y": at.y, "button": "left", "buttons": 1, "clickCount": 1});
    let moved = json!({"type": "mouseMoved", "x": at.x, "y": at.y});
    chromium.call("Input.dispatchMouseEvent", moved).await?;
    repainted(chromium).await?;
    chromium
        .call_all(&[
            ("Input.dispatchMouseEvent", event("mousePressed")),
            ("Input.dispatchMouseEvent", event("mouseReleased")),
        ])
        .await?;
    repainted(chromium).await?;
    repainted(chromium).await
}

/// Waits until the dashboard has drawn two more frames.
pub(crate) async fn repainted(chromium: &mut Chromium) -> anyhow::Result<()> {
    chromium
        .wait_for_growth("kehastusOperator.repaints", 2.0, Duration::from_secs(10))
        .await?;
    Ok(())
}
