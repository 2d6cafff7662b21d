//! The door: every TCP connection counted and bounded, in all and per address, and given up
//! when it makes no progress for a while. Without it, a thousand idle or half-open connections
//! from one machine on the LAN use up the bridge's file descriptors and lock every stage and
//! dashboard out.

use std::collections::HashMap;
use std::future::Future;
use std::io;
use std::net::{IpAddr, SocketAddr};
use std::pin::Pin;
use std::sync::{Arc, Mutex, PoisonError};
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};

use crate::rate_log::{RateLimited, suppressed_note};

/// How many connections the bridge holds, and for how long one may stall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Connections open at once, from everyone.
    pub total: usize,
    /// Connections open at once from one address (a LAN of a few dozen machines: the stage, a
    /// tablet or two, previews).
    pub per_address: usize,
    /// A connection that neither reads nor writes for this long is closed.
    pub idle: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            total: 512,
            per_address: 64,
            idle: Duration::from_secs(30),
        }
    }
}

/// Kernel send buffer per client: about a dozen binary frames of six bodies. Small frames
/// should leave at once, and a slow client's backlog must stay short: the kernel's send buffer
/// is a queue too, and grows to megabytes (seconds of frames) by default. With it capped, a slow
/// client's sends block and the hub skips frames for it.
const CLIENT_SEND_BUFFER_BYTES: usize = 32 * 1024;

#[derive(Debug, Default)]
struct Counts {
    total: usize,
    per_address: HashMap<IpAddr, usize>,
}

/// A listener that keeps to [`Limits`].
#[derive(Debug)]
pub struct Door {
    listener: TcpListener,
    limits: Limits,
    counts: Arc<Mutex<Counts>>,
}

static REFUSALS: RateLimited = RateLimited::new(Duration::from_secs(10), 3);
static ACCEPT_ERRORS: RateLimited = RateLimited::new(Duration::from_secs(10), 3);

impl Door {
    /// The door of `listener`.
    pub fn new(listener: TcpListener, limits: Limits) -> Self {
        Self {
            listener,
            limits,
            counts: Arc::default(),
        }
    }

    /// Connections open now.
    pub fn open_connections(&self) -> usize {
        self.counts
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .total
    }

    /// A ticket for a connection from `address`, if the limits allow one.
    fn admit(&self, address: IpAddr) -> Result<Ticket, String> {
        let mut counts = self.counts.lock().unwrap_or_else(PoisonError::into_inner);
        if counts.total >= self.limits.total {
            return Err(format!(
                "{} connections are open, the most it holds",
                counts.total
            ));
        }
        let from_here = counts.per_address.entry(address).or_default();
        if *from_here >= self.limits.per_address {
            return Err(format!(
                "{address} has {from_here} connections open, the most one address may"
            ));
        }
        *from_here += 1;
        counts.total += 1;
        Ok(Ticket {
            counts: self.counts.clone(),
            address,
        })
    }
}

/// A place in the counts, given back when the connection closes.
#[derive(Debug)]
struct Ticket {
    counts: Arc<Mutex<Counts>>,
    address: IpAddr,
}

impl Drop for Ticket {
    fn drop(&mut self) {
        let mut counts = self.counts.lock().unwrap_or_else(PoisonError::into_inner);
        counts.total = counts.total.saturating_sub(1);
        if let Some(n) = counts.per_address.get_mut(&self.address) {
            *n = n.saturating_sub(1);
            if *n == 0 {
                counts.per_address.remove(&self.address);
            }
        }
    }
}

impl axum::serve::Listener for Door {
    type Io = Guarded;
    type Addr = SocketAddr;

    async fn accept(&mut self) -> (Guarded, SocketAddr) {
        loop {
            let (stream, address) = match self.listener.accept().await {
                Ok(accepted) => accepted,
                Err(err) => {
                    if let Some(suppressed) = ACCEPT_ERRORS.allow() {
                        tracing::error!(
                            "cannot accept a connection: {err}{}",
                            suppressed_note(suppressed)
                        );
                    }
                    // Out of descriptors, most likely: give the open ones time to close.
                    tokio::time::sleep(Duration::from_millis(100)).await;
                    continue;
                }
            };
            match self.admit(address.ip()) {
                Ok(ticket) => {
                    stream.set_nodelay(true).ok();
                    socket2::SockRef::from(&stream)
                        .set_send_buffer_size(CLIENT_SEND_BUFFER_BYTES)
                        .ok();
                    let idle = self.limits.idle;
                    return (
                        Guarded {
                            stream,
                            idle,
                            deadline: Box::pin(tokio::time::sleep(idle)),
                            _ticket: ticket,
                        },
                        address,
                    );
                }
                Err(reason) => {
                    if let Some(suppressed) = REFUSALS.allow() {
                        tracing::warn!(
                            "refused a connection from {address}: {reason}{}",
                            suppressed_note(suppressed)
                        );
                    }
                    drop(stream);
                }
            }
        }
    }

