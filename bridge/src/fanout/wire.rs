//! The WebSocket frames the bridge writes (RFC 6455 §5.2). A server's frames are not masked, so
//! a whole frame is a header of 2, 4 or 10 bytes and the payload as it is: made once per message
//! and shared by every client that gets it, then written to each socket as it stands.

use bytes::{BufMut as _, Bytes, BytesMut};

/// The kinds of frame the bridge sends (pongs and close answers are the reader's library's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Opcode {
    /// UTF-8 text (the JSON form).
    Text,
    /// Bytes (the binary form).
    Binary,
    /// The closing handshake.
    Close,
}

impl Opcode {
    fn bits(self) -> u8 {
        match self {
            Self::Text => 0x1,
            Self::Binary => 0x2,
            Self::Close => 0x8,
        }
    }
}

/// One final, unfragmented frame carrying `payload`.
pub fn frame(opcode: Opcode, payload: &[u8]) -> Bytes {
    let mut out = BytesMut::with_capacity(payload.len() + 10);
    out.put_u8(0x80 | opcode.bits());
    if let Ok(short) = u8::try_from(payload.len())
        && short <= 125
    {
        out.put_u8(short);
    } else if let Ok(medium) = u16::try_from(payload.len()) {
        out.put_u8(126);
        out.put_u16(medium);
    } else {
        out.put_u8(127);
        out.put_u64(payload.len() as u64);
    }
    out.extend_from_slice(payload);
    out.freeze()
}

/// A Close frame with `code` and `reason`, the reason cut on a character boundary to the 123
/// bytes a control frame leaves for it.
pub fn close(code: u16, reason: &str) -> Bytes {
    let mut end = reason.len().min(123);
    while !reason.is_char_boundary(end) {
        end -= 1;
    }
    let mut payload = Vec::with_capacity(2 + end);
    payload.extend_from_slice(&code.to_be_bytes());
    payload.extend_from_slice(&reason.as_bytes()[..end]);
    frame(Opcode::Close, &payload)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio_tungstenite::tungstenite::protocol::CloseFrame;
    use tokio_tungstenite::tungstenite::protocol::frame::Frame;
    use tokio_tungstenite::tungstenite::protocol::frame::coding::{Data, OpCode};

    /// The library's own encoder, for comparison.
    fn theirs(frame: Frame) -> Vec<u8> {
        let mut out = Vec::new();
        frame.format(&mut out).unwrap();
        out
    }

    #[test]
    fn frames_match_tungstenites_at_every_length_boundary() {
        for len in [0, 1, 125, 126, 127, 65_535, 65_536, 200_000] {
            let payload: Vec<u8> = (0..len).map(|i| (i % 251) as u8).collect();
            for (ours, data) in [(Opcode::Binary, Data::Binary), (Opcode::Text, Data::Text)] {
                assert_eq!(
                    frame(ours, &payload).as_ref(),
                    theirs(Frame::message(payload.clone(), OpCode::Data(data), true)),
                    "{ours:?}, {len} bytes"
                );
            }
        }
    }

    #[test]
    fn a_close_frame_matches_and_its_reason_is_cut_on_a_character() {
        let reason = "ä".repeat(100); // 200 bytes
        let ours = close(1001, &reason);
        let cut = "ä".repeat(61); // 122 bytes: the 62nd would end at byte 124
        assert_eq!(
            ours.as_ref(),
            theirs(Frame::close(Some(CloseFrame {
                code: 1001.into(),
                reason: cut.into(),
            })))
        );
        assert!(
            ours.len() <= 2 + 125,
            "a control frame's payload is at most 125 bytes"
        );
    }
}
