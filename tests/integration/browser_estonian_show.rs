//! The tablet safe to run a show from, in Estonian, as issue 29 says it is done: on an iPad in
//! headless Chromium, with the dashboard in Estonian, the operator locks the setup for the show,
//! runs the five-cue show with GO, recovers from a wrong tap (an avatar hidden mid-show) with
//! one Undo, gets the bridge's refusal of an Undo too far said in Estonian with nothing
//! changed, and blacks the stage out in one tap and brings it back. Every tap lands where the
//! native layout of the same dashboard in Estonian puts its control.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable as _;
use integration_tests::chromium::Chromium;
use integration_tests::{api_state, spawn_bridge_with, temp_dir, test_output_dir};
use shared::show::ShowState;
use shared::show_mode::ShowMode;
use web::operator::Panel;
use web::texts::{Language, Page, Texts};

use crate::browser::{decode, prerequisites};
use crate::browser_cues::open_stage;
use crate::browser_five_cues::{CUES, build_five_cues};
use crate::dashboard_page;

const TABLET: egui::Vec2 = egui::vec2(1024.0, 768.0);

fn estonian() -> Texts {
    Texts::new(Page::Dashboard, Language::Estonian)
}

/// Taps the control labelled `label` (on `panel`, opened first in the layout as on the page),
/// where the Estonian layout of the bridge's show now puts it.
async fn tap(
    operator: &mut Chromium,
    addr: SocketAddr,
    panel: Option<Panel>,
    label: &str,
) -> anyhow::Result<()> {
    dashboard_page::repainted(operator).await?;
    let mut layout = dashboard_page::layout_in(addr, TABLET, None, estonian()).await?;
    if let Some(panel) = panel {
        // The tab, on the page as in the layout.
        let name = panel.label(&estonian());
        let tab = layout.get_by_label(&name);
        let at = tab.rect().center();
        tab.click();
        layout.run();
        dashboard_page::click(operator, at).await?;
        let opened = operator
            .wait_for(
                &format!("kehastusOperator.panel === '{panel:?}'"),
                Duration::from_secs(10),
            )
            .await;
        if let Err(err) = opened {
            shoot(operator, "not-opened").await?;
            anyhow::bail!("{name} at {at:?} did not open: {err:#}");
        }
    }
    let at = layout
        .get_all_by_label(label)
        .next()
        .ok_or_else(|| anyhow::anyhow!("no {label:?} on the Estonian tablet"))?
        .rect()
        .center();
    dashboard_page::click(operator, at).await
}

