//! A node's sensor clock on the bridge's clock: when each frame was taken, from the sensor's
//! own timestamp and when the frame came. Pure, so the simulator's nodes and the live link go
//! through the same model.
//!
//! The offset is the least of "arrived − sensor time" seen lately: the frame that took the
//! shortest way. A crystal runs fast or slow against another by tens of parts per million, so
//! the least is let out by [`MAX_DRIFT_PPM`] of the sensor time passed: a sensor running slow
//! (its offset growing) is followed, one running fast (its offset shrinking) is taken at once.
//! What stays is the link's shortest delay, the same for every node on one network.

/// How far two clocks may run apart, parts per million: the offset is let out at this rate.
/// PC and sensor crystals are specified to ±50 ppm, so two of them to ±100; twice that is
/// followed. A faster drift is not followed: its frames read late by the difference.
pub const MAX_DRIFT_PPM: i64 = 200;

/// A sensor time further than this from the model is a new clock (the node or its sensor
/// restarted), microseconds.
pub const CLOCK_JUMP_MICROS: i64 = 1_000_000;

/// One node's sensor clock as the bridge follows it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeClock {
    /// The bridge's clock minus the sensor's, microseconds.
    bridge_minus_sensor_micros: i64,
    /// The newest sensor time seen, microseconds.
    newest_sensor_micros: i64,
}

/// What one frame did to the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Followed {
    /// The frame fitted the clock.
    Kept,
    /// The frame's time was a jump: the model starts again from it.
    Restarted,
}

impl NodeClock {
    /// The model from its first frame: taken by the sensor at `sensor_micros`, come at
    /// `arrived_micros` on the bridge's clock.
    pub fn start(sensor_micros: i64, arrived_micros: i64) -> Self {
        Self {
            bridge_minus_sensor_micros: arrived_micros.saturating_sub(sensor_micros),
            newest_sensor_micros: sensor_micros,
        }
    }

    /// The model with one more frame.
    pub fn follow(&mut self, sensor_micros: i64, arrived_micros: i64) -> Followed {
        let sample = arrived_micros.saturating_sub(sensor_micros);
        if (sample - self.bridge_minus_sensor_micros).abs() >= CLOCK_JUMP_MICROS {
            *self = Self::start(sensor_micros, arrived_micros);
            return Followed::Restarted;
        }
        let passed = sensor_micros
            .saturating_sub(self.newest_sensor_micros)
            .max(0);
        // Rounded up, so even a fast sensor's frames let it out.
        let slack = (passed.saturating_mul(MAX_DRIFT_PPM) + 999_999) / 1_000_000;
        self.bridge_minus_sensor_micros =
            sample.min(self.bridge_minus_sensor_micros.saturating_add(slack));
        self.newest_sensor_micros = self.newest_sensor_micros.max(sensor_micros);
        Followed::Kept
    }

    /// When a frame with sensor time `sensor_micros` was taken, on the bridge's clock.
    pub fn bridge_micros(&self, sensor_micros: i64) -> i64 {
        sensor_micros.saturating_add(self.bridge_minus_sensor_micros)
    }

    /// The bridge's clock minus the sensor's, microseconds.
    pub fn bridge_minus_sensor_micros(&self) -> i64 {
        self.bridge_minus_sensor_micros
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame's way over the network: at least 300 µs, mostly under 3 ms, one in fifty
    /// held up to 60 ms (a busy switch, a Wi-Fi retry), drawn from `n`.
    fn delay_micros(n: u64) -> i64 {
        let mut state = n.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0x5eed;
        state ^= state >> 31;
        state = state.wrapping_mul(0xbf58_476d_1ce4_e5b9);
        state ^= state >> 29;
        let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
        if n % 50 == 7 {
            300 + (unit * 60_000.0) as i64
        } else {
            300 + (-(1.0 - unit).ln() * 800.0) as i64
        }
    }

    /// Ten minutes at 30 Hz from a sensor whose clock runs `drift_ppm` fast against the
    /// bridge's and 5 s behind it: the worst and the 99th-percentile error of when the model
    /// says each frame was taken, against when it was (plus the shortest way), microseconds.
    fn errors(drift_ppm: f64) -> (i64, i64) {
        let frames = 10 * 60 * 30;
        let mut clock = None::<NodeClock>;
        let mut errors = Vec::new();
        for n in 0..frames {
            let taken = n * 1_000_000 / 30 + 20_000_000;
            let sensor = taken - 5_000_000 + (taken as f64 * drift_ppm * 1e-6) as i64;
            let arrived = taken + delay_micros(n as u64);
            let clock = clock.get_or_insert_with(|| NodeClock::start(sensor, arrived));
            assert_eq!(clock.follow(sensor, arrived), Followed::Kept);
            if n > 30 {
                errors.push((clock.bridge_micros(sensor) - (taken + 300)).abs());
            }
        }
        errors.sort_unstable();
        (errors[errors.len() - 1], errors[errors.len() * 99 / 100])
    }

    #[test]
    fn a_drifting_sensor_clock_is_followed_to_within_a_millisecond() {
        for drift_ppm in [-150.0, -50.0, 0.0, 50.0, 150.0] {
            let (worst, p99) = errors(drift_ppm);
            println!("{drift_ppm:+} ppm: worst {worst} µs, p99 {p99} µs");
            assert!(worst < 1_000 && p99 < 500, "{drift_ppm} ppm: {worst} µs");
        }
        // Faster than the model lets out: its frames read late, and the test above would fail.
        let (worst, _) = errors(-400.0);
        assert!(worst > 1_000, "a drift past the bound shows: {worst} µs");
    }

    #[test]
    fn a_restarted_sensor_starts_the_model_again() {
        let mut clock = NodeClock::start(1_000_000, 6_000_000);
        // Came 67 µs slower than the first: the model lets out 200 ppm of 33 333 µs, 7 µs.
        assert_eq!(clock.follow(1_033_333, 6_033_400), Followed::Kept);
        assert_eq!(clock.bridge_micros(1_033_333), 6_033_340);
        // The sensor counts from zero again.
        assert_eq!(clock.follow(0, 6_066_700), Followed::Restarted);
        assert_eq!(clock.bridge_micros(0), 6_066_700);
    }
}
