//! A webcam node's own `/camera` page (`kehastus node --sensor camera`): the bridge's camera
//! page served on this PC's loopback address only, so the browser gives it the camera without
//! https (a page from `localhost` is a secure context). Its `/ws` takes camera pages only: the
//! Hello, the clock's pings, and each picture's pose into the node's camera feeds, which the
//! node's camera source turns into frames as the bridge's does. Nothing else on the LAN can
//! reach it.

use std::net::SocketAddr;
use std::path::Path;
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::response::Response;
use axum::routing::get;
use serde::Deserialize;
use shared::protocol::{Access, ClientMsg, PROTOCOL_VERSION, ServerHello};
use shared::{Role, ServerMsg};

use crate::fanout::{Encoded, Format};
use crate::rate_log::{RateLimited, suppressed_note};
use crate::server::session::{Data, decode_data};
use crate::source::camera::feed::CameraFeeds;

/// How long a page may take to say Hello.
const HELLO_TIMEOUT: Duration = Duration::from_secs(5);
/// No camera page's message is near this; a longer one is refused by the socket.
const MAX_MESSAGE_BYTES: usize = 64 * 1024;
/// Pings answered at most this often per page.
const PONG_EVERY: Duration = Duration::from_millis(200);
static IGNORED: RateLimited = RateLimited::new(Duration::from_secs(10), 5);

/// What the page's sessions share.
#[derive(Clone)]
struct PageState {
    feeds: CameraFeeds,
    node: String,
}

/// A running page server; dropping it keeps it running until the node ends.
#[derive(Debug)]
pub struct CameraPage {
    /// Where it listens.
    pub addr: SocketAddr,
}

/// Serves the camera page from `www_dir` on `listen`, which must be a loopback address, its
/// pictures going to `feeds`.
pub async fn serve(
    listen: SocketAddr,
    www_dir: &Path,
    feeds: CameraFeeds,
    node: &str,
) -> Result<CameraPage, String> {
    if !listen.ip().is_loopback() {
        return Err(format!(
            "the camera page is served on this PC only ({listen} is not a loopback address): a \
             browser gives the camera to a page from localhost, and no one else may feed it"
        ));
    }
    let state = PageState {
        feeds,
        node: node.to_owned(),
    };
    let router = Router::new()
        .route_service("/", crate::files::page(&www_dir.join("camera.html")))
        .route_service("/camera", crate::files::page(&www_dir.join("camera.html")))
        .route("/ws", get(upgrade))
        .with_state(state)
        .merge(crate::files::pages(www_dir));
    let listener = tokio::net::TcpListener::bind(listen)
        .await
        .map_err(|err| format!("cannot serve the camera page on {listen}: {err}"))?;
    let addr = listener
        .local_addr()
        .map_err(|err| format!("cannot serve the camera page on {listen}: {err}"))?;
    tokio::spawn(async move {
        if let Err(err) = axum::serve(listener, router).await {
            tracing::error!("the camera page stopped: {err}");
        }
    });
    Ok(CameraPage { addr })
}

#[derive(Debug, Deserialize)]
struct WsQuery {
    #[serde(default)]
    format: Format,
}

async fn upgrade(
    ws: WebSocketUpgrade,
    Query(query): Query<WsQuery>,
    State(state): State<PageState>,
) -> Response {
    ws.max_message_size(MAX_MESSAGE_BYTES)
        .max_frame_size(MAX_MESSAGE_BYTES)
        .on_upgrade(move |socket| async move {
            if let Err(reason) = session(socket, query.format, &state).await {
                tracing::debug!("camera page session ended: {reason}");
            }
        })
}

/// `msg` in the page's form.
fn message(format: Format, msg: &ServerMsg) -> Message {
    match format.encode(msg) {
        Encoded::Binary(data) => Message::Binary(data.into()),
        Encoded::Text(text) => Message::Text(text.into()),
    }
}

/// A page's message, if it is one of the protocol's (pings, pongs and closes are the socket's).
fn decode(message: &Message) -> Option<Result<ClientMsg, String>> {
    match message {
        Message::Binary(bytes) => Some(decode_data(Data::Binary(bytes))),
        Message::Text(text) => Some(decode_data(Data::Text(text))),
        Message::Ping(_) | Message::Pong(_) | Message::Close(_) => None,
    }
}

