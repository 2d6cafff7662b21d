//! Test harness: a real bridge on `127.0.0.1:0`, real WebSocket clients, and headless Chromium
//! driven over the DevTools protocol.

pub mod chromium;
pub mod osc;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context as _, bail};
use futures_util::{SinkExt as _, StreamExt as _};
use shared::protocol::{Access, ClientHello, Message as _, PROTOCOL_VERSION};
use shared::show::{Command, ShowState};
use shared::source::SourceChoice;
use shared::{ClientMsg, Role, ServerMsg};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// A WebSocket client connection.
pub type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;

/// Held by a test that measures this process's resident memory and by one that makes a lot of
/// it (a lavapipe device, whose driver keeps tens of MiB): in the one test binary the two must
/// not overlap, or the first sees the second's memory as its own growth.
pub static PROCESS_MEMORY: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

/// The real models in ../shared/data/avatars the tests pose, as paths inside it.
pub const AVATAR_FILES: [&str; 5] = [
    "CesiumMan/CesiumMan.glb",
    "RobotExpressive/RobotExpressive.glb",
    "Cryptovoxels-VRM0/cryptovoxels.vrm",
    "VRM1-DebugRobot/debug_robot.vrm",
    "Kenney-MiniCharacter/character-female-a.glb",
];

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
    spawn_bridge_with(listen, temp_dir("bridge")).await
}

/// A demo bridge keeping its show in `data_dir` (to restart one on the same show).
/// 127.0.0.1 on a port the system chooses.
pub fn loopback() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], 0))
}

/// The teal mannequin the show tests keep as `teal.glb`.
pub fn teal_glb() -> Vec<u8> {
    shared::avatar::mannequin::mannequin_glb([0.1, 0.7, 0.7])
}

