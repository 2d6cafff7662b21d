//! A set on the stage in headless Chromium: the new show's sets folder holds the built-in
//! studio, an upload adds a set and junk is refused with a reason; chosen for the main output
//! (the command the Look tab's button sends), the stage draws it; damaged on disk mid-show, the
//! bridge lists why, the stage draws without it and says so — on the page, in what it reports
//! to the bridge (the dashboard's client list) — and the tablet's Look tab says so too. Then a
//! slot's model changed live crossfades into the new one instead of popping.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable as _;
use integration_tests::{
    api_state, command, connect_with_token, spawn_bridge_with, temp_dir, test_output_dir, upload_to,
};
use serde_json::json;
use shared::Role;
use shared::avatar::mannequin::mannequin_glb;
use shared::avatar::studio_set::{STUDIO_SET_NAME, studio_set_glb};
use shared::look::{MAIN_OUTPUT, StageOutput};
use shared::show::Command;

use crate::browser::{decode, prerequisites};
use crate::browser_cues::open_stage;
use crate::dashboard_page;

/// The share of pixels that differ clearly between two pictures of the same size.
fn differing_share(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let differing = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).take(3).any(|(x, y)| x.abs_diff(y) > 30))
        .count();
    differing as f64 / f64::from(a.width() * a.height())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_set_is_drawn_and_a_damaged_one_falls_back_with_a_sentence() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("browser-sets");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data.clone()).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let base = format!("http://{addr}");

    // The studio set is there from the start (the folder is scanned beside the start).
    let deadline = Instant::now() + Duration::from_secs(10);
    let studio = loop {
        let show = api_state(addr).await?;
        if let Some(studio) = show.sets.iter().find(|s| s.name == STUDIO_SET_NAME) {
            break studio.clone();
        }
        anyhow::ensure!(Instant::now() < deadline, "no studio set: {:?}", show.sets);
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert!(
        studio.problem.is_none() && studio.triangles > 50,
        "{studio:?}"
    );
    let (status, body) = upload_to(
        addr,
        "sets",
        "man.glb",
        Some(&token),
        &mannequin_glb([0.5; 3]),
    )
    .await?;
    assert_eq!(status, 201, "{body}");
    let (status, body) = upload_to(addr, "sets", "junk.glb", Some(&token), b"not a scene").await?;
    assert!(
        status == 422 && body.contains("junk.glb was refused"),
        "{status} {body}"
    );
    let (status, _) = upload_to(addr, "sets", "man.glb", None, b"x").await?;
    assert_eq!(status, 401, "an upload without the token");
    let listed: Vec<String> = api_state(addr)
        .await?
        .sets
        .into_iter()
        .map(|s| s.name)
        .collect();
    assert_eq!(listed, ["man.glb", STUDIO_SET_NAME], "junk was kept");

    let mut stage = open_stage(&binary, &format!("{base}/")).await?;
    assert_eq!(stage.eval("kehastusStage.set").await?, json!(""));
    let bare = decode(&stage.screenshot().await?)?;

    // The Look tab's "studio.glb" button: the main output with the set.
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let dressed_output = StageOutput {
        set: Some(STUDIO_SET_NAME.to_owned()),
        ..StageOutput::named(MAIN_OUTPUT)
    };
    let chosen = Instant::now();
    assert_eq!(
        command(
            &mut ws,
            1,
            Command::SetStageOutput(Box::new(dressed_output))
        )
        .await?,
        Ok(())
    );
    stage
        .wait_for(
            "kehastusStage.set === 'studio.glb'",
            Duration::from_secs(30),
        )
        .await
        .map_err(|err| anyhow::anyhow!("the set was never drawn: {err:#}\n{}", stage.console()))?;
    let drawn_after = chosen.elapsed();
    stage
        .wait_for_growth("kehastusStage.framesDrawn", 2.0, Duration::from_secs(20))
        .await?;
    let dressed = decode(&stage.screenshot().await?)?;
    dressed.save(test_output_dir().join("set-dressed.png"))?;
    let dressed_share = differing_share(&bare, &dressed);
    assert!(
        dressed_share > 0.3,
        "the set changed only {:.0} % of the stage",
        dressed_share * 100.0
    );
    assert_eq!(stage.eval("kehastusStage.problems").await?, json!(""));

    // Damaged on disk mid-show (a copy cut short): listed with its problem within a rescan.
    let cut = studio_set_glb();
    std::fs::write(
        data.join("sets").join(STUDIO_SET_NAME),
        &cut[..cut.len() / 2],
    )?;
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let show = api_state(addr).await?;
        let listed = show.sets.iter().find(|s| s.name == STUDIO_SET_NAME);
        if listed.is_some_and(|s| s.problem.is_some()) {
            break;
        }
        anyhow::ensure!(
            Instant::now() < deadline,
            "the damage was never found: {listed:?}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let sentence = "The set studio.glb cannot be shown (";
    stage
        .wait_for(
            &format!("kehastusStage.set === '' && kehastusStage.problems.includes({sentence:?})"),
            Duration::from_secs(20),
        )
        .await
        .map_err(|err| {
            anyhow::anyhow!("the stage never fell back: {err:#}\n{}", stage.console())
        })?;
    let problems = stage.eval("kehastusStage.problems").await?;
    stage
        .wait_for_growth("kehastusStage.framesDrawn", 2.0, Duration::from_secs(20))
        .await?;
    let fallen = decode(&stage.screenshot().await?)?;
    fallen.save(test_output_dir().join("set-fallen-back.png"))?;
    let fallen_share = differing_share(&bare, &fallen);
    assert!(
        fallen_share * 4.0 < dressed_share,
        "without its set the stage still differs from the bare one in {:.0} % of it",
        fallen_share * 100.0
    );

    // The stage tells the bridge, so the dashboard's client list (the token's) shows the
    // sentence.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let told = match integration_tests::next_msg(&mut ws).await? {
            shared::ServerMsg::Status(status) => status.clients.iter().any(|c| {
                c.stats
                    .iter()
                    .flat_map(|s| &s.problems)
                    .any(|p| p.contains(sentence))
            }),
            _ => false,
        };
        if told {
            break;
        }
        anyhow::ensure!(Instant::now() < deadline, "the bridge never heard");
    }
    // And the tablet's Look tab, drawn from the bridge's show.
    let mut layout = dashboard_page::layout(addr, egui::vec2(1024.0, 1400.0), None).await?;
    layout.get_by_label("Look").click();
    layout.run();
    layout.get_by_label_contains("The set studio.glb cannot be shown (");
    // A slot's model changed live dissolves into the new one instead of popping.
    let (status, body) = integration_tests::upload(
        addr,
        "pink.glb",
        Some(&token),
        &mannequin_glb([0.95, 0.25, 0.6]),
    )
    .await?;
    assert_eq!(status, 201, "{body}");
    let picked = Instant::now();
    let set_model = Command::SetModel {
        slot: 0,
        model: Some("pink.glb".to_owned()),
    };
    assert_eq!(command(&mut ws, 2, set_model).await?, Ok(()));
    stage
        .wait_for("kehastusStage.crossfades >= 1", Duration::from_secs(30))
        .await
        .map_err(|err| anyhow::anyhow!("no crossfade: {err:#}\n{}", stage.console()))?;
    let began = picked.elapsed();
    stage
        .wait_for(
            "kehastusStage.crossfades === 0 && kehastusStage.slotModels.startsWith('pink.glb,')",
            Duration::from_secs(10),
        )
        .await?;
    let crossfade = picked.elapsed() - began;
    // The fade lasts 1 s on the page's clock. Seen from here, through polls 200 ms apart into
    // a page that may be busy uploading the new model, its start can be seen late (0.45 s of
    // it were seen in a loaded run of the whole suite, 0.83 s alone); a pop is seen for at most
    // one poll.
    assert!(
        crossfade >= Duration::from_millis(300),
        "the crossfade took {crossfade:?}: a pop"
    );
    println!(
        "live model change: crossfade from {:.2} s after the command, for {:.2} s",
        began.as_secs_f64(),
        crossfade.as_secs_f64()
    );
    println!(
        "set: drawn {:.2} s after it was chosen, {:.0} % of the stage changed; damaged, the stage \
         differs from the bare one in {:.0} % and says: {problems}",
        drawn_after.as_secs_f64(),
        dressed_share * 100.0,
        fallen_share * 100.0
    );
    stage.close().await;
    Ok(())
}
