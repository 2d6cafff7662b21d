//! What the double plays: a script of frames the test writes from a real recording, little
//! endian.
//!
//! ```text
//! "KDBL" · version u32 (= 1) · frames u32 · face rotation [f32; 4] (x, y, z, w)
//! frame*  relative time i64 (100 ns ticks) · floor plane [f32; 4] · bodies u32 (≤ 6) · body*
//! body    tracking id u64 · hand left state, confidence, hand right state, confidence i32 ×4 ·
//!         25 × (position [f32; 3], tracking state i32) · 25 × orientation [f32; 4]
//! ```

/// The script's first bytes.
pub const MAGIC: [u8; 4] = *b"KDBL";
/// Its version.
pub const VERSION: u32 = 1;
/// The most frames a script holds (ten minutes at 30 Hz).
pub const MAX_FRAMES: u32 = 18_000;

/// One joint as `IBody::GetJoints` gives it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Joint {
    /// Camera space, metres.
    pub position: [f32; 3],
    /// 0 not tracked, 1 inferred, 2 tracked.
    pub tracking_state: i32,
}

/// One tracked body.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// `get_TrackingId`.
    pub tracking_id: u64,
    /// Left state, left confidence, right state, right confidence.
    pub hands: [i32; 4],
    /// `GetJoints`, in `JointType` order.
    pub joints: [Joint; 25],
    /// `GetJointOrientations`, in `JointType` order (x, y, z, w).
    pub orientations: [[f32; 4]; 25],
}

/// One body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// `get_RelativeTime`, 100 ns ticks.
    pub relative_ticks: i64,
    /// `get_FloorClipPlane`.
    pub floor_plane: [f32; 4],
    /// The tracked bodies, at most six.
    pub bodies: Vec<Body>,
}

/// A whole script.
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    /// What every face source reports for its body.
    pub face_rotation: [f32; 4],
    /// The frames, played at 30 a second.
    pub frames: Vec<Frame>,
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let bytes = self
            .bytes
            .get(self.at..self.at + N)
            .ok_or_else(|| format!("the script ends at byte {}", self.bytes.len()))?;
        self.at += N;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        Ok(out)
    }
    fn u32(&mut self) -> Result<u32, String> {
        self.take().map(u32::from_le_bytes)
    }
    fn i32(&mut self) -> Result<i32, String> {
        self.take().map(i32::from_le_bytes)
    }
    fn u64(&mut self) -> Result<u64, String> {
        self.take().map(u64::from_le_bytes)
    }
    fn i64(&mut self) -> Result<i64, String> {
        self.take().map(i64::from_le_bytes)
    }
    fn f32(&mut self) -> Result<f32, String> {
        self.take().map(f32::from_le_bytes)
    }
    fn f32s<const N: usize>(&mut self) -> Result<[f32; N], String> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f32()?;
        }
        Ok(out)
    }
}

impl Script {
    /// Reads a script.
    pub fn decode(bytes: &[u8]) -> Result<Self, String> {
        let mut r = Reader { bytes, at: 0 };
        if r.take::<4>()? != MAGIC {
            return Err("not a Kinect20 double script".to_owned());
        }
        let version = r.u32()?;
        if version != VERSION {
            return Err(format!(
                "script version {version}, this double reads {VERSION}"
            ));
        }
        let count = r.u32()?;
        if count > MAX_FRAMES {
            return Err(format!("{count} frames, at most {MAX_FRAMES}"));
        }
        let face_rotation = r.f32s()?;
        let mut frames = Vec::with_capacity(count as usize);
        for _ in 0..count {
            let relative_ticks = r.i64()?;
            let floor_plane = r.f32s()?;
            let bodies = r.u32()?;
            if bodies > 6 {
                return Err(format!("{bodies} bodies in a frame, at most 6"));
            }
            let mut frame = Frame {
                relative_ticks,
                floor_plane,
                bodies: Vec::new(),
            };
            for _ in 0..bodies {
                let tracking_id = r.u64()?;
                let hands = [r.i32()?, r.i32()?, r.i32()?, r.i32()?];
                let mut joints = [Joint::default(); 25];
                for joint in &mut joints {
                    joint.position = r.f32s()?;
                    joint.tracking_state = r.i32()?;
                }
                let mut orientations = [[0.0; 4]; 25];
                for orientation in &mut orientations {
                    *orientation = r.f32s()?;
                }
                frame.bodies.push(Body {
                    tracking_id,
                    hands,
                    joints,
                    orientations,
                });
            }
            frames.push(frame);
        }
        Ok(Self {
            face_rotation,
            frames,
        })
    }

    /// Writes a script.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(self.frames.len() as u32).to_le_bytes());
        let f32s = |out: &mut Vec<u8>, values: &[f32]| {
            for v in values {
                out.extend_from_slice(&v.to_le_bytes());
            }
        };
        f32s(&mut out, &self.face_rotation);
        for frame in &self.frames {
            out.extend_from_slice(&frame.relative_ticks.to_le_bytes());
            f32s(&mut out, &frame.floor_plane);
            out.extend_from_slice(&(frame.bodies.len() as u32).to_le_bytes());
            for body in &frame.bodies {
                out.extend_from_slice(&body.tracking_id.to_le_bytes());
                for h in body.hands {
                    out.extend_from_slice(&h.to_le_bytes());
                }
                for joint in &body.joints {
                    f32s(&mut out, &joint.position);
                    out.extend_from_slice(&joint.tracking_state.to_le_bytes());
                }
                for orientation in &body.orientations {
                    f32s(&mut out, orientation);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_script_reads_back_and_a_cut_one_is_refused() {
        let script = Script {
            face_rotation: [0.0, 0.2, 0.0, 0.98],
            frames: vec![Frame {
                relative_ticks: 12_345,
                floor_plane: [0.0, 1.0, 0.0, 0.8],
                bodies: vec![Body {
                    tracking_id: 72_057_594_037_928_243,
                    hands: [2, 1, 3, 0],
                    joints: [Joint {
                        position: [0.1, -0.4, 2.2],
                        tracking_state: 2,
                    }; 25],
                    orientations: [[0.0, 0.0, 0.0, 1.0]; 25],
                }],
            }],
        };
        let bytes = script.encode();
        assert_eq!(Script::decode(&bytes), Ok(script));
        assert!(Script::decode(&bytes[..bytes.len() - 1]).is_err());
    }
}
