//! Prints jitter and lag of every position filter with its default settings on the synthetic
//! Kinect-like signal (rest, 1 m/s walk, rest; 4 mm noise per axis), averaged over 50 seeds.
//! Run: `cargo bench -p bridge --bench filter_table`.

use bridge::filter::eval::evaluate_seeds;
use shared::filter::{FilterSettings, PositionFilterKind};

fn main() {
    let noise_m = 0.004;
    let seeds = 50;
    let raw = evaluate_seeds(
        &FilterSettings {
            kind: PositionFilterKind::None,
            ..FilterSettings::default()
        },
        noise_m,
        seeds,
    );
    println!("filter                 jitter at rest   lag at 1 m/s   worst error   jitter vs raw");
    for (name, kind) in [
        ("none", PositionFilterKind::None),
        ("moving average (5)", PositionFilterKind::MovingAverage),
        ("Holt (Kinect SDK)", PositionFilterKind::Holt),
        ("One Euro (default)", PositionFilterKind::OneEuro),
    ] {
        let settings = FilterSettings {
            kind,
            ..FilterSettings::default()
        };
        let f = evaluate_seeds(&settings, noise_m, seeds);
        println!(
            "{name:<22} {:>9.2} mm {:>11.1} ms {:>10.1} mm {:>12.2}",
            f.jitter_mm,
            f.lag_ms,
            f.worst_error_mm,
            f.jitter_mm / raw.jitter_mm
        );
    }
}
