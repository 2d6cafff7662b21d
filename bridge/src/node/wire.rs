//! What a sensor node sends the bridge: one frame of its source's raw bodies (the take's own
//! frame form, on the sensor's clock), with the node's name, a sequence number and the node's
//! wall clock when it sent it, signed with the show's node key. Pure.
//!
//! The bridge reads a message only within [`MAX_MESSAGE_BYTES`], checks the signature before it
//! decodes anything, then checks the frame as a take's frames are checked: nobody without the
//! key can put a body on the stage, and no message can cost more than its bound.
//!
//! `KHND`, version (u16 LE), sequence (u64 LE), sent (u64 LE, Unix µs), name length (u8),
//! name, the sensor's view (kind u8, field of view f32 LE degrees, near and far f32 LE metres;
//! since version 2), frame, HMAC-SHA3-256 over everything before it (32 bytes).

use hmac::{Hmac, Mac as _};
use sha3::Sha3_256;
use shared::nodes::{NodeSensor, SensorView};

use crate::source::RawFrame;

type Signer = Hmac<Sha3_256>;

/// The first bytes of every node message.
pub const MAGIC: [u8; 4] = *b"KHND";
/// The message form's version (2: the sensor's view).
pub const VERSION: u16 = 2;
/// No node message is near this (six bodies are about 5 kB); a longer one is refused unread.
pub const MAX_MESSAGE_BYTES: usize = 32 * 1024;
/// The signature's length.
const TAG_BYTES: usize = 32;
/// Magic, version, sequence, sent, name length.
const HEADER_BYTES: usize = 4 + 2 + 8 + 8 + 1;
/// Kind, field of view, near, far.
const VIEW_BYTES: usize = 1 + 4 + 4 + 4;

fn kind_byte(kind: NodeSensor) -> u8 {
    match kind {
        NodeSensor::KinectV2 => 1,
        NodeSensor::AzureKinect => 2,
        NodeSensor::Camera => 3,
        NodeSensor::Replay => 4,
    }
}

fn kind_of(byte: u8) -> Option<NodeSensor> {
    Some(match byte {
        1 => NodeSensor::KinectV2,
        2 => NodeSensor::AzureKinect,
        3 => NodeSensor::Camera,
        4 => NodeSensor::Replay,
        _ => return None,
    })
}

/// The key a show's nodes sign with: derived from the show's secret (one way: it does not give
/// the operator token away), 32 bytes.
#[derive(Clone)]
pub struct NodeKey([u8; 32]);

impl std::fmt::Debug for NodeKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("NodeKey(…)")
    }
}

impl NodeKey {
    /// The node key of the show whose secret is `secret` (its operator token).
    pub fn of_show(secret: &str) -> Self {
        Self::derive(secret.as_bytes())
    }

    /// The key a node was given as text (`--key`, what the dashboard shows): its hex form.
    pub fn from_hex(text: &str) -> Result<Self, String> {
        // The dashboard shows it in groups of eight, to be typed as shown.
        let text: String = text.chars().filter(|c| !c.is_whitespace()).collect();
        let text = text.as_str();
        if text.len() != 64 || !text.chars().all(|c| c.is_ascii_hexdigit()) {
            return Err("a node key is 64 hexadecimal digits (the dashboard shows it)".to_owned());
        }
        let mut key = [0u8; 32];
        for (i, byte) in key.iter_mut().enumerate() {
            *byte = u8::from_str_radix(&text[2 * i..2 * i + 2], 16)
                .map_err(|err| format!("not a node key: {err}"))?;
        }
        Ok(Self(key))
    }

