//! The messages between the bridge and its clients, and their two encodings.
//!
//! Binary (the default): `MAGIC` (4 bytes), `PROTOCOL_VERSION` (u16, little endian), then the
//! message in postcard, except a stage frame: its tag, then the frame in the quantized
//! [`crate::compact`] form. JSON (`/ws?format=json`, for third-party clients): one text message per
//! message, `{"magic":"KHST","version":N,"msg":{…}}` (N the `PROTOCOL_VERSION`) with serde's
//! externally tagged enums.
//!
//! A connection starts with a Hello from each side; the bridge then says what the client may do
//! ([`ServerMsg::Access`]: control needs the operator token), sends the show state and streams. The bridge answers a client whose magic or
//! version is wrong with [`ServerMsg::Refused`] and closes the socket.

use serde::{Deserialize, Serialize, de::DeserializeOwned};

use crate::frame::{SLOT_COUNT, StageFrame};
use crate::show::{Command, ShowState};
use crate::source::{SensorReport, SourceHealth};

/// The first four bytes of every binary message.
pub const MAGIC: [u8; 4] = *b"KHST";

/// The most problems a client may report at once, and the longest one, bytes: every
/// dashboard's status carries them.
pub const MAX_PROBLEMS: usize = 8;
/// See [`MAX_PROBLEMS`].
pub const MAX_PROBLEM_BYTES: usize = 300;
/// The longest graphics backend name a client may report ("WebGPU", "WebGL2"), bytes.
pub const MAX_BACKEND_BYTES: usize = 32;

/// Bumped whenever a message changes shape; both sides must speak the same version.
pub const PROTOCOL_VERSION: u16 = 23;

const HEADER_LEN: usize = MAGIC.len() + 2;

/// What kind of client is connecting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Role {
    /// The projector's stage page.
    Stage,
    /// An operator dashboard.
    Operator,
    /// A read-only preview of the stage.
    Preview,
    /// A camera page: it finds bodies in its pictures and sends them (with the token).
    Camera,
    /// Anything else (third-party clients, tests).
    Other,
}

impl Role {
    /// A short lowercase name, for logs and URLs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Stage => "stage",
            Self::Operator => "operator",
            Self::Preview => "preview",
            Self::Camera => "camera",
            Self::Other => "other",
        }
    }
}

/// The client's first message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClientHello {
    /// The protocol version the client speaks.
    pub protocol_version: u16,
    /// What the client is.
    pub role: Role,
    /// A free-form name for the dashboard's client list ("Projector", "iPad 2").
    pub name: String,
    /// The operator token, from the operator URL; without it the client may only watch.
    pub token: Option<String>,
}

/// Figures a client reports now and then, so the operator sees every client's health.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClientStats {
    /// Frames drawn per second on the client.
    pub frames_drawn_per_s: f32,
    /// Frames received from the bridge per second.
    pub frames_received_per_s: f32,
    /// How old the newest frame was when it was drawn, milliseconds.
    pub newest_frame_age_ms: f32,
    /// How often the client has reconnected since it started.
    pub reconnects: u32,
    /// The graphics backend in use ("WebGPU", "WebGL2"), if the client draws.
    pub backend: Option<String>,
    /// What the client cannot do as asked, in sentences (a model it cannot draw).
    pub problems: Vec<String>,
    /// A stage's latency: from the bridge taking the sensor's frame to the refresh that shows
    /// it, on the bridge's clock (the page's clock compared by pings), milliseconds; the mean
    /// over the last report's refreshes. What the sensor and its driver take before the bridge
    /// has the frame is not in it.
    pub sensor_to_screen_ms: Option<f32>,
    /// How a stage times what it draws.
    pub timing: Option<StageTiming>,
    /// The stage output a stage page shows (`?output=`), for the dashboard's list of outputs.
    pub output: Option<String>,
}

/// How a stage turns 30 Hz frames into what each refresh of the display shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum StageTiming {
    /// One frame period late, blended between the two frames around that moment (smooth, and a
    /// frame period behind).
    Delay,
    /// The newest frame carried forward to now along the last frame's motion, at most one frame
    /// period ahead.
    #[default]
    Predict,
}

impl StageTiming {
    /// Reads `delay` or `predict` (the stage's `?timing=`).
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "delay" => Some(Self::Delay),
            "predict" => Some(Self::Predict),
            _ => None,
        }
    }

    /// The name [`StageTiming::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Self::Delay => "delay",
            Self::Predict => "predict",
        }
    }
}

