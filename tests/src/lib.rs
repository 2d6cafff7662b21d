//! Test harness: a real bridge on `127.0.0.1:0`, real WebSocket clients, and headless Chromium
//! driven over the DevTools protocol.

pub mod chromium;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context as _, bail};
use futures_util::{SinkExt as _, StreamExt as _};
use shared::protocol::{ClientHello, Message as _, PROTOCOL_VERSION};
use shared::{ClientMsg, Role, ServerMsg};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// A WebSocket client connection.
pub type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;

/// The checkout's root folder.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default()
}

/// Where tests put what a person may want to look at (screenshots).
pub fn test_output_dir() -> PathBuf {
    let dir = repo_root().join("target").join("test-output");
    std::fs::create_dir_all(&dir).ok();
    dir
}

/// Starts a bridge on the demo source, listening on a free loopback port.
pub async fn spawn_bridge() -> anyhow::Result<bridge::Bridge> {
    spawn_bridge_at(SocketAddr::from(([127, 0, 0, 1], 0))).await
}

/// Starts a bridge on the demo source at `listen` (to restart one where the pages expect it).
pub async fn spawn_bridge_at(listen: SocketAddr) -> anyhow::Result<bridge::Bridge> {
    bridge::start(bridge::config::Config {
        listen,
        www_dir: repo_root().join("www"),
        source: bridge::config::SourceConfig::Demo { seed: 1 },
        record: None,
    })
    .await
}

/// Connects to the bridge's `/ws` (with `query`, e.g. `"?format=json"`).
pub async fn connect(addr: SocketAddr, query: &str) -> anyhow::Result<Ws> {
    let url = format!("ws://{addr}/ws{query}");
    let (ws, _) = tokio::time::timeout(
        Duration::from_secs(5),
        tokio_tungstenite::connect_async(&url),
    )
    .await
    .context("connecting timed out")??;
    Ok(ws)
}

/// Reads the next protocol message, binary or JSON; skips pings.
pub async fn next_msg(ws: &mut Ws) -> anyhow::Result<ServerMsg> {
    loop {
        let message = tokio::time::timeout(Duration::from_secs(5), ws.next())
            .await
            .context("no message within 5 s")?
            .context("the bridge closed the connection")??;
        return Ok(match message {
            Message::Binary(bytes) => ServerMsg::decode(&bytes)?,
            Message::Text(text) => ServerMsg::from_json(&text)?,
            Message::Close(frame) => bail!("closed by the bridge: {frame:?}"),
            _ => continue,
        });
    }
}

/// Connects with a tiny socket receive buffer, so that a client that stops reading fills its
/// TCP window within a second and the bridge's sends to it really block.
pub async fn connect_with_small_buffer(addr: SocketAddr, role: Role) -> anyhow::Result<Ws> {
    let socket = tokio::net::TcpSocket::new_v4()?;
    socket.set_recv_buffer_size(2048)?;
    let stream = socket.connect(addr).await?;
    let url = format!("ws://{addr}/ws");
    let (mut ws, _) = tokio_tungstenite::client_async(url, MaybeTlsStream::Plain(stream)).await?;
    let ServerMsg::Hello(_) = next_msg(&mut ws).await? else {
        bail!("the bridge's first message was not a Hello");
    };
    let msg = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role,
        name: "stalled".to_owned(),
    });
    ws.send(Message::Binary(msg.encode().into())).await?;
    Ok(ws)
}

/// Connects and completes the Hello exchange in the binary form.
pub async fn connect_as(addr: SocketAddr, role: Role) -> anyhow::Result<Ws> {
    let mut ws = connect(addr, "").await?;
    let ServerMsg::Hello(hello) = next_msg(&mut ws).await? else {
        bail!("the bridge's first message was not a Hello");
    };
    assert_eq!(hello.protocol_version, PROTOCOL_VERSION);
    let msg = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role,
        name: format!("test {}", role.name()),
    });
    ws.send(Message::Binary(msg.encode().into())).await?;
    Ok(ws)
}
