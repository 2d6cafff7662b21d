//! Filter: per slot, per joint smoothing of positions, with an outlier gate in front, harder
//! smoothing for Inferred joints, and a reset whenever a slot changes performer. Pure: time comes
//! from the sensor's timestamps.

pub mod holt;
pub mod meter;
pub mod moving_average;
pub mod one_euro;

use glam::Vec3;
use shared::filter::{FilterSettings, PositionFilterKind};
use shared::{JointId, SLOT_COUNT, TrackingState};

use self::holt::Holt;
use self::moving_average::MovingAverage;
use self::one_euro::OneEuro;
use crate::source::RawJoint;

/// A gap in the sensor's clock longer than this restarts the filters (old state is stale).
const RESET_AFTER_S: f32 = 0.5;
const NOMINAL_DT_S: f32 = 1.0 / 30.0;

#[derive(Clone, Debug)]
enum State {
    None,
    MovingAverage(MovingAverage),
    Holt(Holt),
    OneEuro(OneEuro),
}

impl State {
    fn new(kind: PositionFilterKind) -> Self {
        match kind {
            PositionFilterKind::None => Self::None,
            PositionFilterKind::MovingAverage => Self::MovingAverage(MovingAverage::default()),
            PositionFilterKind::Holt => Self::Holt(Holt::default()),
            PositionFilterKind::OneEuro => Self::OneEuro(OneEuro::default()),
        }
    }
}

/// One joint's filter.
#[derive(Clone, Debug)]
pub struct JointFilter {
    state: State,
    last_output: Option<Vec3>,
    suspect: Option<Vec3>,
}

impl JointFilter {
    /// A fresh filter of `kind`.
    pub fn new(kind: PositionFilterKind) -> Self {
        Self {
            state: State::new(kind),
            last_output: None,
            suspect: None,
        }
    }

    /// Filters one sample taken `dt_s` after the previous one.
    pub fn apply(
        &mut self,
        raw: Vec3,
        state: TrackingState,
        dt_s: f32,
        settings: &FilterSettings,
    ) -> Vec3 {
        if state == TrackingState::NotTracked || !raw.is_finite() {
            // The position means nothing: hold the last one, learn nothing.
            return self.last_output.unwrap_or(raw);
        }
        if let Some(last) = self.last_output {
            let jump = settings.outlier_jump_m;
            if jump > 0.0 && raw.distance(last) > jump {
                // One frame far away is an outlier; two frames in the same place are real.
                let confirmed = self.suspect.is_some_and(|s| s.distance(raw) < jump);
                if !confirmed {
                    self.suspect = Some(raw);
                    return last;
                }
            }
        }
        self.suspect = None;
        let softness = if state == TrackingState::Inferred {
            settings.inferred_factor
        } else {
            1.0
        };
        let out = match &mut self.state {
            State::None => raw,
            State::MovingAverage(filter) => {
                filter.apply(raw, usize::from(settings.moving_average_frames))
            }
            State::Holt(filter) => filter.apply(raw, &settings.holt, softness),
            State::OneEuro(filter) => filter.apply(raw, dt_s, &settings.one_euro, softness),
        };
        self.last_output = Some(out);
        out
    }
}

/// One body's joint filters.
#[derive(Clone, Debug)]
pub struct BodyFilter {
    joints: Vec<JointFilter>,
    last_time_micros: Option<u64>,
}

impl BodyFilter {
    /// Fresh filters of `kind` for every joint.
    pub fn new(kind: PositionFilterKind) -> Self {
        Self {
            joints: (0..JointId::COUNT)
                .map(|_| JointFilter::new(kind))
                .collect(),
            last_time_micros: None,
        }
    }

    /// Filters a body's joints in place.
    pub fn apply(
        &mut self,
        joints: &mut [RawJoint; JointId::COUNT],
        time_micros: u64,
        settings: &FilterSettings,
    ) {
        let dt_s = match self.last_time_micros {
            Some(last) if time_micros > last => (time_micros - last) as f32 * 1e-6,
            _ => NOMINAL_DT_S,
        };
        if dt_s > RESET_AFTER_S {
            *self = Self::new(settings.kind);
        }
        self.last_time_micros = Some(time_micros);
        let dt_s = dt_s.clamp(1e-3, RESET_AFTER_S);
        for (joint, filter) in joints.iter_mut().zip(&mut self.joints) {
            joint.position_m = filter.apply(joint.position_m, joint.state, dt_s, settings);
        }
    }
}

