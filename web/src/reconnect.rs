//! When to try the bridge again: exponential backoff from a quarter second up to five seconds,
//! reset by a successful Hello, so a restarted bridge is found within seconds and a dead one is
//! not hammered.

/// First wait after a lost connection, milliseconds.
pub const FIRST_DELAY_MS: f64 = 250.0;
/// Longest wait between attempts, milliseconds.
pub const MAX_DELAY_MS: f64 = 5_000.0;

/// The reconnect schedule of one client.
#[derive(Clone, Debug, PartialEq)]
pub struct Backoff {
    delay_ms: f64,
    next_attempt_ms: Option<f64>,
}

impl Default for Backoff {
    fn default() -> Self {
        Self {
            delay_ms: FIRST_DELAY_MS,
            next_attempt_ms: Some(0.0),
        }
    }
}

impl Backoff {
    /// The connection was lost (or an attempt failed) at `now_ms`: schedule the next attempt.
    pub fn failed(&mut self, now_ms: f64) {
        if self.next_attempt_ms.is_none() {
            self.next_attempt_ms = Some(now_ms + self.delay_ms);
            self.delay_ms = (self.delay_ms * 2.0).min(MAX_DELAY_MS);
        }
    }

    /// The bridge answered: the next loss starts from the shortest wait again.
    pub fn succeeded(&mut self) {
        self.delay_ms = FIRST_DELAY_MS;
    }

    /// Whether to attempt now; if so, the attempt is under way until [`Backoff::failed`].
    pub fn should_attempt(&mut self, now_ms: f64) -> bool {
        match self.next_attempt_ms {
            Some(at) if now_ms >= at => {
                self.next_attempt_ms = None;
                true
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waits_double_up_to_the_limit_and_reset_on_success() {
        let mut backoff = Backoff::default();
        assert!(backoff.should_attempt(0.0));
        assert!(!backoff.should_attempt(1.0), "one attempt at a time");
        let mut now = 0.0;
        let mut waits = Vec::new();
        for _ in 0..7 {
            backoff.failed(now);
            let start = now;
            while !backoff.should_attempt(now) {
                now += 10.0;
            }
            waits.push(now - start);
        }
        assert_eq!(
            waits,
            [250.0, 500.0, 1000.0, 2000.0, 4000.0, 5000.0, 5000.0]
        );
        backoff.succeeded();
        backoff.failed(now);
        assert!(!backoff.should_attempt(now + 240.0));
        assert!(backoff.should_attempt(now + 250.0));
    }
}
