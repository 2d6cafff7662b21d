//! The dashboard's own work per frame in headless Chromium: eframe's time for a frame (the
//! dashboard's logic, egui's layout and tessellation, and painting with WebGL, SwiftShader's
//! share of it included where it runs inside the call) from `kehastusOperator.frameCpuMs`,
//! sampled ten times a second, and Chromium's CPU time per repaint from `/proc`, with six
//! tracked performers streaming (a take of the demo's crowd, replayed) on the panel that opens
//! first (the slots, every figure changing every frame) at a tablet's 1024 × 768.
//!
//! Each row is a bundle: the one `cargo xtask web` made (`operator`) against the one for browsers
//! without wasm SIMD (`operator_compat`, also not optimized by wasm-opt), the baseline in the
//! same run when two builds of `operator` (other profile settings) are compared in two runs.
//! Run with the release bundles built:
//! `cargo xtask web && cargo bench -p integration_tests --bench dashboard_frame_time`.

use std::time::Duration;

use integration_tests::chromium::{Chromium, bench_prerequisites};
use serde_json::{Value, json};

struct Sample {
    label: String,
    p50_ms: f64,
    p95_ms: f64,
    repaints_per_s: f64,
    chromium_ms_per_repaint: f64,
}

/// Opens the dashboard with `bundle`, waits until six performers stream, and samples its frame
/// time for eight seconds.
async fn measure(chromium: &mut Chromium, url: &str, label: String) -> anyhow::Result<Sample> {
    chromium.navigate(url).await?;
    chromium
        .wait_for(
            "window.kehastusOperator && kehastusOperator.framesReceived > 60 \
             && kehastusOperator.slots.split(',').filter(s => s === 'Tracking').length >= 6",
            Duration::from_secs(90),
        )
        .await?;
    tokio::time::sleep(Duration::from_secs(3)).await; // Past the first loads and compiles.
    let repaints = |v: Value| v.as_f64().unwrap_or(0.0);
    let repaints_before = repaints(chromium.eval("kehastusOperator.repaints").await?);
    let cpu_before = chromium.cpu_time().unwrap_or_default();
    let started = std::time::Instant::now();
    let mut frame_ms = Vec::new();
    while started.elapsed() < Duration::from_secs(8) {
        tokio::time::sleep(Duration::from_millis(100)).await;
        let ms = chromium.eval("kehastusOperator.frameCpuMs").await?;
        if let Some(ms) = ms.as_f64().filter(|ms| ms.is_finite()) {
            frame_ms.push(ms);
        }
    }
    let seconds = started.elapsed().as_secs_f64();
    let painted = repaints(chromium.eval("kehastusOperator.repaints").await?) - repaints_before;
    let cpu = chromium
        .cpu_time()
        .unwrap_or_default()
        .saturating_sub(cpu_before);
    anyhow::ensure!(!frame_ms.is_empty(), "{label}: no frame time was reported");
    frame_ms.sort_by(f64::total_cmp);
    let at = |q: f64| frame_ms[((frame_ms.len() - 1) as f64 * q).round() as usize];
    Ok(Sample {
        label,
        p50_ms: at(0.5),
        p95_ms: at(0.95),
        repaints_per_s: painted / seconds,
        chromium_ms_per_repaint: cpu.as_secs_f64() * 1e3 / painted.max(1.0),
    })
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let Some(binary) = bench_prerequisites("operator.js") else {
        return Ok(());
    };
    let bridge = integration_tests::spawn_crowd_bridge().await?;
    let base = format!("http://{}", bridge.local_addr());
    let token = bridge.token().to_owned();
    let mut chromium = Chromium::launch(&binary).await?;
    chromium
        .call(
            "Emulation.setDeviceMetricsOverride",
            json!({"width": 1024, "height": 768, "deviceScaleFactor": 1, "mobile": false}),
        )
        .await?;
    let rows = [
        ("operator (cargo xtask web)", ""),
        ("operator_compat (no SIMD, no wasm-opt)", "&bundle=compat"),
    ];
    let mut samples = Vec::new();
    // Twice each, alternating, so that the machine's drift falls on both.
    for _ in 0..2 {
        for (label, query) in rows {
            let url = format!("{base}/operator?token={token}{query}");
            samples.push(measure(&mut chromium, &url, label.to_owned()).await?);
        }
    }
    println!(
        "dashboard frame time, headless Chromium (SwiftShader), 1024×768, six performers streaming"
    );
    println!(
        "{:<44} {:>7} {:>7} {:>10} {:>14} {:>9}",
        "bundle", "p50 ms", "p95 ms", "repaints/s", "Chromium ms/rp", "p50 ratio"
    );
    let baseline = samples[0].p50_ms;
    for s in &samples {
        println!(
            "{:<44} {:>7.2} {:>7.2} {:>10.1} {:>14.2} {:>8.2}×",
            s.label,
            s.p50_ms,
            s.p95_ms,
            s.repaints_per_s,
            s.chromium_ms_per_repaint,
            s.p50_ms / baseline
        );
    }
    println!("(ratios against the first row)");
    chromium.close().await;
    bridge.shutdown().await
}
