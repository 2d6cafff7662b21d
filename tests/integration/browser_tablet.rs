//! The dashboard as the operator's device shows it (issue 17): headless Chromium set up as
//! tablets and a phone at pixel ratios 1, 2 and 3. At each, the canvas's backing store is its CSS
//! size times the ratio (sharp), egui lays out in CSS pixels (the layout checked natively in
//! `web/tests/dashboard_layout.rs` is the one shown), and it follows a rotation or a zoom without
//! a reload. At ratio 2 a tap on the touch screen changes a slot's model: taps land where the
//! controls are drawn. Every tab is shot in both languages, and the tablet keeps the language
//! it was switched to. Screenshots go to `target/test-output/tablet-*.png`.

use std::net::SocketAddr;
use std::time::Duration;

use egui_kittest::kittest::Queryable as _;
use integration_tests::chromium::Chromium;
use integration_tests::{api_state, spawn_bridge_with, temp_dir, test_output_dir, upload};
use serde_json::{Value, json};
use shared::avatar::mannequin::mannequin_glb;
use web::operator::Panel;
use web::texts::{Language, Page, Texts};

use crate::browser::{decode, prerequisites};
use crate::dashboard_page;

/// CSS sizes of the devices an operator uses.
const DEVICES: [(&str, u32, u32); 5] = [
    ("ipad-landscape", 1024, 768),
    ("ipad-portrait", 768, 1024),
    ("ipad-pro", 1366, 1024),
    ("android-tablet", 800, 1280),
    ("phone", 390, 844),
];

async fn emulate(
    chromium: &mut Chromium,
    width: u32,
    height: u32,
    ratio: f64,
) -> anyhow::Result<()> {
    chromium
        .call(
            "Emulation.setDeviceMetricsOverride",
            json!({"width": width, "height": height, "deviceScaleFactor": ratio, "mobile": true}),
        )
        .await?;
    Ok(())
}

/// Waits until the dashboard has laid out for `width`×`height` CSS pixels at `ratio`, then checks
/// the canvas and the layout and saves a screenshot.
async fn check_device(
    chromium: &mut Chromium,
    name: &str,
    (width, height): (u32, u32),
    ratio: f64,
) -> anyhow::Result<Value> {
    let backing = (
        (f64::from(width) * ratio).round(),
        (f64::from(height) * ratio).round(),
    );
    let laid_out = format!(
        "(() => {{ const c = document.getElementById('operator'), o = window.kehastusOperator; \
         return !!c && !!o && c.width === {} && c.height === {} && Math.abs(o.screenWidth - {width}) < 1 \
         && Math.abs(o.screenHeight - {height}) < 1 && o.pixelsPerPoint === {ratio} \
         && o.framesSinceConnect > 0; }})()",
        backing.0, backing.1
    );
    chromium
        .wait_for(&laid_out, Duration::from_secs(20))
        .await
        .map_err(|err| {
            anyhow::anyhow!(
                "{name} at ratio {ratio}: {err:#}\nconsole:\n{}",
                chromium.console()
            )
        })?;
    chromium
        .wait_for_growth("kehastusOperator.repaints", 2.0, Duration::from_secs(10))
        .await?;
    let figures = chromium
        .eval(
            "(() => { const c = document.getElementById('operator'), r = c.getBoundingClientRect(), \
             o = window.kehastusOperator; return {canvas: [c.width, c.height], css: [r.width, r.height], \
             dpr: devicePixelRatio, points: [o.screenWidth, o.screenHeight], \
             pixelsPerPoint: o.pixelsPerPoint}; })()",
        )
        .await?;
    let shot = decode(&chromium.screenshot().await?)?;
    assert_eq!(
        (f64::from(shot.width()), f64::from(shot.height())),
        backing,
        "{name} at ratio {ratio}: the screenshot is not at the device's resolution"
    );
    let file = format!("tablet-{name}@{ratio}x.png");
    shot.save(test_output_dir().join(&file))?;
    Ok(json!({"device": name, "ratio": ratio, "figures": figures, "screenshot": file}))
}

#[tokio::test]
async fn the_dashboard_is_sharp_and_whole_at_every_pixel_ratio() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("browser-tablet");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let (status, body) = upload(
        addr,
        "pink.glb",
        Some(&token),
        &mannequin_glb([0.95, 0.25, 0.6]),
    )
    .await?;
    anyhow::ensure!(status == 201, "upload: {status} {body}");

    let mut chromium = Chromium::launch(&binary).await?;
    chromium
        .call(
            "Emulation.setTouchEmulationEnabled",
            json!({"enabled": true, "maxTouchPoints": 5}),
        )
        .await?;
    // An iPad from the first load (the case that was laid out for half the screen).
    emulate(&mut chromium, 1024, 768, 2.0).await?;
    chromium
        .navigate(&format!("http://{addr}/operator?token={token}"))
        .await?;
    let mut figures = vec![check_device(&mut chromium, "ipad-landscape", (1024, 768), 2.0).await?];

    // A tap where slot 1's model picker is drawn, then on the model: positions from the same
    // dashboard laid out natively at the same size in points, which are CSS pixels.
    let mut layout = dashboard_page::layout(addr, egui::vec2(1024.0, 768.0), None).await?;
    let picker = layout
        .get_all_by_label("Model")
        .next()
        .map(|node| {
            node.click();
            node.rect()
        })
        .ok_or_else(|| anyhow::anyhow!("no model picker"))?;
    layout.run();
    let item = layout.get_by_label("pink.glb").rect();
    for at in [picker.center(), item.center()] {
        tap(&mut chromium, at).await?;
    }
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    loop {
        let show = api_state(addr).await?;
        if show.slots[0].model.as_deref() == Some("pink.glb") {
            break;
        }
        if tokio::time::Instant::now() >= deadline {
            let shot = decode(&chromium.screenshot().await?)?;
            shot.save(test_output_dir().join("tablet-tap-missed.png"))?;
            let page = chromium
                .eval("JSON.stringify(window.kehastusOperator)")
                .await?;
            anyhow::bail!(
                "tapping slot 1's picker and pink.glb did not choose it: slot 1 is {:?}; the page \
                 says {page} (see tablet-tap-missed.png)",
                show.slots[0]
            );
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }

    // Every device at every ratio, switched live as a rotation, a split screen or a zoom does.
    for ratio in [1.0, 2.0, 3.0] {
        for (name, width, height) in DEVICES {
            emulate(&mut chromium, width, height, ratio).await?;
            figures.push(check_device(&mut chromium, name, (width, height), ratio).await?);
        }
    }
    let path = test_output_dir().join("tablet-figures.json");
    std::fs::write(&path, serde_json::to_string_pretty(&figures)?)?;
    chromium.close().await;
    bridge.shutdown().await
}

