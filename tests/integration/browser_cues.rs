//! A show run from the cue list: two stage outputs open at once in headless Chromium (`/` and
//! `/?output=side`) each draw their own camera and background; GO clicked on the tablet's Cues
//! tab (where the native layout of the same dashboard puts it) changes the main output's
//! background, framing and slot 1's model within the cue's fade, and leaves the side output
//! as it was.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable as _;
use integration_tests::chromium::Chromium;
use integration_tests::{
    api_state, command, connect_with_token, spawn_bridge_with, temp_dir, test_output_dir, upload,
};
use serde_json::json;
use shared::Role;
use shared::avatar::mannequin::mannequin_glb;
use shared::cue::CueTarget;
use shared::look::{Background, FramingPreset, StageOutput};
use shared::show::Command;

use crate::browser::{count, decode, hue_distance, pixel_hue, prerequisites, screen_hue};
use crate::dashboard_page;

const PINK: [f32; 3] = [0.95, 0.25, 0.6];
const TABLET: egui::Vec2 = egui::vec2(1024.0, 768.0);
const DUSK: Background = Background {
    top: [30, 40, 90],
    bottom: [200, 120, 80],
};
const DAY: Background = Background {
    top: [120, 170, 230],
    bottom: [230, 228, 215],
};
/// Cue 2's fade, seconds: long enough to be seen half way on a loaded machine. The first
/// picture after the tablet's GO is asked 2.3 s after the click alone, 4.6 s in a full test run
/// (session 21): a 4 s fade was over by then.
const FADE_S: f32 = 8.0;

/// Whether the picture's top-left and bottom-left corners are `background`'s colours (within a
/// few steps: the page composites what the shader wrote).
fn shows_background(shot: &image::RgbaImage, background: Background) -> bool {
    let near =
        |p: &image::Rgba<u8>, c: [u8; 3]| p.0.iter().zip(c).all(|(a, b)| a.abs_diff(b) <= 12);
    let (_, height) = shot.dimensions();
    near(shot.get_pixel(3, 3), background.top)
        && near(shot.get_pixel(3, height - 4), background.bottom)
}

/// The rows the avatars' pixels span (anything far from the background's grey-blue).
fn pink_pixels(shot: &image::RgbaImage) -> usize {
    let target = screen_hue(PINK);
    count(shot, |p| {
        pixel_hue(p).is_some_and(|h| hue_distance(h, target) < 10.0)
    })
}

/// Pixels that are not the backdrop: a gradient is one colour across each row, so anything
/// off its row's left-edge colour by more than a few steps is drawn on top of it.
fn off_backdrop(shot: &image::RgbaImage) -> usize {
    let (width, height) = shot.dimensions();
    (0..height)
        .map(|y| {
            let edge = shot.get_pixel(2, y).0;
            (0..width)
                .filter(|&x| {
                    let p = shot.get_pixel(x, y).0;
                    p.iter().zip(edge).take(3).any(|(a, b)| a.abs_diff(b) > 12)
                })
                .count()
        })
        .sum()
}

