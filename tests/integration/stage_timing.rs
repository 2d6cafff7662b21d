//! What the stage shows at each refresh against where the performer is at that moment, for the
//! stage's two timings and two filters: the pipeline over the real recordings and the demo,
//! frames arriving at their own times (no network: its share is measured in the browser test
//! `browser::the_stage_reports_its_sensor_to_screen_latency`), refreshes at 60 Hz sampled by the
//! stage's own `web::interpolate`. The truth at a refresh is the unfiltered stage joints of the
//! frames around it, interpolated to that moment. The offset that best lines the two up is the
//! whole chain's lag: the filter's and the stage's together.

use std::path::Path;

use bridge::pipeline::Pipeline;
use bridge::source::RawFrame;
use integration_tests::repo_root;
use shared::filter::{FilterSettings, PositionFilterKind};
use shared::{StageFrame, TrackingState};
use web::interpolate::{FrameHistory, Timing};

/// The display's refresh period, milliseconds.
const REFRESH_MS: f64 = 1000.0 / 60.0;

#[derive(Clone, Copy, Debug)]
struct Figures {
    /// Mean distance of a shown joint from where it is at that refresh, millimetres.
    error_mm: f64,
    /// The shift of the truth, milliseconds, at which the shown joints fit it best.
    lag_ms: f64,
    /// Mean error at that shift: what is left once the lag is taken out (prediction overshoot,
    /// the filter's smoothing), millimetres.
    error_at_lag_mm: f64,
}

fn pipeline_frames(raw: &[RawFrame], filter: FilterSettings) -> Vec<StageFrame> {
    let mut pipeline = Pipeline::new(Default::default(), Default::default(), filter);
    raw.iter()
        .map(|frame| pipeline.process(frame, frame.sensor_time_micros))
        .collect()
}

/// Every refresh's shown frame, with its time (ms on the frames' clock).
fn refreshes(frames: &[StageFrame], timing: Timing) -> Vec<(f64, StageFrame)> {
    let mut history = FrameHistory::default();
    let mut out = Vec::new();
    for (k, frame) in frames.iter().enumerate() {
        let arrival_ms = frame.bridge_time_micros as f64 / 1000.0;
        history.push(frame.clone(), arrival_ms);
        let next_ms = frames
            .get(k + 1)
            .map_or(arrival_ms, |f| f.bridge_time_micros as f64 / 1000.0);
        // The refreshes until the next frame arrives, on a 60 Hz grid.
        let mut refresh_ms = (arrival_ms / REFRESH_MS).ceil() * REFRESH_MS;
        while refresh_ms < next_ms {
            if let Some(sample) = history.sample(refresh_ms, timing) {
                out.push((refresh_ms, sample.frame));
            }
            refresh_ms += REFRESH_MS;
        }
    }
    out
}

/// Mean joint error of `shown` against `truth` shifted back by `shift_ms`.
fn error_mm(shown: &[(f64, StageFrame)], truth: &[StageFrame], shift_ms: f64) -> Option<f64> {
    let times: Vec<f64> = truth
        .iter()
        .map(|f| f.bridge_time_micros as f64 / 1000.0)
        .collect();
    let (mut sum, mut count) = (0.0, 0u64);
    for (at_ms, frame) in shown {
        let t = at_ms - shift_ms;
        let k = times.partition_point(|&x| x <= t);
        if k == 0 || k >= times.len() {
            continue;
        }
        let (a, b) = (&truth[k - 1], &truth[k]);
        let u = ((t - times[k - 1]) / (times[k] - times[k - 1]).max(1e-3)) as f32;
        for ((slot, ta), tb) in frame.slots.iter().zip(&a.slots).zip(&b.slots) {
            if slot.tracking_id.is_none()
                || slot.tracking_id != ta.tracking_id
                || ta.tracking_id != tb.tracking_id
            {
                continue;
            }
            let (Some(joints), Some(ja), Some(jb)) = (&slot.joints, &ta.joints, &tb.joints) else {
                continue;
            };
            for ((joint, a), b) in joints.iter().zip(ja).zip(jb) {
                if a.state != TrackingState::Tracked || b.state != TrackingState::Tracked {
                    continue;
                }
                let there = a.position_m.lerp(b.position_m, u);
                sum += f64::from(joint.position_m.distance(there));
                count += 1;
            }
        }
    }
    (count > 0).then(|| sum / count as f64 * 1000.0)
}

