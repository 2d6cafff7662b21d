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
