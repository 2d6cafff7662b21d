//! The show state over the wire: dashboards with and without the operator token, commands and
//! their refusals, the model library and uploads, and a restart that brings the show back.

use std::net::SocketAddr;

use integration_tests::{
    api_state, command, connect_with_token, http, next_show, spawn_bridge_with, temp_dir, upload,
};
use shared::Role;
use shared::avatar::mannequin::mannequin_glb;
use shared::filter::{FilterSettings, PositionFilterKind};
use shared::protocol::Access;
use shared::show::Command;

fn loopback() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], 0))
}

#[tokio::test]
async fn two_dashboards_agree_and_a_viewer_changes_nothing() -> anyhow::Result<()> {
    let data = temp_dir("show-two");
    let bridge = spawn_bridge_with(loopback(), data.clone()).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();

    let (mut a, access, note) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    assert_eq!((access, note), (Access::Control, None));
    let (mut b, access, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    assert_eq!(access, Access::Control);
    // The first scan of the folders (beside the start) lists the built-in set.
    let mut first = next_show(&mut b, 0).await?;
    while first.sets.is_empty() {
        first = next_show(&mut b, first.revision + 1).await?;
    }
    assert!(first.models.is_empty());

    // A model uploaded from one dashboard is in every dashboard's library.
    let glb = mannequin_glb([0.9, 0.5, 0.1]);
    let (status, body) = upload(addr, "orange.glb", Some(&token), &glb).await?;
    assert_eq!(status, 201, "{body}");
    let seen = next_show(&mut b, first.revision + 1).await?;
    assert_eq!(seen.models.len(), 1);
    assert_eq!(seen.models[0].name, "orange.glb");
    let (status, served) =
        http("GET", &format!("http://{addr}/models/orange.glb"), &[], &[]).await?;
    assert_eq!(status, 200);
    assert!(!served.is_empty());

    // The show file (with the token) is one folder up from the models: never served.
    for path in [
        "/models/../show.json",
        "/models/..%2Fshow.json",
        "/models/%2e%2e/show.json",
    ] {
        let (status, body) = http("GET", &format!("http://{addr}{path}"), &[], &[]).await?;
        assert!(
            status != 200 && !body.contains(&token),
            "{path}: {status} {body}"
        );
    }

    // Nor through a link put in the models folder.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(data.join("show.json"), data.join("models/link.glb"))?;
        let (status, body) =
            http("GET", &format!("http://{addr}/models/link.glb"), &[], &[]).await?;
        assert!(
            status == 404 && !body.contains(&token),
            "a link served: {status} {body}"
        );
        std::fs::remove_file(data.join("models/link.glb"))?;
    }

    // A assigns it and hides slot 2; B sees both.
    let set = Command::SetModel {
        slot: 0,
        model: Some("orange.glb".to_owned()),
    };
    assert_eq!(command(&mut a, 1, set).await?, Ok(()));
    let hide = Command::SetVisible {
        slot: 1,
        visible: false,
    };
    assert_eq!(command(&mut a, 2, hide).await?, Ok(()));
    let after = api_state(addr).await?;
    let seen = next_show(&mut b, after.revision).await?;
    assert_eq!(seen.slots[0].model.as_deref(), Some("orange.glb"));
    assert!(!seen.slots[1].visible);
    assert_eq!(seen, after, "the dashboards and /api/state agree");

    // Bad commands get a reason and change nothing.
    let reply = command(
        &mut a,
        3,
        Command::SetModel {
            slot: 2,
            model: Some("../../etc/passwd".to_owned()),
        },
    )
    .await?;
    assert!(
        reply
            .as_ref()
            .is_err_and(|e| e.contains("must not start with a dot")),
        "{reply:?}"
    );
    let reply = command(
        &mut a,
        4,
        Command::SetVisible {
            slot: 9,
            visible: true,
        },
    )
    .await?;
    assert_eq!(
        reply,
        Err("there is no slot 10: slots are 1 to 6".to_owned())
    );
    let mut filter = FilterSettings::default();
    filter.one_euro.beta_hz_per_m_s = f32::NAN;
    let reply = command(&mut a, 5, Command::SetFilter(filter)).await?;
    assert!(reply.is_err(), "NaN accepted");
    // The stagecraft's commands too: a NaN camera, no field of view, a giant or a vanished
    // avatar, a cue naming a model the library lacks, GO with no cues.
    let mut nan_camera = shared::look::StageOutput::named("side");
    nan_camera.framing.eye_m[1] = f32::NAN;
    let mut no_view = shared::look::StageOutput::named("main");
    no_view.framing.projection = shared::look::Projection::Perspective { fov_y_deg: 0.0 };
    let look = |scale| shared::look::SlotLook {
        scale,
        ..shared::look::SlotLook::default()
    };
    let mut missing = after.cue_of_now("Forest", 1.0);
    missing.slots[4].model = Some("tree.glb".to_owned());
    for (id, hostile, words) in [
        (
            50,
            Command::SetStageOutput(Box::new(nan_camera)),
            "camera's y",
        ),
        (
            51,
            Command::SetStageOutput(Box::new(no_view)),
            "field of view",
        ),
        (
            52,
            Command::SetSlotLook {
                slot: 0,
                look: look(0.0),
            },
            "scale",
        ),
        (
            53,
            Command::SetSlotLook {
                slot: 0,
                look: look(1000.0),
            },
            "scale",
        ),
        (
            54,
            Command::StoreCue {
                number: 1,
                cue: Box::new(missing),
            },
            "no model \"tree.glb\"",
        ),
        (55, Command::Go(shared::cue::CueTarget::Next), "no cues"),
    ] {
        let reply = command(&mut a, id, hostile).await?;
        assert!(
            reply.as_ref().is_err_and(|e| e.contains(words)),
            "{words}: {reply:?}"
        );
    }
    assert_eq!(api_state(addr).await?, after);

    // A viewer without the token, and one with a wrong token, can watch but not change.
    let (mut viewer, access, note) = connect_with_token(addr, Role::Preview, None).await?;
    assert_eq!((access, note), (Access::Watch, None));
    let (mut wrong, access, note) = connect_with_token(
        addr,
        Role::Operator,
        Some("0123456789abcdef0123456789abcdef"),
    )
    .await?;
    assert_eq!(access, Access::Watch);
    assert!(note.is_some_and(|n| n.contains("token is wrong")));
    let (_, _, note) = connect_with_token(addr, Role::Operator, None).await?;
    assert!(note.is_some_and(|n| n.contains("no operator token")));
    for ws in [&mut viewer, &mut wrong] {
        let show = Command::SetVisible {
            slot: 1,
            visible: true,
        };
        let reply = command(ws, 6, show).await?;
        assert!(
            reply
                .as_ref()
                .is_err_and(|e| e.contains("cannot change the show")),
            "{reply:?}"
        );
    }
    assert_eq!(api_state(addr).await?, after);
    // And uploads need the token.
    let (status, body) = upload(addr, "sneaky.glb", None, &glb).await?;
    assert_eq!(status, 401, "{body}");
    let (status, body) = upload(addr, "sneaky.glb", Some("nope"), &glb).await?;
    assert_eq!(status, 401);
    assert!(body.contains("token is wrong"), "{body}");
    assert_eq!(api_state(addr).await?.models.len(), 1);
    bridge.shutdown().await
}