/// Opens a stage page at `url` and waits until it draws with the bridge's show.
pub(crate) async fn open_stage(binary: &std::path::Path, url: &str) -> anyhow::Result<Chromium> {
    let mut stage = Chromium::launch(binary).await?;
    stage.navigate(url).await?;
    stage
        .wait_for(
            "window.kehastusStage && kehastusStage.framesDrawn > 20 && kehastusStage.showRevision >= 0",
            Duration::from_secs(60),
        )
        .await
        .map_err(|err| anyhow::anyhow!("{url} never drew: {err:#}\nconsole:\n{}", stage.console()))?;
    Ok(stage)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn go_on_the_tablet_runs_a_cue_on_one_output_and_not_the_other() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("browser-cues");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data.clone()).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let base = format!("http://{addr}");
    let (status, body) = upload(addr, "pink.glb", Some(&token), &mannequin_glb(PINK)).await?;
    anyhow::ensure!(status == 201, "upload: {status} {body}");

    // The show, as an operator builds it: a side output from above on a daylight backdrop;
    // cue 1 the plain stage, cue 2 ("Forest") pink on slot 1, a dusk gradient and the flat
    // framing on the main output.
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let side = StageOutput {
        framing: FramingPreset::High.framing(),
        background: DAY,
        ..StageOutput::named("side")
    };
    let ok = Ok(());
    assert_eq!(
        command(&mut ws, 1, Command::SetStageOutput(Box::new(side))).await?,
        ok
    );
    let show = api_state(addr).await?;
    let open = show.cue_of_now("Open", 0.0);
    let mut forest = show.cue_of_now("Forest", FADE_S);
    forest.slots[0].model = Some("pink.glb".to_owned());
    forest.outputs[0].background = DUSK;
    forest.outputs[0].framing = FramingPreset::Flat.framing();
    for (id, number, cue) in [(2, 1, open), (3, 2, forest)] {
        let store = Command::StoreCue {
            number,
            cue: Box::new(cue),
        };
        assert_eq!(command(&mut ws, id, store).await?, ok);
    }
    assert_eq!(
        command(&mut ws, 4, Command::Go(CueTarget::Number(1))).await?,
        ok
    );

    // Both outputs at once, each its own.
    let mut main = open_stage(&binary, &format!("{base}/")).await?;
    let mut side = open_stage(&binary, &format!("{base}/?output=side")).await?;
    assert_eq!(side.eval("kehastusStage.output").await?, json!("side"));
    assert_eq!(side.eval("kehastusStage.problems").await?, json!(""));
    let main_before = decode(&main.screenshot().await?)?;
    let side_before = decode(&side.screenshot().await?)?;
    main_before.save(test_output_dir().join("cues-main-before.png"))?;
    side_before.save(test_output_dir().join("cues-side-before.png"))?;
    assert!(
        shows_background(&side_before, DAY),
        "the side output is not on its daylight backdrop: {:?}",
        side_before.get_pixel(3, 3)
    );
    assert!(
        !shows_background(&main_before, DAY) && !shows_background(&main_before, DUSK),
        "the main output shows another output's background: {:?}",
        main_before.get_pixel(3, 3)
    );

    // GO on the tablet, where the native layout of the Cues tab puts it.
    let mut operator = dashboard_page::open_on_tablet(
        &binary,
        &format!("{base}/operator?token={token}"),
        TABLET,
        "kehastusOperator.showRevision >= 0 && kehastusOperator.status === 'connected'",
    )
    .await?;
    dashboard_page::repainted(&mut operator).await?;
    let mut layout = dashboard_page::layout(addr, TABLET, None).await?;
    let cues_tab = layout.get_by_label("Cues").rect();
    layout.get_by_label("Cues").click();
    layout.run();
    let go = layout.get_by_label("GO: 2 Forest").rect();
    dashboard_page::click(&mut operator, cues_tab.center()).await?;
    let clicked = Instant::now();
    dashboard_page::click(&mut operator, go.center()).await?;
    // The main output fades: while it says so, its background is between the two cues'.
    let fading = main
        .wait_for("kehastusStage.fading", Duration::from_secs_f32(FADE_S))
        .await;
    // A picture while the page still fades. On a loaded machine one screenshot can take
    // seconds, so pictures are asked for from the fade's start until one shows a blend or the
    // page says the fade is over; each one's timing goes in the message if none does.
    let mut shots = Vec::new();
    let mid_fade = loop {
        let asked = clicked.elapsed();
        let shot = decode(&main.screenshot().await?)?;
        let blended =
            !shows_background(&shot, DUSK) && !shows_background(&shot, Background::default());
        let still_fading = main.eval("kehastusStage.fading").await? == json!(true);
        shots.push(format!(
            "{:.2}–{:.2} s {:?}{}",
            asked.as_secs_f64(),
            clicked.elapsed().as_secs_f64(),
            shot.get_pixel(3, 3).0,
            if still_fading { " fading" } else { "" }
        ));
        if blended || !still_fading || clicked.elapsed() > Duration::from_secs_f32(FADE_S + 6.0) {
            break shot;
        }
    };
    mid_fade.save(test_output_dir().join("cues-main-fading.png"))?;
    let shot = decode(&operator.screenshot().await?)?;
    shot.save(test_output_dir().join("operator-cues.png"))?;

    // The show ran cue 2.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let show = api_state(addr).await?;
        if show.cues.current == Some(1) {
            break;
        }
        anyhow::ensure!(
            Instant::now() < deadline,
            "GO on the tablet did not run cue 2: the show is at {:?} (see operator-cues.png)",
            show.cues.current
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    // By the fade's end (with seconds for a loaded machine's compositor) the main output's
    // background is the dusk gradient.
    let after = loop {
        main.wait_for_growth("kehastusStage.framesDrawn", 2.0, Duration::from_secs(20))
            .await?;
        let shot = decode(&main.screenshot().await?)?;
        if shows_background(&shot, DUSK) {
            break shot;
        }
        anyhow::ensure!(
            clicked.elapsed() < Duration::from_secs_f32(FADE_S + 6.0),
            "the main output never reached cue 2's background: {:?}, {:?} after {:?}",
            shot.get_pixel(3, 3),
            shot.get_pixel(3, shot.height() - 4),
            clicked.elapsed()
        );
    };
    let reached = clicked.elapsed();
    after.save(test_output_dir().join("cues-main-after.png"))?;
    fading.map_err(|err| anyhow::anyhow!("the main output never said it was fading: {err:#}"))?;
    assert!(
        !shows_background(&mid_fade, DUSK) && !shows_background(&mid_fade, Background::default()),
        "mid-fade the main output showed one cue's background, not a blend: {:?} \
         (pictures after GO: {})",
        mid_fade.get_pixel(3, 3),
        shots.join(", ")
    );
    // Slot 1's model and the flat framing: pink avatars where there were none.
    let shown = "kehastusStage.slotModels.startsWith('pink.glb,') \
                 && kehastusStage.drawnSlots.split(',').includes('0')";
    main.wait_for(shown, Duration::from_secs(40)).await?;
    let deadline = Instant::now() + Duration::from_secs(20);
    let (pink, pink_shot) = loop {
        let shot = decode(&main.screenshot().await?)?;
        let pink = pink_pixels(&shot);
        if pink > 200 || Instant::now() >= deadline {
            shot.save(test_output_dir().join("cues-main-pink.png"))?;
            break (pink, shot);
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    assert!(pink > 200, "slot 1 is not pink after cue 2: {pink} pixels");
    assert!(pink_pixels(&main_before) < 50, "pink before cue 2");
    // The side output kept its own look.
    let side_after = decode(&side.screenshot().await?)?;
    side_after.save(test_output_dir().join("cues-side-after.png"))?;
    assert!(
        shows_background(&side_after, DAY),
        "the side output changed with cue 2"
    );
    // Blackout, tapped on the tablet where its layout puts it: no avatar on the stage within
    // its 1 s fade (a loaded machine gets 5 s); tapped again, the pink avatars are back.
    let layout = dashboard_page::layout(addr, TABLET, None).await?;
    let blackout = layout.get_by_label("Blackout").rect();
    let revision = operator.eval("kehastusOperator.showRevision").await?;
    let tapped = Instant::now();
    dashboard_page::click(&mut operator, blackout.center()).await?;
    main.wait_for("kehastusStage.drawnSlots === ''", Duration::from_secs(6))
        .await
        .map_err(|err| anyhow::anyhow!("the stage still draws after the blackout: {err:#}"))?;
    let dark_after = tapped.elapsed();
    let dark = decode(&main.screenshot().await?)?;
    dark.save(test_output_dir().join("cues-main-blackout.png"))?;
    let shown_before = off_backdrop(&pink_shot);
    assert!(
        shown_before > 1000,
        "{shown_before} pixels drawn over the backdrop before"
    );
    assert_eq!(
        off_backdrop(&dark),
        0,
        "something drawn on stage in the blackout"
    );
    assert!(
        shows_background(&dark, DUSK),
        "a blackout keeps the backdrop"
    );
    assert!(
        api_state(addr).await?.blackout,
        "the show keeps the blackout"
    );
    // The tablet has the dark show (its button now says so) before it is tapped again.
    operator
        .wait_for(
            &format!("kehastusOperator.showRevision > {revision}"),
            Duration::from_secs(6),
        )
        .await?;
    dashboard_page::repainted(&mut operator).await?;
    let layout = dashboard_page::layout(addr, TABLET, None).await?;
    let back = layout.get_by_label("Bring them back").rect();
    dashboard_page::click(&mut operator, back.center()).await?;
    // Back as they were: whoever is on stage now (the demo's performers come and go).
    main.wait_for("kehastusStage.drawnSlots !== ''", Duration::from_secs(6))
        .await?;
    let deadline = Instant::now() + Duration::from_secs(10);
    let drawn_back = loop {
        let drawn = off_backdrop(&decode(&main.screenshot().await?)?);
        if drawn > 1000 || Instant::now() >= deadline {
            break drawn;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    assert!(
        drawn_back > 1000,
        "nobody back after the blackout: {drawn_back} pixels"
    );
    assert!(!api_state(addr).await?.blackout);
    println!(
        "blackout tapped on the tablet: the stage drew no avatar {:.2} s later, back after a \
         second tap",
        dark_after.as_secs_f64()
    );
    // A projector page opened now, mid-show, shows cue 2 at once: it does not fade to it.
    main.navigate(&format!("{base}/")).await?;
    main.wait_for(
        "window.kehastusStage && kehastusStage.framesDrawn > 5 && kehastusStage.showRevision >= 0",
        Duration::from_secs(60),
    )
    .await?;
    let reopened = decode(&main.screenshot().await?)?;
    assert_eq!(main.eval("kehastusStage.fading").await?, json!(false));
    assert!(
        shows_background(&reopened, DUSK),
        "a page opened after the GO faded to the look instead of showing it: {:?}",
        reopened.get_pixel(3, 3)
    );
    println!(
        "cue 2 ({FADE_S} s fade) on the main output's pixels {:.2} s after GO on the tablet; \
         pictures during the fade: {}",
        reached.as_secs_f64(),
        shots.join(", ")
    );
    main.close().await;
    side.close().await;
    operator.close().await;
    Ok(())
}
