//! The third-party example client (`www/examples/joints.html`, plain JavaScript on the JSON
//! stream, as docs/PROTOCOL.md describes it) in headless Chromium: it is served, speaks the
//! bridge's protocol version, receives frames and draws the demo's performers.

use std::time::Duration;

use integration_tests::chromium::Chromium;
use integration_tests::{repo_root, spawn_bridge};
use shared::protocol::PROTOCOL_VERSION;

#[test]
fn the_example_speaks_this_protocol_version() {
    let page = std::fs::read_to_string(repo_root().join("www/examples/joints.html")).unwrap();
    assert!(
        page.contains(&format!("const PROTOCOL_VERSION = {PROTOCOL_VERSION};")),
        "www/examples/joints.html must say PROTOCOL_VERSION = {PROTOCOL_VERSION} (and \
         docs/PROTOCOL.md what changed)"
    );
}

#[tokio::test]
async fn the_example_client_draws_the_demo_from_the_json_stream() -> anyhow::Result<()> {
    let Some(binary) = super::browser::prerequisites()? else {
        return Ok(());
    };
    let bridge = spawn_bridge().await?;
    let mut chromium = Chromium::launch(&binary).await?;
    chromium
        .navigate(&format!(
            "http://{}/examples/joints.html",
            bridge.local_addr()
        ))
        .await?;
    let frames = chromium
        .wait_for(
            // The page may have no body yet right after navigating (it raced under load).
            "document.body && Number(document.body.dataset.frames) >= 30 \
             && Number(document.body.dataset.shown) >= 2 \
             && document.getElementById('status').textContent",
            Duration::from_secs(15),
        )
        .await?;
    let status = frames.as_str().unwrap_or_default().to_owned();
    assert!(status.starts_with("frame "), "{status}");
    // The drawing: coloured lines on the dark page.
    let coloured = chromium
        .eval(
            "(() => { const c = document.getElementById('stage'); \
             const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; \
             let n = 0; for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0) n++; return n; })()",
        )
        .await?;
    assert!(
        coloured.as_u64().unwrap_or(0) > 500,
        "{coloured} pixels drawn"
    );
    println!("the example client: {status}, {coloured} pixels drawn");
    chromium.close().await;
    bridge.shutdown().await
}
