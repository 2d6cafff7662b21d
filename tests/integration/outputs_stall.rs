//! Outputs that cannot deliver slow nothing else: with the demo's crowd (six performers) on
//! stage, VMC sends five slots at 120 a second to a loopback port nobody listens on (every send
//! refused) and OSC sends the flat profile to a socket that never reads (its buffer full within
//! a second, the rest dropped by the kernel); the stage's stream keeps its rate against the
//! same bridge with the outputs off, measured in the same run, and slot 1's healthy VMC receiver
//! gets a bundle per frame. Figures printed for docs/BENCHMARKS.md.

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use integration_tests::{command, connect_as, connect_with_token, next_msg, spawn_crowd_bridge};
use shared::output::{OscOutSettings, OscProfile, VmcSettings};
use shared::show::Command as ShowCommand;
use shared::{Role, ServerMsg};

/// Frames per second a stage client sees over `seconds`: the sequence numbers' progress over
/// the time between the first and the last frame (a burst of queued frames does not count).
async fn stage_rate(ws: &mut integration_tests::Ws, seconds: f32) -> anyhow::Result<f32> {
    let started = Instant::now();
    let mut first: Option<(u64, Instant)> = None;
    let mut last = None;
    while started.elapsed().as_secs_f32() < seconds {
        if let ServerMsg::Frame(frame) = next_msg(ws).await? {
            let seen = (frame.seq, Instant::now());
            first.get_or_insert(seen);
            last = Some(seen);
        }
    }
    let (Some(first), Some(last)) = (first, last) else {
        anyhow::bail!("no frames in {seconds} s");
    };
    Ok((last.0 - first.0) as f32 / last.1.duration_since(first.1).as_secs_f32())
}

/// Datagrams that reach `socket` within `seconds` (read without blocking the runtime).
async fn count_datagrams(socket: &UdpSocket, seconds: f32) -> anyhow::Result<u32> {
    socket.set_nonblocking(true)?;
    let started = Instant::now();
    let mut buffer = vec![0u8; 65_536];
    let mut count = 0;
    while started.elapsed().as_secs_f32() < seconds {
        match socket.recv(&mut buffer) {
            Ok(_) => count += 1,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                tokio::time::sleep(Duration::from_millis(2)).await;
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok(count)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_output_slows_neither_the_stage_nor_the_other_receivers() -> anyhow::Result<()> {
    let bridge = spawn_crowd_bridge().await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let (mut operator, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let mut stage = connect_as(addr, Role::Stage).await?;
    // Let the crowd come on.
    stage_rate(&mut stage, 1.0).await?;
    let baseline = stage_rate(&mut stage, 3.0).await?;

    let healthy = UdpSocket::bind("127.0.0.1:0")?;
    // A port nobody listens on: bound, then closed.
    let closed = UdpSocket::bind("127.0.0.1:0")?.local_addr()?;
    let full = UdpSocket::bind("127.0.0.1:0")?; // Never read until the end.
    let mut vmc = VmcSettings {
        enabled: true,
        max_rate_hz: 120,
        ..VmcSettings::default()
    };
    vmc.targets[0] = Some(healthy.local_addr()?);
    for target in &mut vmc.targets[1..] {
        *target = Some(closed);
    }
    assert_eq!(
        command(&mut operator, 1, ShowCommand::SetVmc(vmc)).await?,
        Ok(())
    );
    let osc = OscOutSettings {
        enabled: true,
        target: Some(full.local_addr()?),
        profile: OscProfile::Flat,
        max_rate_hz: 120,
    };
    assert_eq!(
        command(&mut operator, 2, ShowCommand::SetOscOut(osc)).await?,
        Ok(())
    );
    tokio::time::sleep(Duration::from_millis(500)).await;

    let (stalled, received) =
        tokio::join!(stage_rate(&mut stage, 3.0), count_datagrams(&healthy, 3.0));
    let (stalled, received) = (stalled?, received?);
    let received_per_s = received as f32 / 3.0;

    // The dashboard sees the refusals.
    let deadline = Instant::now() + Duration::from_secs(5);
    let vmc_errors = loop {
        anyhow::ensure!(Instant::now() < deadline, "no status with VMC errors");
        if let ServerMsg::Status(status) = next_msg(&mut operator).await?
            && let Some(health) = status.outputs.iter().find(|o| o.name == "VMC")
            && health.errors > 0
        {
            let why = health.last_error.clone().unwrap_or_default();
            anyhow::ensure!(
                why.contains("nothing is listening"),
                "VMC's error does not say the receiver is missing: {why}"
            );
            break health.errors;
        }
    };
    let queued = count_datagrams(&full, 0.2).await?;
    println!(
        "stalled outputs: stage {baseline:.1} frames/s with the outputs off, {stalled:.1} with \
         five refused VMC receivers and a full OSC one ({:.2}x); slot 1's VMC receiver \
         {received_per_s:.1} bundles/s; {vmc_errors} VMC sends refused; the full socket held \
         {queued} datagrams",
        stalled / baseline
    );
    assert!(
        stalled > baseline * 0.8,
        "{stalled} against {baseline} frames/s"
    );
    assert!(
        received_per_s > baseline * 0.8,
        "the healthy receiver got {received_per_s} bundles/s"
    );
    bridge.shutdown().await
}
