//! Takes: recordings of a source's raw frames, in a versioned, append-only file that survives a
//! crash, and importers for other people's recordings.
//!
//! # The take file, version 2
//!
//! ```text
//! header   "KHTAKE" (6 bytes) · version u16 LE (= 2)
//! record*  length u32 LE · CRC-32 (IEEE) of the payload u32 LE · payload (`length` bytes)
//! payload  postcard of `TakeFrame`: sensor_time_micros u64, floor_plane Option<[f32; 4]>,
//!          bodies Vec<{ tracking_id u64, joints [{ position_m [f32; 3],
//!          orientation Option<[f32; 4]> (x, y, z, w), state u8 (0 NotTracked, 1 Inferred,
//!          2 Tracked) }; 25], hands [u8; 2] (left, right: the Kinect's HandState number,
//!          +128 when confident), face Option<[f32; 4]> (x, y, z, w) }>, in Kinect v2 camera
//!          space, metres
//! ```
//!
//! Version 1 (no hands, no face) is still read.
//!
//! Records are only ever appended. A reader stops at a record whose length runs past the end
//! (the tail of a take cut short by a crash) and keeps every whole frame before it; a record
//! whose checksum fails is corruption and an error naming its byte offset.

pub mod import;
mod record;

pub use record::{Recorder, RecorderHandle, RecordingWatch};

use std::io::Write as _;
use std::path::Path;

use glam::{Quat, Vec3, Vec4};
use serde::{Deserialize, Serialize};
use shared::{Hand, HandState, JointId, TrackingState};

use crate::source::{RawBody, RawFrame, RawJoint};

/// The first bytes of every take.
pub const TAKE_MAGIC: [u8; 6] = *b"KHTAKE";
/// The take format's version.
pub const TAKE_VERSION: u16 = 2;
/// The largest recording accepted or replayed, bytes (a take of six performers grows by about
/// 0.5 MB a minute).
pub const MAX_TAKE_BYTES: usize = 512 * 1024 * 1024;
/// The first version, still read: bodies without hands and face.
const TAKE_VERSION_1: u16 = 1;
const HEADER_LEN: usize = TAKE_MAGIC.len() + 2;
/// No frame of six bodies comes near this; a larger length is corruption.
const MAX_RECORD_BYTES: u32 = 1 << 20;

