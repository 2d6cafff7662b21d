//! OSC cues in: a UDP port (off until the operator turns it on) where QLab's Network cues, or
//! any OSC sender on the allow-list, run the show. Each message becomes the dashboard's own
//! command ([`cue`]), applied by the show service exactly as a dashboard's, and the sender gets
//! the outcome back as an OSC reply in QLab's style: `/reply/<address>` with a JSON string
//! `{"address": …, "status": "ok"}` or `{"address": …, "status": "error", "data": <sentence>}`.
//!
//! Bounded: a datagram is read into a fixed buffer (anything longer is cut and refused as
//! broken), at most [`MAX_MESSAGES`] messages of one are looked at, and at most
//! [`MAX_CUES_PER_S`] cues a second are applied (the rest refused, answered). A sender not on the
//! allow-list costs one read and one comparison: it is counted, never answered.

pub mod cue;

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rosc::{OscMessage, OscPacket, OscType};
use shared::control::OscInSettings;
use tokio::net::UdpSocket;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::output::OutputCounters;
use crate::show::ShowService;

/// The longest datagram read, bytes; cues are a few dozen.
pub const MAX_DATAGRAM_BYTES: usize = 8192;
/// The most messages of one datagram (a bundle) that are applied.
pub const MAX_MESSAGES: usize = 32;
/// The most cues applied a second.
pub const MAX_CUES_PER_S: u32 = 100;

/// Starts listening for cues on `bind_ip` as the show's settings say; health into `counters`.
pub fn spawn_osc_in(
    bind_ip: IpAddr,
    show: ShowService,
    counters: Arc<OutputCounters>,
    mut shutdown: watch::Receiver<bool>,
) -> JoinHandle<()> {
    let mut settings_rx = show.subscribe();
    tokio::spawn(async move {
        let mut settings = settings_rx.borrow_and_update().osc_in.clone();
        let mut socket = listen(bind_ip, &settings, &counters).await;
        let mut buffer = vec![0u8; MAX_DATAGRAM_BYTES];
        let mut second = tokio::time::interval(Duration::from_secs(1));
        let mut applied_this_second = 0u32;
        let mut window = (Instant::now(), 0u32);
        loop {
            tokio::select! {
                _ = shutdown.changed() => return,
                changed = settings_rx.changed() => {
                    if changed.is_err() {
                        return;
                    }
                    let next = settings_rx.borrow_and_update().osc_in.clone();
                    if next.enabled != settings.enabled || next.port != settings.port {
                        drop(socket.take()); // Closed before a new one binds the same port.
                        settings = next;
                        socket = listen(bind_ip, &settings, &counters).await;
                    } else {
                        settings = next;
                    }
                }
                _ = second.tick() => {
                    counters.set_packets_per_s(applied_this_second);
                    applied_this_second = 0;
                }
                received = recv(socket.as_ref(), &mut buffer) => {
                    let (length, from) = match received {
                        Ok(received) => received,
                        Err(err) => {
                            counters.error(format!("cannot read a cue: {err}"));
                            continue;
                        }
                    };
                    if !settings.allows(from.ip()) {
                        counters.error(format!(
                            "ignored a cue from {}: not an allowed sender",
                            from.ip()
                        ));
                        continue;
                    }
                    let Some(socket) = socket.as_ref() else { continue };
                    for (address, outcome) in messages(&buffer[..length]) {
                        let outcome = match outcome {
                            Ok(message) => {
                                let now = Instant::now();
                                if now.duration_since(window.0) >= Duration::from_secs(1) {
                                    window = (now, 0);
                                }
                                window.1 += 1;
                                if window.1 > MAX_CUES_PER_S {
                                    Err(format!(
                                        "too many cues: at most {MAX_CUES_PER_S} a second"
                                    ))
                                } else {
                                    apply(&show, &message).await
                                }
                            }
                            Err(why) => Err(why),
                        };
                        match &outcome {
                            Ok(()) => applied_this_second += 1,
                            Err(why) => counters.error(format!("{address}: {why}")),
                        }
                        reply(socket, from, &address, outcome);
                    }
                }
            }
        }
    })
}

/// A socket on the settings' port when they are on; `None`, with the reason in the health,
/// when they are off or the port is taken.
async fn listen(
    bind_ip: IpAddr,
    settings: &OscInSettings,
    counters: &OutputCounters,
) -> Option<UdpSocket> {
    counters.set_enabled(settings.enabled);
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