/// Messages from a client to the bridge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ClientMsg {
    /// The first message on every connection.
    Hello(ClientHello),
    /// Health figures.
    Stats(ClientStats),
    /// Change the show; answered with [`ServerMsg::Reply`] carrying the same id.
    Command {
        /// Chosen by the client to match the reply.
        id: u32,
        /// What to do.
        command: Command,
    },
    /// What a camera page found in its newest picture (a camera with the token only).
    Camera(crate::camera::CameraPose),
    /// The client's clock, for [`ServerMsg::Pong`] (the bridge answers about five a second).
    Ping {
        /// The client's clock when it sent this, microseconds (any origin).
        sent_micros: u64,
    },
}

/// What a client may do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Access {
    /// Receive frames and the show state.
    Watch,
    /// Also send commands and upload models (the operator token was given).
    Control,
}

/// One connected client, as the dashboard lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClientSummary {
    /// The client's number on this bridge.
    pub id: u64,
    /// What it is.
    pub role: Role,
    /// The name it gave.
    pub name: String,
    /// Whether it may change the show.
    pub access: Access,
    /// Seconds since it connected.
    pub connected_s: f32,
    /// What it reported last.
    pub stats: Option<ClientStats>,
    /// Frames it skipped because it read slower than the sensor.
    pub frames_skipped: u64,
}

/// How well the filter does right now, measured on the live stream.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FilterReadout {
    /// Frame-to-frame jitter of the raw joints (RMS of the second difference), millimetres.
    pub raw_jitter_mm: f32,
    /// The same after the filter, millimetres.
    pub jitter_mm: f32,
    /// How far the filtered joints trail the raw ones, divided by their speed, milliseconds
    /// (measured only while joints move faster than 0.3 m/s).
    pub lag_ms: f32,
}

/// Where the sensor is, as measured from the floor it sees.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SensorPlacement {
    /// Height of the sensor above the floor, metres.
    pub height_m: f32,
    /// How far it looks down (positive) or up, degrees.
    pub tilt_deg: f32,
    /// How far it leans to its right (positive) or left, degrees.
    pub roll_deg: f32,
}

/// The bridge's health, sent to dashboards once a second.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BridgeStatus {
    /// The source feeding the stage and how it stands.
    pub source: SourceHealth,
    /// The sensors the bridge found, and why the others cannot be used.
    pub sensors: Vec<SensorReport>,
    /// Frames the source delivered per second, over the last second.
    pub source_frames_per_s: f32,
    /// Age of the newest frame, milliseconds.
    pub newest_frame_age_ms: f32,
    /// Seconds since the bridge started.
    pub uptime_s: f32,
    /// The clients connected, stages and dashboards first, at most 64 of them.
    pub clients: Vec<ClientSummary>,
    /// How many are connected in all.
    pub clients_total: u32,
    /// The filter's live figures, over the last second of tracked joints.
    pub filter: Option<FilterReadout>,
    /// The sensor's placement from the floor plane, when the sensor reports one.
    pub sensor: Option<SensorPlacement>,
    /// How each output beside the stream is doing.
    pub outputs: Vec<crate::output::OutputHealth>,
    /// The connections the bridge holds and what it refused.
    pub door: DoorStatus,
    /// The sensor nodes, while they feed the stage.
    pub nodes: Option<Box<crate::nodes::NodesStatus>>,
}

/// The connections the bridge holds, and what it refused since it started (a crowd, or an
/// attack, shows here before anyone is locked out).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DoorStatus {
    /// Connections open now.
    pub open: u32,
    /// The most it holds (a part kept for token holders and stages).
    pub limit: u32,
    /// Connections refused: the door was full, or their address had its most.
    pub connections_refused: u64,
    /// Commands refused (no token, or a command that cannot be done).
    pub commands_refused: u64,
}

/// The bridge's first message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServerHello {
    /// The protocol version the bridge speaks.
    pub protocol_version: u16,
    /// The bridge's version (its crate version).
    pub bridge_version: String,
    /// The rate at which frames are produced, Hz.
    pub frame_rate_hz: f32,
}