/// Why a take or recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TakeError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// Not a take.
    #[error("not a Kehastus take: it does not start with \"KHTAKE\"")]
    NotATake,
    /// A take of another version.
    #[error(
        "take format version {found} is not supported (this bridge reads versions 1 to {TAKE_VERSION})"
    )]
    UnsupportedVersion {
        /// The version found.
        found: u16,
    },
    /// A damaged record.
    #[error("the record at byte {offset} is damaged: {reason}")]
    Corrupt {
        /// Byte offset of the record's start.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// An imported file is malformed.
    #[error("{format}, line {line}: {reason}")]
    Malformed {
        /// The format being read.
        format: &'static str,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// An imported file parsed, but a frame in it breaks a rule (see [`RawFrame::check`]).
    #[error("{format}, frame {frame}: {reason}")]
    Invalid {
        /// The format being read.
        format: &'static str,
        /// 0-based frame number.
        frame: usize,
        /// What is wrong.
        reason: String,
    },
    /// The file's kind could not be recognised.
    #[error("{0}")]
    UnknownFormat(String),
    /// The file is read whole but holds no frame to play (a take stopped at once, or cut off
    /// inside its first frame).
    #[error("{path} holds no whole frame")]
    Empty {
        /// The file.
        path: String,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct TakeJoint {
    position_m: [f32; 3],
    orientation: Option<[f32; 4]>,
    state: u8,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct TakeBody {
    tracking_id: u64,
    joints: Vec<TakeJoint>,
    hands: [u8; 2],
    face: Option<[f32; 4]>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct TakeFrame {
    sensor_time_micros: u64,
    floor_plane: Option<[f32; 4]>,
    bodies: Vec<TakeBody>,
}

/// A body of a version 1 take.
#[derive(Clone, Debug, PartialEq, Deserialize)]
struct TakeBodyV1 {
    tracking_id: u64,
    joints: Vec<TakeJoint>,
}

/// A frame of a version 1 take.
#[derive(Clone, Debug, PartialEq, Deserialize)]
struct TakeFrameV1 {
    sensor_time_micros: u64,
    floor_plane: Option<[f32; 4]>,
    bodies: Vec<TakeBodyV1>,
}

impl From<TakeFrameV1> for TakeFrame {
    fn from(old: TakeFrameV1) -> Self {
        Self {
            sensor_time_micros: old.sensor_time_micros,
            floor_plane: old.floor_plane,
            bodies: old
                .bodies
                .into_iter()
                .map(|body| TakeBody {
                    tracking_id: body.tracking_id,
                    joints: body.joints,
                    hands: [0; 2],
                    face: None,
                })
                .collect(),
        }
    }
}

const CONFIDENT: u8 = 128;

fn hand_code(hand: Hand) -> u8 {
    hand.state as u8 | if hand.confident { CONFIDENT } else { 0 }
}

fn hand_from_code(code: u8) -> Result<Hand, String> {
    let state = HandState::from_code(code & !CONFIDENT)
        .ok_or_else(|| format!("hand state {} is unknown", code & !CONFIDENT))?;
    Ok(Hand {
        state,
        confident: code & CONFIDENT != 0,
    })
}

fn state_code(state: TrackingState) -> u8 {
    state as u8
}

fn state_from_code(code: u8) -> Option<TrackingState> {
    match code {
        0 => Some(TrackingState::NotTracked),
        1 => Some(TrackingState::Inferred),
        2 => Some(TrackingState::Tracked),
        _ => None,
    }
}

impl TakeFrame {
    fn from_raw(frame: &RawFrame) -> Self {
        Self {
            sensor_time_micros: frame.sensor_time_micros,
            floor_plane: frame.floor_plane.map(|plane| plane.to_array()),
            bodies: frame
                .bodies
                .iter()
                .map(|body| TakeBody {
                    tracking_id: body.tracking_id,
                    joints: body
                        .joints
                        .iter()
                        .map(|joint| TakeJoint {
                            position_m: joint.position_m.to_array(),
                            orientation: joint.orientation.map(|q| q.to_array()),
                            state: state_code(joint.state),
                        })
                        .collect(),
                    hands: body.hands.map(hand_code),
                    face: body.face.map(|q| q.to_array()),
                })
                .collect(),
        }
    }

    fn into_raw(self) -> Result<RawFrame, String> {
        let mut bodies = Vec::with_capacity(self.bodies.len());
        for body in self.bodies {
            if body.joints.len() != JointId::COUNT {
                return Err(format!("a body has {} joints, not 25", body.joints.len()));
            }
            let mut joints = [RawJoint::default(); JointId::COUNT];
            for (out, joint) in joints.iter_mut().zip(body.joints) {
                *out = RawJoint {
                    position_m: Vec3::from_array(joint.position_m),
                    orientation: joint.orientation.map(Quat::from_array),
                    state: state_from_code(joint.state)
                        .ok_or_else(|| format!("tracking state {} is unknown", joint.state))?,
                };
            }
            let [left, right] = body.hands;
            bodies.push(RawBody {
                hands: [hand_from_code(left)?, hand_from_code(right)?],
                face: body.face.map(Quat::from_array),
                ..RawBody::new(body.tracking_id, joints)
            });
        }
        Ok(RawFrame {
            sensor_time_micros: self.sensor_time_micros,
            bodies,
            floor_plane: self.floor_plane.map(Vec4::from_array),
        })
    }
}

/// The take header.
pub fn header() -> Vec<u8> {
    let mut bytes = TAKE_MAGIC.to_vec();
    bytes.extend_from_slice(&TAKE_VERSION.to_le_bytes());
    bytes
}

/// One frame in the take's own form (what a record holds, and what a sensor node sends).
pub fn encode_frame(frame: &RawFrame) -> Vec<u8> {
    postcard::to_allocvec(&TakeFrame::from_raw(frame)).unwrap_or_default()
}

/// A frame from [`encode_frame`]'s bytes, checked as a take's frames are.
pub fn decode_frame(payload: &[u8]) -> Result<RawFrame, String> {
    let frame: TakeFrame = postcard::from_bytes(payload).map_err(|err| err.to_string())?;
    let frame = frame.into_raw()?;
    frame.check()?;
    Ok(frame)
}

/// One frame as a record (length, checksum, payload).
pub fn encode_record(frame: &RawFrame) -> Vec<u8> {
    let payload = encode_frame(frame);
    let mut record = Vec::with_capacity(payload.len() + 8);
    record.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    record.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    record.extend_from_slice(&payload);
    record
}

/// What reading a take found.
#[derive(Debug)]
pub struct TakeContents {
    /// Every whole frame, in order.
    pub frames: Vec<RawFrame>,
    /// Bytes at the end that were not a whole record (a take cut short), if any.
    pub truncated_tail_bytes: usize,
}

/// Reads a take from memory.
pub fn decode(bytes: &[u8]) -> Result<TakeContents, TakeError> {
    if bytes.len() < HEADER_LEN || bytes[..TAKE_MAGIC.len()] != TAKE_MAGIC {
        return Err(TakeError::NotATake);
    }
    let version = u16::from_le_bytes([bytes[6], bytes[7]]);
    if !(TAKE_VERSION_1..=TAKE_VERSION).contains(&version) {
        return Err(TakeError::UnsupportedVersion { found: version });
    }
    let mut frames = Vec::new();
    let mut at = HEADER_LEN;
    while at < bytes.len() {
        let rest = &bytes[at..];
        let (Some(len), Some(crc)) = (rest.get(0..4), rest.get(4..8)) else {
            break; // A cut-off record header.
        };
        let len = u32::from_le_bytes([len[0], len[1], len[2], len[3]]);
        let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
        if len > MAX_RECORD_BYTES {
            return Err(TakeError::Corrupt {
                offset: at as u64,
                reason: format!("a record of {len} bytes"),
            });
        }
        let Some(payload) = rest.get(8..8 + len as usize) else {
            break; // A cut-off payload.
        };
        let corrupt = |reason: String| TakeError::Corrupt {
            offset: at as u64,
            reason,
        };
        if crc32fast::hash(payload) != crc {
            return Err(corrupt("its checksum does not match".to_owned()));
        }
        let frame: TakeFrame = if version == TAKE_VERSION_1 {
            postcard::from_bytes::<TakeFrameV1>(payload).map(TakeFrame::from)
        } else {
            postcard::from_bytes(payload)
        }
        .map_err(|err| corrupt(err.to_string()))?;
        let frame = frame.into_raw().map_err(corrupt)?;
        frame.check().map_err(corrupt)?;
        frames.push(frame);
        at += 8 + len as usize;
    }
    Ok(TakeContents {
        frames,
        truncated_tail_bytes: bytes.len() - at,
    })
}

/// Reads a take file.
pub fn read(path: &Path) -> Result<TakeContents, TakeError> {
    let bytes = std::fs::read(path).map_err(|source| TakeError::Io {
        path: path.display().to_string(),
        source,
    })?;
    decode(&bytes)
}

/// Writes frames as a new take file (written beside, then renamed into place).
pub fn write(path: &Path, frames: &[RawFrame]) -> std::io::Result<()> {
    let temporary = path.with_extension("take.partial");
    {
        let mut file = std::io::BufWriter::new(std::fs::File::create(&temporary)?);
        file.write_all(&header())?;
        for frame in frames {
            file.write_all(&encode_record(frame))?;
        }
        file.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    }
    std::fs::rename(&temporary, path)
}

/// Reads any recording: a take, or one of the imported formats (by content, then extension).
pub fn load_any(path: &Path) -> Result<Vec<RawFrame>, TakeError> {
    let bytes = std::fs::read(path).map_err(|source| TakeError::Io {
        path: path.display().to_string(),
        source,
    })?;
    load_bytes(path, &bytes)
}

/// Reads any recording from memory; `path` names it (its extension helps tell the format).
pub fn load_bytes(path: &Path, bytes: &[u8]) -> Result<Vec<RawFrame>, TakeError> {
    if bytes.starts_with(&TAKE_MAGIC) {
        let contents = decode(bytes)?;
        if contents.truncated_tail_bytes > 0 {
            tracing::warn!(
                "{} ends in {} bytes of a cut-off frame; replaying the {} whole frames before it",
                path.display(),
                contents.truncated_tail_bytes,
                contents.frames.len()
            );
        }
        if contents.frames.is_empty() {
            return Err(TakeError::Empty {
                path: path.display().to_string(),
            });
        }
        return Ok(contents.frames);
    }
    import::import(path, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::demo::DemoScene;

    fn demo_frames(count: u64) -> Vec<RawFrame> {
        let scene = DemoScene::new(4);
        (300..300 + count).map(|i| scene.frame_at(i)).collect()
    }

    fn take_bytes(frames: &[RawFrame]) -> Vec<u8> {
        let mut bytes = header();
        for frame in frames {
            bytes.extend(encode_record(frame));
        }
        bytes
    }

    #[test]
    fn a_take_round_trips() {
        let frames = demo_frames(40);
        let contents = decode(&take_bytes(&frames)).unwrap();
        assert_eq!(contents.frames, frames);
        assert_eq!(contents.truncated_tail_bytes, 0);
    }

    #[test]
    fn a_take_cut_at_any_byte_replays_up_to_the_last_whole_frame() {
        let frames = demo_frames(6);
        let bytes = take_bytes(&frames);
        let mut ends = vec![HEADER_LEN];
        for frame in &frames {
            ends.push(ends[ends.len() - 1] + encode_record(frame).len());
        }
        for cut in HEADER_LEN..bytes.len() {
            let contents = decode(&bytes[..cut]).unwrap();
            let whole = ends.iter().filter(|&&end| end <= cut).count() - 1;
            assert_eq!(contents.frames.len(), whole, "cut at {cut}");
            assert_eq!(contents.frames[..], frames[..whole]);
        }
        assert!(matches!(decode(&bytes[..3]), Err(TakeError::NotATake)));
    }

    #[test]
    fn hands_and_faces_round_trip_and_version_1_takes_still_read() {
        let mut frames = demo_frames(3);
        frames[1].bodies[0].face = Some(Quat::from_rotation_y(0.3));
        frames[1].bodies[0].hands[1] = Hand {
            state: HandState::Lasso,
            confident: true,
        };
        assert_eq!(decode(&take_bytes(&frames)).unwrap().frames, frames);
        // A version 1 take: the same frames without hands and faces.
        let mut old = TAKE_MAGIC.to_vec();
        old.extend_from_slice(&1u16.to_le_bytes());
        #[derive(Serialize)]
        struct V1Body<'a> {
            tracking_id: u64,
            joints: &'a [TakeJoint],
        }
        #[derive(Serialize)]
        struct V1Frame<'a> {
            sensor_time_micros: u64,
            floor_plane: Option<[f32; 4]>,
            bodies: Vec<V1Body<'a>>,
        }
        let new = TakeFrame::from_raw(&frames[1]);
        let payload = postcard::to_allocvec(&V1Frame {
            sensor_time_micros: new.sensor_time_micros,
            floor_plane: new.floor_plane,
            bodies: new
                .bodies
                .iter()
                .map(|b| V1Body {
                    tracking_id: b.tracking_id,
                    joints: &b.joints,
                })
                .collect(),
        })
        .unwrap();
        old.extend((payload.len() as u32).to_le_bytes());
        old.extend(crc32fast::hash(&payload).to_le_bytes());
        old.extend(payload);
        let read = decode(&old).unwrap().frames;
        assert_eq!(read.len(), 1);
        assert_eq!(read[0].bodies[0].joints, frames[1].bodies[0].joints);
        assert_eq!(read[0].bodies[0].face, None);
        assert_eq!(read[0].bodies[0].hands, [Hand::default(); 2]);
    }

    #[test]
    fn damage_is_an_error_naming_the_offset() {
        let frames = demo_frames(3);
        let mut bytes = take_bytes(&frames);
        let second = HEADER_LEN + encode_record(&frames[0]).len();
        bytes[second + 20] ^= 0xFF;
        let err = decode(&bytes).unwrap_err();
        assert!(
            err.to_string().contains(&format!("at byte {second}")),
            "{err}"
        );

        let mut bytes = take_bytes(&frames);
        bytes[6] = 9;
        assert!(
            decode(&bytes)
                .unwrap_err()
                .to_string()
                .contains("version 9")
        );
    }
}
