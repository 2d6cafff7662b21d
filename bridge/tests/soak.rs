//! An accelerated show (issue 11): the demo, recorded as a take, replayed in a loop at 100 times
//! real speed through the real binary for three simulated hours (about two minutes), while
//! clients connect, watch, stall, send garbage, half-open connections, change the show and
//! vanish — at most 24 at a time, from many loopback addresses. Throughout:
//!
//! - resident memory stays flat: its growth per simulated hour (a least-squares fit after the
//!   first tenth) is small, and so is its peak;
//! - a watcher that reads all along keeps getting frames every second (no client stalls it);
//! - no counter goes backwards (frame numbers, sensor time, `/healthz` figures), the stream
//!   never stalls, and every client that left is gone from the bridge afterwards.
//!
//! `KEHASTUS_SOAK_HOURS` sets the simulated hours (3 by default; longer by hand).

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use common::{Ws, client_from, command, memory_mib, open_descriptors, start_bridge_with};
use futures_util::{SinkExt as _, StreamExt as _};
use shared::Role;
use shared::ServerMsg;
use shared::protocol::Message as _;
use shared::show::Command;
use tokio::io::AsyncWriteExt as _;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;

const SPEED: f64 = 100.0;
const MAX_CHURNERS: usize = 24;

/// What the watcher that reads all along saw.
#[derive(Default)]
struct Watched {
    /// The newest frame's sensor time minus the first's: simulated time, µs.
    simulated_micros: AtomicU64,
    frames: AtomicU64,
}

/// Reads every frame, checking that frame numbers and sensor time only go forward; returns the
/// lowest number of frames in any one wall-clock second.
async fn watch(mut ws: Ws, watched: Arc<Watched>, until: Arc<tokio::sync::Notify>) -> u64 {
    let mut first_time = None;
    let mut last_seq = None;
    let mut last_time = 0;
    let mut lowest = u64::MAX;
    let mut this_second = 0;
    let mut second = Instant::now();
    let stop = until.notified();
    tokio::pin!(stop);
    loop {
        let message = tokio::select! {
            () = &mut stop => break,
            message = tokio::time::timeout(Duration::from_secs(2), ws.next()) => message,
        };
        let Ok(Some(Ok(Message::Binary(bytes)))) = message else {
            panic!("the watcher's stream stalled or closed: {message:?}");
        };
        if let Ok(ServerMsg::Frame(frame)) = ServerMsg::decode(&bytes) {
            if let Some(last) = last_seq {
                assert!(frame.seq > last, "frame {} came after {last}", frame.seq);
            }
            assert!(
                frame.sensor_time_micros >= last_time,
                "sensor time went back from {last_time} to {}",
                frame.sensor_time_micros
            );
            last_seq = Some(frame.seq);
            last_time = frame.sensor_time_micros;
            let first = *first_time.get_or_insert(frame.sensor_time_micros);
            watched
                .simulated_micros
                .store(frame.sensor_time_micros - first, Ordering::Relaxed);
            watched.frames.fetch_add(1, Ordering::Relaxed);
            this_second += 1;
        }
        if second.elapsed() >= Duration::from_secs(1) {
            lowest = lowest.min(this_second);
            this_second = 0;
            second = Instant::now();
        }
    }
    lowest
}

