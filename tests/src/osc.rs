//! A third-party OSC receiver for the tests: python-osc listening on a loopback port
//! (`tests/python/osc_receive.py`, in the venv `cargo xtask test` makes).

use std::io::{BufRead as _, BufReader};
use std::net::SocketAddr;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use serde_json::Value;

use crate::repo_root;

/// One OSC message as python-osc read it.
pub type Received = (String, Vec<Value>);

/// python-osc listening on a loopback port; what it read, a datagram per entry.
pub struct OscReceiver {
    child: Child,
    port: u16,
    /// What it read, a datagram per entry.
    pub datagrams: mpsc::Receiver<Vec<Received>>,
}

impl OscReceiver {
    /// Starts a receiver that takes at most `count` datagrams and gives up after `idle_s`
    /// seconds without one.
    pub fn start(python: &Path, count: usize, idle_s: f32) -> anyhow::Result<Self> {
        let mut child = Command::new(python)
            .arg(repo_root().join("tests/python/osc_receive.py"))
            .args([count.to_string(), idle_s.to_string()])
            .stdout(Stdio::piped())
            .spawn()
            .context("starting python")?;
        let mut stdout = BufReader::new(child.stdout.take().context("python's stdout")?);
        let mut first = String::new();
        stdout.read_line(&mut first)?;
        let port: u16 = first.trim().parse().context("the receiver's port")?;
        let (tx, datagrams) = mpsc::channel();
        std::thread::Builder::new()
            .name("osc-receiver".to_owned())
            .spawn(move || {
                for line in stdout.lines().map_while(Result::ok) {
                    let Ok(parsed) = serde_json::from_str::<Vec<Received>>(&line) else {
                        continue;
                    };
                    if tx.send(parsed).is_err() {
                        return;
                    }
                }
            })?;
        Ok(Self {
            child,
            port,
            datagrams,
        })
    }

    /// Where it listens.
    pub fn addr(&self) -> SocketAddr {
        SocketAddr::from(([127, 0, 0, 1], self.port))
    }

    /// Up to `count` datagrams, waiting at most `within` (without blocking the runtime).
    pub async fn collect(&self, count: usize, within: Duration) -> Vec<Vec<Received>> {
        let deadline = Instant::now() + within;
        let mut out = Vec::new();
        while out.len() < count && Instant::now() < deadline {
            match self.datagrams.try_recv() {
                Ok(datagram) => out.push(datagram),
                Err(_) => tokio::time::sleep(Duration::from_millis(10)).await,
            }
        }
        out
    }
}

impl Drop for OscReceiver {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}
