//! Headless Chromium, driven over the DevTools protocol (JSON over a WebSocket).
//!
//! A few dozen lines of protocol instead of a CDP crate: the crates generate thousands of types
//! and cost minutes of build time on a two-core CI for the five calls used here.

use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;

use anyhow::{Context as _, bail};
use base64::Engine as _;
use futures_util::{SinkExt as _, StreamExt as _};
use serde_json::{Value, json};
use tokio::io::{AsyncBufReadExt as _, BufReader};
use tokio::process::{Child, Command};
use tokio_tungstenite::tungstenite::Message;

use crate::Ws;

/// Flags under which SwiftShader renders both WebGPU and WebGL2 headless
/// (../shared/notes/toolchain.md).
pub const FLAGS: &[&str] = &[
    "--headless",
    "--no-sandbox",
    "--disable-gpu-sandbox",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--enable-unsafe-webgpu",
    "--enable-features=Vulkan",
    "--use-vulkan=swiftshader",
    "--use-webgpu-adapter=swiftshader",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--enable-gpu",
    "--ignore-gpu-blocklist",
    "--window-size=1280,720",
    "--remote-debugging-port=0",
];

/// A running headless Chromium with one page.
pub struct Chromium {
    child: Child,
    ws: Ws,
    session_id: String,
    next_id: u64,
    profile_dir: PathBuf,
    console: Vec<String>,
}

/// Where Chromium is, if it is installed.
pub fn find_chromium() -> Option<PathBuf> {
    [
        "/usr/bin/chromium",
        "/usr/bin/chromium-browser",
        "/usr/bin/google-chrome",
    ]
    .into_iter()
    .map(PathBuf::from)
    .find(|path| path.is_file())
}

/// What a bench in Chromium needs: Chromium, and the release bundles in `www/pkg` (`loader`, a
/// bundle's `.js`, stands for them). `None`, saying what is missing, where either is.
pub fn bench_prerequisites(loader: &str) -> Option<PathBuf> {
    let Some(binary) = find_chromium() else {
        println!("skipped: Chromium is not installed");
        return None;
    };
    let pkg = crate::repo_root().join("www/pkg");
    if !pkg.join(loader).is_file() {
        println!("skipped: no bundles in {} (cargo xtask web)", pkg.display());
        return None;
    }
    Some(binary)
}

impl Chromium {
    /// Starts Chromium with a fresh profile and opens a blank page.
    pub async fn launch(binary: &std::path::Path) -> anyhow::Result<Self> {
        Self::launch_with(binary, &[]).await
    }

    /// [`Chromium::launch`], with `extra` flags (a fake camera, for one).
    pub async fn launch_with(binary: &std::path::Path, extra: &[String]) -> anyhow::Result<Self> {
        Self::launch_flags(binary, FLAGS, extra).await
    }

