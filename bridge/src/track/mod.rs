//! Track: which performer is on which of the six avatar slots, and each slot's state machine
//! Empty → Entering (fade in) → Tracked ⇄ Occluded (hold) → Leaving (fade out) → Empty.
//!
//! Two policies. The seed's: a new tracking id takes the lowest free slot; a lost one frees its
//! slot at once. The default adds a grace period and re-identification: a Kinect gives a person
//! lost behind someone a *new* id when it finds them again, so a new id that appears near where a
//! slot's performer vanished, with the same body proportions, gets that slot back. The operator
//! can pin an id to a slot and swap two slots. Pure: time comes from the sensor's clock.

use std::collections::BTreeMap;

use glam::Vec3;
use shared::track::{TrackPolicy, TrackSettings};
use shared::{JointId, SLOT_COUNT, SlotState, TrackingState};

use crate::source::RawJoint;

/// A body measured for re-identification: lengths that do not change when a person moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proportions {
    /// Spine base to head, metres.
    pub torso_m: f32,
    /// Shoulder to shoulder, metres.
    pub shoulders_m: f32,
    /// Upper plus lower arm, mean of both sides, metres.
    pub arm_m: f32,
    /// Thigh plus shin, mean of both sides, metres.
    pub leg_m: f32,
}

impl Proportions {
    /// Measures a body from its Tracked joints; `None` when too few are tracked.
    pub fn measure(joints: &[RawJoint; JointId::COUNT]) -> Option<Self> {
        use JointId::*;
        let length = |chain: &[JointId]| -> Option<f32> {
            let mut total = 0.0;
            for pair in chain.windows(2) {
                let (a, b) = (joints[pair[0].index()], joints[pair[1].index()]);
                if a.state != TrackingState::Tracked || b.state != TrackingState::Tracked {
                    return None;
                }
                total += a.position_m.distance(b.position_m);
            }
            Some(total)
        };
        let mean = |a: Option<f32>, b: Option<f32>| match (a, b) {
            (Some(a), Some(b)) => Some((a + b) / 2.0),
            (one, other) => one.or(other),
        };
        Some(Self {
            torso_m: length(&[SpineBase, SpineMid, SpineShoulder, Neck, Head])?,
            shoulders_m: length(&[ShoulderLeft, ShoulderRight])?,
            arm_m: mean(
                length(&[ShoulderLeft, ElbowLeft, WristLeft]),
                length(&[ShoulderRight, ElbowRight, WristRight]),
            )?,
            leg_m: mean(
                length(&[HipLeft, KneeLeft, AnkleLeft]),
                length(&[HipRight, KneeRight, AnkleRight]),
            )?,
        })
    }

    /// Mean relative difference of the lengths (0.1 = 10 %).
    pub fn difference(&self, other: &Self) -> f32 {
        let rel = |a: f32, b: f32| (a - b).abs() / a.max(b).max(1e-3);
        (rel(self.torso_m, other.torso_m)
            + rel(self.shoulders_m, other.shoulders_m)
            + rel(self.arm_m, other.arm_m)
            + rel(self.leg_m, other.leg_m))
            / 4.0
    }

    fn blend(&mut self, new: &Self, weight: f32) {
        let mix = |a: &mut f32, b: f32| *a += (b - *a) * weight;
        mix(&mut self.torso_m, new.torso_m);
        mix(&mut self.shoulders_m, new.shoulders_m);
        mix(&mut self.arm_m, new.arm_m);
        mix(&mut self.leg_m, new.leg_m);
    }
}

/// Bodies whose proportions differ by more than this are not the same person.
const MAX_PROPORTION_DIFFERENCE: f32 = 0.10;
/// A newcomer whose proportions match a slot's owner this well is that owner back.
const OWNER_MATCH: f32 = 0.025;
/// Frames of measurement before a newcomer's proportions are trusted.
const MEASURED_FRAMES: u32 = 8;
/// While a newcomer might be an absent owner, their avatar waits unseen this long at most, so the
/// audience never sees someone on another performer's avatar, seconds.
const WAIT_UNSEEN_S: f32 = 2.0;
/// How fast a hidden performer may have walked from where they vanished, m/s.
const HIDDEN_WALK_M_S: f32 = 1.0;
/// A newcomer is the slot's owner after this long without a better match, seconds.
const PROVISIONAL_S: f32 = 8.0;