/// Messages from the bridge to a client.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ServerMsg {
    /// The answer to a client's Hello.
    Hello(ServerHello),
    /// The latest stage frame.
    Frame(StageFrame),
    /// The answer to the client's Hello: what it may do. Then come the show and the frames.
    Access {
        /// Watch or control.
        access: Access,
        /// Why a client that gave a token, or a dashboard, may only watch.
        note: Option<String>,
    },
    /// The show state: sent after Hello and after every change (boxed: it is the largest
    /// message and rare).
    Show(Box<ShowState>),
    /// The answer to a [`ClientMsg::Command`].
    Reply {
        /// The command's id.
        id: u32,
        /// `Err` says why nothing changed, in English (for logs and third-party clients).
        result: Result<(), String>,
        /// The same refusal as a sentence to say in the page's language; `None` when done.
        #[serde(default)]
        said: Option<crate::said::Said>,
    },
    /// The bridge's health, for dashboards.
    Status(BridgeStatus),
    /// The bridge will not talk to this client; the socket closes after this.
    Refused {
        /// Why, in words for a person.
        reason: String,
    },
    /// The answer to a [`ClientMsg::Ping`]: the client compares its clock with the bridge's
    /// ([`crate::clock::ClockSync`]).
    Pong {
        /// The ping's own time, as it came.
        sent_micros: u64,
        /// The bridge's clock when it answered, microseconds since the Unix epoch.
        bridge_micros: u64,
    },
}

/// Why bytes could not be read as a message. Every variant reads as a sentence.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// Fewer bytes than the header.
    #[error("message too short: {len} bytes, a header alone is {HEADER_LEN}")]
    TooShort {
        /// Bytes received.
        len: usize,
    },
    /// Not a Kehastus message.
    #[error("not a Kehastus message: it starts with {found:?}, expected {MAGIC:?}")]
    WrongMagic {
        /// The first four bytes received.
        found: [u8; 4],
    },
    /// A Kehastus message of another protocol version.
    #[error(
        "protocol version {found} is not supported (this side speaks version {PROTOCOL_VERSION}): \
         run the bridge and the pages from the same release"
    )]
    UnsupportedVersion {
        /// The version received.
        found: u16,
    },
    /// The body is not a valid message.
    #[error("malformed message: {0}")]
    Malformed(String),
    /// Decoded, but something after the message.
    #[error("malformed message: {count} unexpected bytes after the message")]
    TrailingBytes {
        /// How many bytes were left over.
        count: usize,
    },
    /// Decoded, but its content breaks a rule of the protocol.
    #[error("invalid message: {0}")]
    Invalid(String),
}

/// A message of the protocol: encodes and decodes itself in both forms.
pub trait Message: Serialize + DeserializeOwned {
    /// Checks rules the types alone cannot express.
    fn validate(&self) -> Result<(), DecodeError> {
        Ok(())
    }

    /// The binary form: header, then postcard.
    fn encode(&self) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(256);
        bytes.extend_from_slice(&MAGIC);
        bytes.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
        // Serializing plain data into a Vec cannot fail: postcard's only errors are for
        // unsupported serde features (none used here) and full buffers (a Vec grows).
        postcard::to_extend(self, bytes).unwrap_or_default()
    }

    /// Reads the binary form, checking magic, version and content.
    fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let body = check_header(bytes)?;
        let (msg, rest) = postcard::take_from_bytes::<Self>(body)
            .map_err(|err| DecodeError::Malformed(err.to_string()))?;
        if !rest.is_empty() {
            return Err(DecodeError::TrailingBytes { count: rest.len() });
        }
        msg.validate()?;
        Ok(msg)
    }

    /// The JSON form.
    fn to_json(&self) -> String {
        let envelope = JsonEnvelope {
            magic: MAGIC_STR.to_owned(),
            version: PROTOCOL_VERSION,
            msg: self,
        };
        serde_json::to_string(&envelope).unwrap_or_default()
    }

    /// Reads the JSON form, checking magic, version and content.
    fn from_json(text: &str) -> Result<Self, DecodeError> {
        // The header first, so that a client of another version gets the version error and not
        // a confusing one about a field.
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|err| DecodeError::Malformed(err.to_string()))?;
        // Every number here fits a 32-bit float (or is an integer): a larger one would be
        // read as infinity, which JSON cannot write back.
        if beyond_f32(&value) {
            return Err(DecodeError::Malformed(
                "a number is larger than any the protocol carries".to_owned(),
            ));
        }
        let header = JsonHeader::deserialize(&value)
            .map_err(|err| DecodeError::Malformed(err.to_string()))?;
        if header.magic != MAGIC_STR {
            let mut found = [0u8; 4];
            for (slot, byte) in found.iter_mut().zip(header.magic.bytes()) {
                *slot = byte;
            }
            return Err(DecodeError::WrongMagic { found });
        }
        if header.version != PROTOCOL_VERSION {
            return Err(DecodeError::UnsupportedVersion {
                found: header.version,
            });
        }
        let envelope = JsonEnvelope::<Self>::deserialize(&value)
            .map_err(|err| DecodeError::Malformed(err.to_string()))?;
        envelope.msg.validate()?;
        Ok(envelope.msg)
    }
}