fn evaluate(raw: &[RawFrame], filter: FilterSettings, timing: Timing) -> Figures {
    let truth = pipeline_frames(
        raw,
        FilterSettings {
            kind: PositionFilterKind::None,
            ..FilterSettings::default()
        },
    );
    let shown = refreshes(&pipeline_frames(raw, filter), timing);
    let error = error_mm(&shown, &truth, 0.0).unwrap_or(f64::NAN);
    let (lag_ms, error_at_lag_mm) = (-10..=40)
        .map(|step| f64::from(step) * 5.0)
        .filter_map(|shift| Some((shift, error_mm(&shown, &truth, shift)?)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((f64::NAN, f64::NAN));
    Figures {
        error_mm: error,
        lag_ms,
        error_at_lag_mm,
    }
}

fn table(name: &str, raw: &[RawFrame]) -> [(String, Figures); 4] {
    let one_euro = FilterSettings::default();
    let seed = FilterSettings {
        kind: PositionFilterKind::MovingAverage,
        moving_average_frames: 5,
        ..FilterSettings::default()
    };
    let rows = [
        ("moving average 5 (the seed's), delay", seed, Timing::Delay),
        ("One Euro, delay (session 8)", one_euro, Timing::Delay),
        ("moving average 5, predict", seed, Timing::Predict),
        ("One Euro, predict (default)", one_euro, Timing::Predict),
    ]
    .map(|(label, filter, timing)| (label.to_owned(), evaluate(raw, filter, timing)));
    for (label, f) in &rows {
        eprintln!(
            "{name} | {label} | {:.1} mm | {:.0} ms | {:.1} mm",
            f.error_mm, f.lag_ms, f.error_at_lag_mm
        );
    }
    rows
}

fn recording(name: &str) -> Option<Vec<RawFrame>> {
    let path: &Path = &repo_root().join("../shared/data/skeletons").join(name);
    if !path.exists() {
        eprintln!("skipping: {} is not here", path.display());
        return None;
    }
    Some(bridge::take::load_any(path).unwrap_or_else(|err| panic!("{}: {err}", path.display())))
}

fn assert_prediction_helps(name: &str, rows: &[(String, Figures); 4]) {
    let (delay, predict) = (rows[1].1, rows[3].1);
    assert!(
        predict.error_mm < delay.error_mm,
        "{name}: predicting shows the performer farther from where they are: {predict:?} vs {delay:?}"
    );
    assert!(
        predict.lag_ms + 20.0 <= delay.lag_ms,
        "{name}: prediction takes less than 20 ms off the lag: {predict:?} vs {delay:?}"
    );
    // Against the seed's chain too.
    assert!(predict.error_mm < rows[0].1.error_mm, "{name}: {rows:?}");
}

#[test]
fn prediction_shows_the_performer_nearer_where_they_are_than_drawing_a_frame_late() {
    let scene = bridge::source::demo::DemoScene::new(1);
    let demo: Vec<RawFrame> = (0..bridge::source::demo::loop_frames())
        .map(|i| scene.frame_at(i))
        .collect();
    assert_prediction_helps("demo", &table("demo", &demo));
    for name in [
        "kinectron/recorded_skeleton.json",
        "msr-labanotation/Ges01_wavehand.csv",
    ] {
        if let Some(raw) = recording(name) {
            assert_prediction_helps(name, &table(name, &raw));
        }
    }
}
