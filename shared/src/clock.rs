//! Two clocks compared over a link, the way NTP does it: one side sends its time, the other
//! answers with its own, and the answer that came back fastest of the last few gives the
//! difference (the other clock read half way through the round trip). A camera page uses it
//! to stamp its pictures with the bridge's clock.

use std::collections::VecDeque;

/// How many answers are kept: the fastest of them counts.
pub const SAMPLES: usize = 8;

/// The difference between this side's clock and the other's, from pings and their answers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClockSync {
    /// (round trip, other minus this) per answer, microseconds; the newest last.
    samples: VecDeque<(u64, i64)>,
}

impl ClockSync {
    /// A ping sent at `sent_micros` (this side's clock) answered with the other side's
    /// `remote_micros`, back at `received_micros`. An answer from before its ping is ignored.
    pub fn sample(&mut self, sent_micros: u64, remote_micros: u64, received_micros: u64) {
        let Some(round_trip) = received_micros.checked_sub(sent_micros) else {
            return;
        };
        let midway = i128::from(sent_micros) + i128::from(round_trip / 2);
        let Ok(offset) = i64::try_from(i128::from(remote_micros) - midway) else {
            return;
        };
        if self.samples.len() == SAMPLES {
            self.samples.pop_front();
        }
        self.samples.push_back((round_trip, offset));
    }

    fn fastest(&self) -> Option<(u64, i64)> {
        self.samples.iter().copied().min_by_key(|(trip, _)| *trip)
    }

    /// The other clock minus this one, microseconds, once an answer came.
    pub fn offset_micros(&self) -> Option<i64> {
        self.fastest().map(|(_, offset)| offset)
    }

    /// The round trip of the answer the offset comes from: the offset is right within half
    /// of it.
    pub fn round_trip_micros(&self) -> Option<u64> {
        self.fastest().map(|(trip, _)| trip)
    }

    /// `local_micros` of this clock on the other one.
    pub fn to_remote(&self, local_micros: u64) -> Option<u64> {
        let remote = i128::from(local_micros) + i128::from(self.offset_micros()?);
        u64::try_from(remote).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fastest_answer_gives_the_difference() {
        let mut sync = ClockSync::default();
        assert_eq!(sync.offset_micros(), None);
        // The other clock is 5 s ahead. A slow answer (queued 40 ms one way) is off by 20 ms;
        // a fast one (1 ms each way) by nothing.
        let ahead: u64 = 5_000_000;
        let ahead_i: i64 = 5_000_000;
        sync.sample(1_000_000, 1_000_000 + ahead + 40_000, 1_041_000);
        assert_eq!(sync.offset_micros(), Some(ahead_i + 19_500));
        sync.sample(2_000_000, 2_001_000 + ahead, 2_002_000);
        assert_eq!(sync.offset_micros(), Some(ahead_i));
        assert_eq!(sync.round_trip_micros(), Some(2_000));
        assert_eq!(sync.to_remote(3_000_000), Some(3_000_000 + 5_000_000));
        // An answer from before its ping changes nothing.
        sync.sample(5_000_000, 1, 4_000_000);
        assert_eq!(sync.offset_micros(), Some(ahead_i));
        // The fast answer ages out after SAMPLES others.
        for n in 0..SAMPLES as u64 {
            let sent = 10_000_000 + n * 1_000_000;
            sync.sample(sent, sent + ahead + 10_000 + 3_000, sent + 20_000);
        }
        assert_eq!(sync.offset_micros(), Some(ahead_i + 3_000));
    }

    #[test]
    fn a_clock_behind_and_extreme_values_do_not_overflow() {
        let mut sync = ClockSync::default();
        sync.sample(u64::MAX - 10, 0, u64::MAX);
        assert_eq!(sync.offset_micros(), None, "beyond i64: ignored");
        sync.sample(10_000_000, 2_000_000, 10_000_000);
        assert_eq!(sync.offset_micros(), Some(-8_000_000));
        assert_eq!(
            sync.to_remote(1_000_000),
            None,
            "before the other clock's zero"
        );
    }
}
