//! Tracking settings: how performers are kept on their avatar slots.

use serde::{Deserialize, Serialize};

/// The slot assignment rule.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TrackPolicy {
    /// The 2018 seed: a new person takes the lowest free slot; a lost one's avatar is hidden at
    /// once.
    Seed,
    /// The seed plus a grace period (pose held, then faded out) and re-identification of a
    /// returning performer by where they vanished and by their body proportions.
    #[default]
    Default,
}

/// Tracking settings, per show.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackSettings {
    /// The rule.
    pub policy: TrackPolicy,
    /// How long a lost performer's avatar holds its pose before it fades, seconds.
    pub grace_s: f32,
    /// Fade-in time of a new avatar, seconds.
    pub fade_in_s: f32,
    /// Fade-out time of a leaving avatar, seconds.
    pub fade_out_s: f32,
    /// A new body this close to where a slot's performer vanished may be them, metres.
    pub reid_radius_m: f32,
    /// How long after a slot empties its performer can still be recognised, seconds.
    pub reid_window_s: f32,
}

impl Default for TrackSettings {
    fn default() -> Self {
        Self {
            policy: TrackPolicy::Default,
            grace_s: 1.5,
            fade_in_s: 0.4,
            fade_out_s: 0.8,
            reid_radius_m: 0.9,
            reid_window_s: 6.0,
        }
    }
}

impl TrackSettings {
    /// Checks every value against its range.
    pub fn validate(&self) -> Result<(), String> {
        for (name, value, max) in [
            ("grace period", self.grace_s, 30.0),
            ("fade-in", self.fade_in_s, 10.0),
            ("fade-out", self.fade_out_s, 10.0),
            ("re-identification radius", self.reid_radius_m, 5.0),
            ("re-identification window", self.reid_window_s, 120.0),
        ] {
            if !(value.is_finite() && (0.0..=max).contains(&value)) {
                return Err(format!("{name} must be between 0 and {max}, not {value}"));
            }
        }
        Ok(())
    }
}
