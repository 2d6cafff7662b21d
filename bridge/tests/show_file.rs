//! The show file under `kill -9`: the real binary takes a stream of commands and is killed at
//! random moments; every time, the show file it leaves is whole, readable, and holds at least
//! every change the bridge had confirmed.

use std::process::Stdio;
use std::time::Duration;

use bridge::show::store::ShowFile;
use futures_util::{SinkExt as _, StreamExt as _};
use shared::protocol::{ClientHello, Message as _, PROTOCOL_VERSION};
use shared::show::{CalibrationSettings, Command};
use shared::{ClientMsg, Role, ServerMsg};
use tokio::io::{AsyncBufReadExt as _, BufReader};
use tokio_tungstenite::tungstenite::Message;

/// The operator URL the binary prints: `operator: http://HOST:PORT/operator?token=T`.
fn parse_operator_url(line: &str) -> Option<(u16, String)> {
    let rest = line.trim().strip_prefix("operator: http://")?;
    let (_host, rest) = rest.split_once(':')?;
    let (port, rest) = rest.split_once('/')?;
    let token = rest.strip_prefix("operator?token=")?;
    Some((port.parse().ok()?, token.to_owned()))
}

#[tokio::test]
async fn kill_9_during_saves_never_leaves_a_broken_show_file() {
    let dir = std::env::temp_dir().join(format!("kehastus-showfile-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let file = ShowFile::new(dir.join("show.json"));
    let mut last_confirmed_yaw = -1.0f32;
    for round in 0..6u32 {
        let mut child = tokio::process::Command::new(env!("CARGO_BIN_EXE_kehastus"))
            .args(["--bind", "127.0.0.1", "--port", "0", "--data"])
            .arg(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .kill_on_drop(true)
            .spawn()
            .unwrap();
        let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
        let (port, token) = tokio::time::timeout(Duration::from_secs(20), async {
            loop {
                let line = lines
                    .next_line()
                    .await
                    .unwrap()
                    .expect("the bridge printed no URL");
                if let Some(found) = parse_operator_url(&line) {
                    return found;
                }
            }
        })
        .await
        .unwrap();
        tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });

        // The show came back as the last round left it, with the same token.
        if round > 0 {
            let saved = file.load().unwrap().unwrap();
            assert_eq!(saved.token, token);
        }

        let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://127.0.0.1:{port}/ws"))
            .await
            .unwrap();
        let hello = ClientMsg::Hello(ClientHello {
            protocol_version: PROTOCOL_VERSION,
            role: Role::Operator,
            name: "kill test".to_owned(),
            token: Some(token),
        });
        ws.send(Message::Binary(hello.encode().into()))
            .await
            .unwrap();

        // Commands as fast as the bridge takes them, each a new yaw; killed at a moment that
        // differs every round.
        let kill_after = Duration::from_millis(150 + u64::from(round) * 97);
        let started = tokio::time::Instant::now();
        let base = last_confirmed_yaw.max(0.0);
        let mut id = 0u32;
        let mut sent_yaw = std::collections::HashMap::new();
        while started.elapsed() < kill_after {
            id += 1;
            let yaw = base + id as f32 * 0.01;
            sent_yaw.insert(id, yaw);
            let calibration = CalibrationSettings {
                yaw_deg: yaw.min(180.0),
                ..CalibrationSettings::default()
            };
            let command = ClientMsg::Command {
                id,
                command: Command::SetCalibration(calibration),
            };
            ws.send(Message::Binary(command.encode().into()))
                .await
                .unwrap();
            // Read what has arrived, without waiting long.
            while let Ok(Some(Ok(message))) =
                tokio::time::timeout(Duration::from_millis(2), ws.next()).await
            {
                if let Message::Binary(bytes) = message
                    && let Ok(ServerMsg::Reply {
                        id, result: Ok(()), ..
                    }) = ServerMsg::decode(&bytes)
                {
                    last_confirmed_yaw = last_confirmed_yaw.max(sent_yaw[&id].min(180.0));
                }
            }
        }
        child.start_kill().unwrap();
        child.wait().await.unwrap();

        let saved = file
            .load()
            .unwrap_or_else(|err| panic!("round {round}: {err}"))
            .expect("a show file");
        let yaw = saved.show.calibration.yaw_deg;
        assert!(
            yaw + 1e-4 >= last_confirmed_yaw,
            "round {round}: a confirmed change was lost (file {yaw}, confirmed {last_confirmed_yaw})"
        );
        assert!(id > 3, "round {round}: only {id} commands sent");
    }
    assert!(last_confirmed_yaw > 0.0, "no command was ever confirmed");
    std::fs::remove_dir_all(&dir).ok();
}
