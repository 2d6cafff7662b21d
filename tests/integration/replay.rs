//! Replays through the live pipeline: a take cut short by a crash, and a real recording.

use std::net::SocketAddr;
use std::time::Duration;

use integration_tests::{connect_as, next_msg, repo_root};
use shared::source::SourceChoice;
use shared::{Role, ServerMsg};

async fn replay_bridge(path: std::path::PathBuf, speed: f32) -> anyhow::Result<bridge::Bridge> {
    let replay = SourceChoice::File {
        path: path.display().to_string(),
        speed,
        looped: true,
    };
    bridge::start(integration_tests::config(
        SocketAddr::from(([127, 0, 0, 1], 0)),
        integration_tests::temp_dir("replay"),
        replay,
    ))
    .await
}

/// Frames until `count` have arrived; returns how many had a performer in slot 1.
async fn frames_with_a_performer(
    ws: &mut integration_tests::Ws,
    count: usize,
) -> anyhow::Result<usize> {
    let mut with = 0;
    let mut seen = 0;
    while seen < count {
        if let ServerMsg::Frame(frame) = next_msg(ws).await? {
            seen += 1;
            with += usize::from(frame.slots[0].joints.is_some());
        }
    }
    Ok(with)
}

#[tokio::test]
async fn a_take_cut_short_replays_up_to_its_last_whole_frame() -> anyhow::Result<()> {
    let scene = bridge::source::demo::DemoScene::new(1);
    let frames: Vec<_> = (150..240).map(|i| scene.frame_at(i)).collect();
    let dir = std::env::temp_dir().join(format!("kehastus-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("cut.take");
    bridge::take::write(&path, &frames)?;
    let bytes = std::fs::read(&path)?;
    std::fs::write(&path, &bytes[..bytes.len() - 7])?;
    assert_eq!(bridge::take::read(&path)?.frames.len(), frames.len() - 1);

    let bridge = replay_bridge(path, 4.0).await?;
    let mut ws = connect_as(bridge.local_addr(), Role::Other).await?;
    let with = tokio::time::timeout(
        Duration::from_secs(10),
        frames_with_a_performer(&mut ws, 60),
    )
    .await??;
    assert!(with > 50, "{with} of 60 frames had a performer");
    std::fs::remove_dir_all(&dir).ok();
    bridge.shutdown().await
}

#[tokio::test]
async fn the_real_kinectron_recording_replays() -> anyhow::Result<()> {
    let path = repo_root().join("../shared/data/skeletons/kinectron/recorded_skeleton.json");
    if !path.exists() {
        eprintln!("skipping: {} is not here", path.display());
        return Ok(());
    }
    let bridge = replay_bridge(path, 2.0).await?;
    let mut ws = connect_as(bridge.local_addr(), Role::Other).await?;
    let with = tokio::time::timeout(
        Duration::from_secs(10),
        frames_with_a_performer(&mut ws, 45),
    )
    .await??;
    assert!(with > 40, "{with} of 45 frames had the performer");
    bridge.shutdown().await
}

#[tokio::test]
async fn a_missing_or_broken_recording_is_a_clear_error() -> anyhow::Result<()> {
    let err = replay_bridge("/nonexistent/show.take".into(), 1.0)
        .await
        .unwrap_err();
    assert!(
        format!("{err:#}").contains("cannot read /nonexistent/show.take"),
        "{err:#}"
    );
    let dir = std::env::temp_dir().join(format!("kehastus-broken-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("broken.skeleton");
    std::fs::write(
        &path,
        "1\n1\n72057594037931101 0 1 1 1 1 0 0 0 2\n25\n0.1 0.2\n",
    )?;
    let err = replay_bridge(path, 1.0).await.unwrap_err();
    assert!(
        format!("{err:#}").contains("NTU RGB+D skeleton, line 5"),
        "{err:#}"
    );
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
