//! Projection from the tablet to the projector, in Chromium: a test pattern set for output
//! `side` shows on side's stage page and not on main's; on the Projection tab of a dashboard
//! (a 1024×768 tablet) the operator drags side's top-left corner, and side's stage page draws
//! through the projection within the next frames: its screenshot goes black where the picture
//! moved away from the corner. Where the handle is comes from the dashboard laid out natively
//! at the same size (egui draws into a canvas; there is no DOM to drag).

use std::net::SocketAddr;
use std::time::Duration;

use egui_kittest::kittest::Queryable as _;
use integration_tests::chromium::Chromium;
use integration_tests::{
    api_state, command, connect_with_token, spawn_bridge_with, temp_dir, test_output_dir,
};
use serde_json::json;
use shared::Role;
use shared::look::{MAIN_OUTPUT, StageOutput};
use shared::projection::TestPattern;
use shared::show::Command;

use crate::browser::{decode, prerequisites};
use crate::dashboard_page;

const TABLET: egui::Vec2 = egui::vec2(1024.0, 768.0);

/// The stage page of `output`, drawing.
async fn open_stage(
    binary: &std::path::Path,
    base: &str,
    output: &str,
) -> anyhow::Result<Chromium> {
    let mut stage = Chromium::launch(binary).await?;
    stage.navigate(&format!("{base}/?output={output}")).await?;
    stage
        .wait_for(
            &format!(
                "window.kehastusStage && kehastusStage.output === '{output}' \
                 && kehastusStage.framesDrawn > 5 && kehastusStage.showRevision >= 0"
            ),
            Duration::from_secs(60),
        )
        .await
        .map_err(|err| anyhow::anyhow!("{output} never drew: {err:#}\n{}", stage.console()))?;
    Ok(stage)
}

/// The share of the screenshot's rows whose middle column is white: the grid pattern's centre
/// line.
fn centre_line_white(shot: &image::RgbaImage) -> f64 {
    let x = shot.width() / 2;
    let white = (0..shot.height())
        .filter(|y| {
            // The line is a few pixels wide; any of the middle three will do.
            (x.saturating_sub(1)..=x + 1)
                .any(|x| shot.get_pixel(x, *y).0[..3].iter().all(|c| *c > 230))
        })
        .count();
    white as f64 / f64::from(shot.height())
}