/// Waits until the bridge's show is as `done` says (within 10 s).
async fn until(
    addr: SocketAddr,
    what: &str,
    done: impl Fn(&ShowState) -> bool,
) -> anyhow::Result<ShowState> {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let show = api_state(addr).await?;
        if done(&show) {
            return Ok(show);
        }
        anyhow::ensure!(Instant::now() < deadline, "{what}: not so after 10 s");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// What the cue look puts on stage: slot 1's model, every output's look.
fn look(show: &ShowState) -> (Option<String>, Vec<shared::look::StageOutput>) {
    (
        show.slots[0].model.clone(),
        show.stage_outputs.all().to_vec(),
    )
}

/// GO `number` tapped on the Cues tab, on the button that names it; how long until the
/// bridge ran it goes in `took`.
async fn go(
    operator: &mut Chromium,
    addr: SocketAddr,
    number: usize,
    took: &mut Vec<String>,
) -> anyhow::Result<()> {
    let tapped = Instant::now();
    let label = format!("GO: {number} {}", CUES[number - 1].name);
    tap(operator, addr, Some(Panel::Cues), &label).await?;
    until(addr, &format!("GO {number}"), |s| {
        s.cues.current == u16::try_from(number - 1).ok()
    })
    .await?;
    took.push(format!("{number} {:.2} s", tapped.elapsed().as_secs_f64()));
    Ok(())
}

async fn shoot(operator: &mut Chromium, name: &str) -> anyhow::Result<()> {
    let shot = decode(&operator.screenshot().await?)?;
    shot.save(test_output_dir().join(format!("show-et-{name}.png")))?;
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_five_cue_show_runs_from_the_tablet_in_estonian_with_one_undo_and_a_blackout()
-> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("browser-estonian-show");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    build_five_cues(addr, &token).await?;
    let url = format!("http://{addr}/operator?token={token}&lang=et");
    let mut operator =
        dashboard_page::open_on_tablet(&binary, &url, TABLET, "kehastusOperator.language === 'et'")
            .await?;
    let mut stage = open_stage(&binary, &format!("http://{addr}/")).await?;

    // Locked for the show in one tap.
    tap(&mut operator, addr, None, "Lukusta").await?;
    until(addr, "locked", |s| s.mode == ShowMode::Show).await?;

    // GO through the list on the Cues tab, each GO on the button that names the next cue.
    let mut took = Vec::new();
    for number in 1..=3 {
        go(&mut operator, addr, number, &mut took).await?;
    }
    shoot(&mut operator, "cue-3").await?;

    // A wrong tap mid-show: slot 1's avatar hidden on the Slots tab.
    let before = api_state(addr).await?;
    assert_eq!(before.slots[0].model.as_deref(), CUES[2].slot_1);
    tap(&mut operator, addr, Some(Panel::Slots), "Peida avatar").await?;
    until(addr, "slot 1 hidden", |s| !s.slots[0].visible).await?;
    // One Undo: shown again, and cue 3's look is still what is on stage.
    tap(&mut operator, addr, None, "Võta tagasi").await?;
    let undone = until(addr, "slot 1 shown again", |s| s.slots[0].visible).await?;
    assert_eq!(look(&undone), look(&before), "Undo changed cue 3's look");
    assert_eq!(undone.cues.current, Some(2));
    assert_eq!(undone.mode, ShowMode::Show);
    shoot(&mut operator, "undone").await?;

    // One Undo too far would undo the setup (the cues' building) the show locked: the bridge
    // refuses it, the tablet says so in Estonian, and nothing changes.
    let revision = undone.revision;
    tap(&mut operator, addr, None, "Võta tagasi").await?;
    operator
        .wait_for(
            "kehastusOperator.noticeWords.includes('muudaks seadistust')",
            Duration::from_secs(10),
        )
        .await
        .map_err(|err| anyhow::anyhow!("no Estonian refusal on the tablet: {err:#}"))?;
    let words = operator.eval("kehastusOperator.noticeWords").await?;
    let english = operator.eval("kehastusOperator.notice").await?;
    shoot(&mut operator, "refused").await?;
    let after = api_state(addr).await?;
    assert_eq!(after.revision, revision, "a refused Undo changed the show");
    assert_eq!(look(&after), look(&before));
    assert!(
        english
            .as_str()
            .is_some_and(|e| e.contains("would change the setup")),
        "{english}"
    );

    // The refusal stands at the panel's foot for a while: the tabs and GO stay in reach.
    for number in 4..=5 {
        go(&mut operator, addr, number, &mut took).await?;
    }

    // Blackout in one tap: nobody on stage; one more tap brings them back.
    tap(&mut operator, addr, None, "Pimendus").await?;
    until(addr, "black", |s| s.blackout).await?;
    stage
        .wait_for("kehastusStage.drawnSlots === ''", Duration::from_secs(6))
        .await
        .map_err(|err| anyhow::anyhow!("the stage still draws after the blackout: {err:#}"))?;
    shoot(&mut operator, "blackout").await?;
    tap(&mut operator, addr, None, "Too tagasi").await?;
    until(addr, "back", |s| !s.blackout).await?;
    stage
        .wait_for("kehastusStage.drawnSlots !== ''", Duration::from_secs(10))
        .await?;
    let end = api_state(addr).await?;
    assert_eq!(end.cues.current, Some(4));
    assert_eq!(end.mode, ShowMode::Show);
    println!(
        "the five-cue show in Estonian on the tablet: GO to the bridge {}; the Undo too far \
         said {words}",
        took.join(", ")
    );
    stage.close().await;
    operator.close().await;
    bridge.shutdown().await
}
