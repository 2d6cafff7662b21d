//! The door: every TCP connection counted and bounded, in all and per address, and given up
//! when it makes no progress for a while. Without it, a thousand idle or half-open connections
//! from one machine on the LAN use up the bridge's file descriptors and lock every stage and
//! dashboard out.
//!
//! A reserve of the places is kept for the show's own machines: addresses that connected with
//! the operator token, and stage pages that drew for a while. When everyone else has filled the
//! rest (a crowd of previews, or half-open requests), a stage page that reloads or a tablet back
//! from a Wi-Fi blip still gets in. The door sees addresses, not people: a machine that
//! imitated a stage page would also be remembered, at most [`MAX_TRUSTED`] of them, and each
//! may use at most [`Limits::reserve_per_address`] of the reserve.

use std::collections::{HashMap, VecDeque};
use std::io;
use std::net::{IpAddr, SocketAddr};
use std::pin::Pin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};

use crate::rate_log::{RateLimited, suppressed_note};

/// How many connections the bridge holds, and for how long one may stall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Connections open at once, from everyone, the reserve included.
    pub total: usize,
    /// Of `total`, the places only the show's own addresses (token holders, stages) may take.
    pub reserve: usize,
    /// Connections open at once from one address (a LAN of a few dozen machines: the stage, a
    /// tablet or two, previews).
    pub per_address: usize,
    /// Places of the reserve one of the show's addresses may hold.
    pub reserve_per_address: usize,
    /// A connection that neither reads nor writes for this long is closed.
    pub idle: Duration,
    /// A request's headers must have arrived this long after the connection waits for them
    /// (a slow-header attack holds a place for ever otherwise; a keep-alive connection with no
    /// new request is closed as well).
    pub request_headers: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            total: 1024,
            reserve: 128,
            per_address: 64,
            reserve_per_address: 16,
            idle: Duration::from_secs(30),
            request_headers: Duration::from_secs(5),
        }
    }
}

impl Limits {
    /// These limits within `descriptors` open files (the process's limit): the connections
    /// leave room for the show's files, takes and the libraries' checks.
    pub fn within_descriptors(self, descriptors: u64) -> Self {
        const KEPT_FOR_FILES: u64 = 256;
        let most =
            usize::try_from(descriptors.saturating_sub(KEPT_FOR_FILES)).unwrap_or(usize::MAX);
        let total = self.total.min(most).max(16);
        Self {
            total,
            reserve: self.reserve.min(total / 4),
            ..self
        }
    }
}

/// The most addresses remembered as the show's own, of each kind.
pub const MAX_TRUSTED: usize = 16;

/// Why an address is one of the show's own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trust {
    /// A client there connected with the operator token.
    Token,
    /// A stage page there drew frames for a while.
    Stage,
}

/// The addresses the reserve is for: the newest [`MAX_TRUSTED`] of each kind, so stages (which
/// need no token) cannot push the token holders out. Cheap to clone.
#[derive(Clone, Debug, Default)]
pub struct Trusted {
    inner: Arc<Mutex<TrustedLists>>,
}

#[derive(Debug, Default)]
struct TrustedLists {
    token: VecDeque<IpAddr>,
    stage: VecDeque<IpAddr>,
}

impl Trusted {
    fn lock(&self) -> std::sync::MutexGuard<'_, TrustedLists> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Remembers `address` as one of the show's, for `why`.
    pub fn trust(&self, address: IpAddr, why: Trust) {
        let mut lists = self.lock();
        let list = match why {
            Trust::Token => &mut lists.token,
            Trust::Stage => &mut lists.stage,
        };
        list.retain(|known| *known != address);
        if list.len() >= MAX_TRUSTED {
            list.pop_front();
        }
        list.push_back(address);
    }

    /// Whether `address` is one of the show's.
    pub fn trusts(&self, address: IpAddr) -> bool {
        let lists = self.lock();
        lists.token.contains(&address) || lists.stage.contains(&address)
    }

    /// How many addresses are remembered.
    pub fn len(&self) -> usize {
        let lists = self.lock();
        lists.token.len() + lists.stage.len()
    }

    /// Whether none is.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What the door refused and let in, since the bridge started, for `/metrics` and the
/// dashboard. Cheap to clone.
#[derive(Clone, Debug, Default)]
pub struct DoorCounts {
    inner: Arc<Mutex<Counts>>,
    refused_full: Arc<AtomicU64>,
    refused_per_address: Arc<AtomicU64>,
    reserve_admitted: Arc<AtomicU64>,
    timed_out: Arc<AtomicU64>,
}

/// The door's figures now.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DoorFigures {
    /// Connections open.
    pub open: usize,
    /// Of those, in the reserve.
    pub open_in_reserve: usize,
    /// Connections refused because the door was full.
    pub refused_full: u64,
    /// Connections refused because their address had its most.
    pub refused_per_address: u64,
    /// Connections let into the reserve.
    pub reserve_admitted: u64,
    /// Connections closed because a request's headers came too slowly (or none came).
    pub timed_out: u64,
}

