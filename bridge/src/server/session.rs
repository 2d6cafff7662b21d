//! `/ws`: a client's session. The Hello handshake (a wrong version or no Hello is refused with
//! a reason), the access its token gives (control or watch), then the stream: the fan-out
//! writes the frames and this session's own messages (the show, the status for dashboards,
//! replies, pongs), while the session reads the client (stats, pings, commands, camera
//! pictures). Bad input changes nothing and is logged at a bounded rate.

use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use axum::extract::{ConnectInfo, Query, Request, State};
use axum::response::Response;
use futures_util::StreamExt as _;
use serde::Deserialize;
use shared::protocol::{
    Access, ClientHello, ClientMsg, Message as _, PROTOCOL_VERSION, ServerHello,
};
use shared::show::CommandError;
use shared::{Role, ServerMsg};

use super::AppState;
use crate::door::Trust;
use crate::fanout::socket::ClientIo;
use crate::fanout::{ClientLink, Format, wire};
use crate::rate_log::{RateLimited, suppressed_note};
use tokio_tungstenite::WebSocketStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::protocol::{Role as WsRole, WebSocketConfig};

/// Log lines clients can cause: a few every ten seconds each.
static IGNORED_MESSAGES: RateLimited = RateLimited::new(Duration::from_secs(10), 5);
static REFUSED_CLIENTS: RateLimited = RateLimited::new(Duration::from_secs(10), 5);
static REFUSED_COMMANDS: RateLimited = RateLimited::new(Duration::from_secs(10), 20);
static COMINGS_AND_GOINGS: RateLimited = RateLimited::new(Duration::from_secs(10), 20);

/// How long a client may take to say Hello.
const HELLO_TIMEOUT: Duration = Duration::from_secs(5);
/// No client message is anywhere near this; larger ones are refused by the socket.
const MAX_CLIENT_MESSAGE_BYTES: usize = 64 * 1024;
/// How often dashboards get the bridge's status.
const STATUS_EVERY: Duration = Duration::from_secs(1);
/// What a client with a wrong token is told.
const WRONG_TOKEN: &str = "the operator token is wrong: this client can watch but not change \
    anything. Open the operator address the bridge printed (it ends in ?token=…)";

/// A stage page that has streamed this long is one of the show's: its address may use the
/// door's reserve when it reconnects.
const STAGE_TRUSTED_AFTER: Duration = Duration::from_secs(10);

/// The WebSocket close code for a protocol error.
const CLOSE_PROTOCOL: u16 = 1002;

/// A session's WebSocket read buffer.
const READ_BUFFER_BYTES: usize = 4 * 1024;

/// Pings answered at most this often per client.
const PONG_EVERY: Duration = Duration::from_millis(200);
/// A picture older than this on arrival says the page's clock estimate is wrong, not its age.
const MAX_PICTURE_AGE_MS: f32 = 10_000.0;

/// How old a picture taken at `taken_micros` (the bridge's clock, as the page reckons it; 0:
/// not known) is at `now_micros`, milliseconds; `None` when unknown or not believable.
fn picture_age(taken_micros: u64, now_micros: u64) -> Option<f32> {
    if taken_micros == 0 {
        return None;
    }
    // Within half a round trip a picture may seem to come from a moment ahead.
    let age_ms = (now_micros as f64 - taken_micros as f64) / 1000.0;
    let age_ms = age_ms as f32;
    (-50.0..=MAX_PICTURE_AGE_MS)
        .contains(&age_ms)
        .then_some(age_ms.max(0.0))
}

#[derive(Debug, Deserialize)]
pub(super) struct WsQuery {
    #[serde(default)]
    format: Format,
}

