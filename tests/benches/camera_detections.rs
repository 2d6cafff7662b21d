//! BlazePose detections per second on the camera page, per model and inference, against a
//! baseline from the same run: BlazePose alone on the same origin, camera and model (the loop
//! `@mediapipe/pose`'s own examples run: no drawing, no checks, no link to the bridge). The
//! ratio is what the page adds.
//!
//! Headless Chromium's fake camera plays the real squats clip
//! (../shared/data/videos/tfjs-squats). Run with the release bundles built:
//! `cargo xtask web && cargo bench -p integration_tests --bench camera_detections`.

use std::time::Duration;

use integration_tests::chromium::{Chromium, find_chromium};
use integration_tests::{repo_root, spawn_bridge};

/// BlazePose alone, started on a page of the bridge's origin (a camera needs localhost).
const BARE: &str = r#"
void (async () => {
  window.bare = { pictures: 0, times: [], error: null };
  try {
    await new Promise((ok, fail) => {
      const s = document.createElement('script');
      s.src = '/node_modules/@mediapipe/pose/pose.js';
      s.onload = ok; s.onerror = fail;
      document.documentElement.appendChild(s);
    });
    const video = document.createElement('video');
    video.muted = true;
    video.srcObject = await navigator.mediaDevices.getUserMedia({ video: { width: 1280, height: 720 } });
    await video.play();
    const query = new URLSearchParams(location.search);
    const pose = new Pose({ locateFile: (f) => `/node_modules/@mediapipe/pose/${f}` });
    pose.setOptions({ modelComplexity: Number(query.get('complexity')),
                      useCpuInference: query.get('inference') === 'cpu' });
    pose.onResults(() => { bare.pictures += 1; bare.times.push(performance.now()); });
    await pose.initialize();
    for (;;) {
      await pose.send({ image: video });
      await new Promise((r) => setTimeout(r, 0));
    }
  } catch (err) { bare.error = String(err); }
})();
"#;

/// Pictures per second over the last `seconds` of `times` (ms).
const RATE: &str = "((t, s) => { const now = performance.now(); const n = t.filter((x) => x > now - s * 1000).length; return n / s; })";

struct Sample {
    label: String,
    per_s: f64,
}

async fn page_rate(chromium: &mut Chromium, url: &str, label: String) -> anyhow::Result<Sample> {
    chromium.navigate(url).await?;
    chromium
        .wait_for(
            "window.kehastusCameraPage && (kehastusCameraPage.error !== null || kehastusCameraPage.pictures >= 3)",
            Duration::from_secs(180),
        )
        .await?;
    let error = chromium.eval("kehastusCameraPage.error").await?;
    anyhow::ensure!(error.is_null(), "{label}: {error}");
    let start = chromium.eval("kehastusCameraPage.pictures").await?;
    tokio::time::sleep(Duration::from_secs(10)).await;
    let end = chromium.eval("kehastusCameraPage.pictures").await?;
    let count = end.as_f64().unwrap_or(0.0) - start.as_f64().unwrap_or(0.0);
    Ok(Sample {
        label,
        per_s: count / 10.0,
    })
}

async fn bare_rate(chromium: &mut Chromium, url: &str, label: String) -> anyhow::Result<Sample> {
    chromium.navigate(url).await?;
    chromium.eval(BARE).await?;
    chromium
        .wait_for(
            "window.bare && (bare.error !== null || bare.pictures >= 3)",
            Duration::from_secs(180),
        )
        .await?;
    let error = chromium.eval("bare.error").await?;
    anyhow::ensure!(error.is_null(), "{label}: {error}");
    tokio::time::sleep(Duration::from_secs(10)).await;
    let per_s = chromium
        .eval(&format!("{RATE}(bare.times, 10)"))
        .await?
        .as_f64()
        .unwrap_or(f64::NAN);
    Ok(Sample { label, per_s })
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let Some(binary) = find_chromium() else {
        println!("skipped: Chromium is not installed");
        return Ok(());
    };
    let video = repo_root().join("../shared/data/videos/tfjs-squats/pose_squats_640x480.mjpeg");
    let Ok(video) = video.canonicalize() else {
        println!("skipped: {} is missing", video.display());
        return Ok(());
    };
    let needed = [
        repo_root().join("www/pkg/camera.js"),
        repo_root().join("www/node_modules/@mediapipe/pose/pose.js"),
    ];
    if let Some(missing) = needed.iter().find(|f| !f.is_file()) {
        println!(
            "skipped: {} is missing (cargo xtask web)",
            missing.display()
        );
        return Ok(());
    }
    let bridge = spawn_bridge().await?;
    let (port, token) = (bridge.local_addr().port(), bridge.token().to_owned());
    let fake_camera = [
        "--use-fake-device-for-media-stream".to_owned(),
        "--use-fake-ui-for-media-stream".to_owned(),
        format!("--use-file-for-fake-video-capture={}", video.display()),
    ];
    let mut chromium = Chromium::launch_with(&binary, &fake_camera).await?;
    let mut rows: Vec<(Sample, Sample)> = Vec::new();
    for (complexity, model) in ["lite", "full", "heavy"].iter().enumerate() {
        for inference in ["cpu", "gpu"] {
            let bare = bare_rate(
                &mut chromium,
                &format!(
                    "http://localhost:{port}/style.css?complexity={complexity}&inference={inference}"
                ),
                format!("BlazePose alone, {model}, {inference}"),
            )
            .await?;
            let page = page_rate(
                &mut chromium,
                &format!(
                    "http://localhost:{port}/camera?token={token}&name=bench&model={model}&inference={inference}"
                ),
                format!("camera page, {model}, {inference}"),
            )
            .await?;
            rows.push((bare, page));
        }
    }
    chromium.close().await;
    bridge.shutdown().await?;
    println!(
        "BlazePose detections per second, headless Chromium (SwiftShader WebGL), fake camera \
         640×480, 10 s each"
    );
    println!(
        "{:<34} {:>10} | {:<30} {:>10} {:>8}",
        "baseline", "per s", "page", "per s", "ratio"
    );
    for (bare, page) in &rows {
        println!(
            "{:<34} {:>10.1} | {:<30} {:>10.1} {:>7.2}×",
            bare.label,
            bare.per_s,
            page.label,
            page.per_s,
            page.per_s / bare.per_s
        );
    }
    Ok(())
}
