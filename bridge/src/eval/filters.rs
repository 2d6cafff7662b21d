//! How well a filter does: jitter at rest and lag in motion, on a synthetic Kinect-like signal
//! with ground truth. Used by the tests (which hold the default to its promise) and by the
//! `filter_table` bench, which prints the figures for every filter.

use glam::Vec3;
use shared::TrackingState;
use shared::filter::FilterSettings;

use crate::filter::JointFilter;

/// Frame period of the synthetic signal (the Kinect v2's 30 Hz).
pub const DT_S: f32 = 1.0 / 30.0;

/// One sample: time, true position, what the sensor reported.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Seconds since the start.
    pub t_s: f32,
    /// The truth.
    pub truth: Vec3,
    /// The truth plus sensor noise.
    pub measured: Vec3,
}

/// 3 s at rest, a 2 s walk at 1 m/s along +X, 3 s at rest; Gaussian noise of `noise_m` per axis
/// (the Kinect v2 jitters by a few millimetres at rest).
pub fn ramp_signal(seed: u64, noise_m: f32) -> Vec<Sample> {
    let mut rng = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut uniform = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        ((rng >> 11) as f64 / (1u64 << 53) as f64) as f32
    };
    let mut gaussian = move || {
        // Box–Muller.
        let u1 = uniform().max(1e-9);
        let u2 = uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
    };
    (0..240)
        .map(|i| {
            let t_s = i as f32 * DT_S;
            let x = (t_s - 3.0).clamp(0.0, 2.0);
            let truth = Vec3::new(x, 1.0, -2.5);
            let noise = Vec3::new(gaussian(), gaussian(), gaussian()) * noise_m;
            Sample {
                t_s,
                truth,
                measured: truth + noise,
            }
        })
        .collect()
}

/// A filter's figures on a signal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// RMS distance from the truth while at rest (after settling), millimetres.
    pub jitter_mm: f32,
    /// How far behind the truth the output is during the steady walk, milliseconds.
    pub lag_ms: f32,
    /// The largest distance from the truth anywhere, millimetres.
    pub worst_error_mm: f32,
}

/// Runs `settings`' filter over `signal` and measures it.
pub fn evaluate(settings: &FilterSettings, signal: &[Sample]) -> Figures {
    let mut filter = JointFilter::new(settings.kind);
    let mut rest_sq = 0.0f64;
    let mut rest_n = 0u32;
    let mut lag_sum_s = 0.0f64;
    let mut lag_n = 0u32;
    let mut worst = 0.0f32;
    for sample in signal {
        let out = filter.apply(sample.measured, TrackingState::Tracked, DT_S, settings);
        let error = out.distance(sample.truth);
        worst = worst.max(error);
        let at_rest = (1.0..3.0).contains(&sample.t_s) || (6.0..8.0).contains(&sample.t_s);
        if at_rest {
            rest_sq += f64::from(error * error);
            rest_n += 1;
        }
        if (3.5..5.0).contains(&sample.t_s) {
            // At 1 m/s, metres behind are seconds behind.
            lag_sum_s += f64::from(sample.truth.x - out.x);
            lag_n += 1;
        }
    }
    Figures {
        jitter_mm: ((rest_sq / f64::from(rest_n.max(1))).sqrt() * 1e3) as f32,
        lag_ms: (lag_sum_s / f64::from(lag_n.max(1)) * 1e3) as f32,
        worst_error_mm: worst * 1e3,
    }
}

/// Averages the figures over several noise seeds, so a lucky seed cannot decide a test.
pub fn evaluate_seeds(settings: &FilterSettings, noise_m: f32, seeds: u64) -> Figures {
    let mut total = Figures {
        jitter_mm: 0.0,
        lag_ms: 0.0,
        worst_error_mm: 0.0,
    };
    for seed in 1..=seeds {
        let figures = evaluate(settings, &ramp_signal(seed, noise_m));
        total.jitter_mm += figures.jitter_mm;
        total.lag_ms += figures.lag_ms;
        total.worst_error_mm = total.worst_error_mm.max(figures.worst_error_mm);
    }
    total.jitter_mm /= seeds as f32;
    total.lag_ms /= seeds as f32;
    total
}