pub(super) async fn ws_upgrade(
    Query(query): Query<WsQuery>,
    State(state): State<AppState>,
    ConnectInfo(peer): ConnectInfo<SocketAddr>,
    mut request: Request,
) -> Response {
    let (response, on_upgrade) = match super::upgrade::accept(&mut request) {
        Ok(accepted) => accepted,
        Err(refusal) => return refusal,
    };
    tokio::spawn(async move {
        let result = async {
            let upgraded = super::upgrade::socket(on_upgrade).await?;
            let (link, gone) = state.fanout.adopt(upgraded.stream, upgraded.place).await?;
            // A frame is refused as soon as its header says it is too long, before anything
            // is kept. The read buffer is small: clients send small messages, and a longer one
            // is read in several chunks.
            let config = WebSocketConfig::default()
                .max_message_size(Some(MAX_CLIENT_MESSAGE_BYTES))
                .max_frame_size(Some(MAX_CLIENT_MESSAGE_BYTES))
                .read_buffer_size(READ_BUFFER_BYTES);
            let incoming = WebSocketStream::from_partially_read(
                link.io(),
                upgraded.read_ahead.to_vec(),
                WsRole::Server,
                Some(config),
            )
            .await;
            let session = Session {
                incoming,
                link,
                gone,
                format: query.format,
                peer,
            };
            session.run(&state).await
        };
        if let Err(reason) = result.await {
            tracing::debug!("client session ended: {reason}");
        }
    });
    response
}

