//! `kehastus render` on lavapipe: three seconds of the demo drawn into a film by the stage's own
//! renderer — the expected number of frames at the rate asked, performers on them whose pixels
//! move, and the same take rendered twice gives the same files byte for byte; bad settings and
//! a folder with files in it are refused before anything is drawn.

use bridge::film::{FilmError, FilmSettings};
use integration_tests::temp_dir;
use shared::show::ShowState;

fn settings(width: u32, height: u32, fps: u32) -> FilmSettings {
    FilmSettings {
        width,
        height,
        fps,
        model: None,
        models_dir: temp_dir("film-models"),
        sets_dir: temp_dir("film-sets"),
    }
}

#[tokio::test]
async fn a_take_renders_to_the_same_frames_every_time() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let dir = temp_dir("film");
    std::fs::create_dir_all(&dir)?;
    let take = dir.join("demo.take");
    let scene = bridge::source::demo::DemoScene::new(1);
    let frames: Vec<_> = (0..91).map(|i| scene.frame_at(300 + i)).collect();
    bridge::take::write(&take, &frames)?;
    let span_s = (frames[90].sensor_time_micros - frames[0].sensor_time_micros) as f64 / 1e6;
    let show = ShowState::default();

    let first = match bridge::film::render(
        &take,
        &show,
        &settings(160, 90, 10),
        &dir.join("a"),
        |_, _| {},
    )
    .await
    {
        Err(FilmError::Adapter(why)) => {
            let required = std::env::var("KEHASTUS_REQUIRE_GPU").is_ok_and(|v| v == "1");
            anyhow::ensure!(!required, "the film test must run, but: {why}");
            eprintln!("skipping the film: {why}");
            return Ok(());
        }
        other => other?,
    };
    let expected = (span_s * 10.0).floor() as usize + 1;
    assert_eq!(first.frames.len(), expected, "{span_s} s at 10 frames/s");

    // Performers on a frame once they have faded in, and they move by the last.
    let image = |path: &std::path::Path| image::open(path).map(|i| i.to_rgba8());
    let a = image(&first.frames[first.frames.len() / 2])?;
    let b = image(&first.frames[first.frames.len() - 1])?;
    let bright = a
        .pixels()
        .filter(|p| p.0[..3].iter().any(|c| *c > 80))
        .count();
    let moved = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 40))
        .count();
    println!(
        "film: {} frames of 160×90 on {}, {bright} avatar pixels half-way, {moved} changed by the last",
        first.frames.len(),
        first.adapter
    );
    assert!(bright > 50, "{bright} bright pixels: no performers drawn");
    assert!(
        moved > 20,
        "{moved} pixels changed: the performers did not move"
    );

    // The video, where ffmpeg is installed (cargo xtask test installs it), read back by ffprobe.
    let required = std::env::var("KEHASTUS_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    match (&first.video, &first.no_video) {
        (Some(video), _) => {
            let probe = std::process::Command::new("ffprobe")
                .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
                .args([
                    "-show_entries",
                    "stream=nb_read_frames,width,height",
                    "-of",
                    "json",
                ])
                .arg(video)
                .output()?;
            anyhow::ensure!(
                probe.status.success(),
                "ffprobe: {}",
                String::from_utf8_lossy(&probe.stderr)
            );
            let read: serde_json::Value = serde_json::from_slice(&probe.stdout)?;
            let stream = &read["streams"][0];
            assert_eq!(stream["width"], 160);
            assert_eq!(stream["height"], 90);
            assert_eq!(stream["nb_read_frames"], expected.to_string(), "{read}");
            println!("film: the video has {expected} frames of 160×90 (ffprobe)");
        }
        (None, why) => {
            anyhow::ensure!(!required, "the film's video must be made, but: {why:?}");
            eprintln!("no video: {why:?}");
        }
    }

    // Again: the same bytes.
    let second = bridge::film::render(
        &take,
        &show,
        &settings(160, 90, 10),
        &dir.join("b"),
        |_, _| {},
    )
    .await?;
    assert_eq!(first.frames.len(), second.frames.len());
    for (x, y) in first
        .frames
        .iter()
        .zip(&second.frames)
        .chain(first.video.iter().zip(&second.video))
    {
        assert_eq!(
            std::fs::read(x)?,
            std::fs::read(y)?,
            "{} differs",
            y.display()
        );
    }

    // Refused before drawing: a folder with frames in it, and hostile settings.
    assert!(matches!(
        bridge::film::render(
            &take,
            &show,
            &settings(160, 90, 10),
            &dir.join("a"),
            |_, _| {}
        )
        .await,
        Err(FilmError::NotEmpty(_))
    ));
    for bad in [
        settings(0, 90, 10),
        settings(160, 90_000, 10),
        settings(160, 90, 0),
    ] {
        let out = dir.join("never");
        assert!(matches!(
            bridge::film::render(&take, &show, &bad, &out, |_, _| {}).await,
            Err(FilmError::Settings(_))
        ));
        assert!(!out.exists());
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
