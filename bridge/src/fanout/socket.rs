//! A streaming client's TCP socket, shared by its session (which reads it) and the fan-out
//! (which writes it). Every byte the client gets goes through one outbox, in whole WebSocket
//! frames and in order: the frames the fan-out writes, the session's own messages, and the
//! WebSocket library's answers to the client's pings and close. A write goes straight to the
//! socket with one non-blocking `write`; what the socket cannot take waits in the outbox,
//! bounded in messages and bytes, and the fan-out writes it when the socket can take more.
//!
//! Only the fan-out waits for the socket to be writable (tokio keeps one waker per direction);
//! the session writes without waiting and, when something is left over, tells the fan-out.

use std::collections::VecDeque;
use std::io;
use std::pin::Pin;
use std::sync::{Arc, Mutex, PoisonError};
use std::task::{Context, Poll, ready};

use bytes::{Buf as _, Bytes};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;
use tokio::sync::Notify;

use crate::door::Ticket;

/// A session's own messages that may wait for a slow client; more and it is let go.
pub const MAX_QUEUED: usize = 64;
/// The bytes that may wait for one client (its largest messages are the show, some kB).
pub const MAX_QUEUED_BYTES: usize = 4 * 1024 * 1024;

/// What came of offering a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Offer {
    /// Written, or begun and its rest waiting.
    Taken,
    /// The socket is full or something written earlier still waits: the frame is skipped.
    Busy,
}

/// Why a message could not be queued.
#[derive(Debug, thiserror::Error)]
pub enum SendError {
    /// Too much already waits for the client.
    #[error("{0}: it does not read")]
    Full(String),
    /// The socket failed.
    #[error("send failed: {0}")]
    Io(#[from] io::Error),
}

/// The socket, its outbox, and the connection's place at the door.
#[derive(Debug)]
pub struct ClientSocket {
    stream: TcpStream,
    outbox: Mutex<Outbox>,
    /// Wakes the fan-out to finish what waits.
    waiting: Arc<Notify>,
    _place: Ticket,
}

#[derive(Debug, Default)]
struct Outbox {
    /// Whole frames not written yet, oldest first; the first may be partly written.
    chunks: VecDeque<Bytes>,
    bytes: usize,
}

impl Outbox {
    /// Writes what waits as far as the socket takes it; `true` when nothing is left.
    fn write(&mut self, stream: &TcpStream) -> io::Result<bool> {
        while let Some(front) = self.chunks.front_mut() {
            match stream.try_write(front) {
                Ok(0) => return Err(io::ErrorKind::WriteZero.into()),
                Ok(written) => {
                    self.bytes -= written;
                    if written == front.len() {
                        self.chunks.pop_front();
                    } else {
                        front.advance(written);
                    }
                }
                Err(err) if err.kind() == io::ErrorKind::WouldBlock => return Ok(false),
                Err(err) => return Err(err),
            }
        }
        Ok(true)
    }

    /// Writes `framed` at once if nothing waits before it, keeping what the socket did not take.
    fn offer(&mut self, stream: &TcpStream, framed: &Bytes) -> io::Result<Offer> {
        if !self.write(stream)? {
            return Ok(Offer::Busy);
        }
        match stream.try_write(framed) {
            Ok(0) if !framed.is_empty() => Err(io::ErrorKind::WriteZero.into()),
            Ok(written) => {
                if written < framed.len() {
                    self.bytes += framed.len() - written;
                    self.chunks.push_back(framed.slice(written..));
                }
                Ok(Offer::Taken)
            }
            Err(err) if err.kind() == io::ErrorKind::WouldBlock => Ok(Offer::Busy),
            Err(err) => Err(err),
        }
    }

