//! Show mode on the real bridge: the setup is refused by the bridge itself (a command over the
//! socket, an upload over HTTP before its body is read), what runs a show still works, the lock
//! survives a restart, and one unlock brings the setup back.

use integration_tests::{
    api_state, command, connect_with_token, loopback, spawn_bridge_with, teal_glb, temp_dir, upload,
};
use shared::Role;
use shared::filter::FilterSettings;
use shared::show::{Command, CommandError};
use shared::show_mode::ShowMode;

#[tokio::test]
async fn show_mode_is_locked_on_the_bridge_and_survives_a_restart() -> anyhow::Result<()> {
    let data = temp_dir("show-mode");
    let bridge = spawn_bridge_with(loopback(), data.clone()).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    assert_eq!(
        command(&mut ws, 1, Command::SetMode(ShowMode::Show)).await?,
        Ok(())
    );
    let smoothing = Command::SetFilter(FilterSettings {
        moving_average_frames: 4,
        ..FilterSettings::default()
    });
    let locked = Err(CommandError::Locked.to_string());
    assert_eq!(command(&mut ws, 2, smoothing.clone()).await?, locked);
    let (status, body) = upload(addr, "teal.glb", Some(&token), &teal_glb()).await?;
    assert_eq!(status, 423, "{body}");
    assert!(body.contains("locked"), "{body}");
    assert!(!data.join("models/teal.glb").exists());
    // What runs a show works.
    let hide = Command::SetVisible {
        slot: 1,
        visible: false,
    };
    assert_eq!(command(&mut ws, 3, hide).await?, Ok(()));
    assert_eq!(
        command(&mut ws, 4, Command::SetBlackout(true)).await?,
        Ok(())
    );
    let show = api_state(addr).await?;
    assert_eq!(show.filter, FilterSettings::default());
    assert!(!show.slots[1].visible && show.blackout);
    drop(ws);
    bridge.shutdown().await?;

    let bridge = spawn_bridge_with(loopback(), data.clone()).await?;
    let addr = bridge.local_addr();
    let (mut ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    assert_eq!(
        api_state(addr).await?.mode,
        ShowMode::Show,
        "a restart stays locked"
    );
    assert_eq!(command(&mut ws, 1, smoothing.clone()).await?, locked);
    assert_eq!(
        command(&mut ws, 2, Command::SetMode(ShowMode::Rehearsal)).await?,
        Ok(())
    );
    assert_eq!(command(&mut ws, 3, smoothing).await?, Ok(()));
    let (status, body) = upload(addr, "teal.glb", Some(&token), &teal_glb()).await?;
    assert_eq!(status, 201, "{body}");
    drop(ws);
    bridge.shutdown().await?;
    std::fs::remove_dir_all(&data).ok();
    Ok(())
}