    async fn launch_flags(
        binary: &std::path::Path,
        flags: &[&str],
        extra: &[String],
    ) -> anyhow::Result<Self> {
        let profile_dir = std::env::temp_dir().join(format!(
            "kehastus-chromium-{}-{}",
            std::process::id(),
            rand_suffix()
        ));
        std::fs::create_dir_all(&profile_dir)?;
        let mut child = Command::new(binary)
            .args(flags)
            .args(extra)
            .arg(format!("--user-data-dir={}", profile_dir.display()))
            .arg("about:blank")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .kill_on_drop(true)
            .spawn()
            .with_context(|| format!("could not start {}", binary.display()))?;
        let stderr = child.stderr.take().context("no stderr")?;
        let mut lines = BufReader::new(stderr).lines();
        let url = tokio::time::timeout(Duration::from_secs(30), async {
            while let Some(line) = lines.next_line().await? {
                if let Some(url) = line.strip_prefix("DevTools listening on ") {
                    return Ok(url.trim().to_owned());
                }
            }
            bail!("Chromium exited before it listened")
        })
        .await
        .context("Chromium did not start within 30 s")??;
        // Keep draining stderr so Chromium never blocks on a full pipe.
        tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });

        let (ws, _) = tokio_tungstenite::connect_async(&url).await?;
        let mut chromium = Self {
            child,
            ws,
            session_id: String::new(),
            next_id: 1,
            profile_dir,
            console: Vec::new(),
        };
        let target = chromium
            .call_browser("Target.createTarget", json!({"url": "about:blank"}))
            .await?;
        let target_id = target["targetId"]
            .as_str()
            .context("no targetId")?
            .to_owned();
        let attached = chromium
            .call_browser(
                "Target.attachToTarget",
                json!({"targetId": target_id, "flatten": true}),
            )
            .await?;
        chromium.session_id = attached["sessionId"]
            .as_str()
            .context("no sessionId")?
            .to_owned();
        chromium.call("Page.enable", json!({})).await?;
        chromium.call("Runtime.enable", json!({})).await?;
        chromium.call("Log.enable", json!({})).await?;
        Ok(chromium)
    }

    async fn send(
        &mut self,
        session: Option<String>,
        method: &str,
        params: Value,
    ) -> anyhow::Result<Value> {
        let mut answers = self.send_all(session, &[(method, params)]).await?;
        answers.pop().context("no answer")
    }

    /// Sends every request before reading any answer (so the browser gets them back to back),
    /// then returns the answers in order.
    async fn send_all(
        &mut self,
        session: Option<String>,
        requests: &[(&str, Value)],
    ) -> anyhow::Result<Vec<Value>> {
        let mut ids = Vec::with_capacity(requests.len());
        for (method, params) in requests {
            let id = self.next_id;
            self.next_id += 1;
            let mut request = json!({"id": id, "method": method, "params": params});
            if let Some(session) = &session {
                request["sessionId"] = Value::String(session.clone());
            }
            self.ws
                .send(Message::Text(request.to_string().into()))
                .await?;
            ids.push((id, *method));
        }
        let mut answers: Vec<Option<Value>> = vec![None; ids.len()];
        tokio::time::timeout(Duration::from_secs(30), async {
            while answers.iter().any(Option::is_none) {
                let Some(message) = self.ws.next().await else {
                    bail!("Chromium closed the DevTools connection");
                };
                let Message::Text(text) = message? else {
                    continue;
                };
                let value: Value = serde_json::from_str(&text)?;
                let Some(index) = ids
                    .iter()
                    .position(|(id, _)| value["id"].as_u64() == Some(*id))
                else {
                    // An event; keep what the page said.
                    if let Some(line) = console_line(&value) {
                        self.console.push(line);
                    }
                    continue;
                };
                if let Some(error) = value.get("error") {
                    bail!("{} failed: {error}", ids[index].1);
                }
                answers[index] = Some(value["result"].clone());
            }
            Ok(())
        })
        .await
        .with_context(|| {
            format!(
                "{:?} got no answer within 30 s",
                ids.iter().map(|i| i.1).collect::<Vec<_>>()
            )
        })??;
        Ok(answers.into_iter().flatten().collect())
    }

    async fn call_browser(&mut self, method: &str, params: Value) -> anyhow::Result<Value> {
        self.send(None, method, params).await
    }

    /// Calls a method on the page.
    pub async fn call(&mut self, method: &str, params: Value) -> anyhow::Result<Value> {
        let session = Some(self.session_id.clone());
        self.send(session, method, params).await
    }

    /// Calls several methods on the page, sent back to back before any answer is read: input
    /// events that must reach the page in one go (a press and its release).
    pub async fn call_all(&mut self, calls: &[(&str, Value)]) -> anyhow::Result<Vec<Value>> {
        let session = Some(self.session_id.clone());
        self.send_all(session, calls).await
    }

    /// Opens `url` in the page.
    pub async fn navigate(&mut self, url: &str) -> anyhow::Result<()> {
        let result = self.call("Page.navigate", json!({"url": url})).await?;
        if let Some(error) = result.get("errorText") {
            bail!("navigating to {url} failed: {error}");
        }
        Ok(())
    }

    /// Evaluates a JavaScript expression in the page and returns its value as JSON.
    pub async fn eval(&mut self, expression: &str) -> anyhow::Result<Value> {
        let result = self
            .call(
                "Runtime.evaluate",
                json!({"expression": expression, "returnByValue": true, "awaitPromise": true}),
            )
            .await?;
        if let Some(exception) = result.get("exceptionDetails") {
            bail!("{expression} threw: {exception}");
        }
        Ok(result["result"]["value"].clone())
    }

    /// Polls `expression` until it is truthy; returns its last value.
    pub async fn wait_for(&mut self, expression: &str, timeout: Duration) -> anyhow::Result<Value> {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let value = self.eval(expression).await?;
            let truthy = !matches!(value, Value::Null | Value::Bool(false))
                && value != json!(0)
                && value != json!("");
            if truthy {
                return Ok(value);
            }
            if tokio::time::Instant::now() >= deadline {
                bail!("{expression} was still {value} after {timeout:?}");
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    }

    /// Waits until the number `expression` evaluates to has grown by at least `by` from what it
    /// is now: for events the page counts (repaints, frames drawn), instead of a fixed sleep.
    pub async fn wait_for_growth(
        &mut self,
        expression: &str,
        by: f64,
        timeout: Duration,
    ) -> anyhow::Result<f64> {
        let start = self.eval(expression).await?.as_f64().with_context(|| {
            format!("{expression} is not a number (is the page's script running?)")
        })?;
        let target = start + by;
        let grown = self
            .wait_for(
                &format!("({expression}) >= {target} && ({expression})"),
                timeout,
            )
            .await?;
        Ok(grown.as_f64().unwrap_or(target))
    }

    /// Everything the page wrote to its console so far, and its uncaught exceptions.
    pub fn console(&self) -> String {
        self.console.join("\n")
    }

    /// A PNG screenshot of the page.
    pub async fn screenshot(&mut self) -> anyhow::Result<Vec<u8>> {
        let result = self
            .call("Page.captureScreenshot", json!({"format": "png"}))
            .await?;
        let data = result["data"].as_str().context("no screenshot data")?;
        Ok(base64::engine::general_purpose::STANDARD.decode(data)?)
    }

    /// The CPU time Chromium has used so far, all its processes together (the GPU process's
    /// SwiftShader included), from `/proc`; `None` where there is no `/proc`.
    pub fn cpu_time(&self) -> Option<Duration> {
        let ticks = self
            .processes()?
            .iter()
            .filter_map(|&pid| proc_stat_ticks(&format!("/proc/{pid}/stat")).map(|(_, t)| t))
            .sum();
        Some(ticks_to_duration(ticks))
    }

    /// The CPU time each of Chromium's live threads has used so far, summed by process type
    /// and thread name (`gpu-process/Thread<>`, `renderer/chromium`, …; digits dropped,
    /// so a pool's workers add up): where a frame's cost goes. Threads that ended are not in it.
    pub fn cpu_time_by_thread(&self) -> Option<std::collections::BTreeMap<String, Duration>> {
        let mut by_name = std::collections::BTreeMap::new();
        for pid in self.processes()? {
            let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            // Chromium rewrites its children's command lines into one space-separated string.
            let kind = String::from_utf8_lossy(&cmdline)
                .split(['\0', ' '])
                .find_map(|arg| arg.strip_prefix("--type=").map(str::to_owned))
                .unwrap_or_else(|| "browser".to_owned());
            let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
                continue;
            };
            for task in tasks.filter_map(Result::ok) {
                let Some((name, ticks)) =
                    proc_stat_ticks(&task.path().join("stat").to_string_lossy())
                else {
                    continue;
                };
                let name: String = name.chars().filter(|c| !c.is_ascii_digit()).collect();
                *by_name
                    .entry(format!("{kind}/{name}"))
                    .or_insert(Duration::ZERO) += ticks_to_duration(ticks);
            }
        }
        Some(by_name)
    }

    /// The browser's process and all its descendants.
    fn processes(&self) -> Option<Vec<u32>> {
        let root = self.child.id()?;
        // Every process's parent.
        let mut parents: Vec<(u32, u32)> = Vec::new();
        for entry in std::fs::read_dir("/proc").ok()?.filter_map(Result::ok) {
            let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
                continue;
            };
            let ppid = stat
                .rsplit_once(')')
                .and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
            if let Some(ppid) = ppid {
                parents.push((pid, ppid));
            }
        }
        let mut tree = vec![root];
        let mut all = Vec::new();
        while let Some(pid) = tree.pop() {
            all.push(pid);
            tree.extend(parents.iter().filter(|&&(_, p)| p == pid).map(|&(c, _)| c));
        }
        Some(all)
    }

    /// Closes the browser.
    pub async fn close(mut self) {
        self.call_browser("Browser.close", json!({})).await.ok();
        tokio::time::timeout(Duration::from_secs(5), self.child.wait())
            .await
            .ok();
    }
}