async fn send(socket: &mut WebSocket, format: Format, msg: &ServerMsg) -> Result<(), String> {
    match tokio::time::timeout(Duration::from_secs(10), socket.send(message(format, msg))).await {
        Ok(Ok(())) => Ok(()),
        Ok(Err(err)) => Err(format!("send failed: {err}")),
        Err(_) => Err("the page did not read for 10 s".to_owned()),
    }
}

async fn refuse(socket: &mut WebSocket, format: Format, reason: String) -> String {
    send(
        socket,
        format,
        &ServerMsg::Refused {
            reason: reason.clone(),
        },
    )
    .await
    .ok();
    reason
}

/// One camera page: Hello, then pings and pictures until it goes.
async fn session(mut socket: WebSocket, format: Format, state: &PageState) -> Result<(), String> {
    let hello = ServerMsg::Hello(ServerHello {
        protocol_version: PROTOCOL_VERSION,
        bridge_version: env!("CARGO_PKG_VERSION").to_owned(),
        frame_rate_hz: 30.0,
    });
    send(&mut socket, format, &hello).await?;
    let hello = loop {
        let incoming = match tokio::time::timeout(HELLO_TIMEOUT, socket.recv()).await {
            Err(_) => return Err(refuse(&mut socket, format, "no Hello within 5 s".into()).await),
            Ok(None | Some(Err(_))) => return Err("closed before Hello".to_owned()),
            Ok(Some(Ok(message))) => message,
        };
        match decode(&incoming) {
            None => {}
            Some(Ok(ClientMsg::Hello(hello))) if hello.protocol_version != PROTOCOL_VERSION => {
                let reason = format!(
                    "protocol version {} is not supported (this node speaks version \
                     {PROTOCOL_VERSION})",
                    hello.protocol_version
                );
                return Err(refuse(&mut socket, format, reason).await);
            }
            Some(Ok(ClientMsg::Hello(hello))) if hello.role == Role::Camera => break hello,
            Some(Ok(ClientMsg::Hello(_))) => {
                let reason = format!(
                    "this is sensor node {:?}'s camera page: only its camera connects here; the \
                     stage and the dashboard are the bridge's",
                    state.node
                );
                return Err(refuse(&mut socket, format, reason).await);
            }
            Some(Ok(_)) => {
                let reason = "the first message must be a Hello".to_owned();
                return Err(refuse(&mut socket, format, reason).await);
            }
            Some(Err(reason)) => return Err(refuse(&mut socket, format, reason).await),
        }
    };
    let camera = match state.feeds.connect(&hello.name) {
        Ok(camera) => camera,
        Err(full) => {
            let access = ServerMsg::Access {
                access: Access::Watch,
                note: Some(format!("this camera's pictures are not used: {full}")),
            };
            send(&mut socket, format, &access).await?;
            return Err(full);
        }
    };
    tracing::info!("camera {:?} connected to node {:?}", hello.name, state.node);
    let access = ServerMsg::Access {
        access: Access::Control,
        note: Some(format!(
            "this camera feeds sensor node {:?}, which sends its performer to the show's bridge",
            state.node
        )),
    };
    let result = async {
        send(&mut socket, format, &access).await?;
        let mut last_pong: Option<Instant> = None;
        loop {
            let Some(incoming) = socket.recv().await else {
                return Ok(());
            };
            let incoming = incoming.map_err(|err| format!("read failed: {err}"))?;
            match decode(&incoming) {
                Some(Ok(ClientMsg::Camera(pose))) => state.feeds.publish(camera, pose),
                Some(Ok(ClientMsg::Ping { sent_micros }))
                    if last_pong.is_none_or(|at| at.elapsed() >= PONG_EVERY) =>
                {
                    last_pong = Some(Instant::now());
                    let pong = ServerMsg::Pong {
                        sent_micros,
                        bridge_micros: crate::time::unix_time_micros(),
                    };
                    send(&mut socket, format, &pong).await?;
                }
                Some(Err(reason)) => {
                    if let Some(suppressed) = IGNORED.allow() {
                        tracing::warn!(
                            "camera {:?} sent a message that was ignored: {reason}{}",
                            hello.name,
                            suppressed_note(suppressed)
                        );
                    }
                }
                // Stats, more pings, commands: nothing a camera node does.
                Some(Ok(_)) | None => {}
            }
        }
    }
    .await;
    state.feeds.disconnect(camera);
    tracing::info!("camera {:?} left node {:?}", hello.name, state.node);
    result
}