/// A filter's figures on a real recording, which has no ground truth: the reference is a
/// centred (zero-lag, non-causal) 9-frame mean of the raw joint. Jitter is the RMS distance from
/// it where the joint is nearly still (under 0.15 m/s), lag the time shift of the reference that
/// best matches the output. Only the first body, only the given joints.
pub fn evaluate_recording(
    settings: &FilterSettings,
    frames: &[crate::source::RawFrame],
    joints: &[shared::JointId],
) -> Figures {
    const HALF: usize = 4;
    let mut rest_sq = 0.0f64;
    let mut rest_n = 0u32;
    let mut worst = 0.0f32;
    let mut shift_errors = vec![0.0f64; 76];
    let mut shift_n = 0u32;
    for &joint in joints {
        let series: Vec<(f32, Vec3)> = frames
            .iter()
            .filter_map(|f| {
                let j = f.bodies.first()?.joints[joint.index()];
                (j.state != TrackingState::NotTracked)
                    .then_some((f.sensor_time_micros as f32 * 1e-6, j.position_m))
            })
            .collect();
        if series.len() < 2 * HALF + 3 {
            continue;
        }
        let mut filter = JointFilter::new(settings.kind);
        let mut previous_t = series[0].0;
        let out: Vec<Vec3> = series
            .iter()
            .map(|&(t, p)| {
                let dt = (t - previous_t).clamp(1e-3, 0.5);
                previous_t = t;
                filter.apply(
                    p,
                    TrackingState::Tracked,
                    if dt > 1e-3 { dt } else { DT_S },
                    settings,
                )
            })
            .collect();
        let reference: Vec<(f32, Vec3)> = (HALF..series.len() - HALF)
            .map(|i| {
                let mean = series[i - HALF..=i + HALF]
                    .iter()
                    .map(|s| s.1)
                    .sum::<Vec3>()
                    / (2 * HALF + 1) as f32;
                (series[i].0, mean)
            })
            .collect();
        let at = |t: f32| -> Option<Vec3> {
            let k = reference.partition_point(|r| r.0 <= t);
            let (a, b) = (reference.get(k.checked_sub(1)?)?, reference.get(k)?);
            let u = ((t - a.0) / (b.0 - a.0).max(1e-6)).clamp(0.0, 1.0);
            Some(a.1.lerp(b.1, u))
        };
        for (k, &(t, reference_now)) in reference.iter().enumerate() {
            let i = k + HALF;
            // Skip the filter's first second: it starts from rest.
            if t - series[0].0 < 1.0 {
                continue;
            }
            let error = out[i].distance(reference_now);
            worst = worst.max(error);
            let speed = match (reference.get(k.wrapping_sub(1)), reference.get(k + 1)) {
                (Some(a), Some(b)) => a.1.distance(b.1) / (b.0 - a.0).max(1e-3),
                _ => f32::MAX,
            };
            if speed < 0.15 {
                rest_sq += f64::from(error * error);
                rest_n += 1;
            }
            let mut complete = true;
            let mut errors = [0.0f64; 76];
            for (shift, slot) in errors.iter_mut().enumerate() {
                match at(t - shift as f32 * 0.002) {
                    Some(r) => *slot = f64::from(out[i].distance_squared(r)),
                    None => complete = false,
                }
            }
            if complete {
                for (total, e) in shift_errors.iter_mut().zip(errors) {
                    *total += e;
                }
                shift_n += 1;
            }
        }
    }
    let best_shift = shift_errors
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(shift, _)| shift);
    Figures {
        jitter_mm: ((rest_sq / f64::from(rest_n.max(1))).sqrt() * 1e3) as f32,
        lag_ms: if shift_n > 0 {
            best_shift as f32 * 2.0
        } else {
            f32::NAN
        },
        worst_error_mm: worst * 1e3,
    }
}

#[cfg(test)]
mod tests {
    use shared::filter::PositionFilterKind;

    use super::*;

    fn figures(kind: PositionFilterKind) -> Figures {
        let settings = FilterSettings {
            kind,
            ..FilterSettings::default()
        };
        evaluate_seeds(&settings, 0.004, 20)
    }

    #[test]
    fn the_measure_sees_the_textbook_moving_average() {
        let raw = figures(PositionFilterKind::None);
        let ma = figures(PositionFilterKind::MovingAverage);
        // A 5-frame mean lags a ramp by 2 frames (66.7 ms) and cuts noise by √5.
        assert!((ma.lag_ms - 66.7).abs() < 3.0, "{ma:?}");
        assert!(
            (ma.jitter_mm / raw.jitter_mm - 0.447).abs() < 0.06,
            "{ma:?} vs {raw:?}"
        );
        assert!(raw.lag_ms.abs() < 2.0, "{raw:?}");
    }

    #[test]
    fn on_a_real_recording_the_default_also_beats_the_moving_average_on_lag() {
        let Some(path) =
            crate::take::import::shared_data("skeletons/msr-labanotation/Ges01_wavehand.csv")
        else {
            return;
        };
        let frames = crate::take::load_any(&path).unwrap();
        let hands = [
            shared::JointId::HandRight,
            shared::JointId::WristRight,
            shared::JointId::ElbowRight,
        ];
        let run = |kind| {
            evaluate_recording(
                &FilterSettings {
                    kind,
                    ..FilterSettings::default()
                },
                &frames,
                &hands,
            )
        };
        let ma = run(PositionFilterKind::MovingAverage);
        let default = run(PositionFilterKind::OneEuro);
        eprintln!("wave, moving average {ma:?}\nwave, default        {default:?}");
        assert!(default.lag_ms < ma.lag_ms, "{default:?} vs {ma:?}");
        assert!(
            ma.lag_ms > 40.0,
            "the measure sees the moving average's lag: {ma:?}"
        );
    }

    #[test]
    fn the_default_lags_far_less_than_the_seeds_moving_average_at_no_more_jitter() {
        let ma = figures(PositionFilterKind::MovingAverage);
        let default = figures(FilterSettings::default().kind);
        eprintln!("moving average {ma:?}\ndefault        {default:?}");
        assert!(default.jitter_mm <= ma.jitter_mm, "{default:?} vs {ma:?}");
        assert!(default.lag_ms < 0.4 * ma.lag_ms, "{default:?} vs {ma:?}");
    }
}
