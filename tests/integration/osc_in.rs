//! OSC cues in, from a real UDP socket on 127.0.0.1 with a third-party encoder and decoder
//! (python-osc, `tests/python/osc_cue.py`, as QLab or TouchOSC would send): every cue changes
//! the show as the dashboard's command does; a bad cue is refused with the dashboard's own
//! sentence and changes nothing; a sender outside the allow-list is ignored, unanswered; the
//! dashboard's status counts it; turned off, the port answers no more.

use std::io::{BufRead as _, BufReader, Write as _};
use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use integration_tests::{
    api_state, command, connect_with_token, next_msg, repo_root, spawn_bridge_with, temp_dir,
    upload, venv_python,
};
use serde_json::{Value, json};
use shared::control::{OSC_IN_NAME, OscInSettings};
use shared::show::Command as ShowCommand;
use shared::source::SourceChoice;
use shared::{Role, ServerMsg};

/// python-osc sending cues to a port and reading the replies.
struct CueSender {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl CueSender {
    fn start(python: &std::path::Path, port: u16) -> anyhow::Result<Self> {
        let mut child = Command::new(python)
            .arg(repo_root().join("tests/python/osc_cue.py"))
            .arg(port.to_string())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .context("starting python")?;
        let stdin = child.stdin.take().context("python's stdin")?;
        let stdout = BufReader::new(child.stdout.take().context("python's stdout")?);
        Ok(Self {
            child,
            stdin,
            stdout,
        })
    }

    /// Sends one cue; the reply's status and sentence (`None`: no reply within 2 s).
    fn cue(&mut self, address: &str, args: Value) -> anyhow::Result<Option<(String, String)>> {
        writeln!(self.stdin, "{}", json!([address, args]))?;
        self.stdin.flush()?;
        let mut line = String::new();
        self.stdout.read_line(&mut line)?;
        let reply: Value = serde_json::from_str(&line).context("python's answer")?;
        if reply["timeout"] == json!(true) {
            return Ok(None);
        }
        anyhow::ensure!(
            reply["address"] == json!(format!("/reply{address}")),
            "reply to {address} came as {}",
            reply["address"]
        );
        let body: Value = serde_json::from_str(reply["args"][0].as_str().context("the body")?)?;
        anyhow::ensure!(body["address"] == json!(address), "{body}");
        Ok(Some((
            body["status"].as_str().unwrap_or_default().to_owned(),
            body["data"].as_str().unwrap_or_default().to_owned(),
        )))
    }

    /// Sends a cue that must be applied.
    fn ok(&mut self, address: &str, args: Value) -> anyhow::Result<()> {
        let reply = self.cue(address, args.clone())?;
        anyhow::ensure!(
            reply.as_ref().is_some_and(|(status, _)| status == "ok"),
            "{address} {args}: {reply:?}"
        );
        Ok(())
    }
}

impl Drop for CueSender {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

/// A UDP port free on 127.0.0.1 a moment ago.
/// An OSC bundle of `total` bytes whose first `cut` bytes are a whole bundle: `first` then a
/// filler message, then more filler.
fn bundle_cut_cleanly_at(cut: usize, total: usize, first: &str) -> anyhow::Result<Vec<u8>> {
    let element = |packet: rosc::OscPacket| -> anyhow::Result<Vec<u8>> {
        let bytes = rosc::encoder::encode(&packet)?;
        let mut out = u32::try_from(bytes.len())?.to_be_bytes().to_vec();
        out.extend(bytes);
        Ok(out)
    };
    let filler = |blob_bytes: usize| {
        element(rosc::OscPacket::Message(rosc::OscMessage {
            addr: "/pad".to_owned(),
            args: vec![rosc::OscType::Blob(vec![0; blob_bytes])],
        }))
    };
    let mut bundle = b"#bundle\0".to_vec();
    bundle.extend([0, 0, 0, 0, 0, 0, 0, 1]);
    bundle.extend(element(rosc::OscPacket::Message(rosc::OscMessage {
        addr: first.to_owned(),
        args: vec![],
    }))?);
    // A filler that ends exactly at the cut (elements are multiples of 4 bytes).
    let empty = filler(0)?.len();
    anyhow::ensure!(cut >= bundle.len() + empty && (cut - bundle.len() - empty).is_multiple_of(4));
    bundle.extend(filler(cut - bundle.len() - empty)?);
    anyhow::ensure!(bundle.len() == cut);
    bundle.extend(filler(total - cut - empty)?);
    Ok(bundle)
}

fn free_udp_port() -> anyhow::Result<u16> {
    Ok(UdpSocket::bind("127.0.0.1:0")?.local_addr()?.port())
}

// The sender's pipes and the stranger's socket block: the bridge runs on other threads.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cues_from_an_allowed_sender_run_the_show_and_others_are_ignored() -> anyhow::Result<()> {
    let Some(python) = venv_python("pythonosc")? else {
        return Ok(());
    };
    let bridge =
        spawn_bridge_with(SocketAddr::from(([127, 0, 0, 1], 0)), temp_dir("osc-in")).await?;
    let addr = bridge.local_addr();
    let token = bridge.token().to_owned();
    let (mut operator, _, _) = connect_with_token(addr, Role::Operator, Some(&token)).await?;
    let mannequin = shared::avatar::mannequin::mannequin_glb([0.5, 0.5, 0.5]);
    let (status, body) = upload(addr, "actor.glb", Some(&token), &mannequin).await?;
    anyhow::ensure!(status == 201, "upload: {status} {body}");

