//! Frame time of the stage page in headless Chromium with six avatars, plain and dressed (a
//! gradient, a fill light and contact shadows), against a baseline from the same run: the same
//! six performers in the skeleton view (same page, link, interpolation and labels; no skinning,
//! no avatar draws). Then six real VRMs (cryptovoxels.vrm from ../shared/data), bare and with
//! the studio set and shadows, against the renderer a user would otherwise pick, in the same
//! Chromium: a three.js + three-vrm page (`tests/node/peer/three_stage.html`, from the npm
//! registry) drawing the same model in every slot from the same stream. Besides each page's own
//! work per frame, Chromium's CPU time per drawn frame (every process, SwiftShader's GPU process
//! included) from `/proc`. Also prints the bundles' sizes and budgets.
//!
//! Frame time is the page's own work per animation frame (poll, interpolate, pose six rigs,
//! encode and submit), from `window.kehastusStage.frameMsP50/P95`; SwiftShader then renders on
//! the CPU too, which the drawn-per-second column shows. Run with the release bundles built:
//! `cargo xtask web && cargo bench -p integration_tests --bench stage_frame_time`.
#![allow(
    clippy::too_many_lines,
    reason = "a bench is one run, measured step after step"
)]

use std::collections::BTreeMap;
use std::time::Duration;

use integration_tests::chromium::{Chromium, bench_prerequisites};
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
    /// Chromium's CPU time per frame drawn over the window, milliseconds.
    cpu_ms_per_frame: f64,
    /// The same by process type and thread name (live threads only), milliseconds per frame.
    threads_ms_per_frame: BTreeMap<String, f64>,
}

/// Opens `url`, waits for `ready`, and samples the page's figures (in `window[object]`) once a
/// second for eight seconds.
async fn measure(
    chromium: &mut Chromium,
    url: &str,
    object: &str,
    label: &'static str,
    ready: &str,
) -> anyhow::Result<Sample> {
    chromium.navigate(url).await?;
    chromium.wait_for(ready, Duration::from_secs(90)).await?;
    tokio::time::sleep(Duration::from_secs(3)).await; // Past the first loads and compiles.
    let (mut p50, mut p95, mut drawn, mut avatars) = (Vec::new(), Vec::new(), Vec::new(), 0.0);
    let frames = format!("{object}.framesDrawn");
    let frames_before = chromium.eval(&frames).await?.as_f64().unwrap_or(0.0);
    let cpu_before = chromium.cpu_time().unwrap_or_default();
    let threads_before = chromium.cpu_time_by_thread().unwrap_or_default();
    for _ in 0..8 {
        tokio::time::sleep(Duration::from_secs(1)).await;
        let s = chromium
            .eval(&format!(
                "[{object}.frameMsP50, {object}.frameMsP95, {object}.drawnPerS, {object}.avatars]"
            ))
            .await?;
        let get = |i: usize| s.get(i).and_then(Value::as_f64).unwrap_or(f64::NAN);
        p50.push(get(0));
        p95.push(get(1));
        drawn.push(get(2));
        avatars = get(3);
    }
    let cpu = chromium
        .cpu_time()
        .unwrap_or_default()
        .saturating_sub(cpu_before);
    let threads_after = chromium.cpu_time_by_thread().unwrap_or_default();
    let frames_drawn = chromium.eval(&frames).await?.as_f64().unwrap_or(0.0) - frames_before;
    let threads_ms_per_frame = threads_after
        .iter()
        .map(|(name, after)| {
            let before = threads_before.get(name).copied().unwrap_or_default();
            let ms = after.saturating_sub(before).as_secs_f64() * 1000.0;
            (name.clone(), ms / frames_drawn.max(1.0))
        })
        .collect();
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
        cpu_ms_per_frame: cpu.as_secs_f64() * 1000.0 / frames_drawn.max(1.0),
        threads_ms_per_frame,
    })
}

/// Sends one operator command on a connection of its own (one kept open would fill with frames
/// while the pages are measured, and the bridge drops a client that does not read).
async fn operate(
    addr: std::net::SocketAddr,
    token: &str,
    id: u32,
    command: Command,
) -> anyhow::Result<()> {
    let (mut ws, _, _) =
        integration_tests::connect_with_token(addr, shared::Role::Operator, Some(token)).await?;
    integration_tests::command(&mut ws, id, command)
        .await?
        .map_err(|e| anyhow::anyhow!(e))
}

