//! `/metrics` read by Prometheus' own parser (prometheus_client, in the venv `cargo xtask test`
//! makes; `tests/python/prometheus_parse.py`): the families are well formed and typed, and their
//! values are the running bridge's — frames in and out, the source, a client's skips under the
//! name it gave (quotes and all), an output's packets, the show file's saves.

use std::net::{SocketAddr, UdpSocket};
use std::process::Command;
use std::time::Duration;

use anyhow::Context as _;
use futures_util::SinkExt as _;
use integration_tests::{
    command, connect, connect_with_token, http, next_msg, repo_root, run_with_input,
    spawn_bridge_with, temp_dir, venv_python,
};
use serde_json::Value;
use shared::output::VmcSettings;
use shared::protocol::{ClientHello, Message as _, PROTOCOL_VERSION};
use shared::show::Command as ShowCommand;
use shared::{ClientMsg, Role, ServerMsg};
use tokio_tungstenite::tungstenite::Message;

fn parse(python: &std::path::Path, text: &str) -> anyhow::Result<Value> {
    let out = run_with_input(
        Command::new(python).arg(repo_root().join("tests/python/prometheus_parse.py")),
        text.as_bytes().to_vec(),
    )
    .with_context(|| format!("prometheus_client could not parse /metrics:\n{text}"))?;
    Ok(serde_json::from_slice(&out)?)
}

/// The value of the sample `name` whose labels include `labels`.
fn sample(families: &Value, name: &str, labels: &[(&str, &str)]) -> Option<f64> {
    families.as_object()?.values().find_map(|family| {
        family["samples"].as_array()?.iter().find_map(|s| {
            (s[0] == name && labels.iter().all(|(k, v)| s[1][*k].as_str() == Some(*v)))
                .then(|| s[2].as_f64())
                .flatten()
        })
    })
}

#[tokio::test]
async fn metrics_are_read_by_prometheus_own_parser_with_the_bridges_figures() -> anyhow::Result<()>
{
    let Some(python) = venv_python("prometheus_client")? else {
        return Ok(());
    };
    let bridge =
        spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), temp_dir("metrics")).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    // A preview whose name needs escaping.
    let mut preview = connect(addr, "").await?;
    next_msg(&mut preview).await?;
    let hello = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role: Role::Preview,
        name: "iPad \"2\" \\ foyer".to_owned(),
        token: None,
    });
    preview.send(Message::Binary(hello.encode().into())).await?;
    // VMC to a socket of ours, so an output has packets.
    let receiver = UdpSocket::bind("127.0.0.1:0")?;
    let (mut operator, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let mut vmc = VmcSettings {
        enabled: true,
        ..VmcSettings::default()
    };
    vmc.targets[0] = Some(receiver.local_addr()?);
    assert_eq!(
        command(&mut operator, 1, ShowCommand::SetVmc(vmc)).await?,
        Ok(())
    );
    tokio::time::sleep(Duration::from_millis(2500)).await;
    // Keep the preview's socket read so it does not stall.
    while tokio::time::timeout(Duration::from_millis(1), next_msg(&mut preview))
        .await
        .is_ok_and(|m| m.is_ok_and(|m| !matches!(m, ServerMsg::Refused { .. })))
    {}

    let (status, text) = http("GET", &format!("http://{addr}/metrics"), &[], &[]).await?;
    assert_eq!(status, 200, "{text}");
    let families = parse(&python, &text)?;
    for (family, kind) in [
        ("kehastus_frames_out", "counter"),
        ("kehastus_frames_in", "counter"),
        ("kehastus_clients", "gauge"),
        ("kehastus_output_packets", "counter"),
        ("kehastus_show_save_last_seconds", "gauge"),
    ] {
        assert_eq!(
            families[family]["type"], kind,
            "{family}: {}",
            families[family]
        );
    }
    let get = |name: &str, labels: &[(&str, &str)]| {
        sample(&families, name, labels).with_context(|| format!("no {name} {labels:?} in\n{text}"))
    };
    let frames_out = get("kehastus_frames_out_total", &[])?;
    assert!(frames_out >= 30.0, "{frames_out}");
    assert!(get("kehastus_frames_in_total", &[])? >= 30.0);
    assert_eq!(get("kehastus_source_running", &[])?, 1.0);
    assert!(get("kehastus_clients", &[])? >= 2.0);
    get(
        "kehastus_client_frames_skipped_total",
        &[("role", "preview"), ("name", "iPad \"2\" \\ foyer")],
    )?;
    assert!(get("kehastus_output_packets_total", &[("output", "VMC")])? >= 30.0);
    assert_eq!(get("kehastus_output_enabled", &[("output", "VMC")])?, 1.0);
    // Every output the dashboard lists has its totals here too (the OSC output once had none).
    let listed: Vec<String> = api_status(&mut operator)
        .await?
        .outputs
        .into_iter()
        .map(|o| o.name)
        .collect();
    assert_eq!(listed, ["VMC", "OSC", shared::control::OSC_IN_NAME]);
    for name in &listed {
        get("kehastus_output_packets_total", &[("output", name)])?;
        get("kehastus_output_errors_total", &[("output", name)])?;
        get("kehastus_output_enabled", &[("output", name)])?;
    }
    assert!(get("kehastus_show_saves_total", &[])? >= 1.0);
    assert!(get("kehastus_show_save_max_seconds", &[])? > 0.0);
    println!(
        "/metrics: {} bytes, {} families, {frames_out} frames out",
        text.len(),
        families.as_object().map_or(0, |f| f.len())
    );
    bridge.shutdown().await
}

/// The next status the bridge sends a dashboard.
async fn api_status(
    operator: &mut integration_tests::Ws,
) -> anyhow::Result<shared::protocol::BridgeStatus> {
    loop {
        if let ServerMsg::Status(status) = next_msg(operator).await? {
            return Ok(status);
        }
    }
}
