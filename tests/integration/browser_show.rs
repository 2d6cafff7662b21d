//! The operator page runs the show and the stage follows: in one headless Chromium the
//! dashboard (as a 1024×768 tablet, with the operator token) changes slot 1's model and hides
//! slot 2 by clicking where those controls are; in another the stage shows both, on its pixels.
//! A model that breaks in the library falls back to the default avatar with a message.
//!
//! egui draws into a canvas, so there is no DOM to click: the same dashboard is laid out
//! natively (egui_kittest) at the same size to find where each control is.

use std::net::SocketAddr;
use std::time::Duration;

use egui_kittest::kittest::Queryable as _;
use integration_tests::chromium::Chromium;
use integration_tests::{
    api_state, command, connect_with_token, spawn_bridge_with, temp_dir, test_output_dir, upload,
};
use serde_json::json;
use shared::Role;
use shared::avatar::mannequin::{SLOT_COLORS, mannequin_glb};
use shared::show::Command;

use crate::browser::{count, decode, hue_distance, pixel_hue, prerequisites, screen_hue};
use crate::dashboard_page;

/// A colour no slot has: the uploaded model's avatars are told apart by it.
const PINK: [f32; 3] = [0.95, 0.25, 0.6];
const TABLET: egui::Vec2 = egui::vec2(1024.0, 768.0);

/// Pixels of the stage screenshot whose hue is `linear`'s.
fn pixels_of(shot: &image::RgbaImage, linear: [f32; 3]) -> usize {
    let target = screen_hue(linear);
    count(shot, |p| {
        pixel_hue(p).is_some_and(|h| hue_distance(h, target) < 10.0)
    })
}

/// Gives the page's own model file input (what "Upload a model…" opens) `file`, and waits for
/// the upload's outcome (`window.kehastusUpload`).
async fn pick_model_file(
    operator: &mut Chromium,
    file: &std::path::Path,
) -> anyhow::Result<serde_json::Value> {
    let document = operator.call("DOM.getDocument", json!({})).await?;
    let input = operator
        .call(
            "DOM.querySelector",
            json!({"nodeId": document["root"]["nodeId"], "selector": "#model-file"}),
        )
        .await?;
    operator
        .call(
            "DOM.setFileInputFiles",
            json!({"nodeId": input["nodeId"], "files": [file.display().to_string()]}),
        )
        .await?;
    operator
        .wait_for(
            "window.kehastusUpload && kehastusUpload.state !== 'uploading' && kehastusUpload",
            Duration::from_secs(20),
        )
        .await
}

