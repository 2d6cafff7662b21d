//! A webcam as a sensor, for real (issue 10): headless Chromium's fake camera plays a real video
//! of a person doing squats (../shared/data/videos/tfjs-squats), the camera page runs BlazePose
//! from `@mediapipe/pose` on it and sends each result to the bridge, and the stage's stream
//! shows a tracked performer whose knees bend when the person squats (angles from the stream).
//! The fake camera plays the 13 s clip in about 2 s (30 pictures/s); BlazePose lite finds
//! the body 10–20 times a second on the CPU here, so 15 s of stream hold several squats.

use std::time::{Duration, Instant};

use integration_tests::chromium::Chromium;
use integration_tests::{connect_with_token, next_msg, repo_root, spawn_bridge};
use serde_json::Value;
use shared::camera::CameraMount;
use shared::frame::SlotState;
use shared::show::Command;
use shared::source::SourceChoice;
use shared::{JointId, Role, ServerMsg};

use crate::browser::prerequisites;

/// The angle at the knee between thigh and shin, degrees (180 straight).
fn knee_angle(joints: &[shared::frame::StageJoint; JointId::COUNT], left: bool) -> f32 {
    let (hip, knee, ankle) = if left {
        (JointId::HipLeft, JointId::KneeLeft, JointId::AnkleLeft)
    } else {
        (JointId::HipRight, JointId::KneeRight, JointId::AnkleRight)
    };
    let at = |j: JointId| joints[j.index()].position_m;
    let (thigh, shin) = (at(hip) - at(knee), at(ankle) - at(knee));
    thigh.angle_between(shin).to_degrees()
}