impl DoorCounts {
    fn lock(&self) -> std::sync::MutexGuard<'_, Counts> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The figures now.
    pub fn figures(&self) -> DoorFigures {
        let counts = self.lock();
        DoorFigures {
            open: counts.total,
            open_in_reserve: counts.in_reserve,
            refused_full: self.refused_full.load(Ordering::Relaxed),
            refused_per_address: self.refused_per_address.load(Ordering::Relaxed),
            reserve_admitted: self.reserve_admitted.load(Ordering::Relaxed),
            timed_out: self.timed_out.load(Ordering::Relaxed),
        }
    }

    /// A connection closed because its request's headers did not come in time.
    pub fn timed_out(&self) {
        self.timed_out.fetch_add(1, Ordering::Relaxed);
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
    in_reserve: usize,
    per_address: HashMap<IpAddr, Held>,
}

/// What one address holds.
#[derive(Clone, Copy, Debug, Default)]
struct Held {
    all: usize,
    in_reserve: usize,
}

/// A listener that keeps to [`Limits`].
#[derive(Debug)]
pub struct Door {
    listener: TcpListener,
    limits: Limits,
    counts: DoorCounts,
    trusted: Trusted,
}

static REFUSALS: RateLimited = RateLimited::new(Duration::from_secs(10), 3);
static ACCEPT_ERRORS: RateLimited = RateLimited::new(Duration::from_secs(10), 3);

/// Why a connection was refused.
#[derive(Debug)]
enum Refusal {
    Full(usize),
    PerAddress(usize),
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Full(open) => write!(f, "{open} connections are open, the most it holds"),
            Self::PerAddress(open) => {
                write!(
                    f,
                    "the address has {open} connections open, the most one may"
                )
            }
        }
    }
}

impl Door {
    /// The door of `listener`; `trusted` are the show's own addresses, for the reserve, and
    /// `counts` where it counts what it lets in and refuses.
    pub fn new(
        listener: TcpListener,
        limits: Limits,
        trusted: Trusted,
        counts: DoorCounts,
    ) -> Self {
        Self {
            listener,
            limits,
            counts,
            trusted,
        }
    }

    /// Its limits.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// Its counts, to read while it runs.
    pub fn counts(&self) -> DoorCounts {
        self.counts.clone()
    }

    /// Connections open now.
    pub fn open_connections(&self) -> usize {
        self.counts.lock().total
    }

    /// A place in the counts, as a connection from `address` would take, for tests of what
    /// holds one.
    #[cfg(test)]
    pub(crate) fn ticket_for_tests(&self, address: IpAddr) -> Ticket {
        self.admit(address).unwrap()
    }

    /// A ticket for a connection from `address`, if the limits allow one.
    fn admit(&self, address: IpAddr) -> Result<Ticket, Refusal> {
        let limits = &self.limits;
        let mut counts = self.counts.lock();
        let held = counts
            .per_address
            .get(&address)
            .copied()
            .unwrap_or_default();
        if held.all >= limits.per_address {
            return Err(Refusal::PerAddress(held.all));
        }
        // A reserve never takes more than half the places.
        let general = limits.total - limits.reserve.min(limits.total / 2);
        let in_general = counts.total - counts.in_reserve;
        let in_reserve = if in_general < general {
            false
        } else if counts.total < limits.total
            && held.in_reserve < limits.reserve_per_address
            && self.trusted.trusts(address)
        {
            true
        } else {
            return Err(Refusal::Full(counts.total));
        };
        let entry = counts.per_address.entry(address).or_default();
        entry.all += 1;
        entry.in_reserve += usize::from(in_reserve);
        counts.total += 1;
        counts.in_reserve += usize::from(in_reserve);
        drop(counts);
        if in_reserve {
            self.counts.reserve_admitted.fetch_add(1, Ordering::Relaxed);
        }
        Ok(Ticket {
            counts: self.counts.clone(),
            address,
            in_reserve,
        })
    }

    /// The next connection the limits let in, with its address (the others are closed at
    /// once, counted and logged at a bounded rate).
    pub async fn accept(&mut self) -> (Guarded, SocketAddr) {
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
                            ticket,
                        },
                        address,
                    );
                }
                Err(reason) => {
                    match reason {
                        Refusal::Full(_) => &self.counts.refused_full,
                        Refusal::PerAddress(_) => &self.counts.refused_per_address,
                    }
                    .fetch_add(1, Ordering::Relaxed);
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

    /// The address it listens on.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.listener.local_addr()
    }
}