/// One short-lived client; `n` picks what it does and from which address.
async fn churn_once(port: u16, token: String, n: u64) {
    let address = [127, 0, 1 + (n % 7) as u8, 1 + (n % 199) as u8];
    match n % 6 {
        // Watches for a second, then says goodbye.
        0 => {
            if let Ok(mut ws) = client_from(address, port, Role::Stage, None).await {
                let _ = tokio::time::timeout(Duration::from_secs(1), async {
                    while ws.next().await.is_some() {}
                })
                .await;
                ws.close(None).await.ok();
            }
        }
        // Stalls: never reads for three seconds, then vanishes without a close.
        1 => {
            if let Ok(ws) = client_from(address, port, Role::Preview, None).await {
                tokio::time::sleep(Duration::from_secs(3)).await;
                drop(ws);
            }
        }
        // Sends garbage.
        2 => {
            if let Ok(mut ws) = client_from(address, port, Role::Preview, None).await {
                for i in 0..20u8 {
                    ws.send(Message::Binary(vec![i; 100].into())).await.ok();
                }
                tokio::time::sleep(Duration::from_millis(300)).await;
            }
        }
        // Half an HTTP request, then nothing.
        3 => {
            if let Ok(mut stream) = TcpStream::connect(("127.0.0.1", port)).await {
                stream.write_all(b"GET /healthz HTTP/1.1\r\nHo").await.ok();
                tokio::time::sleep(Duration::from_secs(2)).await;
            }
        }
        // An operator changes the show (a skeleton view on and off).
        4 => {
            if let Ok(mut ws) = client_from(address, port, Role::Operator, Some(&token)).await {
                let toggle = Command::SetSkeleton {
                    slot: 3,
                    skeleton: n % 12 == 4,
                };
                let _ = command(&mut ws, 1, toggle).await;
            }
        }
        // Reads a few frames and drops the connection mid-stream.
        _ => {
            if let Ok(mut ws) = client_from(address, port, Role::Stage, None).await {
                for _ in 0..5 {
                    if ws.next().await.is_none() {
                        break;
                    }
                }
            }
        }
    }
}

/// `/healthz` as JSON.
async fn healthz(port: u16) -> anyhow::Result<serde_json::Value> {
    let (status, body) = common::http_get(port, "/healthz").await?;
    anyhow::ensure!(status == 200, "/healthz answered {status}: {body}");
    Ok(serde_json::from_str(&body)?)
}

