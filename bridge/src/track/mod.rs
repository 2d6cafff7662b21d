//! Track: which performer is on which of the six avatar slots, and each slot's state machine
//! Empty → Entering (fade in) → Tracked ⇄ Occluded (hold) → Leaving (fade out) → Empty.
//!
//! Two policies. The seed's: a new tracking id takes the lowest free slot; a lost one frees its
//! slot at once. The default adds a grace period and re-identification: a Kinect gives a person
//! lost behind someone a *new* id when it finds them again, so every new id is matched against
//! every missing performer at once (the Hungarian method over all candidates, not first come
//! first served), by where that performer should be by now ([`motion`]: their path extrapolated,
//! with a doubt that grows while they are hidden, and counts for nothing once they have been gone
//! long enough to have crossed behind the set) and by their body proportions ([`proportions`],
//! learnt over the performance). A match that is not clear waits unseen while the newcomer is
//! measured, and the measured newcomers are then matched again to the absent owners on
//! proportions alone. The operator can pin an id to a slot and swap two slots, and both override
//! everything. Pure: time comes from the sensor's clock.

pub mod assign;
pub mod motion;
pub mod numbers;
pub mod proportions;

use std::collections::BTreeMap;

use shared::track::{TrackPolicy, TrackSettings};
use shared::{JointId, SLOT_COUNT, SlotState};

use crate::source::RawJoint;
use assign::FORBIDDEN;
use motion::FloorPath;
pub use proportions::Proportions;
use proportions::{SIGNATURE_FRAMES, Signature};

/// Bodies whose proportions differ by more than this are not the same person.
const MAX_PROPORTION_DIFFERENCE: f32 = 0.10;
/// A newcomer whose proportions match a slot's owner this well is that owner back.
const OWNER_MATCH: f32 = 0.02;
/// Frames of measurement before a newcomer's proportions are trusted.
const MEASURED_FRAMES: u32 = 8;
/// Frames of measurement before a newcomer is taken for an absent owner while a slot nobody
/// owns is free (they may be someone new, of a build close to that owner's).
const MEASURED_FRAMES_AGAINST_NEW: u32 = 24;
/// While a newcomer might be an absent owner, their avatar waits unseen this long at most, so the
/// audience never sees someone on another performer's avatar, seconds.
const WAIT_UNSEEN_S: f32 = 2.0;
/// How fast a hidden performer may have walked from where they were expected, m/s.
const HIDDEN_WALK_M_S: f32 = 1.0;
/// A newcomer is the slot's owner after this long without a better match, seconds.
const PROVISIONAL_S: f32 = 8.0;
/// Where a performer reappears tells who they are for this long after they vanished, seconds...
const POSITION_TRUSTED_S: f32 = 2.0;
/// ...and nothing this much later: by then they may have crossed behind the set, seconds.
const POSITION_FORGOTTEN_S: f32 = 5.0;
/// The cost of "someone new" against re-identifying a missing performer.
const NEW_PERFORMER_COST: f64 = 2.3;
/// A re-identification this much cheaper than the next choice is shown at once; a closer call
/// waits unseen while the newcomer is measured.
const CLEAR_MARGIN: f64 = 0.5;
/// Newcomers are moved to other owners only when that lowers their summed proportion
/// difference by this much (noise must not shuffle people of one build).
const SETTLE_MARGIN: f32 = 0.004;
/// A proportion difference this large costs as much as a prediction's whole doubt.
const BUILD_SCALE: f32 = 0.03;
/// How much one frame's proportions scatter (relative, a Kinect v2's joints at 3 m).
const BUILD_NOISE_PER_FRAME: f32 = 0.015;
/// A newcomer is taken for the owner they match best once the next owner matches worse by this
/// many standard errors of the measurement.
const CLEAR_SIGMAS: f32 = 2.5;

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
    /// The current performer's recent path on the floor.
    path: FloorPath,
    /// The current performer's proportions as measured so far.
    signature: Signature,
    /// The proportions of the performer this slot belongs to: kept while they are off stage,
    /// so they get their own avatar back whenever they return.
    owner: Option<Proportions>,
    /// Set while a newcomer holds the slot without being recognised: from when.
    provisional_since_micros: Option<u64>,
}

