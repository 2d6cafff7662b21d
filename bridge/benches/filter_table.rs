//! Prints jitter and lag of every position filter with its default settings:
//! - on the synthetic Kinect-like signal with ground truth (rest, 1 m/s walk, rest; 4 mm noise
//!   per axis), averaged over 50 seeds;
//! - on the real recordings in ../shared/data (when present), against a zero-lag reference (a
//!   centred 9-frame mean): arm joints of the MSR waves and drawings, all joints of Kinectron.
//!
//! Run: `cargo bench -p bridge --bench filter_table`.

use bridge::eval::filters::{Figures, evaluate_recording, evaluate_seeds};
use shared::JointId;
use shared::filter::{FilterSettings, PositionFilterKind};

const FILTERS: [(&str, PositionFilterKind); 4] = [
    ("none", PositionFilterKind::None),
    ("moving average (5)", PositionFilterKind::MovingAverage),
    ("Holt (Kinect SDK)", PositionFilterKind::Holt),
    ("One Euro (default)", PositionFilterKind::OneEuro),
];

fn settings(kind: PositionFilterKind) -> FilterSettings {
    FilterSettings {
        kind,
        ..FilterSettings::default()
    }
}

fn print_table(title: &str, figures: impl Fn(PositionFilterKind) -> Figures) {
    println!("\n{title}");
    println!("| filter | jitter at rest (mm) | lag (ms) | worst error (mm) | jitter vs none |");
    println!("|---|---|---|---|---|");
    let raw = figures(PositionFilterKind::None);
    for (name, kind) in FILTERS {
        let f = figures(kind);
        println!(
            "| {name} | {:.2} | {:.1} | {:.1} | {:.2} |",
            f.jitter_mm,
            f.lag_ms,
            f.worst_error_mm,
            f.jitter_mm / raw.jitter_mm
        );
    }
}

fn main() {
    print_table(
        "Synthetic 1 m/s ramp, 4 mm noise, 50 seeds (ground truth)",
        |kind| evaluate_seeds(&settings(kind), 0.004, 50),
    );
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/skeletons");
    let arm = [
        JointId::ShoulderRight,
        JointId::ElbowRight,
        JointId::WristRight,
        JointId::HandRight,
        JointId::ElbowLeft,
        JointId::WristLeft,
        JointId::HandLeft,
    ];
    for (file, joints) in [
        ("msr-labanotation/Ges01_wavehand.csv", &arm[..]),
        ("msr-labanotation/Ges02_balancinghands.csv", &arm[..]),
        ("msr-labanotation/Ges03_drawlines.csv", &arm[..]),
        ("kinectron/recorded_skeleton.json", &JointId::ALL[..]),
    ] {
        let path = data.join(file);
        let Ok(frames) = bridge::take::load_any(&path) else {
            println!("\n(skipped {}: not here)", path.display());
            continue;
        };
        print_table(
            &format!(
                "{file} ({} frames, centred 9-frame reference)",
                frames.len()
            ),
            |kind| evaluate_recording(&settings(kind), &frames, joints),
        );
    }
}