/// A place in the door's counts, given back when it is dropped (when the connection closes).
#[derive(Debug)]
pub struct Ticket {
    counts: DoorCounts,
    address: IpAddr,
    in_reserve: bool,
}

impl Drop for Ticket {
    fn drop(&mut self) {
        let mut counts = self.counts.lock();
        counts.total = counts.total.saturating_sub(1);
        if self.in_reserve {
            counts.in_reserve = counts.in_reserve.saturating_sub(1);
        }
        if let Some(held) = counts.per_address.get_mut(&self.address) {
            held.all = held.all.saturating_sub(1);
            if self.in_reserve {
                held.in_reserve = held.in_reserve.saturating_sub(1);
            }
            if held.all == 0 {
                counts.per_address.remove(&self.address);
            }
        }
    }
}

/// An admitted connection: its socket, closed (an error to whoever reads or writes) once it has
/// made no progress for the idle time.
#[derive(Debug)]
pub struct Guarded {
    stream: TcpStream,
    idle: Duration,
    deadline: Pin<Box<tokio::time::Sleep>>,
    ticket: Ticket,
}

impl Guarded {
    /// The socket itself and its place in the counts, for a connection upgraded to a
    /// WebSocket: the fan-out writes to it directly and bounds every wait itself (a client
    /// that takes nothing for its timeout is let go), so the idle timer is not needed there.
    pub fn into_socket(self) -> (TcpStream, Ticket) {
        (self.stream, self.ticket)
    }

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
    use tokio::io::AsyncReadExt as _;

    #[tokio::test]
    async fn the_reserve_is_only_for_the_shows_addresses() {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let trusted = Trusted::default();
        let door = Door::new(
            listener,
            Limits {
                total: 6,
                reserve: 2,
                per_address: 4,
                reserve_per_address: 2,
                ..Limits::default()
            },
            trusted.clone(),
            DoorCounts::default(),
        );
        let (crowd, stranger, stage): (IpAddr, IpAddr, IpAddr) = (
            [127, 0, 0, 2].into(),
            [127, 0, 0, 3].into(),
            [127, 0, 0, 1].into(),
        );
        let mut held: Vec<Ticket> = (0..4).map(|_| door.admit(crowd).unwrap()).collect();
        assert!(matches!(door.admit(stranger), Err(Refusal::Full(4))));
        assert!(
            matches!(door.admit(stage), Err(Refusal::Full(4))),
            "not one of the show's yet"
        );
        trusted.trust(stage, Trust::Stage);
        held.push(door.admit(stage).unwrap());
        held.push(door.admit(stage).unwrap());
        assert!(
            matches!(door.admit(stage), Err(Refusal::Full(6))),
            "its share of the reserve is 2"
        );
        let figures = door.counts().figures();
        assert_eq!((figures.open, figures.open_in_reserve), (6, 2));
        assert_eq!((figures.refused_full, figures.reserve_admitted), (0, 2));
        // A place of the crowd's, given back, is anyone's again; the reserve's stays the show's.
        drop(held.remove(0));
        held.push(door.admit(stranger).unwrap());
        drop(held.remove(3)); // One of the stage's.
        assert!(matches!(door.admit(stranger), Err(Refusal::Full(5))));
        assert!(door.admit(stage).is_ok());
        // Sixteen stages cannot push a token holder out.
        let tablet: IpAddr = [127, 0, 0, 9].into();
        trusted.trust(tablet, Trust::Token);
        for n in 0..20 {
            trusted.trust([127, 0, 1, n].into(), Trust::Stage);
        }
        assert!(trusted.trusts(tablet) && !trusted.trusts(stage));
        assert_eq!(trusted.len(), MAX_TRUSTED + 1);
    }

    #[test]
    fn the_limits_leave_room_for_files() {
        let limits = Limits::default().within_descriptors(1024);
        assert_eq!((limits.total, limits.reserve), (768, 128));
        let tight = Limits::default().within_descriptors(300);
        assert_eq!((tight.total, tight.reserve), (44, 11));
        assert_eq!(
            Limits::default().within_descriptors(1 << 20),
            Limits::default()
        );
    }

    #[tokio::test]
    async fn connections_are_bounded_per_address_and_idle_ones_close() {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let mut door = Door::new(
            listener,
            Limits {
                total: 10,
                reserve: 0,
                per_address: 3,
                idle: Duration::from_millis(300),
                ..Limits::default()
            },
            Trusted::default(),
            DoorCounts::default(),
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
