//! Track: which performer is on which of the six avatar slots.
//!
//! This is the seed's rule: a new tracking id takes the lowest free slot and keeps it while it
//! is seen; an id that disappears frees its slot at once (the avatar is hidden). Grace periods,
//! re-identification and operator pins build on this in the pipeline issue.

use shared::SLOT_COUNT;

/// The seed's slot assignment.
#[derive(Clone, Debug, Default)]
pub struct SeedTracker {
    slots: [Option<u64>; SLOT_COUNT],
}

impl SeedTracker {
    /// Updates the assignment with the ids seen this frame (in the sensor's order) and returns
    /// for every slot the index into `ids` of its performer, if any. Ids beyond six free slots
    /// wait until a slot frees up.
    pub fn assign(&mut self, ids: &[u64]) -> [Option<usize>; SLOT_COUNT] {
        for slot in &mut self.slots {
            if slot.is_some_and(|id| !ids.contains(&id)) {
                *slot = None;
            }
        }
        for &id in ids {
            if self.slots.contains(&Some(id)) {
                continue;
            }
            if let Some(free) = self.slots.iter_mut().find(|slot| slot.is_none()) {
                *free = Some(id);
            }
        }
        self.slots
            .map(|slot| slot.and_then(|id| ids.iter().position(|&seen| seen == id)))
    }

    /// The tracking id in each slot.
    pub fn slots(&self) -> [Option<u64>; SLOT_COUNT] {
        self.slots
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_people_take_the_lowest_free_slot_and_keep_it() {
        let mut tracker = SeedTracker::default();
        assert_eq!(
            tracker.assign(&[10, 20]),
            [Some(0), Some(1), None, None, None, None]
        );
        // Order in the sensor's list changes: slots do not.
        assert_eq!(
            tracker.assign(&[20, 10]),
            [Some(1), Some(0), None, None, None, None]
        );
        // 10 leaves: its slot frees, 20 stays put.
        assert_eq!(
            tracker.assign(&[20]),
            [None, Some(0), None, None, None, None]
        );
        // A newcomer takes the lowest free slot, slot 0.
        assert_eq!(
            tracker.assign(&[20, 30]),
            [Some(1), Some(0), None, None, None, None]
        );
        assert_eq!(tracker.slots()[0], Some(30));
    }

    #[test]
    fn a_seventh_person_waits_for_a_free_slot() {
        let mut tracker = SeedTracker::default();
        let ids: Vec<u64> = (1..=7).collect();
        let assigned = tracker.assign(&ids);
        assert!(assigned.iter().all(Option::is_some));
        assert!(!tracker.slots().contains(&Some(7)));
        let assigned = tracker.assign(&[2, 3, 4, 5, 6, 7]);
        assert_eq!(tracker.slots()[0], Some(7));
        assert_eq!(assigned[0], Some(5));
    }
}
