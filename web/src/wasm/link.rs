//! The page's link to the bridge: connect, say Hello (with the operator token, if the page has
//! one), decode frames, the show and replies, send commands, and reconnect by itself with
//! backoff when the bridge goes away.

use shared::protocol::{
    Access, BridgeStatus, ClientHello, ClientMsg, ClientStats, Message as _, PROTOCOL_VERSION,
};
use shared::show::{Command, ShowState};
use shared::{Role, ServerMsg, StageFrame};

use crate::operator::LinkStatus;
use crate::reconnect::Backoff;

use super::page;

/// A self-healing connection to the bridge.
pub struct Link {
    url: String,
    role: Role,
    name: String,
    token: Option<String>,
    socket: Option<(ewebsock::WsSender, ewebsock::WsReceiver)>,
    wake_up: Option<std::sync::Arc<dyn Fn() + Send + Sync>>,
    backoff: Backoff,
    /// The link's state, for the page to show.
    pub status: LinkStatus,
    /// The bridge's version, once it said Hello.
    pub bridge_version: Option<String>,
    /// The newest frame.
    pub latest: Option<StageFrame>,
    /// Frames received since the page loaded.
    pub frames_received: u64,
    /// Frames received since the bridge last said Hello: 0 while a (re)connected bridge has not
    /// sent a frame yet, so `latest` may still be the lost bridge's last one.
    pub frames_since_connect: u64,
    /// Times the link was lost and attempted again.
    pub reconnects: u32,
    /// What the bridge lets this page do, and why not more.
    pub access: Option<(Access, Option<String>)>,
    /// The show, as the bridge last sent it.
    pub show: Option<ShowState>,
    /// The bridge's status (dashboards only).
    pub bridge_status: Option<BridgeStatus>,
    /// Replies not yet read by the page: command id and result.
    pub replies: Vec<(u32, Result<(), String>, Option<shared::said::Said>)>,
    next_command_id: u32,
    /// The bridge's clock against this page's `performance.now()` (from [`Link::send_ping`]).
    pub clock: shared::clock::ClockSync,
}

impl Link {
    /// A link that connects on the first [`Link::poll`]. `wake_up` is called when a message
    /// arrives (egui uses it to repaint).
    pub fn new(
        role: Role,
        name: String,
        token: Option<String>,
        wake_up: Option<std::sync::Arc<dyn Fn() + Send + Sync>>,
    ) -> Self {
        Self {
            url: page::bridge_ws_url(),
            role,
            name,
            token,
            socket: None,
            wake_up,
            backoff: Backoff::default(),
            status: LinkStatus::Connecting,
            bridge_version: None,
            latest: None,
            frames_received: 0,
            frames_since_connect: 0,
            reconnects: 0,
            access: None,
            show: None,
            bridge_status: None,
            replies: Vec::new(),
            next_command_id: 1,
            clock: shared::clock::ClockSync::default(),
        }
    }

    /// Asks the bridge for its clock, if connected; the answer goes into [`Link::clock`].
    pub fn send_ping(&mut self) {
        if self.status != LinkStatus::Connected {
            return;
        }
        if let Some((sender, _)) = self.socket.as_mut() {
            let sent_micros = page_micros();
            sender.send(ewebsock::WsMessage::Binary(
                ClientMsg::Ping { sent_micros }.encode(),
            ));
        }
    }

    /// The bridge's status, while connected.
    pub fn status_report(&self) -> Option<BridgeStatus> {
        self.bridge_status
            .clone()
            .filter(|_| self.status == LinkStatus::Connected)
    }

    /// Sends a command; its reply will be in [`Link::replies`] under the returned id. `None`
    /// when not connected (the command is not queued: the operator sees the link is down).
    pub fn send_command(&mut self, command: Command) -> Option<u32> {
        if self.status != LinkStatus::Connected {
            return None;
        }
        let (sender, _) = self.socket.as_mut()?;
        let id = self.next_command_id;
        self.next_command_id = self.next_command_id.wrapping_add(1);
        sender.send(ewebsock::WsMessage::Binary(
            ClientMsg::Command { id, command }.encode(),
        ));
        Some(id)
    }