/// Serves `tests/node` (the peer page and three, three-vrm under `node_modules/`) and the
/// shared avatars under `/avatars/` on a loopback port of its own.
async fn serve_peer() -> anyhow::Result<std::net::SocketAddr> {
    let node = repo_root().join("tests/node");
    let avatars = repo_root().join("../shared/data/avatars");
    let app = axum::Router::new()
        .nest_service("/avatars", bridge::files::plain_files(&avatars))
        .fallback_service(bridge::files::plain_files(&node));
    let listener = tokio::net::TcpListener::bind(("127.0.0.1", 0)).await?;
    let addr = listener.local_addr()?;
    tokio::spawn(async move { axum::serve(listener, app).await });
    Ok(addr)
}

/// The table of `samples`, in groups of `group_sizes` rows, each row's p50 against its
/// group's first.
fn print_table(title: &str, baseline_label: &str, samples: &[Sample], group_sizes: &[usize]) {
    println!("{title}");
    println!(
        "{:<44} {:>7} {:>7} {:>8} {:>7} {:>9} {:>9}",
        "page", "p50 ms", "p95 ms", "drawn/s", "avatars", "CPU ms/fr", "p50 ratio"
    );
    let mut rest = samples;
    for size in group_sizes {
        let (group, after) = rest.split_at((*size).min(rest.len()));
        rest = after;
        let Some(baseline) = group.first().map(|s| s.p50_ms) else {
            continue;
        };
        for s in group {
            println!(
                "{:<44} {:>7.2} {:>7.2} {:>8.1} {:>7.0} {:>9.1} {:>8.2}×",
                s.label,
                s.p50_ms,
                s.p95_ms,
                s.drawn_per_s,
                s.avatars,
                s.cpu_ms_per_frame,
                s.p50_ms / baseline
            );
        }
    }
    println!("(ratios against the first row of each group: {baseline_label})");
}

