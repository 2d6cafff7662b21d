//! The show, end to end: an operator builds five cues (different models, a set, two
//! framings, two outputs) by changing the look and storing it, as the tablet does; the bridge
//! restarts; two stage pages (`/` and `/?output=side`) open on the restarted bridge and every
//! GO through the list shows each cue's set, slot 1's model, framing and background on the
//! output it names, and leaves the other as the cue says.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use integration_tests::chromium::Chromium;
use integration_tests::{
    Ws, api_state, command, connect_with_token, spawn_bridge_with, temp_dir, upload, upload_to,
};
use serde_json::json;
use shared::Role;
use shared::avatar::mannequin::mannequin_glb;
use shared::avatar::studio_set::STUDIO_SET_NAME;
use shared::cue::CueTarget;
use shared::look::{Background, FramingPreset, MAIN_OUTPUT, StageOutput};
use shared::show::Command;

use crate::browser::prerequisites;
use crate::browser_cues::open_stage;

const DUSK: Background = Background {
    top: [30, 40, 90],
    bottom: [200, 120, 80],
};

/// What each cue shows: name, fade, the main output's set and framing, its background's top,
/// slot 1's model, the side output's set.
pub(crate) struct Planned {
    pub(crate) name: &'static str,
    fade_s: f32,
    main_set: Option<&'static str>,
    framing: FramingPreset,
    background: Background,
    pub(crate) slot_1: Option<&'static str>,
    side_set: Option<&'static str>,
}

pub(crate) const CUES: [Planned; 5] = [
    Planned {
        name: "Open",
        fade_s: 0.0,
        main_set: None,
        framing: FramingPreset::Front,
        background: Background {
            top: [13, 16, 29],
            bottom: [13, 16, 29],
        },
        slot_1: None,
        side_set: None,
    },
    Planned {
        name: "Studio",
        fade_s: 1.0,
        main_set: Some(STUDIO_SET_NAME),
        framing: FramingPreset::Front,
        background: Background {
            top: [13, 16, 29],
            bottom: [13, 16, 29],
        },
        slot_1: Some("pink.glb"),
        side_set: None,
    },
    Planned {
        name: "Wide",
        fade_s: 1.0,
        main_set: Some(STUDIO_SET_NAME),
        framing: FramingPreset::Wide,
        background: DUSK,
        slot_1: Some("pink.glb"),
        side_set: Some(STUDIO_SET_NAME),
    },
    Planned {
        name: "Statue",
        fade_s: 0.5,
        main_set: Some("statue.glb"),
        framing: FramingPreset::Flat,
        background: DUSK,
        slot_1: Some("teal.glb"),
        side_set: Some(STUDIO_SET_NAME),
    },
    Planned {
        name: "Bows",
        fade_s: 1.0,
        main_set: None,
        framing: FramingPreset::Front,
        background: Background {
            top: [0, 0, 0],
            bottom: [0, 0, 0],
        },
        slot_1: None,
        side_set: None,
    },
];

pub(crate) async fn ok(ws: &mut Ws, id: &mut u32, c: Command) -> anyhow::Result<()> {
    *id += 1;
    command(ws, *id, c.clone())
        .await?
        .map_err(|e| anyhow::anyhow!("{c:?} refused: {e}"))
}

/// What a page says it draws: its set, slot 1's model, its projection and background.
async fn shown(page: &mut Chromium) -> anyhow::Result<serde_json::Value> {
    page.eval(
        "[kehastusStage.set, kehastusStage.slotModels.split(',')[0], kehastusStage.projection, \
         kehastusStage.background.split(',').slice(0, 3).map(c => Number(c).toFixed(4)), \
         kehastusStage.fading]",
    )
    .await
}