#[tokio::test]
async fn the_operator_page_changes_what_the_stage_shows() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("browser-show");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data.clone()).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let base = format!("http://{addr}");
    for name in ["pink.glb", "spare.glb"] {
        let (status, body) = upload(addr, name, Some(&token), &mannequin_glb(PINK)).await?;
        anyhow::ensure!(status == 201, "upload {name}: {status} {body}");
    }

    let mut stage = Chromium::launch(&binary).await?;
    stage.navigate(&format!("{base}/")).await?;
    stage
        .wait_for(
            "window.kehastusStage && kehastusStage.avatars >= 2 && kehastusStage.showRevision >= 0",
            Duration::from_secs(60),
        )
        .await
        .map_err(|err| {
            anyhow::anyhow!(
                "the stage never drew: {err:#}\nconsole:\n{}",
                stage.console()
            )
        })?;
    let before = decode(&stage.screenshot().await?)?;
    assert!(pixels_of(&before, PINK) < 50, "pink before any change");

    let mut operator = dashboard_page::open_on_tablet(
        &binary,
        &format!("{base}/operator?token={token}"),
        TABLET,
        "kehastusOperator.showRevision >= 0 && kehastusOperator.status === 'connected'",
    )
    .await?;
    // Laid out with the show and a frame: what the native layout below assumes.
    dashboard_page::repainted(&mut operator).await?;

    // Where the controls are: the dashboard laid out natively on the same tablet.
    let mut layout = dashboard_page::layout(addr, TABLET, None).await?;
    let picker = match layout.get_all_by_label("Model").next() {
        Some(node) => {
            node.click();
            node.rect()
        }
        None => anyhow::bail!("no model picker"),
    };
    layout.run();
    let pink_item = layout.get_by_label("pink.glb").rect();
    layout.get_by_label("pink.glb").click();
    layout.run();
    let hide_slot_2 = layout
        .get_all_by_label("Hide avatar")
        .nth(1)
        .map(|n| n.rect());
    let hide_slot_2 = hide_slot_2.ok_or_else(|| anyhow::anyhow!("no second Hide button"))?;

    dashboard_page::click(&mut operator, picker.center()).await?;
    dashboard_page::click(&mut operator, pink_item.center()).await?;
    dashboard_page::click(&mut operator, hide_slot_2.center()).await?;
    let shot = decode(&operator.screenshot().await?)?;
    shot.save(test_output_dir().join("operator-show-changed.png"))?;
    // The clicks reached the bridge: the show itself changed (else the stage has nothing to follow).
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    loop {
        let show = api_state(addr).await?;
        if show.slots[0].model.as_deref() == Some("pink.glb") && !show.slots[1].visible {
            break;
        }
        if tokio::time::Instant::now() >= deadline {
            let page = operator
                .eval("JSON.stringify(window.kehastusOperator)")
                .await?;
            anyhow::bail!(
                "the dashboard's clicks did not change the show: slot 1 {:?}, slot 2 {:?}; \
                 the page says {page} (see operator-show-changed.png)",
                show.slots[0],
                show.slots[1]
            );
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }

    // The dashboard's upload, through the page's own file input (what "Upload a model…" opens),
    // with the token from the page's address.
    let file = data.join("upload-me.glb");
    std::fs::write(&file, mannequin_glb([0.3, 0.3, 0.9]))?;
    let uploaded = pick_model_file(&mut operator, &file).await?;
    assert_eq!(uploaded["state"], "done", "{uploaded}");
    let library = api_state(addr).await?.models;
    assert!(
        library.iter().any(|m| m.name == "upload-me.glb"),
        "{library:?}"
    );

    let models = stage
        .wait_for(
            "kehastusStage.slotModels.startsWith('pink.glb,hidden,') && kehastusStage.slotModels",
            Duration::from_secs(20),
        )
        .await
        .map_err(|err| {
            anyhow::anyhow!(
                "the stage did not follow the dashboard: {err:#}\ndashboard console:\n{}",
                operator.console()
            )
        })?;
    // The new model is ready; slot 1's performer may be off stage, or fading, at this moment of
    // the demo's loop: wait until the stage draws slot 1 fully shown, then until its pink is on
    // screen (a loaded machine composites the page late).
    let shown = "kehastusStage.drawnSlots.split(',').includes('0') \
                 && Number(kehastusStage.slotVisibility.split(',')[0]) > 0.9";
    stage.wait_for(shown, Duration::from_secs(40)).await?;
    let deadline = tokio::time::Instant::now() + Duration::from_secs(20);
    let (after, pink) = loop {
        stage
            .wait_for_growth("kehastusStage.framesDrawn", 3.0, Duration::from_secs(20))
            .await?;
        let shot = decode(&stage.screenshot().await?)?;
        let pink = pixels_of(&shot, PINK);
        if pink > 300 || tokio::time::Instant::now() >= deadline {
            break (shot, pink);
        }
    };
    after.save(test_output_dir().join("stage-show-changed.png"))?;
    let slot_2 = pixels_of(&after, SLOT_COLORS[1]);
    let slot_2_before = pixels_of(&before, SLOT_COLORS[1]);
    let page = stage
        .eval("[kehastusStage.drawnSlots, kehastusStage.slotVisibility].join(' / ')")
        .await?;
    assert!(
        pink > 300,
        "slot 1 in its new model: only {pink} pink pixels (drawn / visibility: {page})"
    );
    assert!(
        slot_2 < 50,
        "slot 2 hidden, yet {slot_2} of its blue pixels ({slot_2_before} before)"
    );

    // A model that breaks in the library: the slot falls back with a reason on the page.
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let assign = Command::SetModel {
        slot: 2,
        model: Some("spare.glb".to_owned()),
    };
    assert_eq!(command(&mut ws, 1, assign).await?, Ok(()));
    stage
        .wait_for(
            "kehastusStage.slotModels.split(',')[2] === 'spare.glb'",
            Duration::from_secs(20),
        )
        .await?;
    std::fs::write(data.join("models/spare.glb"), b"glTF but not really")?;
    let problems = stage
        .wait_for(
            "kehastusStage.problems.includes('Slot 3: spare.glb cannot be shown') \
             && kehastusStage.slotModels.split(',')[2] === 'fallback' \
             && kehastusStage.avatars >= 2 \
             && document.getElementById('stage-problems').offsetHeight > 0 \
             && kehastusStage.problems",
            Duration::from_secs(20),
        )
        .await?;
    let broken = decode(&stage.screenshot().await?)?;
    broken.save(test_output_dir().join("stage-model-broken.png"))?;

    // A textured model (CesiumMan's JPEG): the browser decodes its texture for the stage.
    let cesium =
        integration_tests::repo_root().join("../shared/data/avatars/CesiumMan/CesiumMan.glb");
    if cesium.is_file() {
        let (status, body) =
            upload(addr, "cesium.glb", Some(&token), &std::fs::read(&cesium)?).await?;
        anyhow::ensure!(status == 201, "upload cesium.glb: {status} {body}");
        let assign = Command::SetModel {
            slot: 3,
            model: Some("cesium.glb".to_owned()),
        };
        assert_eq!(command(&mut ws, 2, assign).await?, Ok(()));
        stage
            .wait_for(
                "kehastusStage.slotModels.split(',')[3] === 'cesium.glb' \
                 && kehastusStage.texturesDecoded >= 1",
                Duration::from_secs(30),
            )
            .await
            .map_err(|err| anyhow::anyhow!("{err:#}\nstage console:\n{}", stage.console()))?;
        let textured = decode(&stage.screenshot().await?)?;
        textured.save(test_output_dir().join("stage-textured-model.png"))?;
    } else {
        eprintln!(
            "skipping the textured model: {} is not there",
            cesium.display()
        );
    }

    println!(
        "stage after the dashboard's changes: {models}; pink {pink} px, slot 2 blue {slot_2} px (was {slot_2_before}); {problems}"
    );
    stage.close().await;
    operator.close().await;
    bridge.shutdown().await
}

