//! What the bridge adds to a camera page's picture on its way to the stage: from a camera
//! client sending a BlazePose body to a preview receiving the frame with that performer,
//! against a baseline from the same run: a plain WebSocket relay (tokio-tungstenite) that
//! forwards the same message from the same kind of client to the other, the least any server
//! in between could add. Loopback, release build, one picture at a time at 30 a second.
//!
//! `cargo bench -p integration_tests --bench camera_latency`

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use bridge::source::camera::example::standing;
use bridge::source::camera::placement::View;
use futures_util::{SinkExt as _, StreamExt as _};
use integration_tests::{Ws, command, connect_with_token, spawn_bridge};
use shared::camera::CameraMount;
use shared::frame::SlotState;
use shared::protocol::Message as _;
use shared::show::Command;
use shared::source::SourceChoice;
use shared::{ClientMsg, Role, ServerMsg};
use tokio::net::TcpListener;
use tokio_tungstenite::tungstenite::Message;

const PICTURES: usize = 300;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Sends `message` `PICTURES` times, 33 ms apart, on `sender`; each time waits for the first
/// message on `receiver` that `arrived` accepts. Microseconds each, sorted.
async fn round_trips(
    sender: &mut Ws,
    receiver: &mut Ws,
    message: &[u8],
    arrived: impl Fn(&[u8]) -> bool,
) -> anyhow::Result<Vec<f64>> {
    let mut micros = Vec::with_capacity(PICTURES);
    for _ in 0..PICTURES {
        let sent = Instant::now();
        sender
            .send(Message::Binary(message.to_vec().into()))
            .await?;
        loop {
            let next = tokio::time::timeout(Duration::from_secs(2), receiver.next())
                .await?
                .ok_or_else(|| anyhow::anyhow!("closed"))??;
            if let Message::Binary(bytes) = next
                && arrived(&bytes)
            {
                break;
            }
        }
        micros.push(sent.elapsed().as_secs_f64() * 1e6);
        tokio::time::sleep(Duration::from_millis(33)).await;
    }
    micros.sort_by(f64::total_cmp);
    Ok(micros)
}

/// A relay on loopback: every binary message from the first client goes to the second.
async fn relay() -> anyhow::Result<SocketAddr> {
    let listener = TcpListener::bind("127.0.0.1:0").await?;
    let addr = listener.local_addr()?;
    tokio::spawn(async move {
        let accept = async || -> anyhow::Result<Ws> {
            let (stream, _) = listener.accept().await?;
            let ws =
                tokio_tungstenite::accept_async(tokio_tungstenite::MaybeTlsStream::Plain(stream))
                    .await?;
            Ok(ws)
        };
        let (Ok(mut from), Ok(mut to)) = (accept().await, accept().await) else {
            return;
        };
        while let Some(Ok(message)) = from.next().await {
            if message.is_binary() && to.send(message).await.is_err() {
                break;
            }
        }
    });
    Ok(addr)
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let mount = CameraMount {
        height_m: 1.2,
        tilt_down_deg: 0.0,
        vertical_fov_deg: 50.0,
    };
    let view = View {
        mount,
        aspect: 16.0 / 9.0,
    };
    let message = ClientMsg::Camera(standing(&view, 2.5)).encode();

    // Baseline: the relay.
    let addr = relay().await?;
    let url = format!("ws://{addr}/");
    let (mut from, _) = tokio_tungstenite::connect_async(&url).await?;
    let (mut to, _) = tokio_tungstenite::connect_async(&url).await?;
    let relayed = round_trips(&mut from, &mut to, &message, |_| true).await?;

    // The bridge: a camera with the token feeds the stage; a preview watches.
    let bridge = spawn_bridge().await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let (mut operator, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let chosen = SourceChoice::Cameras {
        mount,
        slots: Default::default(),
    };
    anyhow::ensure!(command(&mut operator, 1, Command::SetSource(chosen)).await? == Ok(()));
    let (mut camera, _, _) = connect_with_token(addr, Role::Camera, Some(&token)).await?;
    let (mut preview, _, _) = connect_with_token(addr, Role::Preview, None).await?;
    let tracked = |bytes: &[u8]| {
        matches!(ServerMsg::decode(bytes), Ok(ServerMsg::Frame(frame))
            if frame.slots.iter().any(|s| s.state == SlotState::Tracked))
    };
    // Until the performer is on stage (the tracker's first frames), then measured.
    round_trips(&mut camera, &mut preview, &message, tracked).await?;
    let bridged = round_trips(&mut camera, &mut preview, &message, tracked).await?;
    bridge.shutdown().await?;

    println!(
        "camera picture → frame on a preview, loopback, {PICTURES} pictures at 30/s, message {} bytes",
        message.len()
    );
    println!("{:<44} {:>9} {:>9} {:>9}", "", "p50 µs", "p95 µs", "max µs");
    for (label, micros) in [
        ("plain WebSocket relay (baseline)", &relayed),
        ("bridge: camera source, pipeline, broadcast", &bridged),
    ] {
        println!(
            "{label:<44} {:>9.0} {:>9.0} {:>9.0}",
            percentile(micros, 0.5),
            percentile(micros, 0.95),
            percentile(micros, 1.0)
        );
    }
    println!(
        "p50 ratio {:.2}×, added p50 {:.0} µs",
        percentile(&bridged, 0.5) / percentile(&relayed, 0.5),
        percentile(&bridged, 0.5) - percentile(&relayed, 0.5)
    );
    Ok(())
}