/// A body seen this frame, in stage space.
#[derive(Clone, Copy, Debug)]
pub struct SeenBody<'a> {
    /// The sensor's id.
    pub tracking_id: u64,
    /// Joints in stage space.
    pub joints: &'a [RawJoint; JointId::COUNT],
}

/// What the tracker decided for a slot this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlotAssignment {
    /// The slot's state.
    pub state: SlotState,
    /// 0..1.
    pub visibility: f32,
    /// The performer's current tracking id.
    pub tracking_id: Option<u64>,
    /// Index of the body seen this frame, if the performer was seen.
    pub body: Option<usize>,
    /// Whether the slot's performer changed this frame (filters must start over).
    pub new_performer: bool,
}

#[derive(Clone, Debug, Default)]
struct Slot {
    state: SlotState,
    tracking_id: Option<u64>,
    visibility: f32,
    lost_at_micros: u64,
    freed_at_micros: Option<u64>,
    last_root_m: Option<Vec3>,
    /// The current performer's proportions, and over how many frames they were measured.
    proportions: Option<Proportions>,
    measured_frames: u32,
    /// The proportions of the performer this slot belongs to: kept while they are off stage,
    /// so they get their own avatar back whenever they return.
    owner: Option<Proportions>,
    /// Set while a newcomer holds the slot without being recognised: from when.
    provisional_since_micros: Option<u64>,
}

/// The slot tracker.
#[derive(Clone, Debug, Default)]
pub struct SlotTracker {
    settings: TrackSettings,
    slots: [Slot; SLOT_COUNT],
    pins: BTreeMap<u64, usize>,
    last_time_micros: Option<u64>,
}

impl SlotTracker {
    /// A tracker with `settings` (assumed valid).
    pub fn new(settings: TrackSettings) -> Self {
        Self {
            settings,
            ..Self::default()
        }
    }

    /// Changes the settings while running.
    pub fn set_settings(&mut self, settings: TrackSettings) {
        self.settings = settings;
    }

    /// The operator's pin: `tracking_id` always goes to `slot`.
    pub fn pin(&mut self, tracking_id: u64, slot: usize) {
        if slot < SLOT_COUNT {
            self.pins.retain(|_, s| *s != slot);
            self.pins.insert(tracking_id, slot);
        }
    }

    /// Replaces every pin: slot `i` keeps `pins[i]`, if any.
    pub fn set_pins(&mut self, pins: [Option<u64>; SLOT_COUNT]) {
        self.pins = pins
            .iter()
            .enumerate()
            .filter_map(|(slot, id)| id.map(|id| (id, slot)))
            .collect();
    }

    /// Removes any pin of `tracking_id`.
    pub fn unpin(&mut self, tracking_id: u64) {
        self.pins.remove(&tracking_id);
    }

    /// Forgets every performer and slot (a new source: its ids mean other people), keeping the
    /// settings and the operator's pins.
    pub fn reset(&mut self) {
        *self = Self {
            settings: self.settings,
            pins: std::mem::take(&mut self.pins),
            ..Self::default()
        };
    }

    /// Swaps what two slots hold (the operator saw two performers on each other's avatars).
    pub fn swap(&mut self, a: usize, b: usize) {
        if a < SLOT_COUNT && b < SLOT_COUNT {
            self.slots.swap(a, b);
        }
    }

    /// The tracking id in each slot.
    pub fn tracking_ids(&self) -> [Option<u64>; SLOT_COUNT] {
        std::array::from_fn(|i| self.slots[i].tracking_id)
    }