    /// Queues `framed` after what waits, if the bounds allow, and writes what it can.
    fn queue(&mut self, stream: &TcpStream, framed: Bytes) -> Result<bool, SendError> {
        if self.chunks.len() >= MAX_QUEUED {
            return Err(SendError::Full(format!(
                "{MAX_QUEUED} messages waited for it"
            )));
        }
        if self.bytes + framed.len() > MAX_QUEUED_BYTES {
            return Err(SendError::Full(format!(
                "{} KiB waited for it",
                (self.bytes + framed.len()) / 1024
            )));
        }
        self.bytes += framed.len();
        self.chunks.push_back(framed);
        Ok(self.write(stream)?)
    }
}

impl ClientSocket {
    /// Takes over an upgraded connection's socket; `waiting` is the fan-out's.
    pub fn new(stream: TcpStream, place: Ticket, waiting: Arc<Notify>) -> Arc<Self> {
        Arc::new(Self {
            stream,
            outbox: Mutex::new(Outbox::default()),
            waiting,
            _place: place,
        })
    }

    fn outbox(&self) -> std::sync::MutexGuard<'_, Outbox> {
        self.outbox.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Offers a frame (the fan-out's): written now if the socket takes it and nothing waits.
    pub fn offer(&self, framed: &Bytes) -> io::Result<Offer> {
        self.outbox().offer(&self.stream, framed)
    }

    /// Queues a message after everything before it; never dropped, never waited for. The
    /// fan-out is told when some of it has to wait.
    pub fn send(&self, framed: Bytes) -> Result<(), SendError> {
        if !self.outbox().queue(&self.stream, framed)? {
            self.waiting.notify_one();
        }
        Ok(())
    }

    /// Writes what waits as far as the socket takes it; `true` when nothing is left.
    pub fn flush(&self) -> io::Result<bool> {
        self.outbox().write(&self.stream)
    }

    /// Whether anything waits.
    pub fn waits(&self) -> bool {
        !self.outbox().chunks.is_empty()
    }

    /// Finishes what waits, then asks to be woken through `cx` when the socket can take more;
    /// `Ready(Ok)` once nothing waits. The fan-out's alone.
    pub fn poll_flush(&self, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        loop {
            if self.flush()? {
                return Poll::Ready(Ok(()));
            }
            // Ready again at once when it became writable after the write that would block.
            ready!(self.stream.poll_write_ready(cx))?;
        }
    }
}

/// The session's side, for the WebSocket library: reads come from the socket, writes (its
/// pongs and close answers) go into the outbox after everything before them.
#[derive(Debug)]
pub struct ClientIo(pub Arc<ClientSocket>);

impl AsyncRead for ClientIo {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        if buf.remaining() == 0 {
            // A read of nothing would say the stream ended.
            return Poll::Ready(Ok(()));
        }
        loop {
            ready!(self.0.stream.poll_read_ready(cx))?;
            match self.0.stream.try_read(buf.initialize_unfilled()) {
                Ok(read) => {
                    buf.advance(read);
                    return Poll::Ready(Ok(()));
                }
                // Readiness was cleared: the next poll waits for more.
                Err(err) if err.kind() == io::ErrorKind::WouldBlock => {}
                Err(err) => return Poll::Ready(Err(err)),
            }
        }
    }
}

impl AsyncWrite for ClientIo {
    fn poll_write(
        self: Pin<&mut Self>,
        _cx: &mut Context<'_>,
        data: &[u8],
    ) -> Poll<io::Result<usize>> {
        // The library writes whole frames from its own buffer: all of it goes in, or none.
        match self.0.send(Bytes::copy_from_slice(data)) {
            Ok(()) => Poll::Ready(Ok(data.len())),
            Err(SendError::Io(err)) => Poll::Ready(Err(err)),
            Err(full @ SendError::Full(_)) => Poll::Ready(Err(io::Error::other(full.to_string()))),
        }
    }

    fn poll_flush(self: Pin<&mut Self>, _cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        // The fan-out finishes what waits.
        Poll::Ready(Ok(()))
    }