    /// Its hex form, to type on a sensor PC.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// A short public name for the show, from the key (one way): the Zenoh keys' prefix.
    pub fn show_id(&self) -> String {
        let mut mac = self.signer();
        mac.update(b"kehastus show id v1");
        mac.finalize().into_bytes()[..6]
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    fn derive(secret: &[u8]) -> Self {
        let mut key = [0u8; 32];
        if let Ok(mut mac) = Signer::new_from_slice(secret) {
            mac.update(b"kehastus sensor node key v1");
            key.copy_from_slice(&mac.finalize().into_bytes());
        }
        Self(key)
    }

    fn signer(&self) -> Signer {
        // An HMAC takes a key of any length.
        #[expect(clippy::expect_used, reason = "HMAC accepts keys of every length")]
        Signer::new_from_slice(&self.0).expect("an HMAC key of 32 bytes")
    }
}

/// One message of a node, read.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeMessage {
    /// The node's name.
    pub node: String,
    /// Counts up by one a frame from the node's start (a gap is frames lost on the way).
    pub sequence: u64,
    /// The node's wall clock when it sent the frame, Unix microseconds.
    pub sent_unix_micros: u64,
    /// What the node's sensor sees.
    pub view: SensorView,
    /// The frame, on the sensor's clock.
    pub frame: RawFrame,
}

/// Why a node message was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// Longer than any node message.
    #[error("a node message of {0} bytes, more than {MAX_MESSAGE_BYTES}")]
    TooLong(usize),
    /// Not a node message at all.
    #[error("not a Kehastus node message")]
    NotANodeMessage,
    /// Another version of the form.
    #[error("node message version {0}; this bridge reads version {VERSION}")]
    Version(u16),
    /// The signature does not match: another show's node, or someone without the key.
    #[error("the signature does not match the show's node key")]
    BadSignature,
    /// Signed, but not a good frame.
    #[error("a broken node message: {0}")]
    Broken(String),
}

/// `message` as a node sends it, signed with `key`.
pub fn encode(message: &NodeMessage, key: &NodeKey) -> Result<Vec<u8>, String> {
    shared::names::validate_node_name(&message.node)?;
    message.view.check()?;
    message.frame.check()?;
    let frame = crate::take::encode_frame(&message.frame);
    let mut bytes = Vec::with_capacity(
        HEADER_BYTES + message.node.len() + VIEW_BYTES + frame.len() + TAG_BYTES,
    );
    bytes.extend_from_slice(&MAGIC);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&message.sequence.to_le_bytes());
    bytes.extend_from_slice(&message.sent_unix_micros.to_le_bytes());
    bytes.push(u8::try_from(message.node.len()).map_err(|e| e.to_string())?);
    bytes.extend_from_slice(message.node.as_bytes());
    bytes.push(kind_byte(message.view.kind));
    for value in [
        message.view.fov_deg,
        message.view.near_m,
        message.view.far_m,
    ] {
        bytes.extend_from_slice(&value.to_le_bytes());
    }
    bytes.extend_from_slice(&frame);
    let mut signer = key.signer();
    signer.update(&bytes);
    bytes.extend_from_slice(&signer.finalize().into_bytes());
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(format!(
            "a frame of {} bytes is too long to send",
            bytes.len()
        ));
    }
    Ok(bytes)
}