#[tokio::test]
async fn broken_uploads_are_refused_and_leave_no_file() -> anyhow::Result<()> {
    let data = temp_dir("show-upload");
    let bridge = spawn_bridge_with(loopback(), data.clone()).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let glb = mannequin_glb([0.1, 0.8, 0.3]);
    let cases: [(&str, Vec<u8>, u16, &str); 4] = [
        (
            "junk.glb",
            b"GIF89a not a model".to_vec(),
            422,
            "not a readable",
        ),
        ("half.glb", glb[..glb.len() / 3].to_vec(), 422, "refused"),
        ("../escape.glb", glb.clone(), 422, "model name"),
        ("notes.txt", glb.clone(), 422, "must end in"),
    ];
    for (name, bytes, status, reason) in cases {
        let (got, body) = upload(addr, name, Some(&token), &bytes).await?;
        assert_eq!(got, status, "{name}: {body}");
        assert!(body.contains(reason), "{name}: {body}");
    }
    let too_big = vec![0u8; bridge::show::library::MAX_MODEL_BYTES + 10];
    let (got, body) = upload(addr, "huge.glb", Some(&token), &too_big).await?;
    assert_eq!(got, 413, "{body}");
    let files: Vec<_> = std::fs::read_dir(data.join("models"))?
        .filter_map(Result::ok)
        .map(|e| e.file_name())
        .collect();
    assert!(files.is_empty(), "left behind: {files:?}");
    assert!(!data.join("escape.glb").exists());
    assert!(api_state(addr).await?.models.is_empty());
    bridge.shutdown().await
}