/// Waits until the camera page running `bundle` has sent three results with a body, failing
/// with the page's state and console if it reports an error or takes over 120 s. The page
/// answers throughout (it yields between pictures): loading BlazePose and the first picture
/// take seconds, not minutes.
async fn first_results(page: &mut Chromium, bundle: &str) -> anyhow::Result<()> {
    let ready = format!(
        "window.kehastusCameraPage && kehastusCameraPage.bundle === '{bundle}' \
         && (kehastusCameraPage.error !== null \
             || (kehastusCameraPage.sent >= 3 && kehastusCameraPage.withBody >= 3))"
    );
    let deadline = Instant::now() + Duration::from_secs(120);
    while page.eval(&ready).await? != Value::Bool(true) {
        anyhow::ensure!(
            Instant::now() < deadline,
            "no results from the {bundle} page within 120 s: {}\nconsole:\n{}",
            page.eval("JSON.stringify(window.kehastusCameraPage)")
                .await?,
            page.console()
        );
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
    let error = page.eval("kehastusCameraPage.error").await?;
    anyhow::ensure!(
        error.is_null(),
        "the {bundle} page failed: {error}\n{}",
        page.console()
    );
    Ok(())
}

#[tokio::test]
async fn a_person_in_front_of_a_webcam_is_a_performer_whose_knees_bend() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    let video = repo_root().join("../shared/data/videos/tfjs-squats/pose_squats_640x480.mjpeg");
    let pose_js = repo_root().join("www/node_modules/@mediapipe/pose/pose.js");
    let camera_js = repo_root().join("www/pkg/camera.js");
    let camera_compat_js = repo_root().join("www/pkg/camera_compat.js");
    let Ok(video) = video.canonicalize() else {
        eprintln!("skipping the camera test: {} is missing", video.display());
        return Ok(());
    };
    for (file, how) in [
        (&pose_js, "npm ci in www"),
        (&camera_js, "cargo xtask web"),
        (&camera_compat_js, "cargo xtask web"),
    ] {
        anyhow::ensure!(file.is_file(), "{} is missing ({how})", file.display());
    }
    let bridge = spawn_bridge().await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let (mut operator, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    // The clip: a phone camera about 1 m up, level; the person stands about 3 m away.
    let mount = CameraMount {
        height_m: 1.0,
        tilt_down_deg: 0.0,
        vertical_fov_deg: 60.0,
    };
    let reply = integration_tests::command(
        &mut operator,
        1,
        Command::SetSource(SourceChoice::Cameras {
            mount,
            slots: Default::default(),
        }),
    )
    .await?;
    assert_eq!(reply, Ok(()));
    let fake_camera = [
        "--use-fake-device-for-media-stream".to_owned(),
        "--use-fake-ui-for-media-stream".to_owned(),
        format!("--use-file-for-fake-video-capture={}", video.display()),
    ];
    let mut page = Chromium::launch_with(&binary, &fake_camera).await?;
    // localhost, not 127.0.0.1: a camera is given to secure pages and to localhost only.
    page.navigate(&format!(
        "http://localhost:{}/camera?token={token}&name=squats&model=lite",
        addr.port()
    ))
    .await?;
    let started = Instant::now();
    first_results(&mut page, "camera").await?;
    let first_results_s = started.elapsed().as_secs_f64();
    // A preview from now on (one connected earlier would hold the frames from before the page).
    let (mut stage, _, _) = connect_with_token(addr, Role::Preview, None).await?;

    // Watch the stream for 15 s of squats: a tracked performer, and its knee angles.
    let mut angles = Vec::new();
    let mut tracked_frames = 0u32;
    let mut frames = 0u32;
    let mut hips_y = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(15);
    while Instant::now() < deadline {
        let Ok(ServerMsg::Frame(frame)) = next_msg(&mut stage).await else {
            continue;
        };
        frames += 1;
        for slot in &frame.slots {
            if let (SlotState::Tracked, Some(joints)) = (slot.state, slot.joints.as_ref()) {
                tracked_frames += 1;
                angles.push(knee_angle(joints, true).min(knee_angle(joints, false)));
                hips_y.push(joints[JointId::SpineBase.index()].position_m.y);
            }
        }
    }
    let page_state: Value = page
        .eval("JSON.stringify(window.kehastusCameraPage)")
        .await?;
    let page_state: Value = serde_json::from_str(page_state.as_str().unwrap_or("{}"))?;
    let shot = page.screenshot().await?;
    std::fs::write(
        integration_tests::test_output_dir().join("camera-page.png"),
        &shot,
    )?;
    // The page knows the bridge's clock, so the dashboard says how old its pictures arrive
    // (capture to the bridge: BlazePose's time on the picture, then the link).
    let deadline = Instant::now() + Duration::from_secs(10);
    let picture_age_ms = loop {
        anyhow::ensure!(Instant::now() < deadline, "no camera age in the status");
        if let ServerMsg::Status(status) = next_msg(&mut operator).await?
            && let Some(age) = status
                .clients
                .iter()
                .find(|c| c.name == "squats")
                .and_then(|c| c.stats.as_ref())
                .map(|s| s.newest_frame_age_ms)
                .filter(|age| *age > 0.0)
        {
            break age;
        }
    };
    // The build without wasm SIMD (for browsers that lack it) finds the person as well.
    page.navigate(&format!(
        "http://localhost:{}/camera?token={token}&name=squats&model=lite&bundle=compat",
        addr.port()
    ))
    .await?;
    first_results(&mut page, "camera_compat").await?;
    page.close().await;
    let min = angles.iter().copied().fold(f32::MAX, f32::min);
    let max = angles.iter().copied().fold(f32::MIN, f32::max);
    let (low, high) = (
        hips_y.iter().copied().fold(f32::MAX, f32::min),
        hips_y.iter().copied().fold(f32::MIN, f32::max),
    );
    println!(
        "camera page: first results after {first_results_s:.1} s; page {page_state}; \
         {tracked_frames} of {frames} frames with a tracked performer; knee angle {min:.0}°–{max:.0}°; \
         hips {low:.2}–{high:.2} m up; pictures {picture_age_ms:.0} ms old on arrival"
    );
    assert_eq!(page_state["access"], "control", "{page_state}");
    let round_trip_ms = page_state["clockRoundTripMs"].as_f64().unwrap_or(f64::NAN);
    // The page's CPU inference holds its event loop for a picture at a time (0.4 s each at
    // 2.4 pictures/s beside another browser test on two cores: a best round trip of 1.4 s was
    // seen there), so the clock's round trip is bounded as the pictures' age is.
    assert!(round_trip_ms < 2500.0, "the bridge's clock: {page_state}");
    assert!(
        (1.0..3000.0).contains(&picture_age_ms),
        "pictures {picture_age_ms} ms old on arrival"
    );
    assert!(
        page_state["withBody"].as_f64().unwrap_or(0.0)
            >= 0.8 * page_state["pictures"].as_f64().unwrap_or(1.0),
        "BlazePose found the person in too few pictures: {page_state}"
    );
    assert!(
        f64::from(tracked_frames) >= 0.8 * f64::from(frames),
        "a tracked performer in only {tracked_frames} of {frames} frames"
    );
    // Squats: the knees bend well past a right angle's neighbourhood and straighten again.
    assert!(
        max > 150.0 && min < 130.0,
        "knee angles {min:.0}°–{max:.0}°"
    );
    Ok(())
}