/// A node message from `bytes`, if it is one signed with `key`.
pub fn decode(bytes: &[u8], key: &NodeKey) -> Result<NodeMessage, WireError> {
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(WireError::TooLong(bytes.len()));
    }
    if bytes.len() < HEADER_BYTES + TAG_BYTES || bytes[..4] != MAGIC {
        return Err(WireError::NotANodeMessage);
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != VERSION {
        return Err(WireError::Version(version));
    }
    let (signed, tag) = bytes.split_at(bytes.len() - TAG_BYTES);
    let mut signer = key.signer();
    signer.update(signed);
    // Compared in constant time.
    signer
        .verify_slice(tag)
        .map_err(|_| WireError::BadSignature)?;
    let u64_at = |at: usize| {
        let mut word = [0u8; 8];
        word.copy_from_slice(&signed[at..at + 8]);
        u64::from_le_bytes(word)
    };
    let sequence = u64_at(6);
    let sent_unix_micros = u64_at(14);
    let name_len = usize::from(signed[22]);
    let name = signed
        .get(HEADER_BYTES..HEADER_BYTES + name_len)
        .ok_or_else(|| WireError::Broken("its name is cut short".to_owned()))?;
    let node = std::str::from_utf8(name)
        .map_err(|_| WireError::Broken("its name is not UTF-8".to_owned()))?
        .to_owned();
    shared::names::validate_node_name(&node).map_err(WireError::Broken)?;
    let view_at = HEADER_BYTES + name_len;
    let view = signed
        .get(view_at..view_at + VIEW_BYTES)
        .ok_or_else(|| WireError::Broken("its sensor's view is cut short".to_owned()))?;
    let f32_at =
        |at: usize| f32::from_le_bytes([view[at], view[at + 1], view[at + 2], view[at + 3]]);
    let view = SensorView {
        kind: kind_of(view[0])
            .ok_or_else(|| WireError::Broken(format!("a sensor of kind {}", view[0])))?,
        fov_deg: f32_at(1),
        near_m: f32_at(5),
        far_m: f32_at(9),
    };
    view.check()
        .map_err(|why| WireError::Broken(format!("its sensor's view: {why}")))?;
    let frame =
        crate::take::decode_frame(&signed[view_at + VIEW_BYTES..]).map_err(WireError::Broken)?;
    Ok(NodeMessage {
        node,
        sequence,
        sent_unix_micros,
        view,
        frame,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::demo::DemoScene;

    fn message() -> NodeMessage {
        NodeMessage {
            node: "stage-left".to_owned(),
            sequence: 41,
            sent_unix_micros: 1_797_000_000_000_000,
            view: NodeSensor::KinectV2.typical_view(),
            frame: DemoScene::new(1).crowd_frames(1).remove(0),
        }
    }

    #[test]
    fn a_signed_frame_comes_back_whole_and_six_bodies_fit() {
        let key = NodeKey::of_show("a-show-token-of-some-length");
        let sent = message();
        assert_eq!(sent.frame.bodies.len(), 6);
        let bytes = encode(&sent, &key).unwrap();
        println!("a node message of six bodies: {} bytes", bytes.len());
        assert!(bytes.len() < MAX_MESSAGE_BYTES / 2, "{} bytes", bytes.len());
        assert_eq!(decode(&bytes, &key), Ok(sent));
        // The key survives being typed on a sensor PC.
        let typed = NodeKey::from_hex(&key.to_hex()).unwrap();
        assert_eq!(typed.to_hex(), key.to_hex());
        assert!(NodeKey::from_hex("abc").is_err());
    }

    #[test]
    fn anything_not_signed_with_the_key_is_refused_before_it_is_read() {
        let key = NodeKey::of_show("a-show-token-of-some-length");
        let other = NodeKey::of_show("another-show-token");
        let bytes = encode(&message(), &key).unwrap();
        assert_eq!(decode(&bytes, &other), Err(WireError::BadSignature));
        // Any one bit changed anywhere: refused.
        for at in [0, 5, 8, 20, 23, bytes.len() / 2, bytes.len() - 1] {
            let mut changed = bytes.clone();
            changed[at] ^= 0x10;
            assert!(decode(&changed, &key).is_err(), "byte {at}");
        }
        assert_eq!(
            decode(&vec![0u8; MAX_MESSAGE_BYTES + 1], &key),
            Err(WireError::TooLong(MAX_MESSAGE_BYTES + 1))
        );
        assert_eq!(decode(b"KHND", &key), Err(WireError::NotANodeMessage));
        let mut later = bytes.clone();
        later[4] = 9;
        assert_eq!(decode(&later, &key), Err(WireError::Version(9)));
        // Signed but broken (a node with the key and a bug): refused with the reason.
        let mut bad = message();
        bad.node = "Stage Left".to_owned();
        assert!(encode(&bad, &key).is_err());
        // A view no sensor has, signed: refused on both sides.
        let mut wide = message();
        wide.view.fov_deg = 720.0;
        assert!(encode(&wide, &key).is_err());
        let at = HEADER_BYTES + wide.node.len();
        let good = encode(&message(), &key).unwrap();
        for (offset, value) in [
            (0usize, vec![9u8]),
            (1, 720f32.to_le_bytes().to_vec()),
            (9, f32::NAN.to_le_bytes().to_vec()),
        ] {
            let mut forged = good[..good.len() - TAG_BYTES].to_vec();
            forged[at + offset..at + offset + value.len()].copy_from_slice(&value);
            let mut signer = key.signer();
            signer.update(&forged);
            forged.extend_from_slice(&signer.finalize().into_bytes());
            assert!(
                matches!(decode(&forged, &key), Err(WireError::Broken(_))),
                "view byte {offset}"
            );
        }
    }
}
