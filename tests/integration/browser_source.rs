//! The operator switches the source from the tablet: in one headless Chromium the dashboard's
//! Source panel is opened and "Replay crowd.take" pressed where the native layout says they are;
//! in another the stage, which drew the demo performers, draws the crowd's six.

use std::net::SocketAddr;
use std::time::Duration;

use egui_kittest::kittest::Queryable as _;
use integration_tests::chromium::Chromium;
use integration_tests::{
    api_state, connect_with_token, next_msg, spawn_bridge_with, temp_dir, test_output_dir,
};
use shared::source::SourceChoice;
use shared::{Role, ServerMsg};

use crate::browser::{decode, prerequisites};
use crate::dashboard_page;

const TABLET: egui::Vec2 = egui::vec2(1024.0, 768.0);

#[tokio::test]
async fn the_tablet_switches_the_stage_to_a_take() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("browser-source");
    std::fs::create_dir_all(data.join("takes"))?;
    bridge::take::write(
        &data.join("takes").join("crowd.take"),
        &bridge::source::demo::DemoScene::new(1).crowd_frames(900),
    )?;
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let base = format!("http://{addr}");

    let mut stage = Chromium::launch(&binary).await?;
    stage.navigate(&format!("{base}/")).await?;
    let demo_ids = stage
        .wait_for(
            "window.kehastusStage && kehastusStage.avatars >= 2 && kehastusStage.slotIds",
            Duration::from_secs(60),
        )
        .await?;

    let mut operator = dashboard_page::open_on_tablet(
        &binary,
        &format!("{base}/operator?token={token}"),
        TABLET,
        "kehastusOperator.statusReceived",
    )
    .await?;

    // Where the tab and the button are: the same dashboard, with the bridge's own status.
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let status = tokio::time::timeout(Duration::from_secs(10), async {
        loop {
            if let ServerMsg::Status(status) = next_msg(&mut ws).await? {
                return anyhow::Ok(status);
            }
        }
    })
    .await??;
    let mut layout = dashboard_page::layout(addr, TABLET, Some(status)).await?;
    let tab = layout.get_by_label("Source & REC").rect();
    layout.get_by_label("Source & REC").click();
    layout.run();
    let replay = layout.get_by_label("Replay crowd.take").rect();

    dashboard_page::click(&mut operator, tab.center()).await?;
    dashboard_page::click(&mut operator, replay.center()).await?;
    let shot = decode(&operator.screenshot().await?)?;
    shot.save(test_output_dir().join("operator-source-switched.png"))?;
    let source = api_state(addr).await?.source;
    assert!(
        matches!(&source, SourceChoice::Take { file, .. } if file == "crowd.take"),
        "the dashboard's click chose {source:?} (see operator-source-switched.png)"
    );

    // The stage draws the take's six performers, who are not the demo's.
    let crowd_ids = stage
        .wait_for(
            "kehastusStage.occupiedSlots === 6 && kehastusStage.avatars >= 5 && kehastusStage.slotIds",
            Duration::from_secs(40),
        )
        .await?;
    assert_ne!(
        crowd_ids, demo_ids,
        "the stage still shows the demo's performers"
    );
    let shot = decode(&stage.screenshot().await?)?;
    shot.save(test_output_dir().join("stage-source-switched.png"))?;
    println!("source switched from the tablet: stage ids {demo_ids} → {crowd_ids}");
    stage.close().await;
    operator.close().await;
    bridge.shutdown().await
}
