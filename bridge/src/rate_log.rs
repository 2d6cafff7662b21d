//! Log lines a client can cause, rate-limited: a client sending garbage forty times a second
//! must not fill the disk with log. At most a few lines per window per kind; the next line
//! after a quiet spell says how many were left out.

use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

/// A budget of log lines for one kind of event.
#[derive(Debug)]
pub struct RateLimited {
    window: Duration,
    lines_per_window: u32,
    state: Mutex<Window>,
}

#[derive(Debug)]
struct Window {
    started: Option<Instant>,
    written: u32,
    suppressed: u64,
}

impl RateLimited {
    /// At most `lines_per_window` lines every `window`.
    pub const fn new(window: Duration, lines_per_window: u32) -> Self {
        Self {
            window,
            lines_per_window,
            state: Mutex::new(Window {
                started: None,
                written: 0,
                suppressed: 0,
            }),
        }
    }

    /// Whether a line may be written now; if so, how many were left out before it.
    pub fn allow(&self) -> Option<u64> {
        self.allow_at(Instant::now())
    }

    fn allow_at(&self, now: Instant) -> Option<u64> {
        let mut window = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        let expired = window
            .started
            .is_none_or(|started| now.duration_since(started) >= self.window);
        if expired {
            window.started = Some(now);
            window.written = 0;
        }
        if window.written < self.lines_per_window {
            window.written += 1;
            Some(std::mem::take(&mut window.suppressed))
        } else {
            window.suppressed += 1;
            None
        }
    }
}

/// ` (and N more like it)` when lines were left out, for the end of the next one.
pub fn suppressed_note(suppressed: u64) -> String {
    if suppressed == 0 {
        String::new()
    } else {
        format!(" ({suppressed} more like it were not logged)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flood_is_cut_to_the_budget_and_counted() {
        let limit = RateLimited::new(Duration::from_secs(10), 3);
        let start = Instant::now();
        let allowed = (0..1000)
            .filter(|_| limit.allow_at(start).is_some())
            .count();
        assert_eq!(allowed, 3);
        // The next window: its first line says how many were left out.
        assert_eq!(limit.allow_at(start + Duration::from_secs(11)), Some(997));
        assert_eq!(limit.allow_at(start + Duration::from_secs(11)), Some(0));
        assert_eq!(suppressed_note(997), " (997 more like it were not logged)");
    }
}