#[tokio::test]
async fn a_restarted_bridge_brings_the_show_back() -> anyhow::Result<()> {
    let data = temp_dir("show-restart");
    let bridge = spawn_bridge_with(loopback(), data.clone()).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let (status, body) = upload(
        addr,
        "teal.glb",
        Some(&token),
        &mannequin_glb([0.1, 0.7, 0.7]),
    )
    .await?;
    assert_eq!(status, 201, "{body}");
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let commands = [
        Command::SetModel {
            slot: 3,
            model: Some("teal.glb".to_owned()),
        },
        Command::SetVisible {
            slot: 4,
            visible: false,
        },
        Command::SetSkeleton {
            slot: 0,
            skeleton: true,
        },
        Command::SetFilter(FilterSettings {
            kind: PositionFilterKind::Holt,
            ..FilterSettings::default()
        }),
    ];
    for (id, c) in commands.into_iter().enumerate() {
        assert_eq!(command(&mut ws, id as u32, c).await?, Ok(()));
    }
    // The stagecraft too: a second output (pinned, blended, masked and locked onto its
    // projector, a test pattern up), a slot's look, two cues, the second run.
    let mut projection = shared::projection::Projection::default();
    projection.pin.corners = [[0.05, 0.02], [0.97, 0.0], [1.0, 0.96], [0.0, 1.0]];
    projection.edges[3].width = 0.2;
    projection.masks.push(shared::projection::Mask {
        points: vec![[0.0, 0.9], [0.3, 0.9], [0.3, 1.0], [0.0, 1.0]],
        feather: 0.03,
    });
    projection.locked = true;
    let side = shared::look::StageOutput {
        framing: shared::look::FramingPreset::Flat.framing(),
        grid: true,
        projection: projection.clone(),
        test_pattern: Some(shared::projection::TestPattern::Grid),
        ..shared::look::StageOutput::named("side")
    };
    let look = shared::look::SlotLook {
        scale: 0.6,
        tint: [255, 180, 120],
        label: true,
        ..shared::look::SlotLook::default()
    };
    let stagecraft = [
        Command::SetStageOutput(Box::new(side)),
        Command::SetSlotLook { slot: 2, look },
    ];
    for (id, c) in stagecraft.into_iter().enumerate() {
        assert_eq!(command(&mut ws, 10 + id as u32, c).await?, Ok(()));
    }
    let now = api_state(addr).await?;
    for (number, name) in [(1, "Open"), (2, "Forest")] {
        let store = Command::StoreCue {
            number,
            cue: Box::new(now.cue_of_now(name, 2.0)),
        };
        assert_eq!(
            command(&mut ws, 20 + u32::from(number), store).await?,
            Ok(())
        );
    }
    let go = Command::Go(shared::cue::CueTarget::Name("Forest".to_owned()));
    assert_eq!(command(&mut ws, 30, go).await?, Ok(()));
    let before = api_state(addr).await?;
    assert_eq!(before.cues.cues.len(), 2);
    assert_eq!(before.stage_outputs.all().len(), 2);
    drop(ws);
    bridge.shutdown().await?;

    let bridge = spawn_bridge_with(loopback(), data).await?;
    assert_eq!(bridge.token(), token, "the token is kept with the show");
    let after = api_state(bridge.local_addr()).await?;
    assert_eq!(after.slots, before.slots);
    assert_eq!(after.filter, before.filter);
    assert_eq!(after.models, before.models);
    // The projection is kept; the test pattern is not: a show opens on the stage.
    let kept = after.stage_outputs.get("side").expect("the side output");
    assert_eq!(kept.projection, projection);
    assert_eq!(kept.test_pattern, None);
    assert_eq!(
        after.stage_outputs,
        before.stage_outputs.clone().without_test_patterns()
    );
    assert_eq!(after.cues, before.cues);
    bridge.shutdown().await
}

