//! OSC cues in: a UDP port (off until the operator turns it on) where QLab's Network cues, or
//! any OSC sender on the allow-list, run the show. Each message becomes the dashboard's own
//! command ([`cue`]), applied by the show service exactly as a dashboard's, and the sender gets
//! the outcome back as an OSC reply in QLab's style: `/reply/<address>` with a JSON string
//! `{"address": …, "status": "ok"}` or `{"address": …, "status": "error", "data": <sentence>}`.
//!
//! Bounded: a datagram is read into a fixed buffer one byte longer than the limit, so one
//! that fills it is longer than the limit and refused whole (never cut and half-applied), at most [`MAX_MESSAGES`] messages of one are looked at, and at most
//! [`MAX_CUES_PER_S`] cues a second are applied (the rest refused, answered). A sender not on the
//! allow-list costs one read and one comparison: it is counted, never answered.

pub mod cue;

use std::future::Future;
use std::net::{IpAddr, SocketAddr};
use std::time::{Duration, Instant};

use rosc::{OscMessage, OscPacket, OscType};
use shared::control::OscInSettings;
use shared::show::ShowState;
use tokio::net::UdpSocket;

use crate::output::health::OutputCounters;
use crate::output::task::Output;
use crate::show::ShowService;

/// The longest datagram read, bytes; cues are a few dozen.
pub const MAX_DATAGRAM_BYTES: usize = 8192;
/// The most messages of one datagram (a bundle) that are applied.
pub const MAX_MESSAGES: usize = 32;
/// The most cues applied a second.
pub const MAX_CUES_PER_S: u32 = 100;

/// OSC cues in, as an output of the bridge: the show's settings say whether it listens and on
/// which port; its "packets" are the cues applied.
#[derive(Debug)]
pub struct OscIn {
    bind_ip: IpAddr,
    show: ShowService,
    settings: Option<OscInSettings>,
    socket: Option<UdpSocket>,
    buffer: Vec<u8>,
    /// The start of the current second and the cues applied in it.
    window: (Instant, u32),
}

impl OscIn {
    /// Cues on `bind_ip` into `show`, once the show turns them on.
    pub fn new(bind_ip: IpAddr, show: ShowService) -> Self {
        Self {
            bind_ip,
            show,
            settings: None,
            socket: None,
            // One byte more than the limit: a datagram that fills it was cut, and is refused.
            buffer: vec![0u8; MAX_DATAGRAM_BYTES + 1],
            window: (Instant::now(), 0),
        }
    }
}

impl Output for OscIn {
    type Event = std::io::Result<(usize, SocketAddr)>;
    const NAME: &'static str = shared::control::OSC_IN_NAME;
    const READS_FRAMES: bool = false;

    async fn configure(&mut self, show: &ShowState, counters: &OutputCounters) -> bool {
        let next = show.osc_in.clone();
        let rebind = self
            .settings
            .as_ref()
            .is_none_or(|old| next.enabled != old.enabled || next.port != old.port);
        if rebind {
            drop(self.socket.take()); // Closed before a new one binds the same port.
            self.socket = listen(self.bind_ip, &next, counters).await;
        }
        self.settings = Some(next);
        self.settings.as_ref().is_some_and(|s| s.enabled)
    }

    fn next_event(&mut self) -> impl Future<Output = Self::Event> + Send {
        recv(self.socket.as_ref(), &mut self.buffer)
    }

    async fn event(&mut self, received: Self::Event, counters: &OutputCounters) -> u32 {
        let (length, from) = match received {
            Ok(received) => received,
            Err(err) => {
                counters.error(format!("cannot read a cue: {err}"));
                return 0;
            }
        };
        if !self.settings.as_ref().is_some_and(|s| s.allows(from.ip())) {
            counters.error(format!(
                "ignored a cue from {}: not an allowed sender",
                from.ip()
            ));
            return 0;
        }
        let Some(socket) = self.socket.as_ref() else {
            return 0;
        };
        if length > MAX_DATAGRAM_BYTES {
            let why = format!(
                "a datagram longer than {MAX_DATAGRAM_BYTES} bytes was refused whole; cues are a \
                 few dozen bytes"
            );
            counters.error(format!("from {}: {why}", from.ip()));
            reply(socket, from, "", Err(why));
            return 0;
        }
        let mut applied = 0;
        for (address, outcome) in messages(&self.buffer[..length]) {
            let outcome = match outcome {
                Ok(message) => {
                    let now = Instant::now();
                    if now.duration_since(self.window.0) >= Duration::from_secs(1) {
                        self.window = (now, 0);
                    }
                    self.window.1 += 1;
                    if self.window.1 > MAX_CUES_PER_S {
                        Err(format!("too many cues: at most {MAX_CUES_PER_S} a second"))
                    } else {
                        apply(&self.show, &message).await
                    }
                }
                Err(why) => Err(why),
            };
            match &outcome {
                Ok(()) => applied += 1,
                Err(why) => counters.error(format!("{address}: {why}")),
            }
            reply(socket, from, &address, outcome);
        }
        applied
    }
}