/// Every tab on an iPad in both languages, as the operator sees it (screenshots
/// `tablet-LANG-TAB.png`), and the language chosen on the tablet kept by the browser across a
/// reload (the device's choice, in `localStorage`), also for the stage page on that browser.
#[tokio::test]
async fn every_tab_in_both_languages_and_the_tablet_keeps_its_language() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("browser-languages");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data).await?;
    let addr = bridge.local_addr();
    let url = format!("http://{addr}/operator?token={}", bridge.token());
    let size = egui::vec2(1024.0, 768.0);
    // Headless Chromium asks for English: the page starts in it.
    let mut chromium =
        dashboard_page::open_on_tablet(&binary, &url, size, "kehastusOperator.language === 'en'")
            .await?;
    shoot_every_tab(&mut chromium, addr, size, Language::English).await?;

    // "ET" in the top bar, where the English layout has it; then a reload keeps Estonian.
    let english = dashboard_page::layout(addr, size, None).await?;
    let switch = english.get_by_label("ET").rect().center();
    dashboard_page::click(&mut chromium, switch).await?;
    chromium
        .wait_for(
            "kehastusOperator.language === 'et'",
            Duration::from_secs(10),
        )
        .await?;
    chromium.navigate(&url).await?;
    chromium
        .wait_for(
            "window.kehastusOperator && kehastusOperator.language === 'et'              && kehastusOperator.framesSinceConnect > 0 && document.documentElement.lang === 'et'",
            Duration::from_secs(30),
        )
        .await
        .map_err(|err| anyhow::anyhow!("Estonian was not kept over a reload: {err:#}"))?;
    shoot_every_tab(&mut chromium, addr, size, Language::Estonian).await?;

    // The stage page on the same browser speaks it too (its title, from its own bundle).
    chromium.navigate(&format!("http://{addr}/")).await?;
    chromium
        .wait_for(
            "document.title === 'Kehastus — lava' && document.documentElement.lang === 'et'",
            Duration::from_secs(30),
        )
        .await?;
    chromium.close().await;
    bridge.shutdown().await
}

/// Opens every tab of the dashboard in `chromium` (in `language`, at `size`) by a click where
/// the native layout has it, waits until the page has it open, and saves a screenshot.
async fn shoot_every_tab(
    chromium: &mut Chromium,
    addr: SocketAddr,
    size: egui::Vec2,
    language: Language,
) -> anyhow::Result<()> {
    let texts = Texts::new(Page::Dashboard, language);
    let layout = dashboard_page::layout_in(addr, size, None, texts.clone()).await?;
    for panel in Panel::ALL {
        let label = panel.label(&texts);
        let at = layout.get_by_label(&label).rect().center();
        dashboard_page::click(chromium, at).await?;
        chromium
            .wait_for(
                &format!("kehastusOperator.panel === '{panel:?}'"),
                Duration::from_secs(10),
            )
            .await
            .map_err(|err| anyhow::anyhow!("{label} did not open: {err:#}"))?;
        dashboard_page::repainted(chromium).await?;
        let shot = decode(&chromium.screenshot().await?)?;
        let name = format!("tablet-{}-{panel:?}.png", language.code()).to_lowercase();
        shot.save(test_output_dir().join(name))?;
    }
    Ok(())
}

/// A finger on the touch screen at `at` (CSS pixels), lifted, and the repaints that follow.
async fn tap(chromium: &mut Chromium, at: egui::Pos2) -> anyhow::Result<()> {
    // Down and up sent together: the dashboard sees them in one frame, however loaded the
    // machine (a finger held past egui's 0.8 s is a long press, not a tap).
    let point = json!([{"x": at.x, "y": at.y}]);
    chromium
        .call_all(&[
            (
                "Input.dispatchTouchEvent",
                json!({"type": "touchStart", "touchPoints": point}),
            ),
            (
                "Input.dispatchTouchEvent",
                json!({"type": "touchEnd", "touchPoints": []}),
            ),
        ])
        .await?;
    for _ in 0..2 {
        chromium
            .wait_for_growth("kehastusOperator.repaints", 2.0, Duration::from_secs(10))
            .await?;
    }
    Ok(())
}