    // On with nobody allowed: refused, as the dashboard says it.
    let port = free_udp_port()?;
    let mut settings = OscInSettings {
        enabled: true,
        port,
        allowed_senders: vec![],
    };
    let refused = command(&mut operator, 1, ShowCommand::SetOscIn(settings.clone())).await?;
    assert!(refused.is_err_and(|e| e.contains("nobody")));
    settings.allowed_senders = vec!["127.0.0.1".parse()?];
    assert_eq!(
        command(&mut operator, 2, ShowCommand::SetOscIn(settings.clone())).await?,
        Ok(())
    );
    let mut sender = CueSender::start(&python, port)?;
    // The socket opens a moment after the setting: the first cue may go unanswered.
    let deadline = Instant::now() + Duration::from_secs(5);
    while sender.cue("/kehastus/slot/2/hide", json!([]))?.is_none() {
        anyhow::ensure!(Instant::now() < deadline, "the cue port never answered");
    }
    assert!(!api_state(addr).await?.slots[1].visible);

    sender.ok("/kehastus/slot/2/visible", json!([1]))?;
    sender.ok("/kehastus/slot/3/skeleton", json!([true]))?;
    sender.ok("/kehastus/slot/1/model", json!(["actor.glb"]))?;
    let state = api_state(addr).await?;
    assert!(state.slots[1].visible && state.slots[2].skeleton);
    assert_eq!(state.slots[0].model.as_deref(), Some("actor.glb"));
    sender.ok("/kehastus/slot/1/model", json!([]))?;
    assert_eq!(api_state(addr).await?.slots[0].model, None);
    sender.ok("/kehastus/swap", json!([1, 2]))?;

