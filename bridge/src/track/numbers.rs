//! Short numbers for people to say. A sensor's tracking id is a 17-digit number no operator can
//! read out; the bridge numbers the ids in the order they come on stage (performer 1, 2, 3…),
//! the same on every dashboard, the full id beside it for a closer look. Pure.

use std::collections::HashMap;

/// Ids remembered beyond those on stage now: an id that comes back soon keeps its number.
const REMEMBERED: usize = 64;

/// The numbers given so far.
#[derive(Clone, Debug)]
pub struct PerformerNumbers {
    next: u32,
    given: HashMap<u64, (u32, u64)>,
    /// Counts lookups, for forgetting the least recently seen.
    clock: u64,
}

impl Default for PerformerNumbers {
    fn default() -> Self {
        Self {
            next: 1,
            given: HashMap::new(),
            clock: 0,
        }
    }
}

impl PerformerNumbers {
    /// The number of `tracking_id`: the one it was given, or the next.
    pub fn number(&mut self, tracking_id: u64) -> u32 {
        self.clock += 1;
        if let Some((number, seen)) = self.given.get_mut(&tracking_id) {
            *seen = self.clock;
            return *number;
        }
        if self.given.len() >= REMEMBERED {
            // The one seen longest ago goes; an id on stage is seen every frame.
            if let Some(oldest) = self.given.iter().min_by_key(|(_, (_, seen))| *seen) {
                let oldest = *oldest.0;
                self.given.remove(&oldest);
            }
        }
        let number = self.next;
        self.next = self.next.checked_add(1).unwrap_or(1);
        self.given.insert(tracking_id, (number, self.clock));
        number
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_get_short_numbers_in_order_and_keep_them() {
        let mut numbers = PerformerNumbers::default();
        let kinect = 72_057_594_037_927_951;
        assert_eq!(numbers.number(kinect), 1);
        assert_eq!(numbers.number(kinect + 4), 2);
        assert_eq!(numbers.number(kinect), 1, "the same id, the same number");
        // Many ids come and go; the ones on stage keep theirs, and memory stays bounded.
        for id in 0..1000 {
            numbers.number(id);
            numbers.number(kinect);
        }
        assert_eq!(numbers.number(kinect), 1);
        assert!(numbers.given.len() <= REMEMBERED);
        assert_eq!(numbers.number(5_000), 1003);
    }
}