const MAGIC_STR: &str = "KHST";

/// Whether `value` holds a number beyond the largest finite `f32` (serde_json's nesting limit
/// bounds the depth).
fn beyond_f32(value: &serde_json::Value) -> bool {
    match value {
        serde_json::Value::Number(n) => n.as_f64().is_some_and(|f| f.abs() > f64::from(f32::MAX)),
        serde_json::Value::Array(items) => items.iter().any(beyond_f32),
        serde_json::Value::Object(fields) => fields.values().any(beyond_f32),
        _ => false,
    }
}

#[derive(Serialize, Deserialize)]
struct JsonEnvelope<M> {
    magic: String,
    version: u16,
    msg: M,
}

#[derive(Deserialize)]
struct JsonHeader {
    magic: String,
    version: u16,
}

fn check_header(bytes: &[u8]) -> Result<&[u8], DecodeError> {
    let (Some(magic), Some(version)) = (bytes.get(..4), bytes.get(4..HEADER_LEN)) else {
        return Err(DecodeError::TooShort { len: bytes.len() });
    };
    if magic != MAGIC {
        let mut found = [0u8; 4];
        found.copy_from_slice(magic);
        return Err(DecodeError::WrongMagic { found });
    }
    let found = u16::from_le_bytes([version[0], version[1]]);
    if found != PROTOCOL_VERSION {
        return Err(DecodeError::UnsupportedVersion { found });
    }
    Ok(&bytes[HEADER_LEN..])
}

impl Message for ClientMsg {
    fn validate(&self) -> Result<(), DecodeError> {
        match self {
            Self::Camera(pose) => pose.validate().map_err(DecodeError::Invalid),
            Self::Hello(hello) if hello.name.len() > 200 => Err(DecodeError::Invalid(format!(
                "client name is {} bytes long, at most 200 are allowed",
                hello.name.len()
            ))),
            Self::Hello(hello) if hello.token.as_ref().is_some_and(|t| t.len() > 200) => Err(
                DecodeError::Invalid("the operator token is longer than 200 bytes".to_owned()),
            ),
            Self::Stats(stats)
                if stats.problems.len() > MAX_PROBLEMS
                    || stats.problems.iter().any(|p| p.len() > MAX_PROBLEM_BYTES) =>
            {
                Err(DecodeError::Invalid(format!(
                    "at most {MAX_PROBLEMS} problems of {MAX_PROBLEM_BYTES} bytes each may be reported"
                )))
            }
            Self::Stats(stats)
                if stats
                    .backend
                    .as_ref()
                    .is_some_and(|b| b.len() > MAX_BACKEND_BYTES) =>
            {
                Err(DecodeError::Invalid(format!(
                    "a backend's name is at most {MAX_BACKEND_BYTES} bytes"
                )))
            }
            Self::Stats(stats)
                if ![
                    stats.frames_drawn_per_s,
                    stats.frames_received_per_s,
                    stats.newest_frame_age_ms,
                ]
                .iter()
                .all(|v| v.is_finite() && *v >= 0.0) =>
            {
                Err(DecodeError::Invalid(
                    "client stats must be finite and not negative".to_owned(),
                ))
            }
            _ => Ok(()),
        }
    }
}

/// Postcard's tag of [`ServerMsg::Frame`] (its variant index): a frame's binary form is the
/// header, this byte, then the frame in [`crate::compact`] form instead of postcard.
const FRAME_TAG: u8 = 1;

/// The binary form of `ServerMsg::Frame(frame)`, from a frame that is only borrowed (the
/// bridge encodes each frame once, for every client, without copying it).
pub fn encode_frame(frame: &StageFrame) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(1_600);
    bytes.extend_from_slice(&MAGIC);
    bytes.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    bytes.push(FRAME_TAG);
    crate::compact::encode_into(frame, bytes)
}