    fn poll_shutdown(self: Pin<&mut Self>, _cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        // The socket closes when the session and the fan-out have both let it go.
        Poll::Ready(Ok(()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fanout::wire::{Opcode, frame};
    use futures_util::StreamExt as _;
    use tokio_tungstenite::tungstenite::Message;
    use tokio_tungstenite::tungstenite::protocol::Role;

    /// A connected pair on loopback: the bridge's side as a [`ClientSocket`] (with a small send
    /// buffer, so it fills at once), the client's as a WebSocket reading it.
    async fn pair() -> (
        Arc<ClientSocket>,
        tokio_tungstenite::WebSocketStream<TcpStream>,
    ) {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let address = listener.local_addr().unwrap();
        let client = TcpStream::connect(address).await.unwrap();
        socket2::SockRef::from(&client)
            .set_recv_buffer_size(4096)
            .unwrap();
        let (server, _) = listener.accept().await.unwrap();
        socket2::SockRef::from(&server)
            .set_send_buffer_size(4096)
            .unwrap();
        let door = crate::door::Door::new(
            listener,
            crate::door::Limits::default(),
            crate::door::Trusted::default(),
            crate::door::DoorCounts::default(),
        );
        let place = door.ticket_for_tests(address.ip());
        let socket = ClientSocket::new(server, place, Arc::new(Notify::new()));
        let ws =
            tokio_tungstenite::WebSocketStream::from_raw_socket(client, Role::Client, None).await;
        (socket, ws)
    }

    #[tokio::test]
    async fn a_full_socket_skips_frames_but_never_cuts_one_or_loses_a_message() {
        let (socket, mut ws) = pair().await;
        // Frames of 3 kB until the socket is full: the last one taken is likely cut short by
        // the socket and its rest waits.
        let mut taken = Vec::new();
        let mut busy = 0;
        for seq in 0u32..200 {
            let mut payload = seq.to_be_bytes().to_vec();
            payload.resize(3000, seq as u8);
            match socket.offer(&frame(Opcode::Binary, &payload)).unwrap() {
                Offer::Taken => taken.push(seq),
                Offer::Busy => busy += 1,
            }
        }
        assert!(busy > 0, "the socket filled (taken {})", taken.len());
        assert!(taken.len() < 200);
        // The session's messages queue behind the waiting rest, in order, never dropped.
        for n in 0..5u8 {
            socket.send(frame(Opcode::Text, &[b'a' + n])).unwrap();
        }
        assert!(socket.waits());
        // The client reads; the fan-out's flushing finishes everything.
        let writer = {
            let socket = socket.clone();
            tokio::spawn(async move { std::future::poll_fn(|cx| socket.poll_flush(cx)).await })
        };
        let mut seen = Vec::new();
        let mut texts = String::new();
        while texts.len() < 5 {
            match ws.next().await.unwrap().unwrap() {
                Message::Binary(bytes) => {
                    assert_eq!(bytes.len(), 3000, "a whole frame");
                    let seq = u32::from_be_bytes(bytes[..4].try_into().unwrap());
                    assert!(
                        bytes[4..].iter().all(|&b| b == seq as u8),
                        "frame {seq} intact"
                    );
                    assert!(texts.is_empty(), "frames first, as they were written");
                    seen.push(seq);
                }
                Message::Text(text) => texts.push_str(&text),
                other => panic!("unexpected {other:?}"),
            }
        }
        writer.await.unwrap().unwrap();
        assert_eq!(seen, taken, "every frame taken arrived whole, in order");
        assert_eq!(texts, "abcde");
        assert!(!socket.waits());
    }

    #[tokio::test]
    async fn what_waits_is_bounded() {
        let (socket, _ws) = pair().await;
        let big = frame(Opcode::Binary, &vec![0; 600 * 1024]);
        let mut result = Ok(());
        for _ in 0..MAX_QUEUED {
            result = socket.send(big.clone());
            if result.is_err() {
                break;
            }
        }
        let err = result.unwrap_err();
        assert!(
            err.to_string()
                .contains("KiB waited for it: it does not read"),
            "{err}"
        );
        let (socket, _ws) = pair().await;
        let mut result = Ok(());
        for _ in 0..1000 {
            result = socket.send(frame(Opcode::Binary, &[0; 2000]));
            if result.is_err() {
                break;
            }
        }
        let err = result.unwrap_err();
        assert!(err.to_string().contains("64 messages waited"), "{err}");
    }
}