impl Slot {
    /// Whether this slot's performer is away: lost and held, fading, or gone with an owner kept.
    fn is_missing(&self) -> bool {
        match self.state {
            SlotState::Occluded | SlotState::Leaving => true,
            SlotState::Empty => self.owner.is_some(),
            SlotState::Entering | SlotState::Tracked => false,
        }
    }

    /// Who this slot's performer is, by build: the owner once the slot is empty, else whoever
    /// was last on it.
    fn signature(&self) -> Option<Proportions> {
        match self.state {
            SlotState::Empty => self.owner,
            _ => self.signature.estimate().or(self.owner),
        }
    }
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

    fn pinned_slots(&self) -> Vec<usize> {
        self.pins.values().copied().collect()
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
                self.start(slot, body, &mut out, Start::Afresh);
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
        // New ids: missing performers found again (default policy), else the lowest free slot.
        let newcomers: Vec<usize> = (0..bodies.len()).filter(|&i| !placed[i]).collect();
        let mut someone_new = newcomers.clone();
        if !seed && !newcomers.is_empty() {
            someone_new.clear();
            for (i, choice) in self.reidentify(bodies, &newcomers, time_micros, &out) {
                match choice {
                    Some((slot, how)) => {
                        self.start(slot, &bodies[i], &mut out, how);
                        out[slot].body = Some(i);
                    }
                    None => someone_new.push(i),
                }
            }
        }
        let pinned = self.pinned_slots();
        for i in someone_new {
            if let Some(slot) = self.free_slot(time_micros, &out, &pinned) {
                self.start(slot, &bodies[i], &mut out, Start::Afresh);
                out[slot].body = Some(i);
            }
        }

        let pinned = self.pinned_slots();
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
                    slot.path.push(
                        time_micros,
                        body.joints[JointId::SpineBase.index()].position_m,
                    );
                    if let Some(measured) = Proportions::measure(body.joints) {
                        slot.signature.add(measured);
                        if slot.provisional_since_micros.is_none() {
                            slot.owner = slot.signature.mean();
                        }
                    }
                    slot.state = match slot.state {
                        _ if seed => SlotState::Tracked,
                        SlotState::Empty | SlotState::Leaving | SlotState::Entering => {
                            SlotState::Entering
                        }
                        SlotState::Tracked | SlotState::Occluded => SlotState::Tracked,
                    };
                    // Unseen while the newcomer could be meant for this slot's owner or another
                    // absent one (not on the operator's pinned slot).
                    let confusable = !pinned.contains(&index)
                        && (slot.owner.is_some()
                            || owned_empty
                                .iter()
                                .enumerate()
                                .any(|(j, &owned)| owned && j != index));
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
            self.settle_newcomers(time_micros, &mut out);
        }
        out
    }

    /// Matches the new ids `newcomers` to the missing performers all at once: for each, the slot
    /// it should go to and how, or `None` for "someone new".
    fn reidentify(
        &self,
        bodies: &[SeenBody<'_>],
        newcomers: &[usize],
        time_micros: u64,
        out: &[SlotAssignment; SLOT_COUNT],
    ) -> Vec<(usize, Option<(usize, Start)>)> {
        let pinned = self.pinned_slots();
        let candidates: Vec<usize> = (0..SLOT_COUNT)
            .filter(|&j| out[j].body.is_none() && !pinned.contains(&j))
            .filter(|&j| self.slots[j].is_missing())
            .collect();
        // Rows: newcomers. Columns: the candidates, then one "someone new" per newcomer.
        let costs: Vec<Vec<f64>> = newcomers
            .iter()
            .map(|&i| {
                let mut row: Vec<f64> = candidates
                    .iter()
                    .map(|&j| self.return_cost(&bodies[i], j, time_micros).0)
                    .collect();
                row.extend(std::iter::repeat_n(NEW_PERFORMER_COST, newcomers.len()));
                row
            })
            .collect();
        let columns = assign::minimum_cost(&costs);
        newcomers
            .iter()
            .zip(&costs)
            .zip(columns)
            .map(|((&i, row), column)| {
                let Some(&slot) = candidates.get(column) else {
                    return (i, None);
                };
                let (cost, informed) = self.return_cost(&bodies[i], slot, time_micros);
                if cost >= FORBIDDEN {
                    return (i, None);
                }
                // How clear the call is: against this newcomer's next best choice.
                let next_best = row
                    .iter()
                    .enumerate()
                    .filter(|&(c, _)| c != column)
                    .map(|(_, &c)| c)
                    .fold(f64::INFINITY, f64::min);
                // A choice not made on where they were expected is a guess, however cheap.
                let how = if informed && next_best - cost >= CLEAR_MARGIN {
                    Start::Returning
                } else {
                    Start::Provisional
                };
                (i, Some((slot, how)))
            })
            .collect()
    }

    /// How unlike the missing performer of `slot` a new body is: distance from where they should
    /// be by now (in units of the prediction's doubt, weighed down the longer they were gone),
    /// plus the difference of build. [`FORBIDDEN`] where it cannot be them. Also whether the
    /// cost rests on evidence enough to decide at once: where they were expected.
    fn return_cost(&self, body: &SeenBody<'_>, slot: usize, time_micros: u64) -> (f64, bool) {
        let entry = &self.slots[slot];
        let hidden_s = time_micros.saturating_sub(entry.lost_at_micros) as f32 * 1e-6;
        let window_micros = (self.settings.reid_window_s * 1e6) as u64;
        let beyond_window = entry.state == SlotState::Empty
            && entry
                .freed_at_micros
                .is_none_or(|at| time_micros.saturating_sub(at) > window_micros);
        let weight = if beyond_window {
            0.0
        } else {
            1.0 - ((hidden_s - POSITION_TRUSTED_S) / (POSITION_FORGOTTEN_S - POSITION_TRUSTED_S))
                .clamp(0.0, 1.0)
        };
        let root = body.joints[JointId::SpineBase.index()]
            .position_m
            .with_y(0.0);
        // In units of the prediction's doubt, 0..2; what is forgotten counts as an average guess.
        let position = match entry.path.predict(hidden_s) {
            Some(prediction) if weight > 0.0 => {
                let distance = prediction.position_m.distance(root);
                // Within the trusted time, a body farther than a walk from the prediction is
                // someone else.
                let reach = self.settings.reid_radius_m + HIDDEN_WALK_M_S * hidden_s;
                if weight >= 1.0 && distance > reach {
                    return (FORBIDDEN, false);
                }
                weight * (distance / prediction.uncertainty_m).min(2.0) + (1.0 - weight)
            }
            _ => 1.0,
        };
        let difference = Proportions::measure(body.joints)
            .zip(entry.signature())
            .and_then(|(measured, known)| measured.difference(&known));
        let build = match difference {
            Some(difference) if difference > MAX_PROPORTION_DIFFERENCE => {
                return (FORBIDDEN, false);
            }
            Some(difference) => Some((difference / BUILD_SCALE).min(3.0)),
            // Nothing comparable in view: build unknown, neither for nor against.
            None => None,
        };
        // One frame's build is too noisy to decide on; a trusted place is not.
        let informed = weight >= 0.5;
        (f64::from(position + build.unwrap_or(1.0)), informed)
    }

    /// Puts `body` into `slot`: a returning performer keeps what the slot knows of them, anyone
    /// else starts afresh (a provisional one keeps the slot's owner, to be checked against). An
    /// id is in one slot only.
    fn start(
        &mut self,
        slot: usize,
        body: &SeenBody<'_>,
        out: &mut [SlotAssignment; SLOT_COUNT],
        how: Start,
    ) {
        for (index, other) in self.slots.iter_mut().enumerate() {
            if index != slot && other.tracking_id == Some(body.tracking_id) {
                *other = Slot::default();
                out[index] = SlotAssignment::default();
            }
        }
        let entry = &mut self.slots[slot];
        if how != Start::Returning {
            let state = if entry.state == SlotState::Empty {
                SlotState::Empty
            } else {
                // Someone else's avatar is taken over: it enters anew.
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

    /// Newcomers measured long enough are matched again to the slots whose owners are away, on
    /// build alone, all at once (two newcomers on each other's owners' slots swap); one who is
    /// nobody else's becomes the slot's owner.
    fn settle_newcomers(&mut self, time_micros: u64, out: &mut [SlotAssignment; SLOT_COUNT]) {
        let pinned = self.pinned_slots();
        let measured: Vec<(usize, Proportions)> = (0..SLOT_COUNT)
            .filter(|&j| out[j].body.is_some() && !pinned.contains(&j))
            .filter_map(|j| {
                let slot = &self.slots[j];
                slot.provisional_since_micros?;
                (slot.signature.frames() >= MEASURED_FRAMES).then_some((j, slot.signature.mean()?))
            })
            .collect();
        if measured.is_empty() {
            return;
        }
        let away: Vec<usize> = (0..SLOT_COUNT)
            .filter(|&j| {
                let slot = &self.slots[j];
                // Owned slots whose performer is away, and slots nobody owns yet.
                slot.state == SlotState::Empty && out[j].body.is_none() && !pinned.contains(&j)
            })
            .collect();
        let columns: Vec<usize> = measured.iter().map(|m| m.0).chain(away).collect();
        // An ownerless slot fits anyone as well as a just-good-enough owner; an owner who
        // differs by more than that is somebody else, and fits worse than nobody.
        let difference = |proportions: &Proportions, slot: usize| match self.slots[slot]
            .owner
            .and_then(|owner| owner.difference(proportions))
        {
            Some(d) if d <= OWNER_MATCH => d,
            Some(d) => OWNER_MATCH + d,
            None => OWNER_MATCH,
        };
        let costs: Vec<Vec<f64>> = measured
            .iter()
            .map(|(_, m)| {
                columns
                    .iter()
                    .map(|&c| f64::from(difference(m, c)))
                    .collect()
            })
            .collect();
        let chosen = assign::minimum_cost(&costs);
        let staying: f32 = measured.iter().map(|(j, m)| difference(m, *j)).sum();
        let moving: f32 = measured
            .iter()
            .zip(&chosen)
            .map(|((_, m), &c)| difference(m, columns[c]))
            .sum();
        let owners: [Option<Proportions>; SLOT_COUNT] =
            std::array::from_fn(|j| self.slots[j].owner);
        if moving < staying - SETTLE_MARGIN {
            let moves: Vec<(usize, usize)> = measured
                .iter()
                .zip(&chosen)
                .map(|((from, _), &c)| (*from, columns[c]))
                .filter(|(from, to)| from != to)
                .collect();
            let taken: Vec<(Slot, SlotAssignment)> = moves
                .iter()
                .map(|&(from, _)| (std::mem::take(&mut self.slots[from]), out[from]))
                .collect();
            for &(from, _) in &moves {
                self.slots[from] = Slot {
                    owner: owners[from],
                    freed_at_micros: Some(time_micros),
                    ..Slot::default()
                };
                out[from] = SlotAssignment::default();
            }
            for (&(_, to), (mut slot, assignment)) in moves.iter().zip(taken) {
                slot.owner = owners[to];
                self.slots[to] = slot;
                out[to] = SlotAssignment {
                    new_performer: true,
                    ..assignment
                };
            }
        }
        // Whoever is now where they fit best: their slot's owner if the slot had none, if they
        // match it clearly better than every other absent owner (by more than the measurement's
        // own noise, which shrinks as frames add up), or after long enough without anyone better.
        let unowned_free = (0..SLOT_COUNT).any(|j| {
            self.slots[j].state == SlotState::Empty
                && self.slots[j].owner.is_none()
                && out[j].body.is_none()
                && !pinned.contains(&j)
        });
        // Owners not known to be on stage: of empty slots, of slots a newcomer holds
        // unconfirmed, and of performers lost a moment ago whose avatar still holds (the
        // newcomer may be one of them, found across a gap no view covers).
        let away_owners: Vec<(usize, Proportions)> = (0..SLOT_COUNT)
            .filter(|&j| {
                let slot = &self.slots[j];
                (slot.is_missing() && out[j].body.is_none())
                    || slot.provisional_since_micros.is_some()
            })
            .filter_map(|j| {
                let slot = &self.slots[j];
                let known = if slot.state == SlotState::Empty {
                    slot.owner
                } else {
                    slot.owner.or(slot.signature.mean())
                };
                Some((j, known?))
            })
            .collect();
        for (j, (entry, assignment)) in self.slots.iter_mut().zip(out.iter()).enumerate() {
            let (Some(since), Some(proportions)) =
                (entry.provisional_since_micros, entry.signature.mean())
            else {
                continue;
            };
            if entry.signature.frames() < MEASURED_FRAMES || assignment.body.is_none() {
                continue;
            }
            let waited_s = time_micros.saturating_sub(since) as f32 * 1e-6;
            let settled = match entry.owner {
                None => true,
                Some(owner) => {
                    let own = owner.difference(&proportions).unwrap_or(f32::MAX);
                    let nearest_other = away_owners
                        .iter()
                        .filter(|(k, _)| *k != j)
                        .filter_map(|(_, other)| other.difference(&proportions))
                        .fold(f32::MAX, f32::min);
                    let frames = (entry.signature.frames() as f32).min(SIGNATURE_FRAMES);
                    let noise = BUILD_NOISE_PER_FRAME / frames.sqrt();
                    let enough =
                        !unowned_free || entry.signature.frames() >= MEASURED_FRAMES_AGAINST_NEW;
                    (enough && own < OWNER_MATCH && nearest_other - own > CLEAR_SIGMAS * noise)
                        || waited_s > PROVISIONAL_S
                }
            };
            if settled {
                entry.provisional_since_micros = None;
                entry.owner = Some(proportions);
            }
        }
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

/// How a body goes into a slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Start {
    /// Someone new (or the operator's pin): the slot starts afresh.
    Afresh,
    /// Probably the slot's missing performer, but not clearly: afresh, checked on measurement,
    /// unseen meanwhile while someone else could be meant.
    Provisional,
    /// Clearly the slot's missing performer back: everything the slot knows of them is kept.
    Returning,
}

#[cfg(test)]
mod tests {
    use glam::Vec3;
    use shared::TrackingState;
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
    fn a_newcomer_is_not_settled_on_an_absent_owner_while_a_closer_build_was_just_lost() {
        // A and B differ by 1.5 % of build. B leaves for good; then A is lost at one side and
        // found at once far across the stage (a gap between sensors' views, walked behind the
        // set): too far to be A by position, so the newcomer waits on B's empty slot. It must
        // not be settled as B while A's avatar still holds, and must get A's slot once that
        // empties.
        let mut tracker = SlotTracker::new(TrackSettings::default());
        let (a, b) = (body_at(-2.0, 1.0), body_at(2.0, 1.015));
        let seen = |id, joints| SeenBody {
            tracking_id: id,
            joints,
        };
        let mut t = 0;
        for _ in 0..60 {
            tracker.update(&[seen(1, &a), seen(2, &b)], t);
            t += FRAME;
        }
        for _ in 0..180 {
            tracker.update(&[seen(1, &a)], t);
            t += FRAME;
        }
        for _ in 0..10 {
            tracker.update(&[], t);
            t += FRAME;
        }
        let a_across = body_at(4.0, 1.0);
        let mut out = tracker.update(&[seen(3, &a_across)], t);
        assert_eq!(
            ids(&out)[..2],
            [Some(1), Some(3)],
            "held, and waiting on B's slot"
        );
        for _ in 0..180 {
            t += FRAME;
            out = tracker.update(&[seen(3, &a_across)], t);
        }
        assert_eq!(ids(&out)[..2], [Some(3), None], "A back on A's own avatar");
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
