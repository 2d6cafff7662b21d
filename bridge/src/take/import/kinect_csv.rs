//! Microsoft KinectReader CSV: one line per frame, no header, each line ending in a comma:
//! `RelativeTime` (100 ns ticks), then 25 × (`x`, `y`, `z`, `trackingState`). One body, no id.

use glam::Vec3;
use shared::{JointId, TrackingState};

use crate::source::{RawBody, RawFrame, RawJoint};
use crate::take::TakeError;

/// The id given to the file's one body.
pub const BODY_ID: u64 = 1;

/// Parses a KinectReader recording.
pub fn parse(text: &str) -> Result<Vec<RawFrame>, TakeError> {
    let mut frames = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let line_no = number + 1;
        let malformed = |reason: String| TakeError::Malformed {
            format: "KinectReader CSV",
            line: line_no,
            reason,
        };
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line
            .trim_end_matches(',')
            .split(',')
            .map(str::trim)
            .collect();
        let expected = 1 + 4 * JointId::COUNT;
        if fields.len() != expected {
            return Err(malformed(format!(
                "{} fields, expected {expected}",
                fields.len()
            )));
        }
        let ticks: u64 = fields[0]
            .parse()
            .map_err(|_| malformed(format!("time {:?} is not a whole number", fields[0])))?;
        let number_at = |i: usize| -> Result<f32, TakeError> {
            fields[i]
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    malformed(format!("field {} ({:?}) is not a number", i + 1, fields[i]))
                })
        };
        let mut joints = [RawJoint::default(); JointId::COUNT];
        for (j, joint) in joints.iter_mut().enumerate() {
            let at = 1 + 4 * j;
            let state = match fields[at + 3] {
                "0" => TrackingState::NotTracked,
                "1" => TrackingState::Inferred,
                "2" => TrackingState::Tracked,
                other => {
                    return Err(malformed(format!(
                        "field {} ({other:?}) is not a tracking state 0, 1 or 2",
                        at + 4
                    )));
                }
            };
            *joint = RawJoint {
                position_m: Vec3::new(number_at(at)?, number_at(at + 1)?, number_at(at + 2)?),
                orientation: None,
                state,
            };
        }
        frames.push(RawFrame {
            sensor_time_micros: ticks / 10,
            bodies: vec![RawBody::new(BODY_ID, joints)],
            floor_plane: None,
        });
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_real_recordings_import() {
        for name in [
            "Ges01_wavehand.csv",
            "Ges02_balancinghands.csv",
            "Ges03_drawlines.csv",
        ] {
            let Some(path) =
                crate::take::import::shared_data(&format!("skeletons/msr-labanotation/{name}"))
            else {
                return;
            };
            let frames = crate::take::load_any(&path).unwrap();
            assert!(
                (150..=215).contains(&frames.len()),
                "{name}: {}",
                frames.len()
            );
            let span_s = (frames[frames.len() - 1].sensor_time_micros
                - frames[0].sensor_time_micros) as f32
                * 1e-6;
            let rate = (frames.len() - 1) as f32 / span_s;
            assert!((25.0..35.0).contains(&rate), "{name}: {rate} Hz");
            let states: std::collections::BTreeSet<u8> = frames
                .iter()
                .flat_map(|f| f.bodies[0].joints.iter().map(|j| j.state as u8))
                .collect();
            assert!(states.contains(&2), "{name}: {states:?}");
        }
    }

    #[test]
    fn snippets_and_broken_ones() {
        let joint = "0.1,0.2,2.5,2,";
        let line = |t: u64| format!("{t},{}", joint.repeat(25));
        let frames = parse(&format!("{}\n{}\n", line(1_000_000), line(1_333_333))).unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[1].sensor_time_micros, 133_333);

        let err = parse(&format!("{}\n5,1,2\n", line(0)))
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 2") && err.contains("fields"), "{err}");
        let bad_state = format!("0,{}0.1,0.2,2.5,7,", joint.repeat(24));
        let err = parse(&bad_state).unwrap_err().to_string();
        assert!(err.contains("tracking state"), "{err}");
        let bad_number = format!("0,x,{}", &joint.repeat(25)[4..]);
        let err = parse(&bad_number).unwrap_err().to_string();
        assert!(
            err.contains("line 1") && err.contains("not a number"),
            "{err}"
        );
    }
}
