//! The outputs' UDP sockets: one per receiver, connected so that a receiver nobody listens on
//! is reported (the ICMP "port unreachable" comes back as the next send's error, which an
//! unconnected socket never sees); sends that never wait; [`OscSender`], an OSC packet encoded
//! into a buffer kept between sends and sent so.

use std::net::SocketAddr;

use tokio::net::UdpSocket;

/// At most this many receivers keep a socket; the one sent to least recently gives its up.
/// VMC has six slots and OSC one receiver, so a settings change is the only way past it.
const MAX_SOCKETS: usize = 8;

/// One connected socket per receiver, opened on first use, the most recently used last.
#[derive(Debug, Default)]
pub struct Sockets {
    connected: Vec<(SocketAddr, UdpSocket)>,
}

impl Sockets {
    /// Sends one datagram now or says why not (a full socket buffer skips it).
    pub async fn send(&mut self, bytes: &[u8], target: SocketAddr) -> Result<(), String> {
        let entry = match self.connected.iter().position(|(addr, _)| *addr == target) {
            Some(index) => self.connected.remove(index),
            None => {
                let any = if target.is_ipv4() {
                    SocketAddr::from(([0, 0, 0, 0], 0))
                } else {
                    SocketAddr::from(([0u16; 8], 0))
                };
                let socket = UdpSocket::bind(any)
                    .await
                    .map_err(|err| format!("cannot open a UDP socket: {err}"))?;
                socket
                    .connect(target)
                    .await
                    .map_err(|err| format!("cannot reach {target}: {err}"))?;
                // A new socket is not known writable until the reactor has seen it; without
                // this its first send would be skipped as if the network were full.
                socket
                    .writable()
                    .await
                    .map_err(|err| format!("cannot send to {target}: {err}"))?;
                if self.connected.len() >= MAX_SOCKETS {
                    self.connected.remove(0);
                }
                (target, socket)
            }
        };
        // Most recently used last, so the first is the one to give up.
        self.connected.push(entry);
        let Some((_, socket)) = self.connected.last() else {
            return Err("no socket".to_owned());
        };
        match socket.try_send(bytes) {
            Ok(_) => Ok(()),
            Err(err) if err.kind() == std::io::ErrorKind::WouldBlock => {
                Err("the network did not take the bundle (skipped)".to_owned())
            }
            Err(err) if err.kind() == std::io::ErrorKind::ConnectionRefused => Err(format!(
                "nothing is listening at {target} (is the receiving program running?)"
            )),
            Err(err) => Err(format!("cannot send to {target}: {err}")),
        }
    }
}

/// Sends OSC packets: each encoded into the same buffer, then sent without waiting.
#[derive(Debug)]
pub struct OscSender {
    sockets: Sockets,
    buffer: Vec<u8>,
}

impl OscSender {
    /// A sender whose buffer holds `bytes` before it grows (the largest packet sent).
    pub fn with_capacity(bytes: usize) -> Self {
        Self {
            sockets: Sockets::default(),
            buffer: Vec::with_capacity(bytes),
        }
    }

    /// Encodes `packet` and sends it to `target` now, or says why not.
    pub async fn send(
        &mut self,
        packet: &rosc::OscPacket,
        target: SocketAddr,
    ) -> Result<(), String> {
        self.buffer.clear();
        rosc::encoder::encode_into(packet, &mut self.buffer)
            .map_err(|err| format!("cannot encode: {err}"))?;
        self.sockets.send(&self.buffer, target).await
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_receiver_nobody_listens_on_is_reported_and_a_listening_one_is_not() {
        let listening = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let closed = std::net::UdpSocket::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap();
        let mut sockets = Sockets::default();
        let mut refused = None;
        for _ in 0..20 {
            sockets
                .send(b"ok", listening.local_addr().unwrap())
                .await
                .unwrap();
            if let Err(why) = sockets.send(b"lost", closed).await {
                refused = Some(why);
                break;
            }
            tokio::time::sleep(std::time::Duration::from_millis(5)).await;
        }
        let why = refused.expect("the closed port was never reported");
        assert!(why.contains("nothing is listening"), "{why}");
        assert!(why.contains(&closed.to_string()), "{why}");
    }

    #[tokio::test]
    async fn receivers_past_the_bound_give_up_the_least_recently_used_socket() {
        let receivers: Vec<_> = (0..MAX_SOCKETS + 2)
            .map(|_| std::net::UdpSocket::bind("127.0.0.1:0").unwrap())
            .collect();
        let mut sockets = Sockets::default();
        for receiver in &receivers {
            sockets
                .send(b"x", receiver.local_addr().unwrap())
                .await
                .unwrap();
        }
        // The first receiver again: it moves last, the second is the oldest now.
        let first = receivers[0].local_addr().unwrap();
        sockets.send(b"x", first).await.unwrap();
        assert_eq!(sockets.connected.len(), MAX_SOCKETS);
        assert_eq!(sockets.connected.last().map(|(addr, _)| *addr), Some(first));
        let kept: Vec<_> = sockets.connected.iter().map(|(addr, _)| *addr).collect();
        assert!(!kept.contains(&receivers[1].local_addr().unwrap()));
        assert!(kept.contains(&receivers[MAX_SOCKETS + 1].local_addr().unwrap()));
    }
}
