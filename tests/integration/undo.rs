//! Undo over the wire, on the real bridge with its data folder: a wrong tap (a deleted cue, a
//! model change) taken back by Undo, Redo, the history kept through a restart, the versions'
//! files on disk matching the list, and a viewer who cannot undo.

use integration_tests::{
    api_state, bridge_with_teal, command, connect_with_token, loopback, spawn_bridge_with, temp_dir,
};
use shared::Role;
use shared::show::{Command, ShowState};

/// The cue names in order.
fn cue_names(show: &ShowState) -> Vec<String> {
    show.cues.cues.iter().map(|c| c.name.clone()).collect()
}

/// The version files in the data folder's `history`.
fn version_files(data: &std::path::Path) -> anyhow::Result<usize> {
    Ok(std::fs::read_dir(data.join("history"))?
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().ends_with(".json"))
        .count())
}

#[tokio::test]
async fn one_undo_takes_back_a_wrong_tap_and_the_history_survives_a_restart() -> anyhow::Result<()>
{
    let data = temp_dir("undo");
    let (bridge, mut ws, token) = bridge_with_teal(data.clone()).await?;
    let addr = bridge.local_addr();
    let mut id = 0;
    let mut send = async |ws: &mut integration_tests::Ws, c: Command| {
        id += 1;
        command(ws, id, c).await
    };
    assert_eq!(
        send(&mut ws, Command::Undo).await?,
        Err("there is nothing to undo".to_owned())
    );

    let teal = Command::SetModel {
        slot: 2,
        model: Some("teal.glb".to_owned()),
    };
    assert_eq!(send(&mut ws, teal).await?, Ok(()));
    for (number, name) in [(1, "Open"), (2, "Forest")] {
        let now = api_state(addr).await?;
        let store = Command::StoreCue {
            number,
            cue: Box::new(now.cue_of_now(name, 2.0)),
        };
        assert_eq!(send(&mut ws, store).await?, Ok(()));
    }
    // A GO is not a version: it has Back.
    let go = Command::Go(shared::cue::CueTarget::Name("Forest".to_owned()));
    assert_eq!(send(&mut ws, go).await?, Ok(()));
    // The wrong tap.
    assert_eq!(
        send(&mut ws, Command::DeleteCue { number: 1 }).await?,
        Ok(())
    );
    let wrong = api_state(addr).await?;
    assert_eq!(cue_names(&wrong), vec!["Forest"]);
    let labels: Vec<&str> = wrong
        .history
        .versions
        .iter()
        .map(|v| v.what.as_str())
        .collect();
    assert_eq!(
        labels,
        [
            "the show before the first change",
            "slot 3: teal.glb",
            "cue 1 stored",
            "cue 2 stored",
            "cue 1 deleted"
        ]
    );
    assert_eq!(version_files(&data)?, 5);

    assert_eq!(send(&mut ws, Command::Undo).await?, Ok(()));
    let undone = api_state(addr).await?;
    assert_eq!(cue_names(&undone), vec!["Open", "Forest"]);
    let on_stage = undone
        .cues
        .current
        .map(|i| undone.cues.cues[usize::from(i)].name.as_str());
    assert_eq!(on_stage, Some("Forest"), "the cue on stage stays on stage");
    assert_eq!(undone.history.position, 3);
    assert_eq!(undone.slots[2].model.as_deref(), Some("teal.glb"));
    drop(ws);
    bridge.shutdown().await?;

    // After a restart the history is there and goes on back.
    let bridge = spawn_bridge_with(loopback(), data.clone()).await?;
    let addr = bridge.local_addr();
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let restarted = api_state(addr).await?;
    assert_eq!(restarted.history, undone.history);
    assert_eq!(cue_names(&restarted), vec!["Open", "Forest"]);
    for expected in [vec!["Open"], vec![]] {
        assert_eq!(send(&mut ws, Command::Undo).await?, Ok(()));
        assert_eq!(cue_names(&api_state(addr).await?), expected);
    }
    assert_eq!(send(&mut ws, Command::Undo).await?, Ok(()));
    assert_eq!(
        api_state(addr).await?.slots[2].model,
        None,
        "the model change undone"
    );
    assert_eq!(
        send(&mut ws, Command::Undo).await?,
        Err("there is nothing to undo".to_owned())
    );
    assert_eq!(send(&mut ws, Command::Redo).await?, Ok(()));
    assert_eq!(
        api_state(addr).await?.slots[2].model.as_deref(),
        Some("teal.glb")
    );

    // A new change after an undo drops what was undone, files and all.
    let hide = Command::SetVisible {
        slot: 0,
        visible: false,
    };
    assert_eq!(send(&mut ws, hide).await?, Ok(()));
    assert_eq!(
        send(&mut ws, Command::Redo).await?,
        Err("there is nothing to redo".to_owned())
    );
    let now = api_state(addr).await?;
    assert_eq!(now.history.versions.len(), 3);
    assert_eq!(version_files(&data)?, 3);
    // Restore any kept version: the first one, the show before any change.
    let first = now.history.versions[0].id;
    assert_eq!(
        send(&mut ws, Command::Restore { version: first }).await?,
        Ok(())
    );
    let restored = api_state(addr).await?;
    assert!(restored.slots[0].visible && restored.slots[2].model.is_none());

    // A viewer cannot undo.
    let (mut viewer, _, _) = connect_with_token(addr, Role::Operator, None).await?;
    let refused = command(&mut viewer, 1, Command::Redo).await?;
    assert!(
        refused.is_err_and(|why| why.contains("cannot change")),
        "viewer undid"
    );
    drop((ws, viewer));
    bridge.shutdown().await?;
    std::fs::remove_dir_all(&data).ok();
    Ok(())
}