/// The JSON form of `ServerMsg::Frame(frame)`, from a borrowed frame.
pub fn frame_to_json(frame: &StageFrame) -> String {
    /// `ServerMsg` with its one variant that borrows: serde writes it as `{"Frame": …}`, as
    /// it writes the owned one.
    #[derive(Serialize)]
    #[serde(rename = "ServerMsg")]
    enum Borrowed<'a> {
        Frame(&'a StageFrame),
    }
    let envelope = JsonEnvelope {
        magic: MAGIC_STR.to_owned(),
        version: PROTOCOL_VERSION,
        msg: Borrowed::Frame(frame),
    };
    serde_json::to_string(&envelope).unwrap_or_default()
}

impl Message for ServerMsg {
    fn encode(&self) -> Vec<u8> {
        match self {
            Self::Frame(frame) => encode_frame(frame),
            other => {
                let mut bytes = Vec::with_capacity(256);
                bytes.extend_from_slice(&MAGIC);
                bytes.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
                // Plain data into a Vec cannot fail (see the trait's own `encode`).
                postcard::to_extend(other, bytes).unwrap_or_default()
            }
        }
    }

    fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let body = check_header(bytes)?;
        let msg = match body.split_first() {
            Some((&FRAME_TAG, frame)) => {
                Self::Frame(crate::compact::decode(frame).map_err(DecodeError::Malformed)?)
            }
            _ => {
                let (msg, rest) = postcard::take_from_bytes::<Self>(body)
                    .map_err(|err| DecodeError::Malformed(err.to_string()))?;
                if !rest.is_empty() {
                    return Err(DecodeError::TrailingBytes { count: rest.len() });
                }
                msg
            }
        };
        msg.validate()?;
        Ok(msg)
    }

    fn validate(&self) -> Result<(), DecodeError> {
        let frame = match self {
            Self::Frame(frame) => frame,
            Self::Show(show) => return show.validate().map_err(DecodeError::Invalid),
            _ => return Ok(()),
        };
        if frame.slots.len() != SLOT_COUNT {
            return Err(DecodeError::Invalid(format!(
                "a frame has {SLOT_COUNT} slots, this one has {}",
                frame.slots.len()
            )));
        }
        for (i, slot) in frame.slots.iter().enumerate() {
            if usize::from(slot.index) != i {
                return Err(DecodeError::Invalid(format!(
                    "slot {i} says it is slot {}",
                    slot.index
                )));
            }
            if !(0.0..=1.0).contains(&slot.visibility) {
                return Err(DecodeError::Invalid(format!(
                    "slot {i} has visibility {}, outside 0..1",
                    slot.visibility
                )));
            }
            let finite = slot
                .joints
                .iter()
                .flatten()
                .all(|joint| joint.position_m.is_finite());
            if !finite {
                return Err(DecodeError::Invalid(format!(
                    "slot {i} has a joint position that is not a finite number"
                )));
            }
            if slot.pose.is_some_and(|pose| !pose.is_valid()) {
                return Err(DecodeError::Invalid(format!(
                    "slot {i} has a pose with a non-finite number, a non-unit rotation or a hand outside 0..1"
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::body::{JointId, TrackingState};
    use crate::frame::{SlotFrame, SlotState, StageJoint};
    use crate::humanoid::HumanoidPose;

    #[test]
    fn a_borrowed_frame_encodes_as_the_owned_message() {
        let frame = sample_frame();
        assert_eq!(
            encode_frame(&frame),
            ServerMsg::Frame(frame.clone()).encode()
        );
        assert_eq!(frame_to_json(&frame), ServerMsg::Frame(frame).to_json());
    }

    fn sample_frame() -> StageFrame {
        let mut frame = StageFrame::empty(42);
        frame.sensor_time_micros = 1_234_567;
        frame.bridge_time_micros = 1_700_000_000_000_000;
        let mut joints = [StageJoint::default(); JointId::COUNT];
        for (i, joint) in joints.iter_mut().enumerate() {
            joint.position_m = Vec3::new(i as f32 * 0.1, 1.0 + i as f32 * 0.01, -2.5);
            joint.state = match i % 3 {
                0 => TrackingState::Tracked,
                1 => TrackingState::Inferred,
                _ => TrackingState::NotTracked,
            };
        }
        frame.slots[2] = SlotFrame {
            index: 2,
            state: SlotState::Tracked,
            visibility: 0.75,
            tracking_id: Some(u64::MAX - 7), // Kinect ids exceed 2^53: JSON must keep them exact.
            performer: Some(12),
            joints: Some(joints),
            pose: Some(HumanoidPose {
                hips_position_m: Vec3::new(0.1, 0.9, -2.5),
                bone_rotations: std::array::from_fn(|i| {
                    glam::Quat::from_rotation_y(i as f32 * 0.1).normalize()
                }),
                hands: [
                    crate::humanoid::HandShape::FIST,
                    crate::humanoid::HandShape {
                        grip: 0.5,
                        point: 0.25,
                    },
                ],
            }),
        };
        frame
    }

    fn all_server_msgs() -> Vec<ServerMsg> {
        vec![
            ServerMsg::Hello(ServerHello {
                protocol_version: PROTOCOL_VERSION,
                bridge_version: "0.1.0".to_owned(),
                frame_rate_hz: 30.0,
            }),
            ServerMsg::Access {
                access: Access::Watch,
                note: Some("the operator token is wrong".to_owned()),
            },
            ServerMsg::Access {
                access: Access::Control,
                note: None,
            },
            ServerMsg::Frame(sample_frame()),
            ServerMsg::Show(Box::default()),
            ServerMsg::Show({
                let mut show = Box::<ShowState>::default();
                show.slots[1].model = Some("robot.glb".to_owned());
                show.models.push(crate::show::ModelInfo {
                    name: "robot.glb".to_owned(),
                    size_bytes: 123_456,
                    problem: None,
                });
                show
            }),
            ServerMsg::Reply {
                id: 7,
                result: Err("there is no slot 9: slots are 1 to 6".to_owned()),
                said: Some(crate::said!(
                    "bridge-no-slot",
                    number = 9_u16,
                    count = 6_usize
                )),
            },
            ServerMsg::Reply {
                id: 8,
                result: Ok(()),
                said: None,
            },
            ServerMsg::Status(BridgeStatus {
                source: SourceHealth {
                    name: "replay a.take".to_owned(),
                    state: crate::source::SourceState::Retrying {
                        reason: "gone".to_owned(),
                        attempt: 2,
                    },
                    frames: 10,
                    restarts: 1,
                    replay: Some(crate::source::ReplayProgress::default()),
                },
                sensors: vec![SensorReport {
                    kind: crate::source::SensorKind::AzureKinect,
                    runnable: true,
                    available: true,
                    devices: vec!["#0: 000123".to_owned()],
                    detail: "1 sensor found".to_owned(),
                    said: Some(crate::said!("bridge-sensors-found", count = 1_u32)),
                }],
                source_frames_per_s: 30.0,
                newest_frame_age_ms: 3.0,
                uptime_s: 12.0,
                clients_total: 1,
                clients: vec![ClientSummary {
                    id: 1,
                    role: Role::Stage,
                    name: "Projector".to_owned(),
                    access: Access::Watch,
                    connected_s: 3.5,
                    stats: Some(ClientStats::default()),
                    frames_skipped: 2,
                }],
                filter: Some(FilterReadout::default()),
                sensor: Some(SensorPlacement {
                    height_m: 1.3,
                    tilt_deg: 8.0,
                    roll_deg: 0.5,
                }),
                outputs: vec![crate::output::OutputHealth {
                    name: "VMC".to_owned(),
                    enabled: true,
                    packets_per_s: 60.0,
                    errors: 1,
                    last_error: Some("slot 1 to 10.0.0.2:39539: refused".to_owned()),
                }],
                door: DoorStatus {
                    open: 3,
                    limit: 1024,
                    connections_refused: 2,
                    commands_refused: 1,
                },
                nodes: Some(Box::new(crate::nodes::NodesStatus {
                    nodes: vec![crate::nodes::NodeReport {
                        name: "left".to_owned(),
                        present: true,
                        frames_per_s: 30.0,
                        clock_offset_ms: -183.5,
                        lost: 2,
                        bodies: 3,
                        since_s: 12.5,
                        placed: crate::nodes::NodePlaced::Placed { residual_mm: 11.0 },
                        disagreement_mm: Some(14.0),
                        view: Some(crate::nodes::NodeSensor::KinectV2.typical_view()),
                        on_stage: Some(crate::nodes::NodeOnStage {
                            position_m: [-6.0, -3.0],
                            facing: [1.0, 0.0],
                        }),
                    }],
                    refused: 4,
                    last_refusal: Some("not signed with the show's node key".to_owned()),
                    key: None,
                    warnings: vec![],
                })),
            }),
            ServerMsg::Frame(StageFrame::empty(0)),
            ServerMsg::Refused {
                reason: "wrong version".to_owned(),
            },
            ServerMsg::Pong {
                sent_micros: 12_345,
                bridge_micros: 1_797_000_000_000_000,
            },
        ]
    }

    fn all_client_msgs() -> Vec<ClientMsg> {
        let roles = [
            Role::Stage,
            Role::Operator,
            Role::Preview,
            Role::Camera,
            Role::Other,
        ];
        let mut msgs: Vec<ClientMsg> = roles
            .into_iter()
            .map(|role| {
                ClientMsg::Hello(ClientHello {
                    protocol_version: PROTOCOL_VERSION,
                    role,
                    name: format!("{} ünïcode", role.name()),
                    token: (role == Role::Operator).then(|| "abc123".to_owned()),
                })
            })
            .collect();
        msgs.push(ClientMsg::Stats(ClientStats {
            frames_drawn_per_s: 59.5,
            frames_received_per_s: 30.0,
            newest_frame_age_ms: 12.5,
            reconnects: 3,
            backend: Some("WebGPU".to_owned()),
            problems: vec!["Slot 2: robot.glb cannot be shown".to_owned()],
            sensor_to_screen_ms: Some(41.5),
            timing: Some(StageTiming::Predict),
            output: Some("side".to_owned()),
        }));
        msgs.push(ClientMsg::Stats(ClientStats::default()));
        msgs.push(ClientMsg::Ping {
            sent_micros: u64::MAX,
        });
        msgs.push(ClientMsg::Camera(crate::camera::CameraPose {
            t_micros: 99,
            aspect: 1.5,
            landmarks: vec![
                crate::camera::Landmark {
                    image: [0.25, 0.75],
                    world_m: [0.1, -0.2, 0.3],
                    visibility: 0.5,
                };
                crate::camera::BLAZEPOSE_LANDMARKS
            ],
        }));
        msgs.push(ClientMsg::Command {
            id: 1,
            command: Command::SetModel {
                slot: 0,
                model: Some("robot.glb".to_owned()),
            },
        });
        msgs.push(ClientMsg::Command {
            id: 2,
            command: Command::SetFilter(crate::filter::FilterSettings::default()),
        });
        msgs
    }

    #[test]
    fn every_message_round_trips_in_both_forms() {
        for msg in all_server_msgs() {
            assert_eq!(ServerMsg::from_json(&msg.to_json()), Ok(msg.clone()));
            let bytes = msg.encode();
            match ServerMsg::decode(&bytes) {
                // A frame's binary form is quantized (`compact` bounds the error): it reads
                // back to a frame that encodes to the same bytes.
                Ok(ServerMsg::Frame(frame)) if matches!(msg, ServerMsg::Frame(_)) => {
                    assert_eq!(ServerMsg::Frame(frame).encode(), bytes);
                }
                other => assert_eq!(other, Ok(msg)),
            }
        }
        for msg in all_client_msgs() {
            assert_eq!(ClientMsg::decode(&msg.encode()), Ok(msg.clone()));
            assert_eq!(ClientMsg::from_json(&msg.to_json()), Ok(msg));
        }
    }

    #[test]
    fn a_camera_picture_that_breaks_a_rule_is_refused_at_decoding() {
        let mut pose = crate::camera::CameraPose {
            t_micros: 1,
            aspect: 1.5,
            landmarks: vec![crate::camera::Landmark::default(); 33],
        };
        pose.landmarks[4].visibility = f32::NAN;
        let msg = ClientMsg::Camera(pose);
        let err = ClientMsg::decode(&msg.encode())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("landmark 4"), "{err}");
        // JSON has no NaN: it is written as null, which no number field takes.
        assert!(ClientMsg::from_json(&msg.to_json()).is_err());
    }

    #[test]
    fn every_truncation_is_an_error() {
        for msg in all_server_msgs() {
            let bytes = msg.encode();
            for len in 0..bytes.len() {
                assert!(ServerMsg::decode(&bytes[..len]).is_err(), "cut at {len}");
            }
        }
        for msg in all_client_msgs() {
            let bytes = msg.encode();
            for len in 0..bytes.len() {
                assert!(ClientMsg::decode(&bytes[..len]).is_err(), "cut at {len}");
            }
        }
    }

    #[test]
    fn trailing_bytes_are_refused() {
        let mut bytes = ServerMsg::Refused {
            reason: "no".to_owned(),
        }
        .encode();
        bytes.push(0);
        assert_eq!(
            ServerMsg::decode(&bytes),
            Err(DecodeError::TrailingBytes { count: 1 })
        );
        let mut bytes = ServerMsg::Frame(sample_frame()).encode();
        bytes.push(0);
        assert_eq!(
            ServerMsg::decode(&bytes),
            Err(DecodeError::Malformed(
                "1 byte follows the frame".to_owned()
            ))
        );
    }

    #[test]
    fn random_bytes_never_panic() {
        // A small deterministic generator: the test must not depend on a crate or a clock.
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let valid = ServerMsg::Frame(sample_frame()).encode();
        for round in 0..20_000 {
            let len = (next() % 600) as usize;
            let mut bytes: Vec<u8> = (0..len).map(|_| next() as u8).collect();
            if round % 2 == 0 && bytes.len() >= HEADER_LEN {
                // Half the time keep a valid header, so the body decoder is exercised too.
                bytes[..HEADER_LEN].copy_from_slice(&valid[..HEADER_LEN]);
            }
            if round % 4 == 1 {
                // And flip a few bytes of a real frame.
                bytes = valid.clone();
                for _ in 0..3 {
                    let at = (next() as usize) % bytes.len();
                    bytes[at] ^= next() as u8 | 1;
                }
            }
            ServerMsg::decode(&bytes).ok();
            ClientMsg::decode(&bytes).ok();
            ServerMsg::from_json(&String::from_utf8_lossy(&bytes)).ok();
        }
    }

    #[test]
    fn wrong_magic_is_refused_with_a_reason() {
        let mut bytes = ClientMsg::Stats(ClientStats::default()).encode();
        bytes[..4].copy_from_slice(b"GET ");
        let err = ClientMsg::decode(&bytes).unwrap_err();
        assert_eq!(err, DecodeError::WrongMagic { found: *b"GET " });
        assert!(err.to_string().contains("not a Kehastus message"), "{err}");

        let json = r#"{"magic":"XXXX","version":1,"msg":{"Stats":{}}}"#;
        assert!(matches!(
            ClientMsg::from_json(json),
            Err(DecodeError::WrongMagic { .. })
        ));
    }

    #[test]
    fn wrong_version_is_refused_with_a_reason() {
        let mut bytes = ClientMsg::Stats(ClientStats::default()).encode();
        bytes[4..6].copy_from_slice(&(PROTOCOL_VERSION + 1).to_le_bytes());
        let err = ClientMsg::decode(&bytes).unwrap_err();
        assert_eq!(
            err,
            DecodeError::UnsupportedVersion {
                found: PROTOCOL_VERSION + 1
            }
        );
        let text = err.to_string();
        let expected = format!(
            "protocol version {} is not supported (this side speaks version {PROTOCOL_VERSION})",
            PROTOCOL_VERSION + 1
        );
        assert!(text.contains(&expected), "{text}");

        // JSON of another version is refused on the version, even if its body is unknown.
        let other = PROTOCOL_VERSION + 1;
        let json = format!(r#"{{"magic":"KHST","version":{other},"msg":{{"SomethingNew":{{}}}}}}"#);
        assert_eq!(
            ClientMsg::from_json(&json),
            Err(DecodeError::UnsupportedVersion { found: other })
        );
    }

    #[test]
    fn frames_breaking_the_rules_are_refused() {
        // The binary form cannot carry these (six slots always, millimetres, unit rotations
        // by construction): JSON can, and is checked.
        let refused = |frame: StageFrame| {
            matches!(
                ServerMsg::from_json(&ServerMsg::Frame(frame).to_json()),
                Err(DecodeError::Malformed(_) | DecodeError::Invalid(_))
            )
        };
        let mut frame = sample_frame();
        frame.slots.pop();
        assert!(refused(frame));

        let mut frame = sample_frame();
        frame.slots[2].visibility = 1.5;
        assert!(refused(frame));

        let mut frame = sample_frame();
        if let Some(pose) = frame.slots[2].pose.as_mut() {
            pose.bone_rotations[4] = glam::Quat::from_xyzw(0.0, 0.0, 0.0, 2.0);
        }
        assert!(refused(frame));

        let mut frame = sample_frame();
        frame.slots[3].index = 4;
        assert!(refused(frame));
    }

    #[test]
    fn json_keeps_64_bit_tracking_ids_exact() {
        let json = ServerMsg::Frame(sample_frame()).to_json();
        assert!(json.contains(&(u64::MAX - 7).to_string()), "{json}");
    }
}