/// A socket on the settings' port when they are on; `None`, with the reason in the health,
/// when they are off or the port is taken.
async fn listen(
    bind_ip: IpAddr,
    settings: &OscInSettings,
    counters: &OutputCounters,
) -> Option<UdpSocket> {
    if !settings.enabled {
        return None;
    }
    let at = SocketAddr::new(bind_ip, settings.port);
    match UdpSocket::bind(at).await {
        Ok(socket) => {
            tracing::info!("taking OSC cues on UDP {at}");
            Some(socket)
        }
        Err(err) => {
            counters.error(format!("cannot take OSC cues on UDP {at}: {err}"));
            None
        }
    }
}

/// The next datagram; pending forever while there is no socket.
async fn recv(
    socket: Option<&UdpSocket>,
    buffer: &mut [u8],
) -> std::io::Result<(usize, SocketAddr)> {
    match socket {
        Some(socket) => socket.recv_from(buffer).await,
        None => std::future::pending().await,
    }
}

/// A datagram's messages, in order (a bundle's flattened), each with its address; a datagram
/// that is not OSC is one refusal.
fn messages(datagram: &[u8]) -> Vec<(String, Result<OscMessage, String>)> {
    let packet = match rosc::decoder::decode_udp(datagram) {
        Ok((_, packet)) => packet,
        Err(err) => {
            return vec![(String::new(), Err(format!("not an OSC message ({err})")))];
        }
    };
    let mut out = Vec::new();
    let mut stack = vec![packet];
    while let Some(packet) = stack.pop() {
        match packet {
            OscPacket::Message(message) => {
                if out.len() == MAX_MESSAGES {
                    out.push((
                        message.addr,
                        Err(format!("a datagram may carry at most {MAX_MESSAGES} cues")),
                    ));
                    break;
                }
                out.push((message.addr.clone(), Ok(message)));
            }
            OscPacket::Bundle(bundle) => stack.extend(bundle.content.into_iter().rev()),
        }
    }
    out
}

async fn apply(show: &ShowService, message: &OscMessage) -> Result<(), String> {
    let command = cue::command(message)?;
    show.command(command).await.map_err(|err| err.to_string())
}

/// Answers the sender, without waiting: a reply the socket cannot take now is dropped (the
/// cue's outcome is in the show state and the health either way).
fn reply(socket: &UdpSocket, to: SocketAddr, address: &str, outcome: Result<(), String>) {
    let body = match outcome {
        Ok(()) => serde_json::json!({"address": address, "status": "ok"}),
        Err(why) => serde_json::json!({"address": address, "status": "error", "data": why}),
    };
    let packet = OscPacket::Message(OscMessage {
        addr: format!(
            "/reply{}",
            if address.starts_with('/') {
                address
            } else {
                "/"
            }
        ),
        args: vec![OscType::String(body.to_string())],
    });
    if let Ok(bytes) = rosc::encoder::encode(&packet) {
        socket.try_send_to(&bytes, to).ok();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rosc::{OscBundle, OscTime};

    #[test]
    fn a_bundle_is_read_in_order_and_bounded() {
        let message = |addr: &str| {
            OscPacket::Message(OscMessage {
                addr: addr.to_owned(),
                args: vec![],
            })
        };
        let bundle = |content| {
            OscPacket::Bundle(OscBundle {
                timetag: OscTime {
                    seconds: 0,
                    fractional: 1,
                },
                content,
            })
        };
        let packet = bundle(vec![
            message("/a"),
            bundle(vec![message("/b"), message("/c")]),
            message("/d"),
        ]);
        let bytes = rosc::encoder::encode(&packet).unwrap();
        let addresses: Vec<String> = messages(&bytes).into_iter().map(|(a, _)| a).collect();
        assert_eq!(addresses, ["/a", "/b", "/c", "/d"]);

        let many = bundle((0..100).map(|i| message(&format!("/m{i}"))).collect());
        let read = messages(&rosc::encoder::encode(&many).unwrap());
        assert_eq!(read.len(), MAX_MESSAGES + 1);
        assert!(
            read[MAX_MESSAGES]
                .1
                .as_ref()
                .is_err_and(|e| e.contains("at most"))
        );

        let broken = messages(b"not osc at all");
        assert!(
            broken[0]
                .1
                .as_ref()
                .is_err_and(|e| e.contains("not an OSC message"))
        );
    }
}