    // A take recorded and replayed by cues.
    sender.ok("/kehastus/record/start", json!([]))?;
    assert!(api_state(addr).await?.recording.is_some());
    tokio::time::sleep(Duration::from_millis(500)).await;
    sender.ok("/kehastus/record/stop", json!([]))?;
    assert!(api_state(addr).await?.recording.is_none());
    // The takes folder is scanned after the take is closed.
    let deadline = Instant::now() + Duration::from_secs(5);
    let take = loop {
        if let Some(take) = api_state(addr).await?.takes.first() {
            break take.name.clone();
        }
        anyhow::ensure!(Instant::now() < deadline, "no take was listed");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    sender.ok("/kehastus/source/take", json!([take, 0.5, 1]))?;
    assert_eq!(
        api_state(addr).await?.source,
        SourceChoice::Take {
            file: take,
            speed: 0.5,
            looped: true
        }
    );
    sender.ok("/kehastus/pause", json!([]))?;
    sender.ok("/kehastus/seek", json!([0.2]))?;
    sender.ok("/kehastus/play", json!([]))?;
    sender.ok("/kehastus/source/demo", json!([]))?;
    assert_eq!(
        api_state(addr).await?.source,
        SourceChoice::Demo { seed: 1 }
    );

    // The cue list, as QLab runs it: by number, by name, GO on, back.
    let now = api_state(addr).await?;
    let mut forest = now.cue_of_now("Forest", 2.0);
    forest.slots[0].model = Some("actor.glb".to_owned());
    for (id, number, cue) in [(5, 1, now.cue_of_now("Open", 0.0)), (6, 2, forest)] {
        let store = ShowCommand::StoreCue {
            number,
            cue: Box::new(cue),
        };
        assert_eq!(command(&mut operator, id, store).await?, Ok(()));
    }
    sender.ok("/kehastus/cue/go", json!([2]))?;
    let state = api_state(addr).await?;
    assert_eq!(state.cues.current, Some(1));
    assert_eq!(state.slots[0].model.as_deref(), Some("actor.glb"));
    assert_eq!(state.cues.fade_s, 2.0);
    sender.ok("/kehastus/cue/previous", json!([]))?;
    assert_eq!(api_state(addr).await?.slots[0].model, None);
    sender.ok("/kehastus/go", json!([]))?;
    assert_eq!(api_state(addr).await?.cues.current, Some(1));
    sender.ok("/kehastus/go", json!(["Open"]))?;
    assert_eq!(api_state(addr).await?.cues.current, Some(0));

    // Bad cues: the dashboard's sentence, nothing changed.
    let before = api_state(addr).await?;
    let dashboard = command(
        &mut operator,
        3,
        ShowCommand::SetModel {
            slot: 0,
            model: Some("nosuch.vrm".to_owned()),
        },
    )
    .await?
    .expect_err("a missing model");
    let dashboard_slot = command(
        &mut operator,
        4,
        ShowCommand::SetVisible {
            slot: 8,
            visible: false,
        },
    )
    .await?
    .expect_err("slot 9");
    for (address, args, sentence) in [
        (
            "/kehastus/slot/1/model",
            json!(["nosuch.vrm"]),
            dashboard.as_str(),
        ),
        (
            "/kehastus/slot/9/visible",
            json!([0]),
            dashboard_slot.as_str(),
        ),
        (
            "/kehastus/source/take",
            json!(["missing.take"]),
            "there is no take",
        ),
        ("/kehastus/slot/1/visible", json!(["maybe"]), "takes 1 or 0"),
        (
            "/kehastus/cue/go",
            json!([7]),
            "there is no cue 7: cues are 1 to 2",
        ),
        ("/kehastus/go", json!(["Sea"]), "no cue named \"Sea\""),
        ("/cue/1/start", json!([]), "not a Kehastus cue"),
    ] {
        let reply = sender.cue(address, args)?;
        let Some((status, data)) = reply else {
            anyhow::bail!("{address}: no reply");
        };
        assert_eq!(status, "error", "{address}");
        assert!(
            data.contains(sentence),
            "{address}: {data:?}, not {sentence:?}"
        );
    }
    let after = api_state(addr).await?;
    assert_eq!(
        after.revision, before.revision,
        "a refused cue changed the show"
    );

    // A datagram longer than the limit, cut at 8 KiB where a bundle element ends: refused
    // whole (cut, it would be a good bundle that hides slot 2).
    sender.ok("/kehastus/slot/2/visible", json!([1]))?;
    let before = api_state(addr).await?;
    let oversized = bundle_cut_cleanly_at(8192, 11 * 1024, "/kehastus/slot/2/hide")?;
    let local = UdpSocket::bind("127.0.0.1:0")?;
    local.set_read_timeout(Some(Duration::from_secs(2)))?;
    local.send_to(&oversized, ("127.0.0.1", port))?;
    let mut buffer = [0u8; 2048];
    let (length, _) = local
        .recv_from(&mut buffer)
        .context("no answer to the long datagram")?;
    let (_, answer) = rosc::decoder::decode_udp(&buffer[..length])?;
    let rosc::OscPacket::Message(answer) = answer else {
        anyhow::bail!("the answer is a bundle");
    };
    let answer = format!("{:?}", answer.args);
    assert!(
        answer.contains("error") && answer.contains("longer than 8192 bytes"),
        "{answer}"
    );
    let after = api_state(addr).await?;
    assert!(after.slots[1].visible, "the cut datagram was applied");
    assert_eq!(after.revision, before.revision);

    // Another machine (127.0.0.2 is not on the list): ignored, unanswered, counted.
    let stranger = UdpSocket::bind("127.0.0.2:0")?;
    stranger.set_read_timeout(Some(Duration::from_millis(500)))?;
    let cue = rosc::encoder::encode(&rosc::OscPacket::Message(rosc::OscMessage {
        addr: "/kehastus/slot/1/hide".to_owned(),
        args: vec![],
    }))?;
    stranger.send_to(&cue, ("127.0.0.1", port))?;
    let mut buffer = [0u8; 512];
    assert!(
        stranger.recv_from(&mut buffer).is_err(),
        "a stranger was answered"
    );
    assert!(api_state(addr).await?.slots[0].visible);
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        anyhow::ensure!(
            Instant::now() < deadline,
            "the status never counted the cues"
        );
        if let ServerMsg::Status(status) = next_msg(&mut operator).await?
            && let Some(health) = status.outputs.iter().find(|o| o.name == OSC_IN_NAME)
            && health
                .last_error
                .as_deref()
                .is_some_and(|e| e.contains("127.0.0.2"))
        {
            assert!(health.enabled && health.errors >= 6, "{health:?}");
            break;
        }
    }

    // Off: the port answers no more.
    settings.enabled = false;
    assert_eq!(
        command(&mut operator, 5, ShowCommand::SetOscIn(settings)).await?,
        Ok(())
    );
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert_eq!(sender.cue("/kehastus/slot/1/hide", json!([]))?, None);
    assert!(api_state(addr).await?.slots[0].visible);
    bridge.shutdown().await
}
