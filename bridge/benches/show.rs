//! What one operator command costs the bridge: checking and applying it (`ShowState::apply`),
//! and the atomic save that follows (write a temporary file, fsync, rename, fsync the folder),
//! against a baseline from the same run: serializing the show to JSON, which the save does
//! anyway. The save bounds how fast a dashboard slider can move the show; the frame budget is
//! 33 ms.
//!
//! Run: `cargo bench -p bridge --bench show`.

use std::hint::black_box;
use std::time::Instant;

use bridge::show::store::{SavedShow, ShowFile};
use shared::show::{CalibrationSettings, Command, ModelInfo, ShowState};

fn main() {
    let dir = std::env::temp_dir().join(format!("kehastus-bench-show-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let file = ShowFile::new(dir.join("show.json"));
    let mut show = ShowState {
        models: (0..40)
            .map(|i| ModelInfo {
                name: format!("model-{i}.vrm"),
                size_bytes: 12_000_000,
                problem: None,
            })
            .collect(),
        ..ShowState::default()
    };
    let saved = SavedShow::new("0123456789abcdef0123456789abcdef".to_owned(), show.clone());

    let n = 20_000;
    let start = Instant::now();
    for i in 0..n {
        let command = Command::SetCalibration(CalibrationSettings {
            yaw_deg: (i % 360) as f32 - 180.0,
            ..CalibrationSettings::default()
        });
        black_box(show.apply(black_box(&command)).ok());
    }
    let apply_ns = start.elapsed().as_secs_f64() * 1e9 / f64::from(n);

    let start = Instant::now();
    for _ in 0..n {
        black_box(serde_json::to_string_pretty(black_box(&saved)).ok());
    }
    let serialize_us = start.elapsed().as_secs_f64() * 1e6 / f64::from(n);

    let saves = 200;
    let mut worst_ms = 0.0f64;
    let start = Instant::now();
    for _ in 0..saves {
        let one = Instant::now();
        if let Err(err) = file.save(&saved) {
            eprintln!("save failed: {err}");
            return;
        }
        worst_ms = worst_ms.max(one.elapsed().as_secs_f64() * 1e3);
    }
    let save_us = start.elapsed().as_secs_f64() * 1e6 / f64::from(saves);
    let bytes = std::fs::metadata(file.path()).map_or(0, |m| m.len());
    std::fs::remove_dir_all(&dir).ok();

    println!("show: one command, checked and applied: {apply_ns:.0} ns");
    println!("show: serialize to JSON (baseline):     {serialize_us:.2} µs");
    println!(
        "show: atomic save of {bytes} bytes:        {save_us:.0} µs ({:.1}× the baseline), worst {worst_ms:.1} ms",
        save_us / serialize_us
    );
    println!(
        "show: commands per second the save allows: {:.0}",
        1e6 / (save_us + apply_ns * 1e-3)
    );
}