impl Drop for Chromium {
    fn drop(&mut self) {
        self.child.start_kill().ok();
        std::fs::remove_dir_all(&self.profile_dir).ok();
    }
}

/// A `/proc/…/stat` file's command name and user + system clock ticks.
fn proc_stat_ticks(path: &str) -> Option<(String, u64)> {
    let stat = std::fs::read_to_string(path).ok()?;
    let (head, rest) = stat.rsplit_once(')')?;
    let name = head.split_once('(').map_or("", |(_, n)| n).to_owned();
    // After the command's closing parenthesis: state, ppid, … utime (14th field), stime.
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let number = |i: usize| fields.get(i).and_then(|f| f.parse::<u64>().ok());
    Some((name, number(11)? + number(12)?))
}

/// The kernel's clock ticks are a hundredth of a second on Linux.
fn ticks_to_duration(ticks: u64) -> Duration {
    Duration::from_millis(ticks * 10)
}

fn console_line(event: &Value) -> Option<String> {
    let params = &event["params"];
    match event["method"].as_str()? {
        "Runtime.consoleAPICalled" => {
            let args: Vec<String> = params["args"]
                .as_array()?
                .iter()
                .map(|arg| match &arg["value"] {
                    Value::String(text) => text.clone(),
                    Value::Null => arg["description"].as_str().unwrap_or("").to_owned(),
                    other => other.to_string(),
                })
                .collect();
            Some(format!(
                "console.{}: {}",
                params["type"].as_str()?,
                args.join(" ")
            ))
        }
        "Runtime.exceptionThrown" => Some(format!(
            "exception: {}",
            params["exceptionDetails"]["exception"]["description"]
                .as_str()
                .or(params["exceptionDetails"]["text"].as_str())?
        )),
        "Log.entryAdded" => Some(format!(
            "log.{}: {}",
            params["entry"]["level"].as_str()?,
            params["entry"]["text"].as_str()?
        )),
        _ => None,
    }
}

fn rand_suffix() -> u128 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos())
}
