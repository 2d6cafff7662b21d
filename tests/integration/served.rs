//! The pages' files as the bridge serves them (issue 12): each bundle precompressed in the
//! encoding the browser accepts (brotli, else gzip, else as it is), with an `ETag` that turns a
//! revalidation into a 304 without the body, kept for good under its content's name and loaded
//! through a revalidated loader; and what a first load and a reload of each page really
//! transfer in headless Chromium.

use std::time::Duration;

use integration_tests::chromium::Chromium;
use integration_tests::{repo_root, spawn_bridge};
use serde_json::Value;
use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};

use crate::browser::prerequisites;

struct Reply {
    status: u16,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Reply {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
}

/// A GET on loopback, its status, headers and body bytes as they came over the wire.
async fn get(port: u16, path: &str, headers: &[(&str, &str)]) -> anyhow::Result<Reply> {
    let mut stream = tokio::net::TcpStream::connect(("127.0.0.1", port)).await?;
    let mut request =
        format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n");
    for (name, value) in headers {
        request.push_str(&format!("{name}: {value}\r\n"));
    }
    request.push_str("\r\n");
    stream.write_all(request.as_bytes()).await?;
    let mut bytes = Vec::new();
    tokio::time::timeout(Duration::from_secs(10), stream.read_to_end(&mut bytes)).await??;
    let split = bytes
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .ok_or_else(|| anyhow::anyhow!("no end of headers"))?;
    let head = String::from_utf8_lossy(&bytes[..split]).into_owned();
    let mut lines = head.lines();
    let status = lines
        .next()
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|c| c.parse().ok())
        .ok_or_else(|| anyhow::anyhow!("no status line"))?;
    let headers = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(n, v)| (n.trim().to_owned(), v.trim().to_owned()))
        .collect();
    Ok(Reply {
        status,
        headers,
        body: bytes[split + 4..].to_vec(),
    })
}

/// The file a bundle's loader (`pkg/{name}.js`) imports: the bundle under its content's name.
fn hashed_module(name: &str) -> Option<String> {
    let loader = std::fs::read_to_string(repo_root().join(format!("www/pkg/{name}.js"))).ok()?;
    let start = loader.find("from './")? + "from './".len();
    let end = start + loader[start..].find('\'')?;
    Some(loader[start..end].to_owned())
}

/// A bundle's `.wasm` under its content's name, when a release build wrote its `.br`.
fn precompressed_wasm(name: &str) -> Option<String> {
    let module = hashed_module(name)?;
    let wasm = format!("{}_bg.wasm", module.strip_suffix(".js")?);
    repo_root()
        .join(format!("www/pkg/{wasm}.br"))
        .is_file()
        .then_some(wasm)
}

#[tokio::test]
async fn bundles_are_served_precompressed_and_revalidated_with_a_304() -> anyhow::Result<()> {
    if prerequisites()?.is_none() {
        return Ok(());
    }
    let pkg = repo_root().join("www/pkg");
    let (Some(operator_wasm), Some(stage_wasm), Some(compat_module)) = (
        precompressed_wasm("operator"),
        precompressed_wasm("stage"),
        hashed_module("stage_compat"),
    ) else {
        // A dev build of the bundles (`cargo xtask web --dev`) writes no compressed variants.
        anyhow::ensure!(
            std::env::var("KEHASTUS_REQUIRE_BROWSER").is_err(),
            "no precompressed bundles in {} (cargo xtask web)",
            pkg.display()
        );
        eprintln!("skipping: no precompressed bundles (a dev build)");
        return Ok(());
    };
    let bridge = spawn_bridge().await?;
    let port = bridge.local_addr().port();
    // The bundles are named after their content and kept for good; their loaders, which the
    // pages import, are asked for again each time.
    let forever = "public, max-age=31536000, immutable";
    for (file, cache_control) in [
        (operator_wasm.as_str(), forever),
        (stage_wasm.as_str(), forever),
        (compat_module.as_str(), forever),
        ("operator.js", "no-cache"),
    ] {
        let path = format!("/pkg/{file}");
        let raw = std::fs::read(pkg.join(file))?;
        for (accepts, encoding, suffix) in [
            ("br, gzip, deflate", Some("br"), ".br"),
            ("gzip, deflate", Some("gzip"), ".gz"),
            ("identity", None, ""),
        ] {
            let reply = get(port, &path, &[("Accept-Encoding", accepts)]).await?;
            assert_eq!(reply.status, 200, "{path} ({accepts})");
            assert_eq!(
                reply.header("content-encoding"),
                encoding,
                "{path} ({accepts})"
            );
            let expected = std::fs::read(pkg.join(format!("{file}{suffix}")))?;
            assert!(
                reply.body == expected,
                "{path} ({accepts}): not the {suffix} file"
            );
            assert_eq!(reply.header("vary"), Some("accept-encoding"));
            assert_eq!(reply.header("cache-control"), Some(cache_control), "{path}");
            let tag = reply
                .header("etag")
                .ok_or_else(|| anyhow::anyhow!("{path}: no ETag"))?
                .to_owned();
            let again = get(
                port,
                &path,
                &[("Accept-Encoding", accepts), ("If-None-Match", &tag)],
            )
            .await?;
            assert_eq!(again.status, 304, "{path} ({accepts}) with its ETag");
            assert!(again.body.is_empty());
            assert_eq!(again.header("etag"), Some(tag.as_str()));
            println!(
                "{path} {accepts:>17}: {:>8} bytes ({:.0} % of {}), then 304",
                reply.body.len(),
                100.0 * reply.body.len() as f64 / raw.len() as f64,
                raw.len()
            );
        }
    }
    // A page itself has validators too; a model in the library is served as it is.
    let page = get(port, "/operator", &[]).await?;
    assert_eq!(page.status, 200);
    let tag = page.header("etag").unwrap_or_default().to_owned();
    let again = get(port, "/operator", &[("If-None-Match", &tag)]).await?;
    assert_eq!(again.status, 304);
    bridge.shutdown().await?;
    Ok(())
}

