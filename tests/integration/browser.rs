//! The pages in headless Chromium: the stage draws the demo skeletons on WebGPU and on forced
//! WebGL2 (checked on the pixels of a screenshot, not only on the page's word), and the operator
//! page shows the demo performers' slots as Tracking. Screenshots and figures go to
//! `target/test-output/`.

use std::time::Duration;

use image::RgbaImage;
use integration_tests::chromium::{Chromium, find_chromium};
use integration_tests::{repo_root, spawn_bridge, spawn_bridge_at, test_output_dir};
use serde_json::{Value, json};

/// Skips (with a message) when Chromium or the built pages are missing, unless the test command
/// says they must be there (`KEHASTUS_REQUIRE_BROWSER=1`, set by `cargo xtask test`).
pub(crate) fn prerequisites() -> anyhow::Result<Option<std::path::PathBuf>> {
    let required = std::env::var("KEHASTUS_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    let pkg = repo_root().join("www/pkg");
    let missing = match find_chromium() {
        None => Some("Chromium is not installed (apt-get install chromium)".to_owned()),
        Some(_)
            if [
                "stage",
                "stage_compat",
                "operator",
                "operator_compat",
                "camera",
                "camera_compat",
            ]
            .iter()
            .any(|bundle| !pkg.join(format!("{bundle}.js")).is_file()) =>
        {
            Some(format!(
                "{} has no bundles (cargo xtask web)",
                pkg.display()
            ))
        }
        Some(_) => None,
    };
    match (missing, required) {
        (None, _) => Ok(find_chromium()),
        (Some(why), true) => anyhow::bail!("the browser tests must run, but {why}"),
        (Some(why), false) => {
            eprintln!("skipping the browser tests: {why}");
            Ok(None)
        }
    }
}

fn is_skeleton_green(p: &image::Rgba<u8>) -> bool {
    let [r, g, b, _] = p.0;
    g >= 80 && i32::from(g) > i32::from(r) + 40 && i32::from(g) > i32::from(b) + 40
}

/// The hue of a saturated, lit pixel, degrees; `None` for dark or grey ones.
pub(crate) fn pixel_hue(p: &image::Rgba<u8>) -> Option<f32> {
    let [r, g, b] = [p.0[0], p.0[1], p.0[2]].map(|c| f32::from(c) / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    if max < 0.2 || (max - min) / max < 0.35 {
        return None;
    }
    Some(hue([r, g, b]))
}

/// The hue a linear colour has on screen (after sRGB encoding), degrees.
pub(crate) fn screen_hue(linear: [f32; 3]) -> f32 {
    hue(linear.map(|v| v.powf(1.0 / 2.2)))
}

fn hue([r, g, b]: [f32; 3]) -> f32 {
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    let d = (max - min).max(1e-6);
    if max == r {
        60.0 * (((g - b) / d).rem_euclid(6.0))
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    }
}

/// How far apart two hues are, degrees.
pub(crate) fn hue_distance(a: f32, b: f32) -> f32 {
    (a - b).abs().min(360.0 - (a - b).abs())
}

/// Which slot's avatar colour a pixel shows, if any: by hue, for saturated lit pixels.
fn avatar_slot(p: &image::Rgba<u8>) -> Option<usize> {
    let hue = pixel_hue(p)?;
    shared::avatar::mannequin::SLOT_COLORS
        .map(screen_hue)
        .iter()
        .enumerate()
        .map(|(i, h)| (i, hue_distance(hue, *h)))
        .filter(|(_, distance)| *distance < 12.0)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

fn is_label_white(p: &image::Rgba<u8>) -> bool {
    p.0[..3].iter().all(|&c| c >= 225)
}

pub(crate) fn count(image: &RgbaImage, predicate: impl Fn(&image::Rgba<u8>) -> bool) -> usize {
    image.pixels().filter(|p| predicate(p)).count()
}

pub(crate) fn decode(png: &[u8]) -> anyhow::Result<RgbaImage> {
    Ok(image::load_from_memory_with_format(png, image::ImageFormat::Png)?.to_rgba8())
}

/// What the stage is asked to show.
#[derive(Clone, Copy, PartialEq)]
enum View {
    /// The default: skinned avatars in the slot colours.
    Avatars,
    /// The seed's skeleton view.
    Skeleton,
}

/// Loads the stage with `query`, checks that it draws moving avatars (or skeletons) with labels,
/// and returns its figures.
async fn check_stage(
    chromium: &mut Chromium,
    base: &str,
    query: &str,
    expected_backend: &str,
    view: View,
) -> anyhow::Result<Value> {
    check_stage_with(chromium, base, query, expected_backend, view, 2).await
}

/// [`check_stage`] expecting `performers` on stage, each drawn in its slot's colour.
async fn check_stage_with(
    chromium: &mut Chromium,
    base: &str,
    query: &str,
    expected_backend: &str,
    view: View,
    performers: usize,
) -> anyhow::Result<Value> {
    chromium.navigate(&format!("{base}/{query}")).await?;
    let ready = format!(
        "window.kehastusStage && kehastusStage.framesDrawn > 30 \
         && kehastusStage.occupiedSlots >= {performers} && kehastusStage.cubes > 40 \
         && (kehastusStage.avatars >= {performers} || location.search.includes('skeleton')) \
         && kehastusStage.backend"
    );
    let ready = ready.as_str();
    let backend = chromium
        .wait_for(ready, Duration::from_secs(60))
        .await
        .map_err(|err| {
            anyhow::anyhow!(
                "the stage ({expected_backend}) never drew: {err:#}\npage console:\n{}",
                chromium.console()
            )
        })?;
    assert_eq!(backend, json!(expected_backend));

    let sample = "({drawn: kehastusStage.framesDrawn, received: kehastusStage.framesReceived, \
                  t: performance.now(), seq: kehastusStage.lastSeq})";
    // The demo's performers walk off at the sides and come back, fading out and in; a crowd of
    // six may have two of them off or faded at the moment of a picture. A shot is taken again
    // (at most five times, 0.4 s apart) until it shows what a stage with them all on it shows.
    let needed = if performers > 2 {
        performers - 1
    } else {
        performers
    };
    let before = chromium.eval(sample).await?;
    let first = shot_showing(chromium, view, needed).await?;
    tokio::time::sleep(Duration::from_secs(3)).await;
    let after = chromium.eval(sample).await?;
    let second = shot_showing(chromium, view, needed).await?;
    let name = match view {
        View::Avatars => expected_backend.to_lowercase(),
        View::Skeleton => format!("{}-skeleton", expected_backend.to_lowercase()),
    };
    first.save(test_output_dir().join(format!("stage-{name}-1.png")))?;
    second.save(test_output_dir().join(format!("stage-{name}-2.png")))?;

    let seconds = (after["t"].as_f64().unwrap_or(0.0) - before["t"].as_f64().unwrap_or(0.0)) / 1e3;
    let rate = |key: &str| {
        (after[key].as_f64().unwrap_or(0.0) - before[key].as_f64().unwrap_or(0.0)) / seconds
    };
    let drawn_per_s = rate("drawn");
    let received_per_s = rate("received");
    // The stream flows and the page draws: liveness, not speed (the stage_frame_time bench
    // measures speed; on a loaded machine SwiftShader's WebGL2 draws a few frames a second).
    let drawn = after["drawn"].as_f64().unwrap_or(0.0) - before["drawn"].as_f64().unwrap_or(0.0);
    assert!(
        received_per_s > 10.0,
        "{expected_backend}: {received_per_s:.1} frames/s received"
    );
    assert!(
        drawn >= 6.0,
        "{expected_backend}: {drawn} frames drawn in {seconds:.1} s"
    );
    assert!(after["seq"].as_f64() > before["seq"].as_f64());
    // The audience sees no slot numbers unless the show asks for them.
    let labels = after_labels(chromium).await?;
    match view {
        View::Avatars => assert_eq!(labels, 0.0, "{expected_backend}: labels over avatars"),
        View::Skeleton => assert!(labels >= 1.0, "{expected_backend}: no labels"),
    }

    // The pixels: avatars in two or more slot colours (or green skeletons), white slot labels,
    // and movement between the two shots.
    let mut colours_seen = 0;
    for (shot, image) in [("first", &first), ("second", &second)] {
        match view {
            View::Skeleton => {
                // The operator's skeleton view labels every slot.
                let white = count(image, is_label_white);
                assert!(
                    white > 300,
                    "{expected_backend} {shot} shot: only {white} label pixels"
                );
                let green = count(image, is_skeleton_green);
                assert!(
                    green > 300,
                    "{expected_backend} {shot} shot: only {green} skeleton pixels"
                );
            }
            View::Avatars => {
                let per_slot = per_slot_colour(image);
                colours_seen = per_slot.iter().filter(|&&n| n > 150).count();
                let total: usize = per_slot.iter().sum();
                // One performer may stand behind another for a moment: all but one must show.
                assert!(
                    colours_seen >= needed && total > 2000,
                    "{expected_backend} {shot} shot: avatar pixels per slot colour {per_slot:?}"
                );
            }
        }
    }
    let drawn = |p: &image::Rgba<u8>| match view {
        View::Skeleton => is_skeleton_green(p),
        View::Avatars => avatar_slot(p).is_some(),
    };
    let moved = first
        .pixels()
        .zip(second.pixels())
        .filter(|(a, b)| drawn(a) != drawn(b))
        .count();
    assert!(
        moved > 100,
        "{expected_backend}: nothing moved ({moved} px)"
    );
    Ok(json!({
        "backend": expected_backend,
        "view": if view == View::Avatars { "avatars" } else { "skeleton" },
        "avatar_colours": colours_seen,
        "frames_drawn_per_s": (drawn_per_s * 10.0).round() / 10.0,
        "frames_received_per_s": (received_per_s * 10.0).round() / 10.0,
        "skeleton_pixels": count(&second, is_skeleton_green),
    }))
}

/// Avatar pixels per slot colour.
fn per_slot_colour(image: &RgbaImage) -> [usize; 6] {
    let mut per_slot = [0usize; 6];
    for p in image.pixels() {
        if let Some(slot) = avatar_slot(p) {
            per_slot[slot] += 1;
        }
    }
    per_slot
}

/// A screenshot of the stage showing at least `needed` slot colours (the avatars view), taken
/// again up to four times, 0.4 s apart, while it does not; the last one either way.
async fn shot_showing(
    chromium: &mut Chromium,
    view: View,
    needed: usize,
) -> anyhow::Result<RgbaImage> {
    let mut shot = decode(&chromium.screenshot().await?)?;
    for attempt in 1..5 {
        let per_slot = per_slot_colour(&shot);
        let shown = per_slot.iter().filter(|&&n| n > 150).count();
        if view == View::Skeleton || shown >= needed {
            break;
        }
        println!("shot {attempt} showed {shown} slot colours {per_slot:?}: taken again");
        tokio::time::sleep(Duration::from_millis(400)).await;
        shot = decode(&chromium.screenshot().await?)?;
    }
    Ok(shot)
}

/// How many slot labels the stage shows now.
async fn after_labels(chromium: &mut Chromium) -> anyhow::Result<f64> {
    Ok(chromium
        .eval("kehastusStage.labelsShown")
        .await?
        .as_f64()
        .unwrap_or(-1.0))
}

/// The dashboard at `{base}/operator{query}`, which must load `bundle`.
async fn check_operator(
    chromium: &mut Chromium,
    base: &str,
    query: &str,
    bundle: &str,
) -> anyhow::Result<Value> {
    chromium
        .navigate(&format!("{base}/operator{query}"))
        .await?;
    // The slots are known once a frame has arrived, not when the socket opened: six "Not
    // Tracking" is what a dashboard shows before it has heard of anyone (issue 16).
    let ready = "window.kehastusOperator && kehastusOperator.status === 'connected' \
                 && kehastusOperator.framesSinceConnect > 0 && kehastusOperator.slots";
    let slots = chromium
        .wait_for(ready, Duration::from_secs(60))
        .await
        .map_err(|err| {
            anyhow::anyhow!(
                "the dashboard never received a frame: {err:#}\npage console:\n{}",
                chromium.console()
            )
        })?;
    let slots = slots.as_str().unwrap_or_default().to_owned();
    assert_eq!(slots.split(',').count(), 6, "{slots}");
    assert_eq!(chromium.eval("kehastusOperatorBundle").await?, bundle);
    // Who is where depends on the moment in the demo's loop: at least two are on stage, but one
    // may be hidden behind another for a moment (held, not Tracking). Wait for two to be seen.
    let slots = chromium
        .wait_for(
            "kehastusOperator.slots.split(',').filter(s => s === 'Tracking').length >= 2 \
             && kehastusOperator.slots",
            Duration::from_secs(30),
        )
        .await?;
    let slots = slots.as_str().unwrap_or_default().to_owned();
    // The dashboard keeps up with the stream (it counts every frame, not every repaint).
    let operator_rate = chromium
        .wait_for(
            "kehastusOperator.framesPerS > 20 && kehastusOperator.framesPerS",
            Duration::from_secs(15),
        )
        .await?;
    // Drawn with what it knows: a few repaints after the frames came.
    chromium
        .wait_for_growth("kehastusOperator.repaints", 3.0, Duration::from_secs(10))
        .await?;
    let shot = decode(&chromium.screenshot().await?)?;
    shot.save(test_output_dir().join(format!("{bundle}.png")))?;
    // egui draws into a canvas: the seed's green and red must be on screen.
    let green = count(&shot, |p| {
        let [r, g, b, _] = p.0;
        (30..=55).contains(&r) && (170..=210).contains(&g) && (60..=100).contains(&b)
    });
    let red = count(&shot, |p| {
        let [r, g, b, _] = p.0;
        (195..=235).contains(&r) && g <= 70 && b <= 70
    });
    assert!(green > 200, "only {green} Tracking-green pixels");
    assert!(red > 200, "only {red} Not-Tracking-red pixels");
    Ok(json!({
        "bundle": bundle,
        "slots": slots,
        "frames_received_per_s": operator_rate,
        "green_pixels": green,
        "red_pixels": red,
    }))
}

/// Six performers at once (the demo's crowd, replayed): six avatars on WebGPU and on WebGL2.
#[tokio::test]
async fn six_avatars_at_once_on_webgpu_and_webgl2() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let bridge = integration_tests::spawn_crowd_bridge().await?;
    let base = format!("http://{}", bridge.local_addr());
    let mut chromium = Chromium::launch(&binary).await?;
    let mut figures = Vec::new();
    for (query, backend, name) in [
        ("?backend=webgpu", "WebGPU", "webgpu"),
        ("?backend=webgl2", "WebGL2", "webgl2"),
    ] {
        let mut figure =
            check_stage_with(&mut chromium, &base, query, backend, View::Avatars, 6).await?;
        let shot = decode(&chromium.screenshot().await?)?;
        shot.save(test_output_dir().join(format!("stage-six-avatars-{name}.png")))?;
        figure["avatars"] = chromium.eval("kehastusStage.avatars").await?;
        figures.push(figure);
    }
    println!("six avatars: {}", Value::Array(figures));
    chromium.close().await;
    bridge.shutdown().await
}

/// The picture is the right way up on both backends (WebGL2 draws into the canvas's own
/// framebuffer, whose rows run bottom-up): a gradient's top colour at the top of the
/// screenshot, its bottom colour at the bottom; and no WebGL error on the way.
#[tokio::test]
async fn the_stage_is_the_right_way_up_on_webgpu_and_webgl2() -> anyhow::Result<()> {
    use shared::look::{Background, StageOutput};
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let bridge = integration_tests::spawn_crowd_bridge().await?;
    let addr = bridge.local_addr();
    let (mut ws, _, _) =
        integration_tests::connect_with_token(addr, shared::Role::Operator, Some(bridge.token()))
            .await?;
    let background = Background {
        top: [30, 40, 200],
        bottom: [220, 120, 20],
    };
    let output = StageOutput {
        background,
        shadows: false,
        ..StageOutput::named("main")
    };
    let set = shared::show::Command::SetStageOutput(Box::new(output));
    assert_eq!(integration_tests::command(&mut ws, 1, set).await?, Ok(()));
    drop(ws);
    let mut chromium = Chromium::launch(&binary).await?;
    let mut figures = Vec::new();
    for (query, name) in [("?backend=webgpu", "webgpu"), ("?backend=webgl2", "webgl2")] {
        chromium.navigate(&format!("http://{addr}/{query}")).await?;
        chromium
            .wait_for(
                "window.kehastusStage && kehastusStage.framesDrawn > 10 \
                 && kehastusStage.avatars >= 5",
                Duration::from_secs(60),
            )
            .await
            .map_err(|err| anyhow::anyhow!("{name}: {err:#}\n{}", chromium.console()))?;
        let shot = decode(&chromium.screenshot().await?)?;
        shot.save(test_output_dir().join(format!("stage-upright-{name}.png")))?;
        // Each channel's median over a band of rows (an avatar may cross it).
        let band = |rows: std::ops::Range<u32>| -> [u8; 3] {
            [0, 1, 2].map(|c| {
                let mut values: Vec<u8> = rows
                    .clone()
                    .flat_map(|y| (0..shot.width()).map(move |x| (x, y)))
                    .map(|(x, y)| shot.get_pixel(x, y).0[c])
                    .collect();
                values.sort_unstable();
                values[values.len() / 2]
            })
        };
        let h = shot.height();
        let (top, bottom) = (band(0..6), band(h - 6..h));
        let near = |a: [u8; 3], b: [u8; 3]| a.iter().zip(b).all(|(x, y)| x.abs_diff(y) <= 16);
        assert!(
            near(top, background.top) && near(bottom, background.bottom),
            "{name}: the screenshot's top rows are {top:?} and its bottom rows {bottom:?}; \
             the gradient runs from {:?} at the top to {:?} at the bottom",
            background.top,
            background.bottom
        );
        // Drawing into the canvas's framebuffer must not cost a GL error a frame.
        let console = chromium.console();
        assert!(
            !console.contains("WebGL:"),
            "{name}: the browser reports WebGL errors:\n{console}"
        );
        figures.push(format!("{name}: top {top:?}, bottom {bottom:?}"));
    }
    println!("the right way up: {}", figures.join("; "));
    chromium.close().await;
    bridge.shutdown().await
}

/// The seed's M key shows the status overlay with live figures: its text.
async fn status_overlay(chromium: &mut Chromium) -> anyhow::Result<String> {
    chromium
        .call(
            "Input.dispatchKeyEvent",
            json!({"type": "keyDown", "key": "m", "text": "m"}),
        )
        .await?;
    let overlay = chromium
        .wait_for(
            "!document.getElementById('status').hidden \
             && document.getElementById('status').textContent.includes('on stage') \
             && document.getElementById('status').textContent",
            Duration::from_secs(5),
        )
        .await?;
    Ok(overlay.as_str().unwrap_or_default().to_owned())
}

#[tokio::test]
async fn the_pages_draw_the_demo_in_headless_chromium() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let bridge = spawn_bridge().await?;
    let base = format!("http://{}", bridge.local_addr());
    let mut chromium = Chromium::launch(&binary).await?;

    // The address names no backend: WebGPU's only adapter here is SwiftShader, a software
    // one, so the stage picks WebGL2 (1.5× the frames on it) and its overlay says why.
    let automatic = check_stage(&mut chromium, &base, "", "WebGL2", View::Avatars).await?;
    let overlay = status_overlay(&mut chromium).await?;
    assert!(
        overlay.contains("WebGL2 (WebGPU here is software only, WebGL2 draws more)"),
        "{overlay}"
    );
    // Asked for, WebGPU it is, on the same software adapter.
    let webgpu = check_stage(
        &mut chromium,
        &base,
        "?backend=webgpu",
        "WebGPU",
        View::Avatars,
    )
    .await?;
    let overlay = status_overlay(&mut chromium).await?;
    assert!(
        overlay.contains("WebGPU (as the address asks)"),
        "{overlay}"
    );
    let webgl = check_stage(
        &mut chromium,
        &base,
        "?backend=webgl2",
        "WebGL2",
        View::Avatars,
    )
    .await?;
    let skeleton = check_stage(
        &mut chromium,
        &base,
        "?view=skeleton&backend=webgpu",
        "WebGPU",
        View::Skeleton,
    )
    .await?;
    // The builds without wasm SIMD (for browsers that lack it) work as those with it: the
    // stage's draws WebGL2 whatever the adapter, and its overlay says why.
    let stage_compat = check_stage(
        &mut chromium,
        &base,
        "?bundle=compat",
        "WebGL2",
        View::Avatars,
    )
    .await?;
    assert_eq!(
        chromium.eval("kehastusBackendChoice.bundle").await?,
        json!("stage_compat")
    );
    let overlay = status_overlay(&mut chromium).await?;
    assert!(
        overlay.contains("WebGL2 (this browser has no wasm SIMD: the compatibility build)"),
        "{overlay}"
    );
    let operator_compat =
        check_operator(&mut chromium, &base, "?bundle=compat", "operator_compat").await?;
    let operator = check_operator(&mut chromium, &base, "", "operator").await?;

    // The bridge restarts under the open dashboard: it notices and comes back by itself.
    let addr = bridge.local_addr();
    bridge.shutdown().await?;
    chromium
        .wait_for(
            "kehastusOperator.status.startsWith('lost')",
            Duration::from_secs(10),
        )
        .await?;
    let lost_shot = decode(&chromium.screenshot().await?)?;
    lost_shot.save(test_output_dir().join("operator-bridge-lost.png"))?;
    let bridge = spawn_bridge_at(addr).await?;
    chromium
        .wait_for(
            "kehastusOperator.status === 'connected' && kehastusOperator.reconnects > 0 \
             && kehastusOperator.framesSinceConnect > 0 \
             && kehastusOperator.slots.split(',').filter(s => s === 'Tracking').length >= 2",
            Duration::from_secs(15),
        )
        .await?;

    // And under the stage.
    chromium.navigate(&format!("{base}/")).await?;
    chromium
        .wait_for(
            "window.kehastusStage && kehastusStage.status === 'connected'",
            Duration::from_secs(30),
        )
        .await?;
    bridge.shutdown().await?;
    chromium
        .wait_for(
            "kehastusStage.status.startsWith('lost')",
            Duration::from_secs(10),
        )
        .await?;
    let bridge = spawn_bridge_at(addr).await?;
    chromium
        .wait_for(
            "kehastusStage.status === 'connected' && kehastusStage.reconnects > 0 \
             && kehastusStage.framesSinceConnect > 0 && kehastusStage.occupiedSlots >= 2",
            Duration::from_secs(15),
        )
        .await?;

    let figures = json!({"stage": [automatic, webgpu, webgl, skeleton, stage_compat], "operator": [operator, operator_compat]});
    let path = test_output_dir().join("browser-figures.json");
    std::fs::write(&path, serde_json::to_string_pretty(&figures)?)?;
    println!("browser figures: {figures}");
    chromium.close().await;
    bridge.shutdown().await
}

/// The stage measures how old what it draws is on the bridge's clock (pings), reports it, and
/// the dashboard's client list has it; predicting takes the frame period off that delay adds.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_stage_reports_its_sensor_to_screen_latency() -> anyhow::Result<()> {
    use integration_tests::{connect_with_token, next_msg};
    use shared::Role;
    use shared::protocol::{ServerMsg, StageTiming};

    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let bridge = spawn_bridge().await?;
    let addr = bridge.local_addr();
    let base = format!("http://{addr}");
    let (mut operator, _, _) =
        connect_with_token(addr, Role::Operator, Some(bridge.token())).await?;
    let mut chromium = Chromium::launch(&binary).await?;
    let mut figures = Vec::new();
    for timing in [StageTiming::Delay, StageTiming::Predict] {
        let name = format!("latency-{}", timing.name());
        chromium
            .navigate(&format!("{base}/?timing={}&name={name}", timing.name()))
            .await?;
        chromium
            .wait_for(
                &format!(
                    "window.kehastusStage && kehastusStage.timing === '{}' \
                     && kehastusStage.framesDrawn > 30 && kehastusStage.sensorToScreenMs !== null",
                    timing.name()
                ),
                Duration::from_secs(60),
            )
            .await
            .map_err(|err| {
                anyhow::anyhow!("no latency from the stage: {err:#}\n{}", chromium.console())
            })?;
        // Three reports' worth (each the mean of two seconds of refreshes).
        let mut page_ms = Vec::new();
        for _ in 0..3 {
            tokio::time::sleep(Duration::from_millis(2100)).await;
            let ms = chromium.eval("kehastusStage.sensorToScreenMs").await?;
            page_ms.push(ms.as_f64().unwrap_or(f64::NAN));
        }
        let mean_ms = page_ms.iter().sum::<f64>() / page_ms.len() as f64;
        // The bridge lists it for the dashboard, with the timing.
        let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
        let listed = loop {
            anyhow::ensure!(
                tokio::time::Instant::now() < deadline,
                "the status never listed {name}'s latency"
            );
            if let ServerMsg::Status(status) = next_msg(&mut operator).await?
                && let Some(stats) = status
                    .clients
                    .iter()
                    .find(|c| c.name == name)
                    .and_then(|c| c.stats.clone())
                && let Some(ms) = stats.sensor_to_screen_ms
            {
                assert_eq!(stats.timing, Some(timing));
                break ms;
            }
        };
        for ms in page_ms.iter().copied().chain([f64::from(listed)]) {
            assert!(
                // A page's clock is compared to the bridge's within half a ping's round trip;
                // a clock or unit mistake is off by far more than a loaded machine's few
                // hundred milliseconds (every browser test at once failed a 1 s bound once).
                (-30.0..3000.0).contains(&ms),
                "{name}: {ms} ms is no latency a local stage has (the page said {page_ms:?}, \
                 the bridge listed {listed})"
            );
        }
        figures.push((timing, mean_ms, listed));
    }
    let (delay, predict) = (figures[0].1, figures[1].1);
    println!(
        "sensor to screen: delay {delay:.1} ms, predict {predict:.1} ms (ratio {:.2}); listed {:.1} / {:.1} ms",
        predict / delay,
        figures[0].2,
        figures[1].2
    );
    assert!(
        predict < delay,
        "predicting ({predict:.1} ms) is not ahead of drawing a frame late ({delay:.1} ms)"
    );
    chromium.close().await;
    bridge.shutdown().await
}
