//! What the tests of the real binary share: starting it on a free loopback port and reading
//! what it prints, real WebSocket clients, its memory from `/proc`, and `/api/state`.
#![allow(
    dead_code,
    reason = "each test binary uses its own part of these helpers (`expect` would fail in the \
              binaries that happen to use them all)"
)]

use std::process::Stdio;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use futures_util::{SinkExt as _, StreamExt as _};
use shared::protocol::{ClientHello, Message as _, PROTOCOL_VERSION};
use shared::show::{Command, ShowState};
use shared::{ClientMsg, Role, ServerMsg};
use tokio::io::{AsyncBufReadExt as _, AsyncReadExt as _, AsyncWriteExt as _, BufReader};
use tokio::net::TcpStream;
use tokio::sync::mpsc;
use tokio_tungstenite::tungstenite::Message;

pub type Ws = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<TcpStream>>;

/// A bridge that has started listening: its port and operator token.
#[derive(Debug)]
pub struct Started {
    pub port: u16,
    pub token: String,
}

/// What a process running the bridge prints: each start (a process may run several bridges
/// one after another, as a script does), and a count of the log lines after it.
pub struct Output {
    starts: mpsc::Receiver<Started>,
    logged: Arc<AtomicUsize>,
}

impl Output {
    /// Reads `child`'s standard output from now on.
    pub fn read(child: &mut tokio::process::Child) -> anyhow::Result<Self> {
        let stdout = child
            .stdout
            .take()
            .ok_or_else(|| anyhow::anyhow!("the bridge's output is not piped"))?;
        let (tx, starts) = mpsc::channel(8);
        let logged = Arc::new(AtomicUsize::new(0));
        let counter = logged.clone();
        tokio::spawn(async move {
            let mut lines = BufReader::new(stdout).lines();
            let mut port = None;
            while let Ok(Some(line)) = lines.next_line().await {
                let line = line.trim();
                if let Some(rest) = line.strip_prefix("stage:    http://127.0.0.1:") {
                    port = rest.trim_end_matches('/').parse::<u16>().ok();
                } else if let Some(rest) = line.strip_prefix("operator: http://127.0.0.1:")
                    && let (Some(port), Some((_, token))) = (port.take(), rest.split_once("token="))
                {
                    tx.send(Started {
                        port,
                        token: token.to_owned(),
                    })
                    .await
                    .ok();
                } else {
                    counter.fetch_add(1, Ordering::Relaxed);
                }
            }
        });
        Ok(Self { starts, logged })
    }

    /// The next bridge to start listening (within 20 s).
    pub async fn next_start(&mut self) -> anyhow::Result<Started> {
        tokio::time::timeout(Duration::from_secs(20), self.starts.recv())
            .await
            .map_err(|_| anyhow::anyhow!("no bridge started within 20 s"))?
            .ok_or_else(|| anyhow::anyhow!("the bridge's process ended before it listened"))
    }

    /// Lines printed so far that were not addresses (the log, mostly).
    pub fn lines(&self) -> usize {
        self.logged.load(Ordering::Relaxed)
    }
}

/// The real bridge on a free loopback port, with its port, token and pid.
pub struct Bridge {
    pub child: tokio::process::Child,
    pub port: u16,
    pub pid: u32,
    pub token: String,
    pub output: Output,
    pub dir: std::path::PathBuf,
}

/// A free TCP port on `ip` (for a Zenoh endpoint, which takes no port 0 back to the caller).
pub fn free_port(ip: [u8; 4]) -> u16 {
    std::net::TcpListener::bind((std::net::Ipv4Addr::from(ip), 0))
        .and_then(|l| l.local_addr())
        .map_or(0, |a| a.port())
}

/// `kehastus node` named `name` signing with the node key `key_hex`, multicast scouting off,
/// quiet, killed with the test; the caller adds its source and endpoints.
pub fn node_command(name: &str, key_hex: &str) -> tokio::process::Command {
    let mut command = tokio::process::Command::new(env!("CARGO_BIN_EXE_kehastus"));
    command
        .args(["node", "--name", name, "--key", key_hex, "--no-scouting"])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .kill_on_drop(true);
    command
}

/// A fresh data folder for `label`.
pub fn temp_dir(label: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("kehastus-{label}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).ok();
    dir
}

/// Starts the bridge on the demo with a fresh data folder; `args` go after the options.
pub async fn start_bridge_with(label: &str, args: &[&str]) -> anyhow::Result<Bridge> {
    let command = tokio::process::Command::new(env!("CARGO_BIN_EXE_kehastus"));
    start_bridge_as(label, command, args).await
}

/// Starts the bridge as [`start_bridge_with`] does, its address space capped at
/// `address_space_bytes` (util-linux's `prlimit`): where the kernel refuses an allocation, the
/// bridge aborts, as on a show PC that runs out of memory.
pub async fn start_bridge_capped(
    label: &str,
    address_space_bytes: u64,
    args: &[&str],
) -> anyhow::Result<Bridge> {
    let mut command = tokio::process::Command::new("prlimit");
    command
        .arg(format!("--as={address_space_bytes}"))
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_kehastus"));
    start_bridge_as(label, command, args).await
}

async fn start_bridge_as(
    label: &str,
    mut command: tokio::process::Command,
    args: &[&str],
) -> anyhow::Result<Bridge> {
    let dir = temp_dir(label);
    let mut child = command
        .args(["--bind", "127.0.0.1", "--port", "0", "--data"])
        .arg(&dir)
        .args(args)
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .kill_on_drop(true)
        .spawn()?;
    let pid = child
        .id()
        .ok_or_else(|| anyhow::anyhow!("the bridge has no pid"))?;
    let mut output = Output::read(&mut child)?;
    let Started { port, token } = output.next_start().await?;
    Ok(Bridge {
        child,
        port,
        pid,
        token,
        output,
        dir,
    })
}

/// Starts the bridge on the demo with a fresh data folder.
pub async fn start_bridge(label: &str) -> anyhow::Result<Bridge> {
    start_bridge_with(label, &[]).await
}

/// The bridge process's open file descriptors.
pub fn open_descriptors(pid: u32) -> usize {
    std::fs::read_dir(format!("/proc/{pid}/fd")).map_or(0, |d| d.count())
}

/// The process's peak and current resident memory, MiB.
pub fn memory_mib(pid: u32) -> (f64, f64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
            .unwrap_or(0.0)
            / 1024.0
    };
    (field("VmHWM:"), field("VmRSS:"))
}

