//! How a process that keeps dying is started again (the kiosk's browser, a supervised bridge):
//! after 2 s, doubled while it dies young, up to 30 s; back to 2 s after a minute's healthy run.

use std::time::Duration;

const FIRST: Duration = Duration::from_secs(2);
const LONGEST: Duration = Duration::from_secs(30);
/// A process that ran this long before it died was not dying young.
const HEALTHY_RUN: Duration = Duration::from_secs(60);

/// The pause before each restart.
#[derive(Clone, Debug)]
pub struct Backoff {
    next: Duration,
}

impl Default for Backoff {
    fn default() -> Self {
        Self { next: FIRST }
    }
}

impl Backoff {
    /// The pause before starting again a process that died after running `ran`.
    pub fn after(&mut self, ran: Duration) -> Duration {
        if ran >= HEALTHY_RUN {
            self.next = FIRST;
        }
        let pause = self.next;
        self.next = (self.next * 2).min(LONGEST);
        pause
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dying_young_doubles_the_pause_and_a_healthy_run_resets_it() {
        let mut backoff = Backoff::default();
        let young = Duration::from_secs(1);
        let pauses: Vec<u64> = (0..6).map(|_| backoff.after(young).as_secs()).collect();
        assert_eq!(pauses, [2, 4, 8, 16, 30, 30]);
        assert_eq!(backoff.after(Duration::from_secs(600)).as_secs(), 2);
    }
}
