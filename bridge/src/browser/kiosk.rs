//! `kehastus open-stage`: the stage in a kiosk window (no bars, no tabs) on the projector's
//! display, opened once the bridge answers and opened again if the browser crashes, so a show
//! PC that boots into it needs nobody at the keyboard.

use std::ffi::OsString;
use std::path::PathBuf;
use std::time::Duration;

/// The port a bridge address without one means.
const DEFAULT_PORT: u16 = crate::config::DEFAULT_PORT;
/// How often a bridge that does not answer yet is tried again.
const BRIDGE_RETRY: Duration = Duration::from_secs(1);

/// Where the bridge is: `http://HOST:PORT`, `HOST:PORT` or `HOST`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BridgeAddress {
    /// A name or an IP address (IPv6 in brackets).
    pub host: String,
    /// Its port.
    pub port: u16,
}

impl std::str::FromStr for BridgeAddress {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let rest = text.strip_prefix("http://").unwrap_or(text);
        if rest.contains("://") {
            return Err(format!("{text}: the bridge serves http://, nothing else"));
        }
        let rest = rest.trim_end_matches('/');
        let authority: axum::http::uri::Authority = rest
            .parse()
            .map_err(|_| format!("{text} is not an address like http://192.168.1.10:8420"))?;
        // `http` reads a port past 65535 as none at all.
        let bad_port = rest
            .rsplit_once(':')
            .filter(|(host, _)| !host.starts_with('[') || host.ends_with(']'))
            .is_some_and(|(_, port)| port.parse::<u16>().is_err());
        if authority.host().is_empty() || bad_port || rest.contains('/') || rest.contains('@') {
            return Err(format!(
                "{text} is not an address like http://192.168.1.10:8420"
            ));
        }
        Ok(Self {
            host: authority.host().to_owned(),
            port: authority.port_u16().unwrap_or(DEFAULT_PORT),
        })
    }
}

impl BridgeAddress {
    /// The stage page showing `output`.
    pub fn stage_url(&self, output: &str) -> String {
        format!("http://{}:{}/?output={output}", self.host, self.port)
    }

    /// Whether the bridge takes a connection now.
    async fn answers(&self) -> bool {
        let host = self.host.trim_start_matches('[').trim_end_matches(']');
        tokio::time::timeout(
            BRIDGE_RETRY,
            tokio::net::TcpStream::connect((host, self.port)),
        )
        .await
        .is_ok_and(|connected| connected.is_ok())
    }
}

/// What `open-stage` opens, and how.
#[derive(Clone, Debug)]
pub struct KioskOptions {
    /// The bridge serving the stage.
    pub bridge: BridgeAddress,
    /// The show's output to show (checked by [`shared::names::validate_output_name`]).
    pub output: String,
    /// The browser's program.
    pub browser: PathBuf,
    /// The browser's own profile for this output, so it opens its own window even when the
    /// browser runs already, and two outputs get two windows.
    pub profile_dir: PathBuf,
    /// The top-left corner of the projector's display on the desktop, pixels.
    pub position: Option<(i32, i32)>,
    /// More arguments for the browser, before the address.
    pub extra_args: Vec<String>,
}

/// Why the stage could not be kept open.
#[derive(Debug, thiserror::Error)]
pub enum KioskError {
    /// The output name is not one the show can have.
    #[error("{0}")]
    Output(String),
    /// The browser could not be started at all.
    #[error("cannot start {browser}: {source}")]
    Start {
        /// The program.
        browser: String,
        /// What the system said.
        source: std::io::Error,
    },
}

/// The browser's arguments (not its program) for the stage in kiosk mode.
pub fn command_line(options: &KioskOptions) -> Vec<OsString> {
    let mut user_data_dir = OsString::from("--user-data-dir=");
    user_data_dir.push(&options.profile_dir);
    let mut args: Vec<OsString> = vec![
        "--kiosk".into(),
        user_data_dir,
        "--no-first-run".into(),
        "--no-default-browser-check".into(),
        // No dialog, bubble or bar may cover the stage: not after a crash, not to translate.
        "--noerrdialogs".into(),
        "--disable-session-crashed-bubble".into(),
        "--hide-crash-restore-bubble".into(),
        "--disable-infobars".into(),
        "--disable-features=Translate".into(),
        "--check-for-update-interval=31536000".into(),
        // A touch on a projected touch wall must not zoom or go back a page.
        "--disable-pinch".into(),
        "--overscroll-history-navigation=0".into(),
        "--autoplay-policy=no-user-gesture-required".into(),
    ];
    if let Some((x, y)) = options.position {
        args.push(format!("--window-position={x},{y}").into());
    }
    args.extend(options.extra_args.iter().map(OsString::from));
    args.push(options.bridge.stage_url(&options.output).into());
    args
}