/// A client's data message: the binary form or JSON text.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Data<'a> {
    Binary(&'a [u8]),
    Text(&'a str),
}

/// The protocol message in a client's data message.
pub(crate) fn decode_data(data: Data<'_>) -> Result<ClientMsg, String> {
    match data {
        Data::Binary(bytes) => ClientMsg::decode(bytes).map_err(|e| e.to_string()),
        Data::Text(text) => ClientMsg::from_json(text).map_err(|e| e.to_string()),
    }
}

/// A client's message, if it is one of the protocol's (pings, pongs and closes are the socket's).
fn decode(message: &Message) -> Option<Result<ClientMsg, String>> {
    match message {
        Message::Binary(bytes) => Some(decode_data(Data::Binary(bytes))),
        Message::Text(text) => Some(decode_data(Data::Text(text))),
        Message::Ping(_) | Message::Pong(_) | Message::Close(_) | Message::Frame(_) => None,
    }
}

struct Session {
    /// What the client sends (the library answers its pings and close through the link).
    incoming: WebSocketStream<ClientIo>,
    /// Where everything for the client goes.
    link: ClientLink,
    /// Why the fan-out let the client go.
    gone: tokio::sync::oneshot::Receiver<String>,
    format: Format,
    /// Where the client is.
    peer: SocketAddr,
}

impl Session {
    fn message(&self, msg: &ServerMsg) -> bytes::Bytes {
        self.format.message(msg)
    }

    fn send(&self, framed: bytes::Bytes) -> Result<(), String> {
        self.link.send(framed)
    }

    /// Tells the client why it is refused, closes, and gives the reason back for the caller's
    /// `Err`.
    fn refuse(&self, reason: String) -> String {
        if let Some(suppressed) = REFUSED_CLIENTS.allow() {
            tracing::info!("refusing a client: {reason}{}", suppressed_note(suppressed));
        }
        let refused = self.message(&ServerMsg::Refused {
            reason: reason.clone(),
        });
        self.send(refused).ok();
        // The fan-out writes what waits before it closes the socket.
        self.send(wire::close(CLOSE_PROTOCOL, &reason)).ok();
        reason
    }

    async fn hello(&mut self, state: &AppState) -> Result<ClientHello, String> {
        let hello = self.message(&ServerMsg::Hello(ServerHello {
            protocol_version: PROTOCOL_VERSION,
            bridge_version: env!("CARGO_PKG_VERSION").to_owned(),
            frame_rate_hz: state.frame_rate_hz(),
        }));
        self.send(hello)?;
        let deadline = Instant::now() + HELLO_TIMEOUT;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let incoming = match tokio::time::timeout(left, self.incoming.next()).await {
                Err(_) => return Err(self.refuse("no Hello within 5 s".to_owned())),
                Ok(None | Some(Err(_))) => return Err("closed before Hello".to_owned()),
                Ok(Some(Ok(message))) => message,
            };
            match decode(&incoming) {
                None => continue,
                Some(Ok(ClientMsg::Hello(hello))) if hello.protocol_version == PROTOCOL_VERSION => {
                    return Ok(hello);
                }
                Some(Ok(ClientMsg::Hello(hello))) => {
                    let reason = format!(
                        "protocol version {} is not supported (this bridge speaks version {PROTOCOL_VERSION})",
                        hello.protocol_version
                    );
                    return Err(self.refuse(reason));
                }
                Some(Ok(_)) => {
                    let reason = "the first message must be a Hello".to_owned();
                    return Err(self.refuse(reason));
                }
                Some(Err(reason)) => {
                    return Err(self.refuse(reason));
                }
            }
        }
    }

    async fn run(mut self, state: &AppState) -> Result<(), String> {
        let hello = self.hello(state).await?;
        let (access, note) = match &hello.token {
            Some(token) if state.show.token_matches(token) => (Access::Control, None),
            Some(_) => (Access::Watch, Some(WRONG_TOKEN.to_owned())),
            None if hello.role == Role::Operator => (
                Access::Watch,
                Some(
                    "no operator token: this dashboard can watch but not change anything. \
                     Open the operator address the bridge printed (it ends in ?token=…)"
                        .to_owned(),
                ),
            ),
            None if hello.role == Role::Camera => (
                Access::Watch,
                Some(
                    "no operator token: this camera's pictures are not used. Open the camera \
                     page from the operator address (it ends in ?token=…)"
                        .to_owned(),
                ),
            ),
            None => (Access::Watch, None),
        };
        // A camera with the token feeds the show, six at most.
        let (access, note, camera) = if hello.role == Role::Camera && access == Access::Control {
            match state.cameras.connect(&hello.name) {
                Ok(camera) => (access, note, Some(camera)),
                Err(full) => (
                    Access::Watch,
                    Some(format!("this camera's pictures are not used: {full}")),
                    None,
                ),
            }
        } else {
            (access, note, None)
        };
        if access == Access::Control {
            state.trusted.trust(self.peer.ip(), Trust::Token);
        }
        let welcome = self.message(&ServerMsg::Access { access, note });
        self.send(welcome)?;
        let id = state.clients.add(hello.role, hello.name.clone(), access);
        if let Some(suppressed) = COMINGS_AND_GOINGS.allow() {
            tracing::info!(
                "client {id} connected: {} {:?}, may {}{}",
                hello.role.name(),
                hello.name,
                if access == Access::Control {
                    "control"
                } else {
                    "watch"
                },
                suppressed_note(suppressed)
            );
        }
        let result = self.stream(state, id, hello.role, access, camera).await;
        if let Some(camera) = camera {
            state.cameras.disconnect(camera);
        }
        state.clients.remove(id);
        if let Some(suppressed) = COMINGS_AND_GOINGS.allow() {
            tracing::info!("client {id} left{}", suppressed_note(suppressed));
        }
        result
    }

    /// After the handshake: the fan-out sends the frames; this task reads the client and
    /// writes its own messages (show, status, replies) into the same socket.
    async fn stream(
        mut self,
        state: &AppState,
        id: u64,
        role: Role,
        access: Access,
        camera: Option<u64>,
    ) -> Result<(), String> {
        let format = self.format;
        let message = |msg: &ServerMsg| format.message(msg);
        let link = &self.link;
        link.stream(id, format).await?;
        let reader = &mut self.incoming;
        let gone = &mut self.gone;
        let mut show = state.show.subscribe();
        show.mark_changed(); // The show as it is now.
        let peer = self.peer.ip();
        let stage_trusted = tokio::time::sleep(STAGE_TRUSTED_AFTER);
        tokio::pin!(stage_trusted);
        let mut stage_pending = role == Role::Stage;
        let mut status = tokio::time::interval(STATUS_EVERY);
        status.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut shutdown = state.shutdown.clone();
        // A camera's newest picture's age on arrival, for its figures on the dashboard.
        let mut picture_age_ms: Option<f32> = None;
        let mut last_pong: Option<Instant> = None;
        let refusals_logged = RateLimited::new(Duration::from_secs(10), 5);
        loop {
            tokio::select! {
                reason = &mut *gone => {
                    return Err(reason.unwrap_or_else(|_| "the bridge is shutting down".to_owned()));
                }
                // The fan-out says goodbye to every client.
                _ = shutdown.changed() => return Ok(()),
                () = &mut stage_trusted, if stage_pending => {
                    stage_pending = false;
                    state.trusted.trust(peer, Trust::Stage);
                }
                changed = show.changed() => {
                    if changed.is_err() {
                        return Ok(());
                    }
                    let current = show.borrow_and_update().clone();
                    link.send(message(&ServerMsg::Show(Box::new(current.as_ref().clone()))))?;
                }
                _ = status.tick(), if role == Role::Operator => {
                    link.send(message(&ServerMsg::Status(state.status_for(access))))?;
                }
                incoming = reader.next() => {
                    let received = match incoming {
                        None | Some(Err(_)) => return Ok(()),
                        Some(Ok(Message::Close(_))) => {
                            // The library's answer goes into the outbox; the fan-out writes
                            // it, then closes the socket.
                            futures_util::SinkExt::flush(reader).await.ok();
                            return Ok(());
                        }
                        Some(Ok(received)) => received,
                    };
                    match decode(&received) {
                        Some(Ok(ClientMsg::Stats(mut stats))) => {
                            // A camera's "newest frame age" is how old its newest picture was
                            // when it reached the bridge (the bridge's clock says; the page
                            // cannot know).
                            if let Some(age_ms) = picture_age_ms {
                                stats.newest_frame_age_ms = age_ms;
                            }
                            // A page's clock can be off; a figure no stage could measure is
                            // dropped rather than shown.
                            stats.sensor_to_screen_ms = stats
                                .sensor_to_screen_ms
                                .filter(|ms| ms.is_finite() && (-1000.0..=60_000.0).contains(ms));
                            // So is an output name no page could have been given.
                            stats.output = stats.output.filter(|name| {
                                shared::names::validate_output_name(name).is_ok()
                            });
                            state.clients.update(id, Some(stats), link.skipped.load(Ordering::Relaxed));
                        }
                        // Bounded: about five answers a second; more pings are dropped.
                        Some(Ok(ClientMsg::Ping { sent_micros }))
                            if last_pong.is_none_or(|at| at.elapsed() >= PONG_EVERY) =>
                        {
                            last_pong = Some(Instant::now());
                            let pong = message(&ServerMsg::Pong {
                                sent_micros,
                                bridge_micros: crate::time::unix_time_micros(),
                            });
                            link.send(pong)?;
                        }
                        Some(Ok(ClientMsg::Ping { .. })) => {}
                        Some(Ok(ClientMsg::Command { id: command_id, command })) => {
                            let result = if access == Access::Control {
                                state.show.command(command).await
                            } else {
                                Err(CommandError::NotAllowed(shared::said!(
                                    "bridge-without-token"
                                )))
                            };
                            if let Err(err) = &result {
                                state.commands_refused.fetch_add(1, Ordering::Relaxed);
                                // At a bounded rate per client and in all: a client without
                                // the token sending thousands a second writes a few lines.
                                if let Some(mine) = refusals_logged.allow()
                                    && let Some(all) = REFUSED_COMMANDS.allow()
                                {
                                    tracing::info!(
                                        "client {id}: command refused: {err}{}",
                                        suppressed_note(mine.max(all))
                                    );
                                }
                            }
                            let said = result.as_ref().err().map(CommandError::said);
                            let reply = message(&ServerMsg::Reply {
                                id: command_id,
                                result: result.map_err(|e| e.to_string()),
                                said,
                            });
                            link.send(reply)?;
                        }
                        Some(Ok(ClientMsg::Hello(_))) => {
                            tracing::debug!("client {id} said Hello twice; ignored");
                        }
                        Some(Ok(ClientMsg::Camera(pose))) => match camera {
                            Some(camera) => {
                                picture_age_ms = picture_age(pose.t_micros, crate::time::unix_time_micros());
                                state.cameras.publish(camera, pose);
                            }
                            None => {
                                if let Some(suppressed) = IGNORED_MESSAGES.allow() {
                                    tracing::warn!(
                                        "client {id} sent a camera picture, ignored: it is not a \
                                         camera with the operator token{}",
                                        suppressed_note(suppressed)
                                    );
                                }
                            }
                        },
                        Some(Err(reason)) => {
                            // Bad input changes nothing; the client keeps its stream, and a
                            // flood of it does not flood the log.
                            if let Some(suppressed) = IGNORED_MESSAGES.allow() {
                                tracing::warn!(
                                    "client {id} sent a message that was ignored: {reason}{}",
                                    suppressed_note(suppressed)
                                );
                            }
                        }
                        None => {}
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_picture_age_is_believed_only_within_reason() {
        let now = 1_797_000_000_000_000;
        assert_eq!(
            picture_age(0, now),
            None,
            "the page does not know the clock yet"
        );
        assert_eq!(picture_age(now - 80_000, now), Some(80.0));
        assert_eq!(
            picture_age(now + 20_000, now),
            Some(0.0),
            "within a round trip"
        );
        assert_eq!(picture_age(now + 200_000, now), None, "from the future");
        assert_eq!(picture_age(now - 60_000_000, now), None, "a minute old");
    }
}
