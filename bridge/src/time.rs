//! The bridge's own clock, as the wall sees it.

use std::time::{SystemTime, UNIX_EPOCH};

/// The bridge's clock, microseconds since the Unix epoch: frames, takes and camera pictures.
pub fn unix_time_micros() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX))
}