/// Where each page's CPU per drawn frame went: the threads that took at least 1 ms of one.
fn print_threads(samples: &[Sample]) {
    let mut names: Vec<&String> = samples
        .iter()
        .flat_map(|s| s.threads_ms_per_frame.iter())
        .filter(|(_, ms)| **ms >= 1.0)
        .map(|(name, _)| name)
        .collect();
    names.sort();
    names.dedup();
    println!("CPU ms per drawn frame by thread (columns: the rows above, in order)");
    for name in names {
        let cells: Vec<String> = samples
            .iter()
            .map(|s| {
                let ms = s.threads_ms_per_frame.get(name).copied().unwrap_or(0.0);
                format!("{ms:>7.1}")
            })
            .collect();
        println!("{name:<44} {}", cells.join(" "));
    }
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let Some(binary) = bench_prerequisites("stage.js") else {
        return Ok(());
    };
    // Six performers all the time: a take of the demo's crowd, replayed in a loop.
    let bridge = integration_tests::spawn_crowd_bridge().await?;
    let base = format!("http://{}", bridge.local_addr());
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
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
    // The plain output through a projection: pinned off-square, a 5 × 5 grid warp with its
    // middle moved, a soft edge on the right, a feathered mask in a corner (what a warped,
    // blended output costs over the plain one).
    let mut projection = shared::projection::Projection::default();
    projection.pin.corners = [[0.04, 0.03], [0.97, 0.0], [0.93, 0.98], [0.0, 1.0]];
    let mut grid = shared::projection::GridWarp::at_rest(5, 5)?;
    grid.points[12] = [0.52, 0.47];
    projection.grid = Some(grid);
    projection.edges[1].width = 0.2;
    projection.masks.push(shared::projection::Mask {
        points: vec![[0.0, 0.75], [0.25, 0.75], [0.25, 1.0], [0.0, 1.0]],
        feather: 0.05,
    });
    let warped = StageOutput {
        projection,
        ..plain.clone()
    };
    let mut chromium = Chromium::launch(&binary).await?;
    let six = "window.kehastusStage && kehastusStage.occupiedSlots >= 6";
    let avatars = format!("{six} && kehastusStage.avatars >= 6");
    // No backend asked: the stage picks WebGL2 where WebGPU's adapter is software (here).
    let automatic = format!("{avatars} && kehastusStage.backend === 'WebGL2'");
    let mut samples = Vec::new();
    let mut id = 0;
    // Two groups, each against its backend's skeleton view: WebGPU (rows 0-3), WebGL2 (4-8).
    for (label, query, ready, output) in [
        (
            "six skeletons, WebGPU (baseline)",
            "?view=skeleton&backend=webgpu",
            six.to_owned(),
            &plain,
        ),
        (
            "six avatars, WebGPU",
            "?backend=webgpu",
            avatars.clone(),
            &plain,
        ),
        (
            "six avatars, shadows, gradient, WebGPU",
            "?backend=webgpu",
            avatars.clone(),
            &dressed,
        ),
        (
            "six avatars, warp + blend + mask, WebGPU",
            "?backend=webgpu",
            avatars.clone(),
            &warped,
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
        (
            "six avatars, no backend asked (picks WebGL2)",
            "",
            automatic.clone(),
            &plain,
        ),
        (
            "six avatars, warp + blend + mask, WebGL2",
            "?backend=webgl2",
            avatars.clone(),
            &warped,
        ),
    ] {
        id += 1;
        let set = Command::SetStageOutput(Box::new(output.clone()));
        operate(addr, &token, id, set).await?;
        let url = format!("{base}/{query}");
        samples.push(measure(&mut chromium, &url, "kehastusStage", label, &ready).await?);
    }
    print_table(
        "stage frame time, headless Chromium (SwiftShader), 1280×720, medians of 8 one-second windows",
        "the skeleton view on the same backend",
        &samples,
        &[4, 5],
    );
    // What the projection pass costs: the warped rows against the plain avatars beside them.
    for (warped_row, plain_row, backend) in [(3, 1, "WebGPU"), (8, 5, "WebGL2")] {
        if let (Some(w), Some(p)) = (samples.get(warped_row), samples.get(plain_row)) {
            println!(
                "projection (pin, 5 × 5 grid warp, soft edge, feathered mask), {backend}: p50 \
                 {:.2}× the plain avatars', {:.2} ms more; CPU per drawn frame {:.2}×",
                w.p50_ms / p.p50_ms,
                w.p50_ms - p.p50_ms,
                w.cpu_ms_per_frame / p.cpu_ms_per_frame
            );
        }
    }
    print_threads(&samples);

    // Six real VRMs against three.js + three-vrm drawing the same from the same stream.
    let vrm_path = repo_root().join("../shared/data/avatars/Cryptovoxels-VRM0/cryptovoxels.vrm");
    match std::fs::read(&vrm_path) {
        Err(err) => println!(
            "skipped the three.js comparison: {} ({err})",
            vrm_path.display()
        ),
        Ok(vrm) => {
            let (status, body) =
                integration_tests::upload(addr, "cryptovoxels.vrm", Some(&token), &vrm).await?;
            anyhow::ensure!(status == 201, "upload: {status} {body}");
            for slot in 0..6 {
                id += 1;
                let model = Command::SetModel {
                    slot,
                    model: Some("cryptovoxels.vrm".to_owned()),
                };
                operate(addr, &token, id, model).await?;
            }
            let peer = serve_peer().await?;
            let three = format!(
                "http://{peer}/peer/three_stage.html?bridge={}&model=/avatars/Cryptovoxels-VRM0/cryptovoxels.vrm",
                bridge.local_addr()
            );
            let dressed_set = StageOutput {
                set: Some(shared::avatar::studio_set::STUDIO_SET_NAME.to_owned()),
                ..dressed.clone()
            };
            let vrms =
                format!("{avatars} && kehastusStage.slotModels.startsWith('cryptovoxels.vrm,')");
            let with_set = format!("{vrms} && kehastusStage.set === 'studio.glb'");
            let mut compared = Vec::new();
            for (label, url, object, ready, output) in [
                (
                    "three.js + three-vrm, WebGL2 (peer)",
                    three.clone(),
                    "threeStage",
                    "window.threeStage && threeStage.avatars >= 6".to_owned(),
                    &plain,
                ),
                (
                    "Kehastus, WebGL2",
                    format!("{base}/?backend=webgl2"),
                    "kehastusStage",
                    vrms.clone(),
                    &plain,
                ),
                (
                    "Kehastus, set + shadows + gradient, WebGL2",
                    format!("{base}/?backend=webgl2"),
                    "kehastusStage",
                    with_set.clone(),
                    &dressed_set,
                ),
                (
                    "Kehastus, WebGPU",
                    format!("{base}/?backend=webgpu"),
                    "kehastusStage",
                    vrms.clone(),
                    &plain,
                ),
                (
                    "Kehastus, set + shadows + gradient, WebGPU",
                    format!("{base}/?backend=webgpu"),
                    "kehastusStage",
                    with_set.clone(),
                    &dressed_set,
                ),
            ] {
                id += 1;
                let set = Command::SetStageOutput(Box::new(output.clone()));
                operate(addr, &token, id, set).await?;
                compared.push(measure(&mut chromium, &url, object, label, &ready).await?);
            }
            print_table(
                "six cryptovoxels.vrm from the same stream, same Chromium run",
                "three.js 0.187 + three-vrm 3.5.5",
                &compared,
                &[compared.len()],
            );
            print_threads(&compared);
        }
    }
    chromium.close().await;
    bridge.shutdown().await?;

    let sizes = std::fs::read_to_string(repo_root().join("www/pkg/sizes.json"))?;
    println!("bundles (www/pkg/sizes.json; gzip budgets enforced by cargo xtask web):\n{sizes}");
    Ok(())
}
