//! Where library files are checked: uploads and folder scans alike, at most [`CHECKS_AT_ONCE`]
//! at a time, each on a blocking thread of its own and given a time limit.
//!
//! A check that runs out of time is answered at once ("took longer than …"), and its thread is
//! asked to stop: the readers ask between their costly steps (before each image is decoded), so
//! it ends soon after. Until it really ends it keeps its turn, so checks abandoned by an
//! impatient uploader never pile up: at most [`CHECKS_AT_ONCE`] run, whatever is sent, and
//! each is bounded in memory by the readers' limits ([`shared::avatar::limits`]).

use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::Semaphore;

use super::library::Stop;

/// Checks that run at once; more wait their turn.
pub const CHECKS_AT_ONCE: usize = 2;

/// The longest a check may take. The limits keep checks far shorter (real avatars 1–13 ms, a
/// file at every image limit about 2 s here), so only a file nobody has thought of reaches it.
pub const CHECK_TIME_LIMIT: Duration = Duration::from_secs(20);

/// Why a check gave no answer about the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CheckFailure {
    /// It took longer than the limit.
    TooSlow(Duration),
    /// The check could not run (the bridge is shutting down, or its thread failed).
    NotRun(String),
}

/// The checks' turns and time limit. Cheap to clone: every clone shares the turns.
#[derive(Clone, Debug)]
pub struct Checks {
    turns: Arc<Semaphore>,
    time_limit: Duration,
}

impl Default for Checks {
    fn default() -> Self {
        Self::new(CHECKS_AT_ONCE, CHECK_TIME_LIMIT)
    }
}

impl Checks {
    /// `at_once` checks at a time, each for at most `time_limit`.
    pub fn new(at_once: usize, time_limit: Duration) -> Self {
        Self {
            turns: Arc::new(Semaphore::new(at_once)),
            time_limit,
        }
    }

    /// The time limit.
    pub fn time_limit(&self) -> Duration {
        self.time_limit
    }

    /// Runs `check` when its turn comes, on a blocking thread, with a `Stop` that says when the
    /// time is up; its answer, within the time limit of its start.
    pub async fn run<T: Send + 'static>(
        &self,
        check: impl FnOnce(Stop<'_>) -> T + Send + 'static,
    ) -> Result<T, CheckFailure> {
        let Ok(turn) = self.turns.clone().acquire_owned().await else {
            return Err(CheckFailure::NotRun(
                "the bridge is shutting down".to_owned(),
            ));
        };
        let limit = self.time_limit;
        let checking = tokio::task::spawn_blocking(move || {
            // Held until the check really ends, even when nobody waits for it any more.
            let _turn = turn;
            let deadline = Instant::now() + limit;
            let result = check(&|| Instant::now() >= deadline);
            (result, Instant::now() >= deadline)
        });
        match tokio::time::timeout(limit, checking).await {
            Ok(Ok((answer, false))) => Ok(answer),
            Ok(Ok((_, true))) | Err(_) => Err(CheckFailure::TooSlow(limit)),
            Ok(Err(join)) => Err(CheckFailure::NotRun(join.to_string())),
        }
    }
}

impl CheckFailure {
    /// The sentence for a file's listing.
    pub fn problem(&self) -> String {
        match self {
            Self::TooSlow(limit) => {
                format!("checking it took longer than {:.1} s", limit.as_secs_f64())
            }
            Self::NotRun(why) => format!("it could not be checked: {why}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn an_abandoned_check_keeps_its_turn_until_it_ends() {
        let checks = Checks::new(1, Duration::from_millis(100));
        let started = Instant::now();
        let slow = checks
            .run(|_| {
                // A reader that never asks whether to stop.
                std::thread::sleep(Duration::from_millis(600));
            })
            .await;
        assert_eq!(slow, Err(CheckFailure::TooSlow(Duration::from_millis(100))));
        assert!(
            started.elapsed() < Duration::from_millis(400),
            "answered late"
        );
        // The next check waits for the abandoned one's thread.
        let next = checks.run(|_| 7).await;
        assert_eq!(next, Ok(7));
        assert!(
            started.elapsed() >= Duration::from_millis(550),
            "ran beside an abandoned check after {:?}",
            started.elapsed()
        );
    }

    #[tokio::test]
    async fn a_check_that_asks_stops_at_its_time() {
        let checks = Checks::new(1, Duration::from_millis(100));
        let started = Instant::now();
        let stopped = checks
            .run(|stop| {
                while !stop() {
                    std::thread::sleep(Duration::from_millis(5));
                }
            })
            .await;
        assert_eq!(
            stopped,
            Err(CheckFailure::TooSlow(Duration::from_millis(100)))
        );
        // Its turn is back at once: the thread ended with its time.
        assert_eq!(checks.run(|_| 1).await, Ok(1));
        assert!(started.elapsed() < Duration::from_millis(300));
    }
}
