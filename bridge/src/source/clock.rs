//! One clock for the pipeline across sources: each source's own clock (a sensor's device time,
//! a replay's recording time) mapped so that it only goes forward, through a source switch, a
//! sensor replugged (its clock starts again from zero) and the empty frames the pipeline makes
//! while no source sends anything. The filters and the tracker measure time with it.

use std::time::Duration;

/// The step after a jump back: one frame period at 30 Hz.
const STEP_MICROS: u64 = 33_333;

/// Source times onto pipeline times, which only increase.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SensorClock {
    /// Added to a source time; grows whenever the source's clock goes back.
    offset: u64,
    /// The last time given out.
    last: Option<u64>,
    /// The last time given out for a source frame.
    last_source: Option<u64>,
}

impl SensorClock {
    /// The pipeline time of a source frame stamped `source_micros`.
    pub fn source(&mut self, source_micros: u64) -> u64 {
        let mut out = source_micros.saturating_add(self.offset);
        if let Some(last) = self.last
            && out <= last
        {
            let next = last + STEP_MICROS;
            self.offset = next.saturating_sub(source_micros);
            out = next;
        }
        self.last = Some(out);
        self.last_source = Some(out);
        out
    }

    /// The pipeline time of an empty frame made `since_source` after the last source frame.
    pub fn idle(&mut self, since_source: Duration) -> u64 {
        let base = self.last_source.unwrap_or(0);
        let out = (base + since_source.as_micros() as u64).max(self.last.map_or(0, |l| l + 1));
        self.last = Some(out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_only_goes_forward() {
        let mut clock = SensorClock::default();
        assert_eq!(clock.source(1_000_000), 1_000_000);
        assert_eq!(clock.source(1_033_333), 1_033_333);
        // The source goes quiet: empty frames go on from its last frame.
        assert_eq!(clock.idle(Duration::from_millis(300)), 1_333_333);
        assert_eq!(clock.idle(Duration::from_millis(400)), 1_433_333);
        // A replugged sensor starts its clock again at zero: it continues after the last.
        let after = clock.source(0);
        assert_eq!(after, 1_433_333 + STEP_MICROS);
        assert_eq!(
            clock.source(33_333),
            after + 33_333,
            "and keeps its own pace"
        );
        // A source clock far ahead is taken as it is (times never shrink, gaps may grow).
        let far = clock.source(u64::MAX / 2);
        assert!(far > after);
    }
}
