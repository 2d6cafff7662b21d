//! Fan-out: the bridge streaming six performers at 30 frames/s to many clients, against the
//! peer a user would pick instead in the same run: a Node.js relay on the `ws` package (npm,
//! installed by this bench into `target/bench-node`) broadcasting the same frames, recorded from
//! the bridge. The same clients (tokio-tungstenite, in this process) read both.
//!
//! Figures per server and client count: the server process's CPU per client-frame (the sum of
//! its threads' time on a CPU, `/proc/PID/task/*/schedstat`, in nanoseconds), whole and net of
//! what the server spends with no client (the bridge runs its pipeline, the relay reads its
//! feed: measured first, as long), the spread of one frame's arrival across the clients (p50,
//! p99), frames skipped per client, resident memory and its growth; then the count nearest 64
//! again with one more client that never reads. `cargo bench -p integration_tests --bench
//! fanout` (`-- 16 64` for other client counts). With `KEHASTUS_FANOUT_BEFORE=PATH`, the path
//! of this bench built from another commit, that commit's bridge is measured beside, in the
//! same run.
#![allow(
    clippy::too_many_lines,
    reason = "a bench is one run, measured step after step"
)]

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use futures_util::StreamExt as _;
use integration_tests::{Ws, connect_as, repo_root, spawn_crowd_bridge};
use shared::protocol::Message as _;
use shared::{Role, ServerMsg};
use tokio::io::{AsyncBufReadExt as _, BufReader};
use tokio::process::{Child, Command};
use tokio_tungstenite::tungstenite::Message;

/// Seconds of each measurement, after the clients settle.
const MEASURE_S: u64 = 10;
/// The `ws` release the relay uses.
const WS_VERSION: &str = "8.18.3";

const RELAY_JS: &str = r#"
const { WebSocketServer } = require('ws');
const wss = new WebSocketServer({ host: '127.0.0.1', port: 0 });
wss.on('listening', () => console.log('PORT ' + wss.address().port));
wss.on('connection', (socket, request) => {
  if (request.url === '/feed') {
    socket.on('message', (data) => {
      for (const client of wss.clients) {
        if (client !== socket && client.readyState === 1) client.send(data);
      }
    });
  }
});
"#;

/// The server's CPU time so far (user + system: its threads' time on a CPU, in nanoseconds,
/// from `/proc/PID/task/*/schedstat`; `/proc/PID/stat` counts in 10 ms ticks), and its resident
/// memory, MiB.
fn cpu_and_memory(pid: u32) -> anyhow::Result<(Duration, f64)> {
    let mut on_cpu_ns = 0u64;
    for task in std::fs::read_dir(format!("/proc/{pid}/task"))? {
        // A thread that ended between the listing and the read counts nothing.
        let Ok(stat) = std::fs::read_to_string(task?.path().join("schedstat")) else {
            continue;
        };
        on_cpu_ns += stat
            .split_whitespace()
            .next()
            .ok_or_else(|| anyhow::anyhow!("odd schedstat"))?
            .parse::<u64>()?;
    }
    let status = std::fs::read_to_string(format!("/proc/{pid}/status"))?;
    let rss_kib: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0);
    Ok((Duration::from_nanos(on_cpu_ns), rss_kib / 1024.0))
}

/// What the server spends with no client, CPU seconds per second.
async fn idle_cpu(pid: u32) -> anyhow::Result<f64> {
    let (before, _) = cpu_and_memory(pid)?;
    tokio::time::sleep(Duration::from_secs(MEASURE_S)).await;
    let (after, _) = cpu_and_memory(pid)?;
    Ok(after.saturating_sub(before).as_secs_f64() / MEASURE_S as f64)
}

struct Figures {
    server: String,
    clients: usize,
    /// Whether one more client connected and never read.
    stalled: bool,
    cpu_us_per_client_frame: f64,
    /// The same, net of what the server spends with no client.
    net_us_per_client_frame: f64,
    cpu_percent: f64,
    spread_p50_ms: f64,
    spread_p99_ms: f64,
    skipped_per_client: f64,
    rss_mib: f64,
    /// How much the resident memory grew over the measurement.
    rss_growth_mib: f64,
}