/// A client that says hello as `role` (with `token`, if any) from `local`, another loopback
/// address (another machine on the LAN).
pub async fn client_from(
    local: [u8; 4],
    port: u16,
    role: Role,
    token: Option<&str>,
) -> anyhow::Result<Ws> {
    let name = format!("{} from {local:?}", role.name());
    client_named(local, port, role, token, &name).await
}

/// [`client_from`], with the name it says hello with (a camera page's `?name=`).
pub async fn client_named(
    local: [u8; 4],
    port: u16,
    role: Role,
    token: Option<&str>,
    name: &str,
) -> anyhow::Result<Ws> {
    let socket = tokio::net::TcpSocket::new_v4()?;
    socket.bind(std::net::SocketAddr::from((local, 0)))?;
    let stream = socket
        .connect(std::net::SocketAddr::from(([127, 0, 0, 1], port)))
        .await?;
    let (mut ws, _) = tokio_tungstenite::client_async(
        format!("ws://127.0.0.1:{port}/ws"),
        tokio_tungstenite::MaybeTlsStream::Plain(stream),
    )
    .await?;
    let hello = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role,
        name: name.to_owned(),
        token: token.map(str::to_owned),
    });
    ws.send(Message::Binary(hello.encode().into())).await?;
    Ok(ws)
}

/// A watcher from another machine.
pub async fn watcher_from(local: [u8; 4], port: u16) -> anyhow::Result<Ws> {
    client_from(local, port, Role::Preview, None).await
}

/// A watcher on 127.0.0.1.
pub async fn watcher(port: u16) -> anyhow::Result<Ws> {
    watcher_from([127, 0, 0, 1], port).await
}

/// Sends a command as an operator and waits for its reply (skipping frames and states).
pub async fn command(ws: &mut Ws, id: u32, command: Command) -> anyhow::Result<Result<(), String>> {
    let msg = ClientMsg::Command { id, command };
    ws.send(Message::Binary(msg.encode().into())).await?;
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let message = tokio::time::timeout(left, ws.next())
            .await
            .map_err(|_| anyhow::anyhow!("no reply to command {id}"))?;
        let Some(Ok(Message::Binary(bytes))) = message else {
            anyhow::ensure!(message.is_some(), "the connection closed before the reply");
            continue;
        };
        if let Ok(ServerMsg::Reply {
            id: got, result, ..
        }) = ServerMsg::decode(&bytes)
            && got == id
        {
            return Ok(result);
        }
    }
}

/// Counts the frames a watcher gets while `attack` runs, per second; returns the lowest rate.
pub async fn lowest_rate_during(ws: &mut Ws, attack: impl Future<Output = ()>) -> f64 {
    tokio::pin!(attack);
    let mut done = false;
    let mut rates = Vec::new();
    let mut window = Instant::now();
    let mut frames = 0u32;
    let deadline = Instant::now() + Duration::from_secs(60);
    // At least three seconds, and until the attack is over.
    while (!done || rates.len() < 3) && Instant::now() < deadline {
        tokio::select! {
            () = &mut attack, if !done => done = true,
            message = ws.next() => {
                if let Some(Ok(Message::Binary(bytes))) = message
                    && let Ok(ServerMsg::Frame(_)) = ServerMsg::decode(&bytes)
                {
                    frames += 1;
                }
            }
        }
        if window.elapsed() >= Duration::from_secs(1) {
            rates.push(f64::from(frames) / window.elapsed().as_secs_f64());
            frames = 0;
            window = Instant::now();
        }
    }
    rates.into_iter().fold(f64::MAX, f64::min)
}

/// A `GET` on 127.0.0.1: the status code and the body.
pub async fn http_get(port: u16, path: &str) -> anyhow::Result<(u16, String)> {
    let head = format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    http(port, &head, &[], Duration::from_secs(10)).await
}

/// One HTTP/1.1 request on 127.0.0.1 (`head` ends in a blank line and closes the connection),
/// answered within `timeout`: the status code and the body.
pub async fn http(
    port: u16,
    head: &str,
    body: &[u8],
    timeout: Duration,
) -> anyhow::Result<(u16, String)> {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).await?;
    stream.write_all(head.as_bytes()).await?;
    stream.write_all(body).await?;
    let mut response = Vec::new();
    tokio::time::timeout(timeout, stream.read_to_end(&mut response)).await??;
    let text = String::from_utf8_lossy(&response).into_owned();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|code| code.parse().ok())
        .unwrap_or(0);
    let body = text
        .split_once("\r\n\r\n")
        .map(|(_, body)| body.to_owned())
        .unwrap_or_default();
    Ok((status, body))
}

/// The show as `/api/state` serves it.
pub async fn api_state(port: u16) -> anyhow::Result<ShowState> {
    let (status, body) = http_get(port, "/api/state").await?;
    anyhow::ensure!(status == 200, "/api/state answered {status}: {body}");
    Ok(serde_json::from_str(&body)?)
}
