//! The seed's filter: the mean of the last n positions.

use std::collections::VecDeque;

use glam::Vec3;

/// One joint's window.
#[derive(Clone, Debug, Default)]
pub struct MovingAverage {
    window: VecDeque<Vec3>,
}

impl MovingAverage {
    /// Adds a sample and returns the mean of the last `frames` (at least one).
    pub fn apply(&mut self, raw: Vec3, frames: usize) -> Vec3 {
        let frames = frames.max(1);
        self.window.push_back(raw);
        while self.window.len() > frames {
            self.window.pop_front();
        }
        self.window.iter().copied().sum::<Vec3>() / self.window.len() as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_the_last_n() {
        let mut filter = MovingAverage::default();
        for i in 0..10 {
            filter.apply(Vec3::splat(i as f32), 5);
        }
        assert_eq!(filter.apply(Vec3::splat(10.0), 5), Vec3::splat(8.0));
    }
}
