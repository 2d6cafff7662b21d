//! The libraries managed from the dashboard, on the real bridge: a model in use is neither
//! replaced by an upload unless asked, nor renamed nor deleted; a rename moves the file, a
//! delete keeps it in `deleted/` and a later scan of the folder does not bring it back.

use std::time::Duration;

use integration_tests::{api_state, bridge_with_teal, command, http, teal_glb, temp_dir, upload};
use shared::avatar::mannequin::mannequin_glb;
use shared::library_files::LibraryName;
use shared::show::Command;

fn model_names(show: &shared::show::ShowState) -> Vec<String> {
    show.models.iter().map(|m| m.name.clone()).collect()
}

#[tokio::test]
async fn a_model_is_renamed_and_deleted_only_when_nothing_uses_it() -> anyhow::Result<()> {
    let data = temp_dir("library-files");
    let (bridge, mut ws, token) = bridge_with_teal(data.clone()).await?;
    let addr = bridge.local_addr();
    let teal = Command::SetModel {
        slot: 0,
        model: Some("teal.glb".to_owned()),
    };
    assert_eq!(command(&mut ws, 1, teal).await?, Ok(()));
    let delete = |name: &str| Command::DeleteFile {
        library: LibraryName::Models,
        name: name.to_owned(),
    };
    // Uploading that name again asks first: 409 with where it is used, the file as it was.
    let orange = mannequin_glb([0.9, 0.5, 0.1]);
    let (status, body) = upload(addr, "teal.glb", Some(&token), &orange).await?;
    assert_eq!(status, 409, "{body}");
    assert!(body.contains("in use (slot 1)"), "{body}");
    assert_eq!(std::fs::read(data.join("models/teal.glb"))?, teal_glb());
    let bearer = format!("Bearer {token}");
    let (status, body) = http(
        "POST",
        &format!("http://{addr}/api/models?name=teal.glb&replace=true"),
        &[("Authorization", bearer.as_str())],
        &teal_glb(),
    )
    .await?;
    assert_eq!(status, 201, "replaced when asked: {body}");

    let refused = command(&mut ws, 2, delete("teal.glb")).await?;
    assert!(
        refused
            .as_ref()
            .is_err_and(|why| why.contains("slot 1 uses it")),
        "{refused:?}"
    );
    assert!(data.join("models/teal.glb").exists());

    let free = Command::SetModel {
        slot: 0,
        model: None,
    };
    assert_eq!(command(&mut ws, 3, free).await?, Ok(()));
    let rename = Command::RenameFile {
        library: LibraryName::Models,
        from: "teal.glb".to_owned(),
        to: "sea.glb".to_owned(),
    };
    assert_eq!(command(&mut ws, 4, rename).await?, Ok(()));
    assert!(data.join("models/sea.glb").exists() && !data.join("models/teal.glb").exists());
    assert_eq!(model_names(&api_state(addr).await?), ["sea.glb"]);

    assert_eq!(command(&mut ws, 5, delete("sea.glb")).await?, Ok(()));
    assert!(!data.join("models/sea.glb").exists());
    assert_eq!(
        std::fs::read(data.join("deleted/models/sea.glb"))?,
        teal_glb(),
        "a deleted file is kept aside, whole"
    );
    // The folder is scanned every 2 s: the file stays gone.
    tokio::time::sleep(Duration::from_millis(2_500)).await;
    assert!(model_names(&api_state(addr).await?).is_empty());
    drop(ws);
    bridge.shutdown().await?;
    std::fs::remove_dir_all(&data).ok();
    Ok(())
}