/// The five cues on the bridge at `addr`, built as on the tablet (change the look,
/// store it as the next cue) with the models and the set they use uploaded; the ids used.
pub(crate) async fn build_five_cues(addr: SocketAddr, token: &str) -> anyhow::Result<u32> {
    for (name, color) in [
        ("pink.glb", [0.95, 0.25, 0.6]),
        ("teal.glb", [0.1, 0.7, 0.7]),
    ] {
        let (status, body) = upload(addr, name, Some(token), &mannequin_glb(color)).await?;
        anyhow::ensure!(status == 201, "{name}: {status} {body}");
    }
    let statue = mannequin_glb([0.2, 0.5, 0.2]);
    let (status, body) = upload_to(addr, "sets", "statue.glb", Some(token), &statue).await?;
    anyhow::ensure!(status == 201, "statue.glb: {status} {body}");
    let deadline = Instant::now() + Duration::from_secs(10);
    while !api_state(addr)
        .await?
        .sets
        .iter()
        .any(|s| s.name == STUDIO_SET_NAME)
    {
        anyhow::ensure!(Instant::now() < deadline, "no studio set");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    // Built as on the tablet: change the look, store it as the next cue.
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(token)).await?;
    let mut id = 0;
    let side_framing = FramingPreset::High.framing();
    for (number, cue) in (1..).zip(&CUES) {
        let main = StageOutput {
            framing: cue.framing.framing(),
            background: cue.background,
            set: cue.main_set.map(str::to_owned),
            ..StageOutput::named(MAIN_OUTPUT)
        };
        let side = StageOutput {
            framing: side_framing,
            set: cue.side_set.map(str::to_owned),
            ..StageOutput::named("side")
        };
        ok(&mut ws, &mut id, Command::SetStageOutput(Box::new(main))).await?;
        ok(&mut ws, &mut id, Command::SetStageOutput(Box::new(side))).await?;
        let model = Command::SetModel {
            slot: 0,
            model: cue.slot_1.map(str::to_owned),
        };
        ok(&mut ws, &mut id, model).await?;
        let look = api_state(addr).await?.cue_of_now(cue.name, cue.fade_s);
        let store = Command::StoreCue {
            number,
            cue: Box::new(look),
        };
        ok(&mut ws, &mut id, store).await?;
    }
    Ok(id)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn five_cues_built_survive_a_restart_and_run_on_two_outputs() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let data = temp_dir("five-cues");
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data.clone()).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let mut id = build_five_cues(addr, &token).await?;
    let before = api_state(addr).await?;
    bridge.shutdown().await?;

    // The restarted bridge has the show as it was stored.
    let bridge = spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), data).await?;
    let addr = bridge.local_addr();
    let after = api_state(addr).await?;
    assert_eq!(after.cues, before.cues, "the cues came back changed");
    assert_eq!(after.stage_outputs, before.stage_outputs);
    let names: Vec<&str> = after.cues.cues.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Open", "Studio", "Wide", "Statue", "Bows"]);
    let base = format!("http://{addr}");
    let mut main = open_stage(&binary, &format!("{base}/")).await?;
    let mut side = open_stage(&binary, &format!("{base}/?output=side")).await?;

    // GO through the list: each cue on each output within its fade (and a loaded machine's
    // seconds to fetch a model or a set the first time).
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    // As the page says it, to four places (as a string: 0 and 0.0 are one number, not one JSON).
    let linear = |c: u8| format!("{:.4}", f64::from(shared::look::linear_from_srgb(c)));
    let mut took = Vec::new();
    for cue in &CUES {
        let started = Instant::now();
        ok(&mut ws, &mut id, Command::Go(CueTarget::Next)).await?;
        let projection = if cue.framing == FramingPreset::Flat {
            "orthographic"
        } else {
            "perspective"
        };
        let want_main = json!([
            cue.main_set.unwrap_or(""),
            cue.slot_1.unwrap_or("default"),
            projection,
            cue.background.top.map(linear),
            false
        ]);
        let want_side = json!(cue.side_set.unwrap_or(""));
        let deadline = started + Duration::from_secs_f32(cue.fade_s + 20.0);
        loop {
            let on_main = shown(&mut main).await?;
            let on_side = side.eval("kehastusStage.set").await?;
            if on_main == want_main && on_side == want_side {
                break;
            }
            anyhow::ensure!(
                Instant::now() < deadline,
                "cue {}: the main output shows {on_main} (not {want_main}), the side {on_side} \
                 (not {want_side})\n{}",
                cue.name,
                main.console()
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        took.push(format!(
            "{} {:.2} s",
            cue.name,
            started.elapsed().as_secs_f64()
        ));
        assert_eq!(main.eval("kehastusStage.problems").await?, json!(""));
    }
    println!(
        "five cues after a restart, GO to both outputs showing each: {}",
        took.join(", ")
    );
    main.close().await;
    side.close().await;
    bridge.shutdown().await
}