    /// Updates every slot with the bodies seen at `time_micros`.
    pub fn update(
        &mut self,
        bodies: &[SeenBody<'_>],
        time_micros: u64,
    ) -> [SlotAssignment; SLOT_COUNT] {
        let dt_s = self
            .last_time_micros
            .map_or(0.0, |last| time_micros.saturating_sub(last) as f32 * 1e-6)
            .min(1.0);
        self.last_time_micros = Some(time_micros);
        let seed = self.settings.policy == TrackPolicy::Seed;
        let mut out = [SlotAssignment::default(); SLOT_COUNT];
        let mut placed = vec![false; bodies.len()];

        // Pinned ids go to their slot, whoever was there.
        for (i, body) in bodies.iter().enumerate() {
            let Some(&slot) = self.pins.get(&body.tracking_id) else {
                continue;
            };
            if self.slots[slot].tracking_id != Some(body.tracking_id) {
                self.start(slot, body, &mut out, false);
            }
            placed[i] = true;
            out[slot].body = Some(i);
        }
        // Known ids stay where they are.
        for (i, body) in bodies.iter().enumerate() {
            if placed[i] {
                continue;
            }
            let known = self
                .slots
                .iter()
                .position(|s| s.tracking_id == Some(body.tracking_id));
            if let Some(slot) = known.filter(|&slot| out[slot].body.is_none()) {
                placed[i] = true;
                out[slot].body = Some(i);
            }
        }
        // New ids: a returning performer (default policy), else the lowest free slot.
        for (i, body) in bodies.iter().enumerate() {
            if placed[i] {
                continue;
            }
            let pinned_slots: Vec<usize> = self.pins.values().copied().collect();
            let recognised = if seed {
                None
            } else {
                self.recognise(body, time_micros, &out, &pinned_slots)
            };
            let slot = recognised.map(|slot| (slot, true)).or_else(|| {
                self.free_slot(time_micros, &out, &pinned_slots)
                    .map(|s| (s, false))
            });
            if let Some((slot, returning)) = slot {
                self.start(slot, body, &mut out, returning);
                placed[i] = true;
                out[slot].body = Some(i);
            }
        }

        let owned_empty: Vec<bool> = self
            .slots
            .iter()
            .map(|slot| slot.state == SlotState::Empty && slot.owner.is_some())
            .collect();
        for (index, slot) in self.slots.iter_mut().enumerate() {
            let assignment = &mut out[index];
            match assignment.body.and_then(|i| bodies.get(i)) {
                Some(body) => {
                    slot.lost_at_micros = time_micros;
                    slot.freed_at_micros = None;
                    slot.last_root_m = Some(body.joints[JointId::SpineBase.index()].position_m);
                    if let Some(measured) = Proportions::measure(body.joints) {
                        slot.measured_frames += 1;
                        // A running mean at first, then a slow average.
                        let weight = (1.0 / slot.measured_frames as f32).max(0.05);
                        match slot.proportions.as_mut() {
                            Some(known) => known.blend(&measured, weight),
                            None => slot.proportions = Some(measured),
                        }
                        if slot.provisional_since_micros.is_none() {
                            slot.owner = slot.proportions;
                        }
                    }
                    slot.state = match slot.state {
                        _ if seed => SlotState::Tracked,
                        SlotState::Empty | SlotState::Leaving | SlotState::Entering => {
                            SlotState::Entering
                        }
                        SlotState::Tracked | SlotState::Occluded => SlotState::Tracked,
                    };
                    let confusable = owned_empty
                        .iter()
                        .enumerate()
                        .any(|(j, &owned)| owned && j != index);
                    let waiting = slot.provisional_since_micros.is_some_and(|since| {
                        confusable
                            && (time_micros.saturating_sub(since) as f32 * 1e-6) < WAIT_UNSEEN_S
                    });
                    if seed {
                        slot.visibility = 1.0;
                    } else if waiting {
                        slot.state = SlotState::Entering;
                    } else {
                        let fade = dt_s / self.settings.fade_in_s.max(1e-3);
                        slot.visibility = (slot.visibility + fade).min(1.0);
                        if slot.state == SlotState::Entering && slot.visibility >= 1.0 {
                            slot.state = SlotState::Tracked;
                        }
                    }
                }
                None if slot.tracking_id.is_some() => {
                    let lost_for_s = time_micros.saturating_sub(slot.lost_at_micros) as f32 * 1e-6;
                    if seed {
                        slot.state = SlotState::Empty;
                    } else if lost_for_s <= self.settings.grace_s {
                        slot.state = SlotState::Occluded;
                    } else {
                        slot.state = SlotState::Leaving;
                        slot.visibility -= dt_s / self.settings.fade_out_s.max(1e-3);
                        if slot.visibility <= 0.0 {
                            slot.state = SlotState::Empty;
                        }
                    }
                    if slot.state == SlotState::Empty {
                        slot.tracking_id = None;
                        slot.visibility = 0.0;
                        slot.freed_at_micros = Some(time_micros);
                    }
                }
                None => {}
            }
            assignment.state = slot.state;
            assignment.visibility = slot.visibility.clamp(0.0, 1.0);
            assignment.tracking_id = slot.tracking_id;
        }
        if !seed {
            for slot in 0..SLOT_COUNT {
                if out[slot].body.is_some() {
                    self.settle_newcomer(slot, time_micros, &mut out);
                }
            }
        }
        out
    }

    /// Puts `body` into `slot`: a returning performer keeps what the slot knows of them, anyone
    /// else starts afresh. An id is in one slot only.
    fn start(
        &mut self,
        slot: usize,
        body: &SeenBody<'_>,
        out: &mut [SlotAssignment; SLOT_COUNT],
        returning: bool,
    ) {
        for (index, other) in self.slots.iter_mut().enumerate() {
            if index != slot && other.tracking_id == Some(body.tracking_id) {
                *other = Slot::default();
                out[index] = SlotAssignment::default();
            }
        }
        let entry = &mut self.slots[slot];
        if !returning {
            let state = if entry.state == SlotState::Empty {
                SlotState::Empty
            } else {
                // Someone else's avatar is taken over (a pin): it enters anew.
                SlotState::Leaving
            };
            *entry = Slot {
                state,
                visibility: entry.visibility,
                owner: entry.owner,
                provisional_since_micros: self.last_time_micros,
                ..Slot::default()
            };
        }
        entry.tracking_id = Some(body.tracking_id);
        out[slot].new_performer = true;
    }

    /// A newcomer in `slot` whose measured proportions are another empty slot's owner's moves
    /// there; one who is nobody else's becomes the slot's owner.
    fn settle_newcomer(
        &mut self,
        slot: usize,
        time_micros: u64,
        out: &mut [SlotAssignment; SLOT_COUNT],
    ) {
        let entry = &self.slots[slot];
        let (Some(since), Some(measured)) = (entry.provisional_since_micros, entry.proportions)
        else {
            return;
        };
        if entry.measured_frames < MEASURED_FRAMES {
            return;
        }
        let own = entry
            .owner
            .map_or(f32::MAX, |owner| owner.difference(&measured));
        let pinned: Vec<usize> = self.pins.values().copied().collect();
        let better = (0..SLOT_COUNT)
            .filter(|&j| {
                j != slot && self.slots[j].state == SlotState::Empty && !pinned.contains(&j)
            })
            .filter_map(|j| Some((j, self.slots[j].owner?.difference(&measured))))
            .filter(|&(_, difference)| difference < OWNER_MATCH && difference < own)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((target, _)) = better {
            let owner_here = self.slots[slot].owner;
            let mut moved = std::mem::take(&mut self.slots[slot]);
            moved.owner = self.slots[target].owner;
            moved.provisional_since_micros = None;
            self.slots[target] = moved;
            self.slots[slot] = Slot {
                owner: owner_here,
                freed_at_micros: Some(time_micros),
                ..Slot::default()
            };
            out[target] = SlotAssignment {
                new_performer: true,
                ..out[slot]
            };
            out[slot] = SlotAssignment::default();
            return;
        }
        let waited_s = time_micros.saturating_sub(since) as f32 * 1e-6;
        if own < OWNER_MATCH || entry.owner.is_none() || waited_s > PROVISIONAL_S {
            let entry = &mut self.slots[slot];
            entry.provisional_since_micros = None;
            entry.owner = Some(measured);
        }
    }

    /// The held or recently freed slot whose performer this new body most likely is.
    fn recognise(
        &self,
        body: &SeenBody<'_>,
        time_micros: u64,
        out: &[SlotAssignment; SLOT_COUNT],
        pinned: &[usize],
    ) -> Option<usize> {
        let root = body.joints[JointId::SpineBase.index()].position_m;
        let measured = Proportions::measure(body.joints);
        let window_micros = (self.settings.reid_window_s * 1e6) as u64;
        self.slots
            .iter()
            .enumerate()
            .filter(|(i, _)| out[*i].body.is_none() && !pinned.contains(i))
            .filter(|(_, slot)| match slot.state {
                SlotState::Occluded | SlotState::Leaving => true,
                SlotState::Empty => slot
                    .freed_at_micros
                    .is_some_and(|at| time_micros.saturating_sub(at) <= window_micros),
                SlotState::Entering | SlotState::Tracked => false,
            })
            .filter_map(|(i, slot)| {
                let distance = slot.last_root_m?.with_y(0.0).distance(root.with_y(0.0));
                // Hidden people walk on: the longer they were gone, the farther they may be.
                let hidden_s = time_micros.saturating_sub(slot.lost_at_micros) as f32 * 1e-6;
                // Without proportions to compare (a newcomer half in view), only nearness counts,
                // and only the plain radius.
                let difference = match (measured, slot.proportions) {
                    (Some(a), Some(b)) => Some(a.difference(&b)),
                    _ => None,
                };
                let radius = match difference {
                    Some(_) => (self.settings.reid_radius_m + HIDDEN_WALK_M_S * hidden_s).min(2.0),
                    None => self.settings.reid_radius_m,
                };
                if distance > radius {
                    return None;
                }
                let difference = difference.unwrap_or(0.0);
                if difference > MAX_PROPORTION_DIFFERENCE {
                    return None;
                }
                let score = distance / radius.max(1e-3) + difference / MAX_PROPORTION_DIFFERENCE;
                Some((i, score))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// A free slot for a newcomer: the lowest one nobody owns yet, else the one free the longest
    /// (its owner is the least likely to be about to return).
    fn free_slot(
        &self,
        time_micros: u64,
        out: &[SlotAssignment; SLOT_COUNT],
        pinned: &[usize],
    ) -> Option<usize> {
        let free: Vec<usize> = (0..SLOT_COUNT)
            .filter(|&i| {
                self.slots[i].state == SlotState::Empty
                    && out[i].body.is_none()
                    && !pinned.contains(&i)
            })
            .collect();
        if self.settings.policy == TrackPolicy::Seed {
            return free.first().copied();
        }
        free.iter()
            .copied()
            .find(|&i| self.slots[i].owner.is_none())
            .or_else(|| {
                free.iter().copied().max_by_key(|&i| {
                    time_micros.saturating_sub(self.slots[i].freed_at_micros.unwrap_or(0))
                })
            })
    }
}

#[cfg(test)]
mod tests {
    use shared::track::TrackPolicy;

    use super::*;

    fn body_at(x: f32, scale: f32) -> [RawJoint; JointId::COUNT] {
        let mut joints = [RawJoint::default(); JointId::COUNT];
        for joint in JointId::ALL {
            // A crude body: joints spread by index, scaled by the person's size.
            let i = joint.index() as f32;
            joints[joint.index()] = RawJoint {
                position_m: Vec3::new(x + (i % 5.0) * 0.1 * scale, i * 0.07 * scale, -2.5),
                orientation: None,
                state: TrackingState::Tracked,
            };
        }
        joints
    }

    fn seed() -> SlotTracker {
        SlotTracker::new(TrackSettings {
            policy: TrackPolicy::Seed,
            ..TrackSettings::default()
        })
    }

    const FRAME: u64 = 33_333;

    fn ids(assignment: &[SlotAssignment; SLOT_COUNT]) -> Vec<Option<u64>> {
        assignment.iter().map(|a| a.tracking_id).collect()
    }

    #[test]
    fn seed_new_people_take_the_lowest_free_slot_and_lost_ones_vanish() {
        let mut tracker = seed();
        let (a, b, c) = (body_at(0.0, 1.0), body_at(1.0, 1.0), body_at(2.0, 1.0));
        let seen = |id, joints| SeenBody {
            tracking_id: id,
            joints,
        };
        let out = tracker.update(&[seen(10, &a), seen(20, &b)], 0);
        assert_eq!(ids(&out)[..3], [Some(10), Some(20), None]);
        assert_eq!(out[0].visibility, 1.0);
        // Order in the sensor's list changes: slots do not.
        let out = tracker.update(&[seen(20, &b), seen(10, &a)], FRAME);
        assert_eq!((out[0].body, out[1].body), (Some(1), Some(0)));
        // 10 is lost: its avatar is hidden at once.
        let out = tracker.update(&[seen(20, &b)], 2 * FRAME);
        assert_eq!((out[0].state, out[0].visibility), (SlotState::Empty, 0.0));
        // A newcomer takes the lowest free slot.
        let out = tracker.update(&[seen(20, &b), seen(30, &c)], 3 * FRAME);
        assert_eq!(ids(&out)[..2], [Some(30), Some(20)]);
    }

    #[test]
    fn default_holds_then_fades_a_lost_performer() {
        let mut tracker = SlotTracker::new(TrackSettings::default());
        let a = body_at(0.0, 1.0);
        let seen = [SeenBody {
            tracking_id: 1,
            joints: &a,
        }];
        let mut t = 0;
        let mut out = tracker.update(&seen, t);
        assert_eq!(out[0].state, SlotState::Entering);
        for _ in 0..30 {
            t += FRAME;
            out = tracker.update(&seen, t);
        }
        assert_eq!((out[0].state, out[0].visibility), (SlotState::Tracked, 1.0));
        t += FRAME;
        out = tracker.update(&[], t);
        assert_eq!(
            (out[0].state, out[0].visibility),
            (SlotState::Occluded, 1.0)
        );
        let mut held_frames = 0;
        while out[0].state == SlotState::Occluded {
            t += FRAME;
            out = tracker.update(&[], t);
            held_frames += 1;
        }
        assert_eq!(out[0].state, SlotState::Leaving);
        assert!(
            (44..=46).contains(&held_frames),
            "held for {held_frames} frames, not 1.5 s"
        );
        let mut frames = 0;
        while out[0].state == SlotState::Leaving {
            t += FRAME;
            out = tracker.update(&[], t);
            frames += 1;
        }
        assert_eq!((out[0].state, out[0].tracking_id), (SlotState::Empty, None));
        assert!((20..=26).contains(&frames), "faded over {frames} frames");
    }

    #[test]
    fn a_performer_found_again_with_a_new_id_gets_their_slot_back() {
        let mut tracker = SlotTracker::new(TrackSettings::default());
        let (a, b) = (body_at(0.0, 1.0), body_at(1.5, 1.1));
        let mut t = 0;
        for _ in 0..10 {
            tracker.update(
                &[
                    SeenBody {
                        tracking_id: 1,
                        joints: &a,
                    },
                    SeenBody {
                        tracking_id: 2,
                        joints: &b,
                    },
                ],
                t,
            );
            t += FRAME;
        }
        // 1 is hidden for half a second, then found as 3, close by.
        for _ in 0..15 {
            tracker.update(
                &[SeenBody {
                    tracking_id: 2,
                    joints: &b,
                }],
                t,
            );
            t += FRAME;
        }
        let a_moved = body_at(0.3, 1.0);
        let out = tracker.update(
            &[
                SeenBody {
                    tracking_id: 2,
                    joints: &b,
                },
                SeenBody {
                    tracking_id: 3,
                    joints: &a_moved,
                },
            ],
            t,
        );
        assert_eq!(ids(&out)[..2], [Some(3), Some(2)]);
        assert_eq!(out[0].state, SlotState::Tracked, "no fade for a brief loss");
        assert!(out[0].new_performer, "filters restart on the new id");
    }

    #[test]
    fn someone_of_another_build_is_not_taken_for_the_lost_performer() {
        let mut tracker = SlotTracker::new(TrackSettings::default());
        let a = body_at(0.0, 1.0);
        tracker.update(
            &[SeenBody {
                tracking_id: 1,
                joints: &a,
            }],
            0,
        );
        tracker.update(&[], FRAME);
        let other = body_at(0.1, 1.3); // 30 % bigger, same place.
        let out = tracker.update(
            &[SeenBody {
                tracking_id: 9,
                joints: &other,
            }],
            2 * FRAME,
        );
        assert_eq!(
            out[0].tracking_id,
            Some(1),
            "slot 1 still holds its performer"
        );
        assert_eq!(out[1].tracking_id, Some(9));
    }

    #[test]
    fn pins_and_swaps() {
        let mut tracker = SlotTracker::new(TrackSettings::default());
        let (a, b) = (body_at(0.0, 1.0), body_at(2.0, 1.2));
        let both = [
            SeenBody {
                tracking_id: 1,
                joints: &a,
            },
            SeenBody {
                tracking_id: 2,
                joints: &b,
            },
        ];
        tracker.pin(2, 4);
        let out = tracker.update(&both, 0);
        assert_eq!(out[4].tracking_id, Some(2));
        assert_eq!(out[0].tracking_id, Some(1));
        tracker.swap(0, 4);
        let out = tracker.update(&both, FRAME);
        // The pin wins again for id 2; id 1 stays where the swap put it.
        assert_eq!(out[4].tracking_id, Some(2));
        tracker.unpin(2);
        tracker.swap(0, 4);
        let out = tracker.update(&both, 2 * FRAME);
        assert_eq!((out[0].tracking_id, out[4].tracking_id), (Some(2), Some(1)));
    }
}
