//! The outputs' UDP sockets: one per address family, bound on first use, sends that never wait.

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