    fn local_addr(&self) -> io::Result<SocketAddr> {
        self.listener.local_addr()
    }
}

/// An admitted connection: its socket, closed (an error to whoever reads or writes) once it has
/// made no progress for the idle time.
#[derive(Debug)]
pub struct Guarded {
    stream: TcpStream,
    idle: Duration,
    deadline: Pin<Box<tokio::time::Sleep>>,
    _ticket: Ticket,
}

impl Guarded {
    fn progressed(&mut self) {
        let next = tokio::time::Instant::now() + self.idle;
        self.deadline.as_mut().reset(next);
    }

    /// `Pending` from the socket: an error instead once the idle time is up.
    fn stalled<T>(&mut self, cx: &mut Context<'_>) -> Poll<io::Result<T>> {
        match self.deadline.as_mut().poll(cx) {
            Poll::Ready(()) => Poll::Ready(Err(io::Error::new(
                io::ErrorKind::TimedOut,
                "no progress for the idle time",
            ))),
            Poll::Pending => Poll::Pending,
        }
    }
}

impl AsyncRead for Guarded {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = &mut *self;
        match Pin::new(&mut this.stream).poll_read(cx, buf) {
            Poll::Ready(result) => {
                this.progressed();
                Poll::Ready(result)
            }
            Poll::Pending => this.stalled(cx),
        }
    }
}

impl AsyncWrite for Guarded {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        data: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = &mut *self;
        match Pin::new(&mut this.stream).poll_write(cx, data) {
            Poll::Ready(result) => {
                this.progressed();
                Poll::Ready(result)
            }
            Poll::Pending => this.stalled(cx),
        }
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let this = &mut *self;
        match Pin::new(&mut this.stream).poll_write_vectored(cx, bufs) {
            Poll::Ready(result) => {
                this.progressed();
                Poll::Ready(result)
            }
            Poll::Pending => this.stalled(cx),
        }
    }

    fn is_write_vectored(&self) -> bool {
        self.stream.is_write_vectored()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::serve::Listener as _;
    use tokio::io::AsyncReadExt as _;

    #[tokio::test]
    async fn connections_are_bounded_per_address_and_idle_ones_close() {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let mut door = Door::new(
            listener,
            Limits {
                total: 10,
                per_address: 3,
                idle: Duration::from_millis(300),
            },
        );
        let accepting = tokio::spawn(async move {
            let mut kept = Vec::new();
            for _ in 0..3 {
                kept.push(door.accept().await.0);
            }
            // A fourth from the same address is dropped at the door; the accept goes on waiting.
            let fourth = tokio::time::timeout(Duration::from_millis(500), door.accept()).await;
            assert!(fourth.is_err(), "a fourth connection was let in");
            assert_eq!(door.open_connections(), 3);
            // An idle connection errors once the idle time is up.
            let mut first = kept.remove(0);
            let mut byte = [0u8; 1];
            let read = tokio::time::timeout(Duration::from_secs(2), first.read(&mut byte)).await;
            assert!(
                matches!(read, Ok(Err(ref e)) if e.kind() == io::ErrorKind::TimedOut),
                "{read:?}"
            );
            drop(first);
            assert_eq!(door.open_connections(), 2, "its place was given back");
        });
        let mut clients = Vec::new();
        for _ in 0..4 {
            clients.push(TcpStream::connect(addr).await.unwrap());
        }
        accepting.await.unwrap();
        // The refused one was closed: reading it ends.
        let mut byte = [0u8; 1];
        let refused =
            tokio::time::timeout(Duration::from_secs(2), clients[3].read(&mut byte)).await;
        assert!(matches!(refused, Ok(Ok(0)) | Ok(Err(_))), "{refused:?}");
    }
}
