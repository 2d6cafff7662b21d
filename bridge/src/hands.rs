//! The sensor's hand states (open, closed, lasso), which flicker from frame to frame, as smoothed
//! hand shapes: how far the fingers curl and whether two of them point. Timed by the sensor's
//! clock; an unknown state holds the last shape; a state the sensor is unsure of moves slower.

use shared::humanoid::HandShape;
use shared::{Hand, HandState};

/// How fast a confident state is reached: 63 % in this long.
const CONFIDENT_S: f32 = 0.08;
/// The same for a state the sensor is unsure of.
const UNSURE_S: f32 = 0.3;

/// One hand's smoothed shape.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HandShaper {
    shape: HandShape,
    last_micros: Option<u64>,
}

impl HandShaper {
    /// The shape after `hand` was seen at `time_micros`.
    pub fn update(&mut self, hand: Hand, time_micros: u64) -> HandShape {
        let dt_s = self
            .last_micros
            .map_or(0.0, |last| time_micros.saturating_sub(last) as f32 * 1e-6)
            .min(1.0);
        self.last_micros = Some(time_micros);
        let target = match hand.state {
            HandState::Open => HandShape::OPEN,
            HandState::Closed => HandShape::FIST,
            HandState::Lasso => HandShape::LASSO,
            HandState::Unknown | HandState::NotTracked => return self.shape,
        };
        let time_constant = if hand.confident {
            CONFIDENT_S
        } else {
            UNSURE_S
        };
        let follow = 1.0 - (-dt_s / time_constant).exp();
        let towards = |from: f32, to: f32| (from + (to - from) * follow).clamp(0.0, 1.0);
        self.shape = HandShape {
            grip: towards(self.shape.grip, target.grip),
            point: towards(self.shape.point, target.point),
        };
        self.shape
    }

    /// A new performer: open hands.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hand(state: HandState, confident: bool) -> Hand {
        Hand { state, confident }
    }

    #[test]
    fn a_fist_closes_in_a_few_frames_and_flicker_does_not_open_it() {
        let mut shaper = HandShaper::default();
        let mut t = 0;
        let mut shape = HandShape::OPEN;
        // Half a second of "closed".
        for _ in 0..15 {
            t += 33_333;
            shape = shaper.update(hand(HandState::Closed, true), t);
        }
        assert!(shape.grip > 0.98 && shape.point < 0.01, "{shape:?}");
        // One frame of "open" among closed ones moves the fingers a little, not all the way.
        t += 33_333;
        let flicker = shaper.update(hand(HandState::Open, false), t);
        assert!(flicker.grip > 0.85, "{flicker:?}");
        // Unknown holds.
        t += 33_333;
        assert_eq!(shaper.update(hand(HandState::Unknown, true), t), flicker);
        // Lasso: two fingers out.
        for _ in 0..15 {
            t += 33_333;
            shape = shaper.update(hand(HandState::Lasso, true), t);
        }
        assert!(shape.grip > 0.98 && shape.point > 0.98, "{shape:?}");
        shaper.reset();
        assert_eq!(
            shaper.update(hand(HandState::Unknown, true), t),
            HandShape::OPEN
        );
    }
}