/// Uploading a model under the name of one the show uses, through the dashboard page: the bridge
/// answers 409 before taking the file, the page asks (its `confirm`, answered here by the
/// test), and the file is replaced only when the operator says yes (issue 29).
#[tokio::test]
async fn an_upload_over_a_model_in_use_asks_first() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("browser-upload-in-use");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data.clone()).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let first = mannequin_glb(PINK);
    let (status, body) = upload(addr, "pink.glb", Some(&token), &first).await?;
    anyhow::ensure!(status == 201, "upload: {status} {body}");
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let set = Command::SetModel {
        slot: 0,
        model: Some("pink.glb".to_owned()),
    };
    command(&mut ws, 1, set)
        .await?
        .map_err(anyhow::Error::msg)?;

    let mut operator = dashboard_page::open_on_tablet(
        &binary,
        &format!("http://{addr}/operator?token={token}"),
        TABLET,
        "kehastusOperator.showRevision >= 0",
    )
    .await?;
    let second = mannequin_glb([0.3, 0.3, 0.9]);
    let file = data.join("pink.glb");
    std::fs::write(&file, &second)?;
    let on_disk = || std::fs::read(data.join("models").join("pink.glb"));
    for (answer, kept) in [(false, &first), (true, &second)] {
        operator
            .eval(&format!(
                "window.kehastusUpload = null; window.kehastusAsked = []; \
                 window.confirm = (m) => {{ kehastusAsked.push(m); return {answer}; }}; true"
            ))
            .await?;
        let outcome = pick_model_file(&mut operator, &file).await?;
        let asked = operator.eval("kehastusAsked").await?;
        assert_eq!(outcome["state"], "done", "answered {answer}: {outcome}");
        let question = asked[0].as_str().unwrap_or_default();
        assert!(
            asked.as_array().map(Vec::len) == Some(1)
                && question.contains("pink.glb")
                && question.contains("slot 1"),
            "answered {answer}: asked {asked}"
        );
        assert!(
            on_disk()? == *kept,
            "answered {answer}: the library's pink.glb is not the expected file ({outcome})"
        );
    }
    assert_eq!(
        api_state(addr).await?.slots[0].model.as_deref(),
        Some("pink.glb")
    );
    operator.close().await;
    bridge.shutdown().await
}