/// Least-squares slope of `y` against `x`.
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(sx, sy), (x, y)| (sx + x / n, sy + y / n));
    let (cov, var) = points.iter().fold((0.0, 0.0), |(c, v), (x, y)| {
        (c + (x - mx) * (y - my), v + (x - mx) * (x - mx))
    });
    if var > 0.0 { cov / var } else { 0.0 }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn three_hours_of_show_at_100x_with_clients_coming_and_going() -> anyhow::Result<()> {
    let hours: f64 = std::env::var("KEHASTUS_SOAK_HOURS")
        .ok()
        .and_then(|h| h.parse().ok())
        .unwrap_or(3.0);
    let dir = common::temp_dir("soak-take");
    let take = dir.join("demo.take");
    let scene = bridge::source::demo::DemoScene::new(5);
    let frames: Vec<_> = (0..bridge::source::demo::loop_frames())
        .map(|i| scene.frame_at(i))
        .collect();
    bridge::take::write(&take, &frames)?;
    let take_arg = take.display().to_string();
    let speed = SPEED.to_string();
    let mut bridge =
        start_bridge_with("soak", &["replay", &take_arg, "--loop", "--speed", &speed]).await?;
    let port = bridge.port;
    let pid = bridge.pid;

    let watched = Arc::new(Watched::default());
    let stop = Arc::new(tokio::sync::Notify::new());
    let reference = client_from([127, 0, 0, 2], port, Role::Preview, None).await?;
    let watcher = tokio::spawn(watch(reference, watched.clone(), stop.clone()));
    // Let the replay reach speed, then measure from here.
    tokio::time::sleep(Duration::from_secs(3)).await;
    let descriptors_before = open_descriptors(pid);

    let churners = Arc::new(tokio::sync::Semaphore::new(MAX_CHURNERS));
    let churn = {
        let (token, churners) = (bridge.token.clone(), churners.clone());
        tokio::spawn(async move {
            let mut n = 0u64;
            loop {
                let Ok(permit) = churners.clone().acquire_owned().await else {
                    break;
                };
                let token = token.clone();
                tokio::spawn(async move {
                    churn_once(port, token, n).await;
                    drop(permit);
                });
                n += 1;
                tokio::time::sleep(Duration::from_millis(40)).await;
            }
            n
        })
    };

    let target_micros = (hours * 3600e6) as u64;
    let started = Instant::now();
    let wall_limit = Duration::from_secs_f64(hours * 3600.0 / SPEED * 2.5 + 30.0);
    let mut samples: Vec<(f64, f64)> = Vec::new(); // (simulated hours, resident MiB)
    let mut last_health: Option<serde_json::Value> = None;
    while watched.simulated_micros.load(Ordering::Relaxed) < target_micros
        && started.elapsed() < wall_limit
    {
        tokio::time::sleep(Duration::from_secs(1)).await;
        let simulated_h = watched.simulated_micros.load(Ordering::Relaxed) as f64 / 3600e6;
        samples.push((simulated_h, memory_mib(pid).1));
        let health = healthz(port).await?;
        assert_eq!(health["status"], "ok", "{health}");
        if let Some(last) = &last_health {
            for counter in [
                "seq",
                "frames_published",
                "frames_skipped_by_clients",
                "uptime_s",
            ] {
                let (before, now) = (last[counter].as_f64(), health[counter].as_f64());
                assert!(
                    now >= before,
                    "{counter} went back from {before:?} to {now:?}"
                );
            }
        }
        last_health = Some(health);
    }
    churners.close();
    let clients_made = churn.await?;
    let wall_s = started.elapsed().as_secs_f64();
    let simulated_h = watched.simulated_micros.load(Ordering::Relaxed) as f64 / 3600e6;

    // Every client that left is gone: the bridge lists the watcher alone within a few seconds.
    let deadline = Instant::now() + Duration::from_secs(10);
    let clients_left = loop {
        let total = healthz(port).await?["clients_total"].as_u64().unwrap_or(0);
        if total <= 1 || Instant::now() > deadline {
            break total;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    let descriptors_after = open_descriptors(pid);
    stop.notify_one();
    let lowest_rate = watcher.await?;
    let frames_seen = watched.frames.load(Ordering::Relaxed);
    let (peak_mib, _) = memory_mib(pid);
    bridge.child.kill().await.ok();
    std::fs::remove_dir_all(&dir).ok();

    let settled: Vec<(f64, f64)> = samples.iter().copied().skip(samples.len() / 10).collect();
    let growth_per_h = slope(&settled);
    let (first_mib, last_mib) = (
        settled.first().map_or(0.0, |s| s.1),
        settled.last().map_or(0.0, |s| s.1),
    );
    println!(
        "soak: {simulated_h:.2} simulated hours in {wall_s:.0} s ({:.0}× real time), {clients_made} \
         clients came and went; resident {first_mib:.1} → {last_mib:.1} MiB, growth \
         {growth_per_h:+.2} MiB per simulated hour, peak {peak_mib:.1} MiB; the watcher got \
         {frames_seen} frames, ≥ {lowest_rate} in every second; afterwards {clients_left} \
         client(s) listed, descriptors {descriptors_before} → {descriptors_after}",
        simulated_h * 3600.0 / wall_s
    );
    assert!(
        simulated_h >= hours.min(1.0),
        "only {simulated_h:.2} simulated hours in {wall_s:.0} s"
    );
    assert!(
        growth_per_h < 2.0,
        "resident memory grows {growth_per_h:.2} MiB per simulated hour"
    );
    assert!(peak_mib < 128.0, "peak resident memory {peak_mib:.1} MiB");
    assert!(
        lowest_rate >= 20,
        "the watcher got {lowest_rate} frames in one second"
    );
    assert_eq!(clients_left, 1, "clients that left are still listed");
    assert!(
        descriptors_after <= descriptors_before + 4,
        "descriptors {descriptors_before} → {descriptors_after}"
    );
    Ok(())
}