/// Bytes over the wire for a page's load: the document and every resource, from the browser's
/// own resource timing (`transferSize`: headers and body as received).
const TRANSFERRED: &str = "(() => {
  const entries = [...performance.getEntriesByType('navigation'), ...performance.getEntriesByType('resource')];
  return entries.reduce((sum, e) => sum + (e.transferSize || 0), 0);
})()";

#[tokio::test]
async fn a_reload_transfers_a_small_part_of_a_first_load() -> anyhow::Result<()> {
    let Some(binary) = prerequisites()? else {
        return Ok(());
    };
    if precompressed_wasm("operator").is_none() {
        eprintln!("skipping: no precompressed bundles (a dev build)");
        return Ok(());
    }
    let bridge = spawn_bridge().await?;
    let base = format!("http://{}", bridge.local_addr());
    let token = bridge.token().to_owned();
    let mut chromium = Chromium::launch(&binary).await?;
    let mut figures = Vec::new();
    for (label, path, ready) in [
        (
            "stage",
            "/".to_owned(),
            "window.kehastusStage && kehastusStage.framesReceived > 0",
        ),
        (
            "dashboard",
            format!("/operator?token={token}"),
            "window.kehastusOperator && kehastusOperator.framesReceived > 0",
        ),
    ] {
        chromium.navigate(&format!("{base}{path}")).await?;
        chromium.wait_for(ready, Duration::from_secs(90)).await?;
        // The wasm's fetch ends before it starts: its entry is complete by now.
        let first = chromium.eval(TRANSFERRED).await?.as_f64().unwrap_or(0.0);
        chromium.call("Page.reload", serde_json::json!({})).await?;
        tokio::time::sleep(Duration::from_millis(500)).await;
        chromium.wait_for(ready, Duration::from_secs(90)).await?;
        let reload = chromium.eval(TRANSFERRED).await?.as_f64().unwrap_or(0.0);
        println!(
            "{label}: first load {first:.0} bytes, reload {reload:.0} bytes ({:.2} %)",
            100.0 * reload / first
        );
        figures.push((label, first, reload));
    }
    chromium.close().await;
    bridge.shutdown().await?;
    for (label, first, reload) in &figures {
        assert!(
            *first > 100_000.0,
            "{label}: {first} bytes on a first load?"
        );
        assert!(
            *reload < 0.02 * *first,
            "{label}: a reload transferred {reload} of {first} bytes"
        );
    }
    let figures: Vec<Value> = figures
        .iter()
        .map(|(label, first, reload)| {
            serde_json::json!({"page": label, "first_load_bytes": first, "reload_bytes": reload})
        })
        .collect();
    std::fs::write(
        integration_tests::test_output_dir().join("transfer-figures.json"),
        serde_json::to_string_pretty(&figures)?,
    )?;
    Ok(())
}
