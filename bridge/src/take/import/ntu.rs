//! NTU RGB+D `.skeleton` text: a frame count, then per frame a body count and per body an info
//! line (`trackingID clippedEdges handLeftConfidence handLeftState handRightConfidence
//! handRightState isRestricted leanX leanY bodyTrackingState`), the joint count (25) and 25
//! joint lines (`x y z depthX depthY colorX colorY orientationW orientationX orientationY
//! orientationZ trackingState`, W first). Recorded with a Kinect v2 at 30 Hz.

use glam::{Quat, Vec3};
use shared::{Hand, HandState, JointId, TrackingState};

use crate::source::{RawBody, RawFrame, RawJoint};
use crate::take::TakeError;

const FRAME_MICROS: u64 = 33_333;

struct Lines<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    line: usize,
}

impl<'a> Lines<'a> {
    fn malformed(&self, reason: String) -> TakeError {
        TakeError::Malformed {
            format: "NTU RGB+D skeleton",
            line: self.line,
            reason,
        }
    }

    fn next_fields(&mut self, what: &str) -> Result<Vec<&'a str>, TakeError> {
        for (number, line) in self.lines.by_ref() {
            self.line = number + 1;
            if !line.trim().is_empty() {
                return Ok(line.split_whitespace().collect());
            }
        }
        self.line += 1;
        Err(self.malformed(format!("the file ends where {what} should be")))
    }

    fn count(&mut self, what: &str, max: usize) -> Result<usize, TakeError> {
        let fields = self.next_fields(what)?;
        match fields.as_slice() {
            [one] => one
                .parse::<usize>()
                .ok()
                .filter(|&n| n <= max)
                .ok_or_else(|| {
                    self.malformed(format!("{what} {one:?} is not a number up to {max}"))
                }),
            _ => Err(self.malformed(format!("expected {what} alone on the line"))),
        }
    }
}

/// Parses an NTU RGB+D skeleton file.
pub fn parse(text: &str) -> Result<Vec<RawFrame>, TakeError> {
    let mut lines = Lines {
        lines: text.lines().enumerate(),
        line: 0,
    };
    let frame_count = lines.count("the frame count", 1_000_000)?;
    let mut frames = Vec::with_capacity(frame_count.min(100_000));
    for frame_index in 0..frame_count {
        let body_count = lines.count("a body count", 6)?;
        let mut bodies = Vec::with_capacity(body_count);
        for _ in 0..body_count {
            let info = lines.next_fields("a body's info line")?;
            if info.len() != 10 {
                return Err(lines.malformed(format!(
                    "a body's info line has {} values, not 10",
                    info.len()
                )));
            }
            let tracking_id: u64 = info[0].parse().map_err(|_| {
                lines.malformed(format!("tracking id {:?} is not a number", info[0]))
            })?;
            let joint_count = lines.count("the joint count", 25)?;
            if joint_count != JointId::COUNT {
                return Err(lines.malformed(format!("{joint_count} joints, not 25")));
            }
            let mut joints = [RawJoint::default(); JointId::COUNT];
            for joint in &mut joints {
                let fields = lines.next_fields("a joint line")?;
                if fields.len() != 12 {
                    return Err(lines
                        .malformed(format!("a joint line has {} values, not 12", fields.len())));
                }
                let mut values = [0f32; 11];
                for (value, field) in values.iter_mut().zip(&fields) {
                    *value = field
                        .parse::<f32>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| lines.malformed(format!("{field:?} is not a number")))?;
                }
                let state = match fields[11] {
                    "0" => TrackingState::NotTracked,
                    "1" => TrackingState::Inferred,
                    "2" => TrackingState::Tracked,
                    other => return Err(lines.malformed(format!("tracking state {other:?}"))),
                };
                let q = Quat::from_xyzw(values[8], values[9], values[10], values[7]);
                *joint = RawJoint {
                    position_m: Vec3::new(values[0], values[1], values[2]),
                    orientation: (q.length_squared() > 0.5).then(|| q.normalize()),
                    state,
                };
            }
            // `handLeftConfidence handLeftState handRightConfidence handRightState`, the SDK's
            // numbers; anything else is an unknown hand.
            let hand = |confidence: &str, state: &str| Hand {
                state: state
                    .parse()
                    .ok()
                    .and_then(HandState::from_code)
                    .unwrap_or_default(),
                confident: confidence == "1",
            };
            bodies.push(RawBody {
                hands: [hand(info[2], info[3]), hand(info[4], info[5])],
                ..RawBody::new(tracking_id, joints)
            });
        }
        frames.push(RawFrame {
            sensor_time_micros: frame_index as u64 * FRAME_MICROS,
            bodies,
            floor_plane: None,
        });
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-made file in the published layout: two frames, the second with two bodies.
    fn snippet() -> String {
        let joint = "0.1 0.2 3.1 250.5 200.1 960.2 540.3 1 0 0 0 2\n";
        let body = |id: u64| format!("{id} 0 1 1 1 1 0 0.01 0.02 2\n25\n{}", joint.repeat(25));
        format!("2\n1\n{}2\n{}{}", body(72057594037931101), body(7), body(8))
    }

    #[test]
    fn a_snippet_imports() {
        let frames = parse(&snippet()).unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[0].bodies[0].tracking_id, 72_057_594_037_931_101);
        assert_eq!(frames[1].bodies.len(), 2);
        let joint = frames[0].bodies[0].joints[3];
        assert_eq!(joint.position_m, Vec3::new(0.1, 0.2, 3.1));
        assert_eq!(
            joint.orientation,
            Some(Quat::IDENTITY),
            "W comes first in the file"
        );
        assert_eq!(frames[1].sensor_time_micros, FRAME_MICROS);
    }

    #[test]
    fn broken_files_name_the_line() {
        let text = snippet();
        let cut: String = text.lines().take(20).map(|l| format!("{l}\n")).collect();
        let err = parse(&cut).unwrap_err().to_string();
        assert!(
            err.contains("NTU RGB+D skeleton, line 21") && err.contains("ends"),
            "{err}"
        );
        let bad = text.replacen("3.1 250.5", "3.1 oops", 1);
        let err = parse(&bad).unwrap_err().to_string();
        assert!(err.contains("line 5") && err.contains("oops"), "{err}");
        let err = parse("2\n9\n").unwrap_err().to_string();
        assert!(
            err.contains("line 2") && err.contains("body count"),
            "{err}"
        );
    }
}