/// Connects `n` clients to `url` (`hello`: as the bridge's previews), reads for
/// [`MEASURE_S`] seconds and returns the figures with the server's CPU over that time. With
/// `stalled`, one more client connects first and never reads (its receive buffer small, so the
/// server's writes to it back up at once).
async fn measure(
    server: &str,
    (pid, idle_cpu_per_s): (u32, f64),
    n: usize,
    stalled: bool,
    connect: impl AsyncFn(usize, bool) -> anyhow::Result<Ws>,
) -> anyhow::Result<Figures> {
    let stalled_client = if stalled {
        Some(connect(n, true).await?)
    } else {
        None
    };
    let mut clients = Vec::with_capacity(n);
    for index in 0..n {
        clients.push(connect(index, false).await?);
    }
    // Settle: a second of frames, read and dropped.
    let started = Instant::now();
    let mut tasks = Vec::new();
    for mut ws in clients {
        tasks.push(tokio::spawn(async move {
            let mut arrivals: Vec<(u64, Instant)> = Vec::new();
            let until = started + Duration::from_secs(1 + MEASURE_S);
            while let Ok(Some(Ok(message))) = tokio::time::timeout_at(until.into(), ws.next()).await
            {
                let now = Instant::now();
                if now < started + Duration::from_secs(1) {
                    continue;
                }
                if let Message::Binary(bytes) = message
                    && let Ok(ServerMsg::Frame(frame)) = ServerMsg::decode(&bytes)
                {
                    arrivals.push((frame.seq, now));
                }
            }
            arrivals
        }));
    }
    tokio::time::sleep_until((started + Duration::from_secs(1)).into()).await;
    let (cpu_before, rss_before_mib) = cpu_and_memory(pid)?;
    tokio::time::sleep(Duration::from_secs(MEASURE_S)).await;
    let (cpu_after, rss_mib) = cpu_and_memory(pid)?;
    drop(stalled_client);
    let mut per_frame: BTreeMap<u64, (Instant, Instant, usize)> = BTreeMap::new();
    let mut received = 0usize;
    let mut skipped = 0u64;
    for task in tasks {
        let arrivals = task.await?;
        received += arrivals.len();
        for pair in arrivals.windows(2) {
            skipped += pair[1].0.saturating_sub(pair[0].0).saturating_sub(1);
        }
        for (seq, at) in arrivals {
            let entry = per_frame.entry(seq).or_insert((at, at, 0));
            entry.0 = entry.0.min(at);
            entry.1 = entry.1.max(at);
            entry.2 += 1;
        }
    }
    // Spread over frames every client got.
    let mut spreads: Vec<f64> = per_frame
        .values()
        .filter(|(_, _, count)| *count == n)
        .map(|(first, last, _)| last.duration_since(*first).as_secs_f64() * 1000.0)
        .collect();
    spreads.sort_by(f64::total_cmp);
    let at = |p: f64| {
        spreads
            .get(((spreads.len().max(1) - 1) as f64 * p).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let cpu = cpu_after.saturating_sub(cpu_before).as_secs_f64();
    let net = (cpu - idle_cpu_per_s * MEASURE_S as f64).max(0.0);
    Ok(Figures {
        server: server.to_owned(),
        clients: n,
        stalled,
        cpu_us_per_client_frame: cpu * 1e6 / received.max(1) as f64,
        net_us_per_client_frame: net * 1e6 / received.max(1) as f64,
        cpu_percent: cpu * 100.0 / MEASURE_S as f64,
        spread_p50_ms: at(0.5),
        spread_p99_ms: at(0.99),
        skipped_per_client: skipped as f64 / n as f64,
        rss_mib,
        rss_growth_mib: rss_mib - rss_before_mib,
    })
}

/// A WebSocket client to `port` from the `index`th client's own loopback address (the bridge
/// takes at most 64 connections from one address), saying hello as a preview when `hello`;
/// with a 4 KiB receive buffer when it is to stall.
async fn client(
    port: u16,
    path: &str,
    index: usize,
    hello: bool,
    stall: bool,
) -> anyhow::Result<Ws> {
    use futures_util::SinkExt as _;
    let local = std::net::Ipv4Addr::new(127, 0, 1, u8::try_from(1 + index / 50)?);
    let socket = tokio::net::TcpSocket::new_v4()?;
    if stall {
        socket.set_recv_buffer_size(4096)?;
    }
    socket.bind(std::net::SocketAddr::from((local, 0)))?;
    let stream = socket
        .connect(std::net::SocketAddr::from(([127, 0, 0, 1], port)))
        .await?;
    let (mut ws, _) = tokio_tungstenite::client_async(
        format!("ws://127.0.0.1:{port}{path}"),
        tokio_tungstenite::MaybeTlsStream::Plain(stream),
    )
    .await?;
    if hello {
        let hello = shared::ClientMsg::Hello(shared::protocol::ClientHello {
            protocol_version: shared::protocol::PROTOCOL_VERSION,
            role: Role::Preview,
            name: format!("fan-out {index}"),
            token: None,
        });
        ws.send(Message::Binary(hello.encode().into())).await?;
    }
    Ok(ws)
}

/// Installs `ws` for the relay (once) and starts it; its port.
async fn start_relay(dir: &Path) -> anyhow::Result<(Child, u16)> {
    std::fs::create_dir_all(dir)?;
    if !dir.join("node_modules/ws/package.json").is_file() {
        let status = Command::new("npm")
            .current_dir(dir)
            .args(["install", "--no-audit", "--no-fund", "--no-save"])
            .arg(format!("ws@{WS_VERSION}"))
            .status()
            .await?;
        anyhow::ensure!(status.success(), "npm install ws failed");
    }
    std::fs::write(dir.join("relay.js"), RELAY_JS)?;
    let mut node = Command::new("node");
    node.current_dir(dir).arg("relay.js");
    serving(node).await
}

/// Starts `command`, a server that prints `PORT n` when it listens; it and its port.
async fn serving(mut command: Command) -> anyhow::Result<(Child, u16)> {
    let mut child = command.stdout(Stdio::piped()).kill_on_drop(true).spawn()?;
    let stdout = child
        .stdout
        .take()
        .ok_or_else(|| anyhow::anyhow!("no stdout"))?;
    let mut lines = BufReader::new(stdout).lines();
    let port = loop {
        let line = lines
            .next_line()
            .await?
            .ok_or_else(|| anyhow::anyhow!("the server did not start"))?;
        if let Some(port) = line.strip_prefix("PORT ") {
            break port.trim().parse()?;
        }
    };
    Ok((child, port))
}

/// The least any server can spend: one thread, each frame's WebSocket bytes made once, then one
/// non-blocking write per client (a client whose socket is full skips that frame); nothing read,
/// no tasks, no timers. Run as `--floor FILE` (the recorded frames, each after its u32 length),
/// in a process of its own; prints `PORT n`.
fn serve_floor(frames_file: &Path) -> anyhow::Result<()> {
    use std::io::Write as _;
    use tokio_tungstenite::tungstenite::protocol::frame::Frame;
    use tokio_tungstenite::tungstenite::protocol::frame::coding::{Data, OpCode};
    let recorded = std::fs::read(frames_file)?;
    let mut framed = Vec::new();
    let mut rest = recorded.as_slice();
    while let Some((len, tail)) = rest.split_first_chunk::<4>() {
        let len = u32::from_le_bytes(*len) as usize;
        anyhow::ensure!(tail.len() >= len, "a recorded frame is cut short");
        let mut bytes = Vec::with_capacity(len + 10);
        Frame::message(tail[..len].to_vec(), OpCode::Data(Data::Binary), true)
            .format(&mut bytes)?;
        framed.push(bytes);
        rest = &tail[len..];
    }
    anyhow::ensure!(!framed.is_empty(), "no frames recorded");
    let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
    println!("PORT {}", listener.local_addr()?.port());
    let clients = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let accepted = clients.clone();
    std::thread::Builder::new()
        .name("floor accept".to_owned())
        .spawn(move || {
            for stream in listener.incoming().flatten() {
                let Ok(mut ws) = tokio_tungstenite::tungstenite::accept(stream) else {
                    continue;
                };
                ws.flush().ok();
                let socket = ws.into_inner();
                if socket.set_nonblocking(true).is_ok()
                    && let Ok(mut list) = accepted.lock()
                {
                    list.push(socket);
                }
            }
        })?;
    let mut next = Instant::now();
    for bytes in framed.iter().cycle() {
        next += Duration::from_micros(33_333);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
        let Ok(mut list) = clients.lock() else {
            anyhow::bail!("the accept thread panicked");
        };
        // A client that has gone, or took part of a frame (its stream is broken), is dropped.
        list.retain_mut(|socket| match socket.write(bytes) {
            Ok(n) => n == bytes.len(),
            Err(err) => err.kind() == std::io::ErrorKind::WouldBlock,
        });
    }
    Ok(())
}

/// Writes the recorded frames for [`serve_floor`].
fn record_frames(
    frames: &[tokio_tungstenite::tungstenite::Bytes],
    file: &Path,
) -> anyhow::Result<()> {
    let mut out = Vec::new();
    for frame in frames {
        out.extend_from_slice(&u32::try_from(frame.len())?.to_le_bytes());
        out.extend_from_slice(frame);
    }
    std::fs::write(file, out)?;
    Ok(())
}

/// The bridge in a process of its own (`bench`, this bench or another commit's, run with
/// `--serve`), so its CPU is its own; its port.
async fn start_bridge(bench: &Path) -> anyhow::Result<(Child, u16)> {
    let mut bench = Command::new(bench);
    bench.arg("--serve");
    serving(bench).await
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [flag, file] = args.as_slice()
        && flag == "--floor"
    {
        return serve_floor(Path::new(file));
    }
    if args.first().is_some_and(|a| a == "--serve") {
        let bridge = spawn_crowd_bridge().await?;
        println!("PORT {}", bridge.local_addr().port());
        std::future::pending::<()>().await;
        return Ok(());
    }
    let counts: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let counts = if counts.is_empty() {
        vec![1, 16, 64, 200]
    } else {
        counts
    };
    let has_node = std::process::Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_node {
        println!("skipped: Node.js is not installed (apt-get install nodejs npm)");
        return Ok(());
    }

    let (bridge, bridge_port) = start_bridge(&std::env::current_exe()?).await?;
    let bridge_pid = bridge.id().ok_or_else(|| anyhow::anyhow!("no pid"))?;
    let bridge_addr = std::net::SocketAddr::from(([127, 0, 0, 1], bridge_port));
    // Until six performers are on stage, then 300 frames of them for the relay to send.
    let mut recorder = connect_as(bridge_addr, Role::Preview).await?;
    let mut frames = Vec::new();
    while frames.len() < 300 {
        let Some(Ok(Message::Binary(bytes))) = recorder.next().await else {
            continue;
        };
        if let Ok(ServerMsg::Frame(frame)) = ServerMsg::decode(&bytes)
            && (!frames.is_empty() || frame.slots.iter().all(|s| s.joints.is_some()))
        {
            frames.push(bytes);
        }
    }
    drop(recorder);
    let frame_bytes = frames.iter().map(|f| f.len()).sum::<usize>() / frames.len();

    let node_dir = repo_root().join("target/bench-node");
    std::fs::create_dir_all(&node_dir)?;
    let frames_file = node_dir.join("frames.bin");
    record_frames(&frames, &frames_file)?;
    let mut floor = Command::new(std::env::current_exe()?);
    floor.arg("--floor").arg(&frames_file);
    let (floor, floor_port) = serving(floor).await?;
    let floor_pid = floor.id().ok_or_else(|| anyhow::anyhow!("no pid"))?;

    let (relay, relay_port) = start_relay(&node_dir).await?;
    let relay_pid = relay.id().ok_or_else(|| anyhow::anyhow!("no pid"))?;
    let before = match std::env::var_os("KEHASTUS_FANOUT_BEFORE") {
        Some(path) => {
            let (child, port) = start_bridge(Path::new(&path)).await?;
            let pid = child.id().ok_or_else(|| anyhow::anyhow!("no pid"))?;
            Some((child, port, pid))
        }
        None => None,
    };
    let (mut feed, _) =
        tokio_tungstenite::connect_async(format!("ws://127.0.0.1:{relay_port}/feed")).await?;
    let feeding = tokio::spawn(async move {
        use futures_util::SinkExt as _;
        let mut tick = tokio::time::interval(Duration::from_micros(33_333));
        for bytes in frames.iter().cycle() {
            tick.tick().await;
            if feed.send(Message::Binary(bytes.clone())).await.is_err() {
                break;
            }
        }
    });

    // What each spends with no client, measured one after the other.
    let floor_idle = (floor_pid, idle_cpu(floor_pid).await?);
    let relay_idle = (relay_pid, idle_cpu(relay_pid).await?);
    let bridge_idle = (bridge_pid, idle_cpu(bridge_pid).await?);
    let before_idle = match &before {
        Some((_, _, pid)) => Some((*pid, idle_cpu(*pid).await?)),
        None => None,
    };
    println!(
        "with no client, CPU %: floor {:.2}, relay {:.2}, bridge {:.2}{}",
        floor_idle.1 * 100.0,
        relay_idle.1 * 100.0,
        bridge_idle.1 * 100.0,
        before_idle.map_or(String::new(), |(_, cpu)| format!(
            ", bridge before {:.2}",
            cpu * 100.0
        ))
    );

    // Every count, then the one nearest 64 again with a stalled client beside.
    let stalled_at = counts
        .iter()
        .copied()
        .min_by_key(|n| n.abs_diff(64))
        .unwrap_or(64);
    let runs = counts
        .iter()
        .map(|&n| (n, false))
        .chain([(stalled_at, true)]);
    let mut rows = Vec::new();
    for (n, stalled) in runs {
        // The floor drops a client whose socket fills mid-frame: no stalled row for it.
        if !stalled {
            rows.push(
                measure(
                    "floor: one thread, write()",
                    floor_idle,
                    n,
                    false,
                    async |i, stall| client(floor_port, "/", i, false, stall).await,
                )
                .await?,
            );
        }
        rows.push(
            measure(
                "Node ws relay (baseline)",
                relay_idle,
                n,
                stalled,
                async |i, stall| client(relay_port, "/", i, false, stall).await,
            )
            .await?,
        );
        rows.push(
            measure("bridge", bridge_idle, n, stalled, async |i, stall| {
                client(bridge_port, "/ws", i, true, stall).await
            })
            .await?,
        );
        if let (Some((_, port, _)), Some(idle)) = (&before, before_idle) {
            let port = *port;
            rows.push(
                measure("bridge before", idle, n, stalled, async |i, stall| {
                    client(port, "/ws", i, true, stall).await
                })
                .await?,
            );
        }
    }
    feeding.abort();
    println!(
        "fan-out, six performers at 30 frames/s ({frame_bytes} bytes a frame), loopback, \
         {MEASURE_S} s each"
    );
    println!(
        "{:<26} {:>9} {:>12} {:>9} {:>7} {:>10} {:>10} {:>9} {:>8} {:>9} {:>9} {:>9} {:>9}",
        "server",
        "clients",
        "µs/cl-frame",
        "net µs",
        "CPU %",
        "spread p50",
        "spread p99",
        "skipped",
        "RSS MiB",
        "RSS grew",
        "vs Node",
        "net/Node",
        "net/floor"
    );
    for f in &rows {
        let peer = |name: &str| {
            rows.iter().find(|r| {
                r.server.starts_with(name)
                    && r.clients == f.clients
                    && (r.stalled == f.stalled || name == "floor")
            })
        };
        let baseline = peer("Node").map_or(f64::NAN, |r| r.cpu_us_per_client_frame);
        let net_node = peer("Node").map_or(f64::NAN, |r| r.net_us_per_client_frame);
        let net_floor = peer("floor").map_or(f64::NAN, |r| r.net_us_per_client_frame);
        {
            let clients = if f.stalled {
                format!("{}+stall", f.clients)
            } else {
                f.clients.to_string()
            };
            println!(
                "{:<26} {:>9} {:>12.2} {:>9.2} {:>7.1} {:>8.2}ms {:>8.2}ms {:>9.1} {:>8.1} {:>8.2}M {:>8.2}× {:>8.2}× {:>8.2}×",
                f.server,
                clients,
                f.cpu_us_per_client_frame,
                f.net_us_per_client_frame,
                f.cpu_percent,
                f.spread_p50_ms,
                f.spread_p99_ms,
                f.skipped_per_client,
                f.rss_mib,
                f.rss_growth_mib,
                f.cpu_us_per_client_frame / baseline,
                f.net_us_per_client_frame / net_node,
                f.net_us_per_client_frame / net_floor
            );
        }
    }
    drop((bridge, relay, floor, before));
    Ok(())
}