/// A bridge on loopback over the data folder `data`, `teal.glb` in its models, and a dashboard
/// connected with its operator token: the bridge, the dashboard's socket and the token.
pub async fn bridge_with_teal(data: PathBuf) -> anyhow::Result<(bridge::Bridge, Ws, String)> {
    let bridge = spawn_bridge_with(loopback(), data).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let (status, body) = upload(addr, "teal.glb", Some(&token), &teal_glb()).await?;
    anyhow::ensure!(status == 201, "teal.glb was not kept: {status} {body}");
    let (ws, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    Ok((bridge, ws, token))
}

pub async fn spawn_bridge_with(
    listen: SocketAddr,
    data_dir: PathBuf,
) -> anyhow::Result<bridge::Bridge> {
    bridge::start(config(listen, data_dir, SourceChoice::Demo { seed: 1 })).await
}

/// A bridge's configuration for the tests: `www/` of the checkout, no recording, no sensor
/// folders.
pub fn config(
    listen: SocketAddr,
    data_dir: PathBuf,
    source: SourceChoice,
) -> bridge::config::Config {
    bridge::config::Config {
        listen,
        www_dir: repo_root().join("www"),
        source: Some(source),
        start_at_s: 0.0,
        record: None,
        data_dir,
        sensors: bridge::source::SensorOptions::default(),
        allowed_hosts: Vec::new(),
        // Never multicast from a test: a test that uses nodes names its endpoints.
        nodes: bridge::node::link::LinkOptions::default(),
        open_stage: false,
    }
}

/// A bridge replaying the demo's crowd (six performers all the time) in a loop, from its takes
/// folder.
pub async fn spawn_crowd_bridge() -> anyhow::Result<bridge::Bridge> {
    let dir = temp_dir("crowd");
    let takes = dir.join("data").join("takes");
    std::fs::create_dir_all(&takes)?;
    bridge::take::write(
        &takes.join("crowd.take"),
        &bridge::source::demo::DemoScene::new(1).crowd_frames(900),
    )?;
    let crowd = SourceChoice::Take {
        file: "crowd.take".to_owned(),
        speed: 1.0,
        looped: true,
    };
    bridge::start(config(
        SocketAddr::from(([127, 0, 0, 1], 0)),
        dir.join("data"),
        crowd,
    ))
    .await
}

/// The test venv's Python (`target/tools/python`, made by `cargo xtask test` from
/// `tests/python/requirements.txt`) if it can import `module`; `None`, said on stderr, when it
/// cannot and the run does not require it (`KEHASTUS_REQUIRE_BROWSER=1`, as CI sets, makes it
/// an error).
pub fn venv_python(module: &str) -> anyhow::Result<Option<PathBuf>> {
    let python = repo_root().join("target/tools/python/bin/python");
    let ready = std::process::Command::new(&python)
        .args(["-c", &format!("import {module}")])
        .output()
        .is_ok_and(|o| o.status.success());
    let required = std::env::var("KEHASTUS_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    match (ready, required) {
        (true, _) => Ok(Some(python)),
        (false, true) => bail!(
            "this test must run, but {} cannot import {module} (cargo xtask test makes it)",
            python.display()
        ),
        (false, false) => {
            eprintln!("skipping: {module} is not in target/tools/python (cargo xtask test)");
            Ok(None)
        }
    }
}

/// `tests/node` if Node.js runs and each of `packages` is installed in its `node_modules`
/// (`cargo xtask test` installs them); `None`, said on stderr, when not and the run does not
/// require it (`KEHASTUS_REQUIRE_BROWSER=1` makes it an error).
pub fn node_packages(packages: &[&str]) -> anyhow::Result<Option<PathBuf>> {
    let dir = repo_root().join("tests/node");
    let installed = packages.iter().all(|package| {
        dir.join("node_modules")
            .join(package)
            .join("package.json")
            .is_file()
    });
    let node = std::process::Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let required = std::env::var("KEHASTUS_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    match (node && installed, required) {
        (true, _) => Ok(Some(dir)),
        (false, true) => bail!(
            "this test must run, but Node.js or {packages:?} in {} is missing (cargo xtask test \
             installs them)",
            dir.join("node_modules").display()
        ),
        (false, false) => {
            eprintln!(
                "skipping: Node.js or {packages:?} in tests/node is missing (cargo xtask test)"
            );
            Ok(None)
        }
    }
}

/// Runs `command` with `input` on its stdin (written from a thread, so a program that answers
/// before it has read everything cannot deadlock), and gives its stdout; an error with its
/// stderr if it fails.
pub fn run_with_input(
    command: &mut std::process::Command,
    input: Vec<u8>,
) -> anyhow::Result<Vec<u8>> {
    use std::io::Write as _;
    use std::process::Stdio;
    let mut child = command
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {command:?}"))?;
    let mut stdin = child.stdin.take().context("the child's stdin")?;
    let writer = std::thread::Builder::new()
        .name("child-stdin".to_owned())
        .spawn(move || stdin.write_all(&input))?;
    let output = child.wait_with_output()?;
    writer
        .join()
        .map_err(|_| anyhow::anyhow!("the writer panicked"))??;
    anyhow::ensure!(
        output.status.success(),
        "{command:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    Ok(output.stdout)
}

/// A new empty folder for one test's files, under the system's temporary folder.
pub fn temp_dir(label: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("kehastus-{label}-{}-{n}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    dir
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
        token: None,
    });
    ws.send(Message::Binary(msg.encode().into())).await?;
    Ok(ws)
}

/// Connects and completes the Hello exchange in the binary form.
pub async fn connect_as(addr: SocketAddr, role: Role) -> anyhow::Result<Ws> {
    Ok(connect_with_token(addr, role, None).await?.0)
}

/// Connects, says Hello with `token`, and returns what the bridge granted (and why).
pub async fn connect_with_token(
    addr: SocketAddr,
    role: Role,
    token: Option<&str>,
) -> anyhow::Result<(Ws, Access, Option<String>)> {
    let mut ws = connect(addr, "").await?;
    let ServerMsg::Hello(hello) = next_msg(&mut ws).await? else {
        bail!("the bridge's first message was not a Hello");
    };
    assert_eq!(hello.protocol_version, PROTOCOL_VERSION);
    let msg = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role,
        name: format!("test {}", role.name()),
        token: token.map(str::to_owned),
    });
    ws.send(Message::Binary(msg.encode().into())).await?;
    let ServerMsg::Access { access, note } = next_msg(&mut ws).await? else {
        bail!("the bridge did not answer Hello with Access");
    };
    Ok((ws, access, note))
}