    /// Handles everything that arrived; returns whether a new frame came.
    pub fn poll(&mut self, now_ms: f64) -> bool {
        if self.socket.is_none() && self.backoff.should_attempt(now_ms) {
            self.connect(now_ms);
        }
        let mut new_frame = false;
        let mut lost: Option<String> = None;
        if let Some((sender, receiver)) = self.socket.as_mut() {
            while let Some(event) = receiver.try_recv() {
                match event {
                    ewebsock::WsEvent::Opened => {
                        let hello = ClientMsg::Hello(ClientHello {
                            protocol_version: PROTOCOL_VERSION,
                            role: self.role,
                            name: self.name.clone(),
                            token: self.token.clone(),
                        });
                        sender.send(ewebsock::WsMessage::Binary(hello.encode()));
                    }
                    ewebsock::WsEvent::Message(ewebsock::WsMessage::Binary(bytes)) => {
                        match ServerMsg::decode(&bytes) {
                            Ok(ServerMsg::Hello(hello)) => {
                                self.bridge_version = Some(hello.bridge_version);
                                self.status = LinkStatus::Connected;
                                self.frames_since_connect = 0;
                                self.backoff.succeeded();
                            }
                            Ok(ServerMsg::Frame(frame)) => {
                                self.latest = Some(frame);
                                self.frames_received += 1;
                                self.frames_since_connect += 1;
                                new_frame = true;
                            }
                            Ok(ServerMsg::Access { access, note }) => {
                                if let Some(note) = &note {
                                    log::warn!("{note}");
                                }
                                self.access = Some((access, note));
                            }
                            Ok(ServerMsg::Show(show)) => self.show = Some(*show),
                            Ok(ServerMsg::Status(status)) => self.bridge_status = Some(status),
                            Ok(ServerMsg::Reply { id, result, said }) => {
                                // Bounded: a page that never reads its replies keeps the last 32.
                                if self.replies.len() >= 32 {
                                    let _oldest = self.replies.remove(0);
                                }
                                self.replies.push((id, result, said));
                            }
                            Ok(ServerMsg::Pong {
                                sent_micros,
                                bridge_micros,
                            }) => self.clock.sample(sent_micros, bridge_micros, page_micros()),
                            Ok(ServerMsg::Refused { reason }) => {
                                log::error!("the bridge refused this page: {reason}");
                                self.status = LinkStatus::Refused { reason };
                            }
                            Err(err) => log::warn!("ignored a message from the bridge: {err}"),
                        }
                    }
                    ewebsock::WsEvent::Message(_) => {}
                    ewebsock::WsEvent::Error(reason) => lost = Some(reason),
                    ewebsock::WsEvent::Closed => lost = Some("connection closed".to_owned()),
                }
                if lost.is_some() {
                    break;
                }
            }
        }
        if let Some(reason) = lost {
            self.lose(reason, now_ms);
        }
        new_frame
    }

    /// Sends a camera's picture, if connected (a picture is never queued: the next one is
    /// newer). Whether it went.
    pub fn send_camera(&mut self, pose: shared::camera::CameraPose) -> bool {
        if self.status != LinkStatus::Connected {
            return false;
        }
        let Some((sender, _)) = self.socket.as_mut() else {
            return false;
        };
        sender.send(ewebsock::WsMessage::Binary(
            ClientMsg::Camera(pose).encode(),
        ));
        true
    }

    /// Sends health figures, if connected.
    pub fn send_stats(&mut self, stats: ClientStats) {
        if self.status != LinkStatus::Connected {
            return;
        }
        if let Some((sender, _)) = self.socket.as_mut() {
            sender.send(ewebsock::WsMessage::Binary(
                ClientMsg::Stats(stats).encode(),
            ));
        }
    }

    fn connect(&mut self, now_ms: f64) {
        let options = ewebsock::Options::default();
        let result = match self.wake_up.clone() {
            Some(wake_up) => ewebsock::connect_with_wakeup(&self.url, options, move || wake_up()),
            None => ewebsock::connect(&self.url, options),
        };
        match result {
            Ok(socket) => self.socket = Some(socket),
            Err(reason) => self.lose(reason, now_ms),
        }
    }

    fn lose(&mut self, reason: String, now_ms: f64) {
        if self.socket.take().is_some() || !matches!(self.status, LinkStatus::Lost { .. }) {
            log::warn!("lost the bridge ({reason}); reconnecting");
        }
        if !matches!(self.status, LinkStatus::Refused { .. }) {
            self.status = LinkStatus::Lost { reason };
        }
        self.reconnects += 1;
        self.backoff.failed(now_ms);
    }
}

/// This page's clock for [`shared::clock::ClockSync`]: `performance.now()`, microseconds.
pub fn page_micros() -> u64 {
    let micros = page::now_ms() * 1000.0;
    if micros.is_finite() && micros > 0.0 {
        micros as u64
    } else {
        0
    }
}
