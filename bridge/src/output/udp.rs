//! The outputs' UDP sockets: one per address family, bound on first use, sends that never wait;
//! [`OscSender`], an OSC packet encoded into a buffer kept between sends and sent so.

use std::net::SocketAddr;

use tokio::net::UdpSocket;

/// One socket per address family, bound on first use to any port.
#[derive(Debug, Default)]
pub struct Sockets {
    v4: Option<UdpSocket>,
    v6: Option<UdpSocket>,
}

impl Sockets {
    /// Sends one datagram now or says why not (a full socket buffer skips it).
    pub async fn send(&mut self, bytes: &[u8], target: SocketAddr) -> Result<(), String> {
        let (slot, any): (&mut Option<UdpSocket>, SocketAddr) = if target.is_ipv4() {
            (&mut self.v4, SocketAddr::from(([0, 0, 0, 0], 0)))
        } else {
            (&mut self.v6, SocketAddr::from(([0u16; 8], 0)))
        };
        if slot.is_none() {
            let socket = UdpSocket::bind(any)
                .await
                .map_err(|err| format!("cannot open a UDP socket: {err}"))?;
            *slot = Some(socket);
        }
        let Some(socket) = slot.as_ref() else {
            return Err("no socket".to_owned());
        };
        match socket.try_send_to(bytes, target) {
            Ok(_) => Ok(()),
            Err(err) if err.kind() == std::io::ErrorKind::WouldBlock => {
                Err("the network did not take the bundle (skipped)".to_owned())
            }
            Err(err) => Err(err.to_string()),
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
