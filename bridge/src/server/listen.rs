//! The accept loop: each connection the door lets in is served by hyper's HTTP/1 with a
//! request-header timeout (axum's `serve` has none: a client sending one header byte every few
//! seconds kept its place for ever), upgrades for `/ws`, and each request told its peer's
//! address. On shutdown no new connection is taken and each open one finishes its request.

use std::convert::Infallible;
use std::net::SocketAddr;

use axum::Router;
use axum::extract::ConnectInfo;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::sync::watch;

use crate::door::{Door, DoorCounts};

/// Serves `router` on `door`'s connections until `shutdown` resolves, then waits for the open
/// requests to end.
pub async fn serve(
    mut door: Door,
    router: Router,
    shutdown: impl Future<Output = ()> + Send + 'static,
) {
    let header_timeout = door.limits().request_headers;
    let counts = door.counts();
    // Dropped when shutdown begins: every connection sees it close.
    let (stopping_tx, stopping) = watch::channel(());
    tokio::spawn(async move {
        shutdown.await;
        drop(stopping_tx);
    });
    // Every connection task holds a receiver; the loop waits until none is left.
    let (finished_tx, finished) = watch::channel(());
    let mut watching = stopping.clone();
    loop {
        let (io, peer) = tokio::select! {
            accepted = door.accept() => accepted,
            _ = watching.changed() => break,
        };
        let connection = Connection {
            router: router.clone(),
            peer,
            header_timeout,
            counts: counts.clone(),
        };
        let stopping = stopping.clone();
        let finished = finished.clone();
        tokio::spawn(async move {
            connection.run(io, stopping).await;
            drop(finished);
        });
    }
    drop(finished);
    drop(door);
    finished_tx.closed().await;
}

struct Connection {
    router: Router,
    peer: SocketAddr,
    header_timeout: std::time::Duration,
    counts: DoorCounts,
}

impl Connection {
    async fn run(self, io: crate::door::Guarded, mut stopping: watch::Receiver<()>) {
        let Self {
            router,
            peer,
            header_timeout,
            counts,
        } = self;
        let service = hyper::service::service_fn(move |request: hyper::Request<Incoming>| {
            let mut request = request.map(axum::body::Body::new);
            request.extensions_mut().insert(ConnectInfo(peer));
            let mut router = router.clone();
            async move {
                use tower_service::Service as _;
                router
                    .call(request)
                    .await
                    .map_err(|never: Infallible| never)
            }
        });
        let mut builder = hyper::server::conn::http1::Builder::new();
        builder
            .timer(TokioTimer::new())
            .header_read_timeout(header_timeout);
        let connection = builder
            .serve_connection(TokioIo::new(io), service)
            .with_upgrades();
        tokio::pin!(connection);
        let result = tokio::select! {
            result = connection.as_mut() => result,
            _ = stopping.changed() => {
                connection.as_mut().graceful_shutdown();
                connection.await
            }
        };
        if let Err(err) = result {
            if err.is_timeout() {
                counts.timed_out();
            }
            tracing::trace!("connection from {peer} ended: {err}");
        }
    }
}
