//! The Hello exchange: a client of another protocol version, or one that sends garbage, is
//! refused with a reason a person can read, and the socket closes.

use futures_util::{SinkExt as _, StreamExt as _};
use integration_tests::{connect, next_msg, spawn_bridge};
use shared::protocol::{ClientHello, ClientStats, Message as _, PROTOCOL_VERSION};
use shared::{ClientMsg, Role, ServerMsg};
use tokio_tungstenite::tungstenite::Message;

async fn refusal_for(first_message: Message) -> anyhow::Result<(String, Option<String>)> {
    let bridge = spawn_bridge().await?;
    let mut ws = connect(bridge.local_addr(), "").await?;
    assert!(matches!(next_msg(&mut ws).await?, ServerMsg::Hello(_)));
    ws.send(first_message).await?;
    let ServerMsg::Refused { reason } = next_msg(&mut ws).await? else {
        anyhow::bail!("expected a refusal");
    };
    let close_reason = match ws.next().await {
        Some(Ok(Message::Close(Some(frame)))) => Some(frame.reason.to_string()),
        _ => None,
    };
    bridge.shutdown().await?;
    Ok((reason, close_reason))
}

#[tokio::test]
async fn another_protocol_version_is_refused_with_a_reason() -> anyhow::Result<()> {
    let mut bytes = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role: Role::Stage,
        name: "old page".to_owned(),
        token: None,
    })
    .encode();
    bytes[4..6].copy_from_slice(&(PROTOCOL_VERSION + 1).to_le_bytes());
    let (reason, close) = refusal_for(Message::Binary(bytes.into())).await?;
    let expected = format!("protocol version {} is not supported", PROTOCOL_VERSION + 1);
    assert!(reason.contains(&expected), "{reason}");
    assert!(close.is_some_and(|c| c.contains("protocol version")));
    Ok(())
}

#[tokio::test]
async fn garbage_or_a_missing_hello_is_refused() -> anyhow::Result<()> {
    let (reason, _) = refusal_for(Message::Binary(b"GET / HTTP/1.1".to_vec().into())).await?;
    assert!(reason.contains("not a Kehastus message"), "{reason}");
    let (reason, _) = refusal_for(Message::Text("{not json".into())).await?;
    assert!(reason.contains("malformed"), "{reason}");
    let stats = ClientMsg::Stats(ClientStats::default()).encode();
    let (reason, _) = refusal_for(Message::Binary(stats.into())).await?;
    assert!(reason.contains("must be a Hello"), "{reason}");
    Ok(())
}

#[tokio::test]
async fn bad_messages_after_hello_change_nothing() -> anyhow::Result<()> {
    let bridge = spawn_bridge().await?;
    let mut ws = integration_tests::connect_as(bridge.local_addr(), Role::Stage).await?;
    ws.send(Message::Binary(vec![0xff; 40].into())).await?;
    ws.send(Message::Text("hello?".into())).await?;
    // The stream goes on.
    let mut frames = 0;
    while frames < 10 {
        if let ServerMsg::Frame(_) = next_msg(&mut ws).await? {
            frames += 1;
        }
    }
    bridge.shutdown().await
}