/// The filters of all slots, keyed by the performer in each.
#[derive(Clone, Debug)]
pub struct SlotFilters {
    settings: FilterSettings,
    slots: Vec<Option<(u64, BodyFilter)>>,
}

impl Default for SlotFilters {
    fn default() -> Self {
        Self::new(FilterSettings::default())
    }
}

impl SlotFilters {
    /// Filters with `settings` (assumed valid).
    pub fn new(settings: FilterSettings) -> Self {
        Self {
            settings,
            slots: vec![None; SLOT_COUNT],
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &FilterSettings {
        &self.settings
    }

    /// Changes the settings while running: the same kind keeps its state (new parameters apply
    /// from the next frame), another kind starts fresh.
    pub fn set_settings(&mut self, settings: FilterSettings) {
        if settings.kind != self.settings.kind {
            self.slots.iter_mut().for_each(|slot| *slot = None);
        }
        self.settings = settings;
    }

    /// Filters the joints of the performer `tracking_id` in `slot`; a new performer in the slot
    /// starts from fresh filters.
    pub fn apply(
        &mut self,
        slot: usize,
        tracking_id: u64,
        joints: &mut [RawJoint; JointId::COUNT],
        time_micros: u64,
    ) {
        let Some(entry) = self.slots.get_mut(slot) else {
            return;
        };
        if entry.as_ref().is_none_or(|(id, _)| *id != tracking_id) {
            *entry = Some((tracking_id, BodyFilter::new(self.settings.kind)));
        }
        if let Some((_, filter)) = entry.as_mut() {
            filter.apply(joints, time_micros, &self.settings);
        }
    }

    /// Exchanges two slots' filters (each performer keeps theirs).
    pub fn swap(&mut self, a: usize, b: usize) {
        if a < self.slots.len() && b < self.slots.len() {
            self.slots.swap(a, b);
        }
    }

    /// Forgets the slot's filters (its performer left).
    pub fn clear(&mut self, slot: usize) {
        if let Some(entry) = self.slots.get_mut(slot) {
            *entry = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(kind: PositionFilterKind) -> FilterSettings {
        FilterSettings {
            kind,
            ..FilterSettings::default()
        }
    }

    #[test]
    fn a_single_frame_spike_is_dropped_and_a_real_jump_is_kept() {
        let s = settings(PositionFilterKind::None);
        let mut filter = JointFilter::new(s.kind);
        let dt = NOMINAL_DT_S;
        let t = TrackingState::Tracked;
        filter.apply(Vec3::ZERO, t, dt, &s);
        assert_eq!(
            filter.apply(Vec3::new(1.0, 0.0, 0.0), t, dt, &s),
            Vec3::ZERO
        );
        assert_eq!(filter.apply(Vec3::new(0.01, 0.0, 0.0), t, dt, &s).x, 0.01);
        // A jump that stays is real from its second frame on.
        assert_eq!(filter.apply(Vec3::new(1.0, 0.0, 0.0), t, dt, &s).x, 0.01);
        assert_eq!(filter.apply(Vec3::new(1.0, 0.0, 0.0), t, dt, &s).x, 1.0);
    }

    #[test]
    fn not_tracked_joints_hold_their_last_position() {
        let s = settings(PositionFilterKind::OneEuro);
        let mut filter = JointFilter::new(s.kind);
        filter.apply(Vec3::ONE, TrackingState::Tracked, NOMINAL_DT_S, &s);
        let held = filter.apply(Vec3::ZERO, TrackingState::NotTracked, NOMINAL_DT_S, &s);
        assert_eq!(held, Vec3::ONE);
    }

    #[test]
    fn a_new_performer_in_a_slot_starts_fresh() {
        let mut filters = SlotFilters::new(settings(PositionFilterKind::MovingAverage));
        let mut joints = [RawJoint::default(); JointId::COUNT];
        for (i, time) in (0..10u64).map(|i| (i, i * 33_333)) {
            joints = [RawJoint {
                position_m: Vec3::splat(i as f32 * 0.01),
                orientation: None,
                state: TrackingState::Tracked,
            }; JointId::COUNT];
            filters.apply(0, 7, &mut joints, time);
        }
        assert!(joints[0].position_m.x < 0.09, "averaged");
        let mut fresh = [RawJoint {
            position_m: Vec3::splat(2.0),
            orientation: None,
            state: TrackingState::Tracked,
        }; JointId::COUNT];
        filters.apply(0, 8, &mut fresh, 400_000);
        assert_eq!(
            fresh[0].position_m,
            Vec3::splat(2.0),
            "no history from performer 7"
        );
    }
}