/// Opens the stage once the bridge answers and keeps it open until `stop`, or until the
/// browser is closed by hand (it exits cleanly); a crash opens it again.
///
/// # Errors
/// [`KioskError`] when the output is not valid or the browser cannot be started.
pub async fn run(options: &KioskOptions, stop: impl Future<Output = ()>) -> Result<(), KioskError> {
    shared::names::validate_output_name(&options.output).map_err(KioskError::Output)?;
    tokio::pin!(stop);
    let mut backoff = crate::restart::Backoff::default();
    loop {
        let mut said_waiting = false;
        while !options.bridge.answers().await {
            if !said_waiting {
                tracing::info!(
                    "waiting for the bridge at {}:{}",
                    options.bridge.host,
                    options.bridge.port
                );
                said_waiting = true;
            }
            tokio::select! {
                () = tokio::time::sleep(BRIDGE_RETRY) => {}
                () = &mut stop => return Ok(()),
            }
        }
        let mut child = tokio::process::Command::new(&options.browser)
            .args(command_line(options))
            // Chromium talks a lot on stderr (D-Bus, GPU probing): not into the show's log.
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .kill_on_drop(true)
            .spawn()
            .map_err(|source| KioskError::Start {
                browser: options.browser.display().to_string(),
                source,
            })?;
        let started = tokio::time::Instant::now();
        tracing::info!(
            "the stage of output {:?} is open in {} (process {})",
            options.output,
            options.browser.display(),
            child.id().unwrap_or(0)
        );
        let status = tokio::select! {
            status = child.wait() => status,
            () = &mut stop => {
                child.kill().await.ok();
                return Ok(());
            }
        };
        match status {
            Ok(status) if status.success() => {
                tracing::info!("the stage's browser was closed: not opening it again");
                return Ok(());
            }
            Ok(status) => {
                tracing::warn!("the stage's browser stopped ({status}): opening it again")
            }
            Err(why) => tracing::warn!("the stage's browser is lost ({why}): opening it again"),
        }
        tokio::select! {
            () = tokio::time::sleep(backoff.after(started.elapsed())) => {}
            () = &mut stop => return Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bridge_addresses_are_read_with_or_without_scheme_and_port() {
        let read = |text: &str| text.parse::<BridgeAddress>();
        assert_eq!(
            read("http://192.168.1.10:8421/"),
            Ok(BridgeAddress {
                host: "192.168.1.10".to_owned(),
                port: 8421
            })
        );
        assert_eq!(read("showpc").map(|a| a.port), Ok(DEFAULT_PORT));
        assert_eq!(read("[::1]:9000").map(|a| a.host), Ok("[::1]".to_owned()));
        for bad in [
            "https://showpc",
            "showpc/stage",
            "",
            "user@showpc",
            "showpc:99999",
        ] {
            assert!(read(bad).is_err(), "{bad} was read");
        }
    }

    #[test]
    fn the_kiosk_command_line_ends_with_the_output_stage_and_places_the_window() {
        let options = KioskOptions {
            bridge: "localhost:8420".parse().unwrap(),
            output: "side".to_owned(),
            browser: PathBuf::from("chromium"),
            profile_dir: PathBuf::from("/data/stage-browser/side"),
            position: Some((1920, 0)),
            extra_args: vec!["--headless".to_owned()],
        };
        let args = command_line(&options);
        let text: Vec<String> = args
            .iter()
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        assert_eq!(text[0], "--kiosk");
        assert!(text.contains(&"--user-data-dir=/data/stage-browser/side".to_owned()));
        assert!(text.contains(&"--window-position=1920,0".to_owned()));
        assert_eq!(text[text.len() - 2], "--headless");
        assert_eq!(text[text.len() - 1], "http://localhost:8420/?output=side");
    }
}