/// Sends a command and waits for its reply (frames and other messages in between are skipped).
pub async fn command(ws: &mut Ws, id: u32, command: Command) -> anyhow::Result<Result<(), String>> {
    let msg = ClientMsg::Command { id, command };
    ws.send(Message::Binary(msg.encode().into())).await?;
    loop {
        if let ServerMsg::Reply {
            id: reply_id,
            result,
            ..
        } = next_msg(ws).await?
            && reply_id == id
        {
            return Ok(result);
        }
    }
}

/// The next show state the bridge sends whose revision is at least `min_revision`.
pub async fn next_show(ws: &mut Ws, min_revision: u64) -> anyhow::Result<ShowState> {
    loop {
        if let ServerMsg::Show(show) = next_msg(ws).await?
            && show.revision >= min_revision
        {
            return Ok(*show);
        }
    }
}

/// A minimal HTTP/1.1 request (enough for the bridge's small answers and uploads): the status
/// code and the body as text.
pub async fn http(
    method: &str,
    url: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> anyhow::Result<(u16, String)> {
    let (status, body) = http_raw(method, url, headers, body).await?;
    Ok((status, String::from_utf8_lossy(&body).into_owned()))
}

/// `GET url` with `headers`: the body's bytes, which must come with status 200.
pub async fn http_bytes(url: &str, headers: &[(&str, &str)]) -> anyhow::Result<Vec<u8>> {
    let (status, body) = http_raw("GET", url, headers, &[]).await?;
    anyhow::ensure!(
        status == 200,
        "GET {url}: {status} {}",
        String::from_utf8_lossy(&body)
    );
    Ok(body)
}

/// One HTTP/1.1 request on its own connection: the status and the body's bytes (the bridge
/// sends a length, never chunks, for these).
async fn http_raw(
    method: &str,
    url: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> anyhow::Result<(u16, Vec<u8>)> {
    use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
    let rest = url.strip_prefix("http://").unwrap_or(url);
    let (host, path) = rest.split_once('/').unwrap_or((rest, ""));
    let mut stream = TcpStream::connect(host).await?;
    let mut request = format!(
        "{method} /{path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\nContent-Length: {}\r\n",
        body.len()
    );
    for (name, value) in headers {
        request.push_str(&format!("{name}: {value}\r\n"));
    }
    request.push_str("\r\n");
    stream.write_all(request.as_bytes()).await?;
    // A server may answer (and close) before it has read a refused body: that is fine.
    stream.write_all(body).await.ok();
    let mut response = Vec::new();
    tokio::time::timeout(Duration::from_secs(30), stream.read_to_end(&mut response)).await??;
    let split = response
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .context("no end of the HTTP head")?;
    let head = String::from_utf8_lossy(&response[..split]);
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|code| code.parse().ok())
        .context("no HTTP status line")?;
    Ok((status, response[split + 4..].to_vec()))
}

/// The show as `GET /api/state` gives it.
pub async fn api_state(addr: SocketAddr) -> anyhow::Result<ShowState> {
    let (status, body) = http("GET", &format!("http://{addr}/api/state"), &[], &[]).await?;
    anyhow::ensure!(status == 200, "GET /api/state: {status} {body}");
    Ok(serde_json::from_str(&body)?)
}

/// `POST /api/models?name=…` with `token` as the bearer, if any: the status and the answer.
pub async fn upload(
    addr: SocketAddr,
    name: &str,
    token: Option<&str>,
    bytes: &[u8],
) -> anyhow::Result<(u16, String)> {
    upload_to(addr, "models", name, token, bytes).await
}

/// `POST /api/{library}?name=…` (`models`, `takes`, `sets`) with `token` as the bearer, if any:
/// the status and the answer.
pub async fn upload_to(
    addr: SocketAddr,
    library: &str,
    name: &str,
    token: Option<&str>,
    bytes: &[u8],
) -> anyhow::Result<(u16, String)> {
    let auth = token.map(|t| format!("Bearer {t}"));
    let headers: Vec<(&str, &str)> = auth.iter().map(|a| ("Authorization", a.as_str())).collect();
    let name = name.replace(' ', "%20").replace('/', "%2F");
    let url = format!("http://{addr}/api/{library}?name={name}");
    http("POST", &url, &headers, bytes).await
}