#[tokio::test]
async fn a_websocket_ping_and_close_are_answered_between_the_frames() -> anyhow::Result<()> {
    use tokio_tungstenite::tungstenite::protocol::CloseFrame;
    let bridge = spawn_bridge().await?;
    let mut ws = integration_tests::connect_as(bridge.local_addr(), Role::Stage).await?;
    ws.send(Message::Ping(b"still there?".to_vec().into()))
        .await?;
    let mut frames_before_pong = 0;
    let deadline = tokio::time::Instant::now() + std::time::Duration::from_secs(5);
    loop {
        match tokio::time::timeout_at(deadline, ws.next()).await? {
            Some(Ok(Message::Pong(payload))) => {
                assert_eq!(payload.as_ref(), b"still there?");
                break;
            }
            Some(Ok(Message::Binary(bytes))) => {
                // Every frame whole between the answers.
                ServerMsg::decode(&bytes)?;
                frames_before_pong += 1;
            }
            other => anyhow::bail!("expected frames and a pong, got {other:?}"),
        }
    }
    assert!(frames_before_pong < 10, "the pong came at once");
    ws.send(Message::Close(Some(CloseFrame {
        code: 1000.into(),
        reason: "done".into(),
    })))
    .await?;
    // Frames written before the answer may still come; then the answer, then the end.
    let answer = loop {
        match tokio::time::timeout_at(deadline, ws.next()).await? {
            Some(Ok(Message::Binary(_))) => {}
            Some(Ok(Message::Close(frame))) => break frame,
            other => anyhow::bail!("expected the close answer, got {other:?}"),
        }
    };
    assert_eq!(answer.map(|frame| u16::from(frame.code)), Some(1000));
    assert!(
        matches!(
            tokio::time::timeout_at(deadline, ws.next()).await?,
            None | Some(Err(_))
        ),
        "the socket closes after the close handshake"
    );
    bridge.shutdown().await
}

#[tokio::test]
async fn a_hello_sent_with_the_upgrade_request_is_read() -> anyhow::Result<()> {
    use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
    use tokio_tungstenite::tungstenite::protocol::frame::Frame;
    use tokio_tungstenite::tungstenite::protocol::frame::coding::{Data, OpCode};
    let bridge = spawn_bridge().await?;
    let addr = bridge.local_addr();
    let hello = ClientMsg::Hello(ClientHello {
        protocol_version: PROTOCOL_VERSION,
        role: Role::Preview,
        name: "eager".to_owned(),
        token: None,
    })
    .encode();
    let mut frame = Frame::message(hello, OpCode::Data(Data::Binary), true);
    frame.header_mut().mask = Some([7, 1, 9, 3]);
    let mut bytes = format!(
        "GET /ws HTTP/1.1\r\nHost: {addr}\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n\
         Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n"
    )
    .into_bytes();
    frame.format(&mut bytes)?;
    // One write: the request and the first message in the same packet.
    let mut stream = tokio::net::TcpStream::connect(addr).await?;
    stream.write_all(&bytes).await?;
    let mut head = Vec::new();
    while !head.ends_with(b"\r\n\r\n") {
        let mut byte = [0];
        tokio::time::timeout(
            std::time::Duration::from_secs(5),
            stream.read_exact(&mut byte),
        )
        .await??;
        head.push(byte[0]);
    }
    let head = String::from_utf8(head)?;
    assert!(head.starts_with("HTTP/1.1 101"), "{head}");
    assert!(
        head.to_ascii_lowercase()
            .contains("sec-websocket-accept: s3pplmbitxaq9kygzzhzrbk+xoo="),
        "RFC 6455's own example key answered: {head}"
    );
    let mut ws = tokio_tungstenite::WebSocketStream::from_raw_socket(
        tokio_tungstenite::MaybeTlsStream::Plain(stream),
        tokio_tungstenite::tungstenite::protocol::Role::Client,
        None,
    )
    .await;
    assert!(matches!(next_msg(&mut ws).await?, ServerMsg::Hello(_)));
    assert!(
        matches!(next_msg(&mut ws).await?, ServerMsg::Access { .. }),
        "the Hello that came with the request was read"
    );
    bridge.shutdown().await
}

#[tokio::test]
async fn a_request_to_the_stream_that_is_not_a_websocket_is_told_why() -> anyhow::Result<()> {
    let bridge = spawn_bridge().await?;
    let url = format!("http://{}/ws", bridge.local_addr());
    let (status, body) = integration_tests::http("GET", &url, &[], &[]).await?;
    assert_eq!(status, 426, "{body}");
    assert!(body.contains("/ws is a WebSocket"), "{body}");
    bridge.shutdown().await
}
