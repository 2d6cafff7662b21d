//! Frame time of the stage page in headless Chromium with six avatars, plain and dressed (a
//! gradient, a fill light and contact shadows), against a baseline from the same run: the same
//! six performers in the skeleton view (same page, link, interpolation and labels; no skinning,
//! no avatar draws). Also prints the bundles' sizes and budgets.
//!
//! Frame time is the page's own work per animation frame (poll, interpolate, pose six rigs,
//! encode and submit), from `window.kehastusStage.frameMsP50/P95`; SwiftShader then renders on
//! the CPU too, which the drawn-per-second column shows. Run with the release bundles built:
//! `cargo xtask web && cargo bench -p integration_tests --bench stage_frame_time`.

use std::time::Duration;

use integration_tests::chromium::{Chromium, find_chromium};
use integration_tests::repo_root;
use serde_json::Value;
use shared::look::{Background, Light, Lights, StageOutput};
use shared::show::Command;

struct Sample {
    label: &'static str,
    p50_ms: f64,
    p95_ms: f64,
    drawn_per_s: f64,
    avatars: f64,
}

async fn measure(
    chromium: &mut Chromium,
    base: &str,
    label: &'static str,
    query: &str,
    ready: &str,
) -> anyhow::Result<Sample> {
    chromium.navigate(&format!("{base}/{query}")).await?;
    chromium.wait_for(ready, Duration::from_secs(90)).await?;
    tokio::time::sleep(Duration::from_secs(3)).await; // Past the first loads and compiles.
    let (mut p50, mut p95, mut drawn, mut avatars) = (Vec::new(), Vec::new(), Vec::new(), 0.0);
    for _ in 0..8 {
        tokio::time::sleep(Duration::from_secs(1)).await;
        let s = chromium
            .eval("[kehastusStage.frameMsP50, kehastusStage.frameMsP95, kehastusStage.drawnPerS, kehastusStage.avatars]")
            .await?;
        let get = |i: usize| s.get(i).and_then(Value::as_f64).unwrap_or(f64::NAN);
        p50.push(get(0));
        p95.push(get(1));
        drawn.push(get(2));
        avatars = get(3);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Ok(Sample {
        label,
        p50_ms: median(&mut p50),
        p95_ms: median(&mut p95),
        drawn_per_s: median(&mut drawn),
        avatars,
    })
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let Some(binary) = find_chromium() else {
        println!("skipped: Chromium is not installed");
        return Ok(());
    };
    let pkg = repo_root().join("www/pkg");
    if !pkg.join("stage_webgpu.js").is_file() {
        println!("skipped: no bundles in {} (cargo xtask web)", pkg.display());
        return Ok(());
    }
    // Six performers all the time: a take of the demo's crowd, replayed in a loop.
    let bridge = integration_tests::spawn_crowd_bridge().await?;
    let base = format!("http://{}", bridge.local_addr());
    let (mut operator, _, _) = integration_tests::connect_with_token(
        bridge.local_addr(),
        shared::Role::Operator,
        Some(bridge.token()),
    )
    .await?;
    // The main output plain (no shadows, the plain background: the stage before stagecraft)
    // or dressed (a gradient, key and fill light, contact shadows).
    let plain = StageOutput {
        shadows: false,
        ..StageOutput::named("main")
    };
    let dressed = StageOutput {
        background: Background {
            top: [30, 40, 90],
            bottom: [200, 120, 80],
        },
        lights: Lights {
            fill: Light {
                intensity: 0.35,
                ..Lights::default().fill
            },
            ..Lights::default()
        },
        shadows: true,
        ..StageOutput::named("main")
    };
    let mut chromium = Chromium::launch(&binary).await?;
    let six = "window.kehastusStage && kehastusStage.occupiedSlots >= 6";
    let avatars = format!("{six} && kehastusStage.avatars >= 6");
    let mut samples = Vec::new();
    let mut id = 0;
    for (label, query, ready, output) in [
        (
            "six skeletons, WebGPU (baseline)",
            "?view=skeleton",
            six.to_owned(),
            &plain,
        ),
        ("six avatars, WebGPU", "", avatars.clone(), &plain),
        (
            "six avatars, shadows, gradient, WebGPU",
            "",
            avatars.clone(),
            &dressed,
        ),
        (
            "six skeletons, WebGL2 (baseline)",
            "?view=skeleton&backend=webgl2",
            six.to_owned(),
            &plain,
        ),
        (
            "six avatars, WebGL2",
            "?backend=webgl2",
            avatars.clone(),
            &plain,
        ),
        (
            "six avatars, shadows, gradient, WebGL2",
            "?backend=webgl2",
            avatars.clone(),
            &dressed,
        ),
    ] {
        id += 1;
        let set = Command::SetStageOutput(Box::new(output.clone()));
        integration_tests::command(&mut operator, id, set)
            .await?
            .map_err(|e| anyhow::anyhow!(e))?;
        samples.push(measure(&mut chromium, &base, label, query, &ready).await?);
    }
    chromium.close().await;
    bridge.shutdown().await?;

    println!(
        "stage frame time, headless Chromium (SwiftShader), 1280×720, medians of 8 one-second windows"
    );
    println!(
        "{:<36} {:>8} {:>8} {:>9} {:>8} {:>9}",
        "page", "p50 ms", "p95 ms", "drawn/s", "avatars", "p50 ratio"
    );
    for pair in samples.chunks(3) {
        let baseline = pair[0].p50_ms;
        for s in pair {
            println!(
                "{:<36} {:>8.2} {:>8.2} {:>9.1} {:>8.0} {:>8.2}×",
                s.label,
                s.p50_ms,
                s.p95_ms,
                s.drawn_per_s,
                s.avatars,
                s.p50_ms / baseline
            );
        }
    }
    let sizes = std::fs::read_to_string(pkg.join("sizes.json"))?;
    println!("bundles (www/pkg/sizes.json; gzip budgets enforced by cargo xtask web):\n{sizes}");
    Ok(())
}
