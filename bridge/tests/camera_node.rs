#![cfg(feature = "nodes")]
//! A webcam PC as a sensor node: `kehastus node --sensor camera` serves the camera page on its
//! own localhost (where a browser gives a page the camera without https), takes a camera page's
//! pictures on its `/ws` as the bridge does, and sends the performer over Zenoh on loopback.
//! The page here is a WebSocket client speaking the camera page's messages, with BlazePose's
//! report of a person standing 2.5 m in front of the camera.

mod common;

use std::time::{Duration, Instant};

use bridge::node::receive::{Nodes, listen};
use bridge::node::wire::NodeKey;
use bridge::source::camera::example::standing;
use bridge::source::camera::placement::View;
use common::{free_port, node_command};
use futures_util::{SinkExt, StreamExt};
use shared::camera::CameraMount;
use shared::protocol::{Access, ClientHello, ClientMsg, Message as _, PROTOCOL_VERSION};
use shared::{JointId, Role, ServerMsg};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_tungstenite::tungstenite::Message;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// The node's next protocol message, within `within`.
async fn heard(ws: &mut Ws, within: Duration) -> anyhow::Result<ServerMsg> {
    loop {
        let message = tokio::time::timeout(within, ws.next())
            .await?
            .ok_or_else(|| anyhow::anyhow!("the node closed the page's socket"))??;
        if let Message::Binary(bytes) = message {
            return ServerMsg::decode(&bytes).map_err(|e| anyhow::anyhow!("{e}"));
        }
    }
}

/// A page saying Hello as `role`, and what the node answers after its own Hello.
async fn page(port: u16, role: Role) -> anyhow::Result<(Ws, ServerMsg)> {
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://127.0.0.1:{port}/ws")).await?;
    let ServerMsg::Hello(_) = heard(&mut ws, Duration::from_secs(5)).await? else {
        anyhow::bail!("the node did not say Hello first");
    };
    let hello = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role,
        name: "webcam page".to_owned(),
        token: None,
    });
    ws.send(Message::Binary(hello.encode().into())).await?;
    let answer = heard(&mut ws, Duration::from_secs(5)).await?;
    Ok((ws, answer))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_webcam_node_serves_its_camera_page_on_localhost_and_sends_the_performer()
-> anyhow::Result<()> {
    let key = NodeKey::of_show("the-show-token-of-the-webcam-test");
    let node_at = format!("tcp/127.0.0.8:{}", free_port([127, 0, 0, 8]));
    let page_port = free_port([127, 0, 0, 1]);
    let www = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../www");
    let _node = node_command("webcam", &key.to_hex())
        .args([
            "--sensor",
            "camera",
            "--camera-mount",
            "1.1,0,50",
            "--listen",
            &node_at,
        ])
        .args(["--camera-port", &page_port.to_string()])
        .env("KEHASTUS_WWW", &www)
        .spawn()?;
    let nodes = Nodes::default();
    let listening = listen(
        &bridge::node::link::LinkOptions {
            listen: Vec::new(),
            connect: vec![node_at],
            scouting: false,
        },
        key,
        nodes.clone(),
    )
    .await
    .map_err(|why| anyhow::anyhow!("{why}"))?;

    // The page itself, from the node's localhost.
    let started = Instant::now();
    let html = loop {
        if let Ok(mut http) = tokio::net::TcpStream::connect(("127.0.0.1", page_port)).await {
            http.write_all(b"GET /camera HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n")
                .await?;
            let mut answer = String::new();
            http.read_to_string(&mut answer).await?;
            break answer;
        }
        anyhow::ensure!(
            started.elapsed() < Duration::from_secs(20),
            "no camera page served"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert!(
        html.starts_with("HTTP/1.1 200"),
        "{}",
        &html[..html.len().min(200)]
    );
    // The page's own title (its words fill in from its bundle once it runs).
    assert!(
        html.contains(">Kehastus — camera</title>"),
        "{}",
        &html[..html.len().min(400)]
    );
    println!(
        "the camera page served after {:.2} s",
        started.elapsed().as_secs_f32()
    );

    // Only a camera connects: a stage is sent to the bridge.
    let (_, refused) = page(page_port, Role::Stage).await?;
    match refused {
        ServerMsg::Refused { reason } => {
            println!("a stage page is refused: {reason}");
            assert!(reason.contains("camera page"));
        }
        other => anyhow::bail!("a stage page was let in: {other:?}"),
    }

    // The camera page: pictures of a person standing 2.5 m ahead, 30 a second.
    let (mut camera, access) = page(page_port, Role::Camera).await?;
    let ServerMsg::Access {
        access: Access::Control,
        note,
    } = access
    else {
        anyhow::bail!("the camera was not let in: {access:?}");
    };
    println!("the camera page is told: {note:?}");
    let ping = ClientMsg::Ping { sent_micros: 7 };
    camera.send(Message::Binary(ping.encode().into())).await?;
    let ServerMsg::Pong { sent_micros: 7, .. } = heard(&mut camera, Duration::from_secs(5)).await?
    else {
        anyhow::bail!("no pong");
    };
    let view = View {
        mount: CameraMount {
            height_m: 1.1,
            tilt_down_deg: 0.0,
            vertical_fov_deg: 50.0,
        },
        aspect: 16.0 / 9.0,
    };
    let sending = Instant::now();
    let mut body = None;
    while sending.elapsed() < Duration::from_secs(15) && body.is_none() {
        let mut pose = standing(&view, 2.5);
        pose.t_micros = bridge::time::unix_time_micros();
        camera
            .send(Message::Binary(ClientMsg::Camera(pose).encode().into()))
            .await?;
        tokio::time::sleep(Duration::from_millis(33)).await;
        let snapshot = nodes.snapshot();
        body = snapshot
            .get("webcam")
            .and_then(|node| node.newest.as_ref())
            .filter(|frame| frame.message.view.kind == shared::nodes::NodeSensor::Camera)
            .and_then(|frame| frame.message.frame.bodies.first().cloned());
    }
    let body = body.ok_or_else(|| anyhow::anyhow!("no performer came from the webcam node"))?;
    let hips = body.joints[JointId::SpineBase.index()].position_m;
    println!(
        "the performer reached the link {:.2} s after the first picture, hips at {hips:?} in the \
         camera's space",
        sending.elapsed().as_secs_f32()
    );
    // 2.5 m straight ahead of the lens, as placed from the feet and the camera's height.
    assert!(
        hips.x.abs() < 0.1 && (hips.z - 2.5).abs() < 0.15,
        "{hips:?}"
    );
    listening.close().await;
    Ok(())
}
