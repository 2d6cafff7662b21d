//! Replays recorded frames through the live pipeline: at recorded speed or faster, from a given
//! time, once or looped. Sensor times keep increasing across loops, so filters see a clean cut.

use std::time::{Duration, Instant};

use super::{RawFrame, Source};

/// How to replay.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplayOptions {
    /// 1 = as recorded, 2 = twice as fast.
    pub speed: f64,
    /// Start over at the end.
    pub looped: bool,
    /// Skip the first seconds of the recording.
    pub from_s: f64,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            speed: 1.0,
            looped: false,
            from_s: 0.0,
        }
    }
}

/// A recording played back as a live source.
pub struct ReplaySource {
    name: String,
    frames: Vec<RawFrame>,
    options: ReplayOptions,
    first_index: usize,
    index: usize,
    lap: u64,
    lap_micros: u64,
    start: Option<Instant>,
    start_micros: u64,
}

impl ReplaySource {
    /// A replay of `frames` (in time order); `None` if nothing is left after `from_s`.
    pub fn new(name: String, frames: Vec<RawFrame>, options: ReplayOptions) -> Option<Self> {
        let origin = frames.first()?.sensor_time_micros;
        let from_micros = origin + (options.from_s.max(0.0) * 1e6) as u64;
        let first_index = frames
            .iter()
            .position(|f| f.sensor_time_micros >= from_micros)?;
        let last = frames.last()?.sensor_time_micros;
        // One loop lasts the recording plus one frame period, so the seam looks like a frame.
        let period = frames
            .windows(2)
            .map(|w| {
                w[1].sensor_time_micros
                    .saturating_sub(w[0].sensor_time_micros)
            })
            .filter(|&d| d > 0)
            .min()
            .unwrap_or(33_333);
        let lap_micros = last - frames[first_index].sensor_time_micros + period;
        Some(Self {
            name,
            frames,
            options,
            first_index,
            index: first_index,
            lap: 0,
            lap_micros,
            start: None,
            start_micros: 0,
        })
    }

    /// The frame rate of the recording, Hz.
    pub fn rate_hz(&self) -> f32 {
        let span = self.lap_micros as f32 * 1e-6;
        let count = (self.frames.len() - self.first_index) as f32;
        if span > 0.0 { count / span } else { 30.0 }
    }

    /// The next frame and when it is due (from the first), without waiting.
    fn next_due(&mut self) -> Option<(RawFrame, Duration)> {
        if self.index >= self.frames.len() {
            if !self.options.looped {
                return None;
            }
            self.index = self.first_index;
            self.lap += 1;
        }
        let mut frame = self.frames[self.index].clone();
        self.index += 1;
        let first = self.frames[self.first_index].sensor_time_micros;
        let elapsed_micros = frame.sensor_time_micros - first + self.lap * self.lap_micros;
        frame.sensor_time_micros = self.start_micros + elapsed_micros;
        let due =
            Duration::from_secs_f64(elapsed_micros as f64 * 1e-6 / self.options.speed.max(1e-3));
        Some((frame, due))
    }
}

impl Source for ReplaySource {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn next_frame(&mut self) -> Option<RawFrame> {
        let start = *self.start.get_or_insert_with(Instant::now);
        let (frame, due) = self.next_due()?;
        super::sleep_until(start, due);
        Some(frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::demo::DemoScene;

    fn recording() -> Vec<RawFrame> {
        let scene = DemoScene::new(1);
        (0..30).map(|i| scene.frame_at(i)).collect()
    }

    #[test]
    fn replays_from_a_time_and_loops_with_increasing_times() {
        let options = ReplayOptions {
            speed: 2.0,
            looped: true,
            from_s: 0.5,
        };
        let mut replay = ReplaySource::new("t".into(), recording(), options).unwrap();
        assert_eq!(replay.first_index, 15);
        let mut times = Vec::new();
        let mut dues = Vec::new();
        for _ in 0..40 {
            let (frame, due) = replay.next_due().unwrap();
            times.push(frame.sensor_time_micros);
            dues.push(due);
        }
        assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
        // 15 frames a lap; at double speed a 0.5 s lap takes 0.25 s.
        assert!(
            (dues[15].as_secs_f64() - 0.25).abs() < 0.01,
            "{:?}",
            dues[15]
        );
        assert!((replay.rate_hz() - 30.0).abs() < 0.5);
    }

    #[test]
    fn a_single_replay_ends() {
        let mut replay =
            ReplaySource::new("t".into(), recording(), ReplayOptions::default()).unwrap();
        let mut count = 0;
        while replay.next_due().is_some() {
            count += 1;
        }
        assert_eq!(count, 30);
        assert!(
            ReplaySource::new(
                "t".into(),
                recording(),
                ReplayOptions {
                    from_s: 60.0,
                    ..ReplayOptions::default()
                }
            )
            .is_none()
        );
    }
}
