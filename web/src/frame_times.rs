//! How long the stage's frames take to prepare and submit, summarised once a second as
//! percentiles: the figure the frame-time bench reads (the display rate alone hides a frame that
//! is slow but still fits in 16 ms).

/// Frame times since the last summary.
#[derive(Clone, Debug, Default)]
pub struct FrameTimes {
    window_ms: Vec<f32>,
    /// The last summary.
    pub summary: FrameTimeSummary,
}

/// Percentiles of one window, milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTimeSummary {
    /// Median.
    pub p50_ms: f32,
    /// 95th percentile.
    pub p95_ms: f32,
    /// Slowest.
    pub max_ms: f32,
    /// Frames in the window.
    pub frames: u32,
}

impl FrameTimes {
    /// Adds one frame's time.
    pub fn push(&mut self, ms: f32) {
        // Bounded: a window never holds more than a few seconds at 240 Hz.
        if self.window_ms.len() < 1024 {
            self.window_ms.push(ms);
        }
    }

    /// Ends the window: summarises it into [`FrameTimes::summary`] and starts a new one.
    pub fn roll(&mut self) {
        if self.window_ms.is_empty() {
            return;
        }
        self.window_ms.sort_by(f32::total_cmp);
        let at = |q: f32| {
            let i = ((self.window_ms.len() - 1) as f32 * q).round() as usize;
            self.window_ms[i.min(self.window_ms.len() - 1)]
        };
        self.summary = FrameTimeSummary {
            p50_ms: at(0.5),
            p95_ms: at(0.95),
            max_ms: at(1.0),
            frames: self.window_ms.len() as u32,
        };
        self.window_ms.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_window() {
        let mut times = FrameTimes::default();
        for i in 1..=100 {
            times.push(i as f32);
        }
        times.roll();
        assert_eq!(
            times.summary,
            FrameTimeSummary {
                p50_ms: 51.0,
                p95_ms: 95.0,
                max_ms: 100.0,
                frames: 100
            }
        );
        times.roll();
        assert_eq!(
            times.summary.frames, 100,
            "an empty window keeps the last summary"
        );
    }
}