#[tokio::test]
async fn a_corner_dragged_on_the_tablet_moves_the_stage_and_a_pattern_shows_on_its_output_only()
-> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("browser-projection");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let base = format!("http://{addr}");
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let side = StageOutput::named("side");
    assert_eq!(
        command(&mut ws, 1, Command::SetStageOutput(Box::new(side.clone()))).await?,
        Ok(())
    );
    let mut main_stage = open_stage(&binary, &base, MAIN_OUTPUT).await?;
    let mut side_stage = open_stage(&binary, &base, "side").await?;

    // A pattern on side: side's page shows it, main's does not.
    let grid = StageOutput {
        test_pattern: Some(TestPattern::Grid),
        ..side.clone()
    };
    assert_eq!(
        command(&mut ws, 2, Command::SetStageOutput(Box::new(grid))).await?,
        Ok(())
    );
    side_stage
        .wait_for(
            "kehastusStage.testPattern === 'grid' && kehastusStage.mapped",
            Duration::from_secs(10),
        )
        .await?;
    let shown = decode(&side_stage.screenshot().await?)?;
    shown.save(test_output_dir().join("projection-side-grid.png"))?;
    assert!(
        centre_line_white(&shown) > 0.6,
        "the grid's centre line is on side's screen ({:.2} of its rows)",
        centre_line_white(&shown)
    );
    let main_figures = main_stage
        .eval("[kehastusStage.testPattern, kehastusStage.mapped]")
        .await?;
    assert_eq!(main_figures, json!([null, false]), "main shows no pattern");
    let main_shot = decode(&main_stage.screenshot().await?)?;
    assert!(centre_line_white(&main_shot) < 0.2, "no grid on main");
    assert_eq!(
        command(&mut ws, 3, Command::SetStageOutput(Box::new(side.clone()))).await?,
        Ok(())
    );
    side_stage
        .wait_for(
            "kehastusStage.testPattern === null && !kehastusStage.mapped",
            Duration::from_secs(10),
        )
        .await?;
    // The stage's own dark blue fills the corner before the drag.
    let before = decode(&side_stage.screenshot().await?)?;
    let corner = |shot: &image::RgbaImage| shot.get_pixel(4, 4).0;
    assert!(
        corner(&before)[2] > 10,
        "the background in the corner: {:?}",
        corner(&before)
    );

    // The tablet: the Projection tab, output side, its top-left corner dragged in.
    let mut operator = dashboard_page::open_on_tablet(
        &binary,
        &format!("{base}/operator?token={token}"),
        TABLET,
        "kehastusOperator.showRevision >= 0 && kehastusOperator.status === 'connected'",
    )
    .await?;
    dashboard_page::repainted(&mut operator).await?;
    let mut layout = dashboard_page::layout(addr, TABLET, None).await?;
    let tab = layout.get_by_label("Projection").rect();
    layout.get_by_label("Projection").click();
    layout.run();
    // The output chooser is the tab's first row: the lowest "side" on the screen is it (the
    // status bar above may name the output too).
    let side_choice = layout
        .get_all_by_label("side")
        .map(|n| n.rect())
        .max_by(|a, b| a.min.y.total_cmp(&b.min.y))
        .ok_or_else(|| anyhow::anyhow!("no output side on the Projection tab"))?;
    if let Some(choice) = layout
        .get_all_by_label("side")
        .max_by(|a, b| a.rect().min.y.total_cmp(&b.rect().min.y))
    {
        choice.click();
    }
    layout.run();
    let handle = layout.get_by_label("Top-left corner").rect().center();
    dashboard_page::click(&mut operator, tab.center()).await?;
    dashboard_page::click(&mut operator, side_choice.center()).await?;

    let mouse = |kind: &str, at: egui::Pos2, buttons: u32| json!({"type": kind, "x": at.x, "y": at.y, "button": "left", "buttons": buttons, "clickCount": 1});
    operator
        .call("Input.dispatchMouseEvent", mouse("mouseMoved", handle, 0))
        .await?;
    dashboard_page::repainted(&mut operator).await?;
    operator
        .call("Input.dispatchMouseEvent", mouse("mousePressed", handle, 1))
        .await?;
    dashboard_page::repainted(&mut operator).await?;
    let to = handle + egui::vec2(120.0, 60.0);
    for step in 1..=6 {
        let at = handle + (to - handle) * (step as f32 / 6.0);
        operator
            .call("Input.dispatchMouseEvent", mouse("mouseMoved", at, 1))
            .await?;
        dashboard_page::repainted(&mut operator).await?;
    }
    operator
        .call("Input.dispatchMouseEvent", mouse("mouseReleased", to, 0))
        .await?;
    dashboard_page::repainted(&mut operator).await?;
    decode(&operator.screenshot().await?)?.save(test_output_dir().join("projection-tablet.png"))?;

    // The bridge has the moved corner, and side's stage draws through it.
    let show = api_state(addr).await?;
    let moved = show
        .stage_outputs
        .get("side")
        .map(|o| o.projection.pin.corners[0])
        .ok_or_else(|| anyhow::anyhow!("side is gone"))?;
    assert!(
        moved[0] > 0.05 && moved[1] > 0.03,
        "the corner moved in: {moved:?}"
    );
    side_stage
        .wait_for("kehastusStage.mapped", Duration::from_secs(10))
        .await
        .map_err(|err| anyhow::anyhow!("side never drew the projection: {err:#}"))?;
    let after = decode(&side_stage.screenshot().await?)?;
    after.save(test_output_dir().join("projection-side-pinned.png"))?;
    assert_eq!(
        corner(&after)[..3],
        [0, 0, 0],
        "black where the picture left the corner"
    );
    // Main is untouched.
    let main_figures = main_stage.eval("kehastusStage.mapped").await?;
    assert_eq!(main_figures, json!(false));
    drop(ws);
    bridge.shutdown().await
}