#[tokio::test]
async fn the_dashboard_records_a_take_into_the_takes_folder() -> anyhow::Result<()> {
    let data = temp_dir("show-record");
    let bridge = spawn_bridge_with(loopback(), data.clone()).await?;
    let token = bridge.token().to_owned();
    let (mut ws, _, _) =
        connect_with_token(bridge.local_addr(), Role::Operator, Some(&token)).await?;
    assert_eq!(command(&mut ws, 1, Command::StartRecording).await?, Ok(()));
    let recording = api_state(bridge.local_addr()).await?.recording;
    let file = recording.map(|r| r.file).unwrap_or_default();
    assert!(
        file.starts_with("take-") && file.ends_with(".take"),
        "{file:?}"
    );
    let again = command(&mut ws, 2, Command::StartRecording).await?;
    assert!(again.is_err_and(|e| e.contains("already recording")));
    tokio::time::sleep(std::time::Duration::from_millis(1500)).await;
    assert_eq!(command(&mut ws, 3, Command::StopRecording).await?, Ok(()));
    assert_eq!(api_state(bridge.local_addr()).await?.recording, None);
    // The writer thread finishes the take once the pipeline lets go of it: wait for the frames
    // to be on disk, not for a fixed time.
    let path = data.join("takes").join(&file);
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    let frames = loop {
        let frames = bridge::take::read(&path).map_or(0, |take| take.frames.len());
        if frames > 20 || std::time::Instant::now() > deadline {
            break frames;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    };
    assert!(frames > 20, "{frames} frames in 1.5 s");
    bridge.shutdown().await
}

/// A save that fails (here the show file's place is taken by a folder, as a full disk would
/// fail it) is said: the reply, and the state every dashboard shows, until a retry saves it. A
/// show file that is not even UTF-8 is set aside and the bridge starts with a new show.
#[tokio::test]
async fn a_save_that_fails_is_said_and_retried_and_a_damaged_file_never_stops_a_start()
-> anyhow::Result<()> {
    let data = temp_dir("show-unsaved");
    let bridge = spawn_bridge_with(loopback(), data.clone()).await?;
    let token = bridge.token().to_owned();
    let (mut ws, _, _) =
        connect_with_token(bridge.local_addr(), Role::Operator, Some(&token)).await?;
    let show_file = data.join("show.json");
    std::fs::remove_file(&show_file)?;
    std::fs::create_dir_all(show_file.join("in-the-way"))?;
    let hide = Command::SetVisible {
        slot: 1,
        visible: false,
    };
    let reply = command(&mut ws, 1, hide).await?;
    assert!(
        reply.as_ref().is_err_and(|e| e.contains("NOT SAVED")),
        "{reply:?}"
    );
    let state = api_state(bridge.local_addr()).await?;
    assert!(!state.slots[1].visible, "the change is on stage");
    assert!(state.unsaved.is_some(), "the state says it is not saved");
    // The disk has room again: the next retry saves it.
    std::fs::remove_dir_all(&show_file)?;
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    while api_state(bridge.local_addr()).await?.unsaved.is_some() {
        anyhow::ensure!(std::time::Instant::now() < deadline, "never saved again");
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
    let saved = bridge::show::store::ShowFile::new(show_file.clone())
        .load()?
        .ok_or_else(|| anyhow::anyhow!("no show file"))?;
    assert!(!saved.show.slots[1].visible);
    bridge.shutdown().await?;

    // One byte that is not UTF-8: set aside, a new show, the bridge up.
    let mut bytes = std::fs::read(&show_file)?;
    bytes[10] = 0xFF;
    std::fs::write(&show_file, bytes)?;
    let bridge = spawn_bridge_with(loopback(), data.clone()).await?;
    assert!(
        api_state(bridge.local_addr()).await?.slots[1].visible,
        "a new show"
    );
    assert!(
        data.join("show.unreadable-1.json").exists(),
        "the damaged file was kept"
    );
    bridge.shutdown().await
}

/// Broken files in the models folder never stop a start: the bridge listens, then lists each
/// with its reason (a file of 10 001 nodes is refused by the limits, before anything is read).
#[tokio::test]
async fn broken_files_in_the_library_are_listed_and_never_stop_a_start() -> anyhow::Result<()> {
    let data = temp_dir("show-broken-library");
    std::fs::create_dir_all(data.join("models"))?;
    std::fs::write(data.join("models/junk.glb"), b"not a model")?;
    let nodes: Vec<serde_json::Value> = (0..10_001)
        .map(|i| serde_json::json!({"name": format!("n{i}")}))
        .collect();
    let huge = serde_json::json!({"asset": {"version": "2.0"}, "nodes": nodes});
    std::fs::write(data.join("models/huge.gltf"), huge.to_string())?;
    let bridge = spawn_bridge_with(loopback(), data).await?;
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    let models = loop {
        let models = api_state(bridge.local_addr()).await?.models;
        if models.len() == 2 || std::time::Instant::now() > deadline {
            break models;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    };
    let problem = |name: &str| {
        models
            .iter()
            .find(|m| m.name == name)
            .and_then(|m| m.problem.clone())
            .unwrap_or_default()
    };
    assert!(problem("huge.gltf").contains("10001 nodes"), "{models:?}");
    assert!(problem("junk.glb").contains("not a readable"), "{models:?}");
    bridge.shutdown().await
}
