//! The `Host` check: the bridge answers only to names a theatre LAN gives it, so a web page
//! elsewhere cannot rebind its own domain name to the bridge's address (DNS rebinding) and read
//! `/api/state`, `/healthz`, `/metrics` or the stream from a browser on the LAN. Names that
//! public DNS cannot hand out pass: IP addresses, `localhost`, one-word machine names, and
//! `.local` / `.lan` / `.home.arpa` / `.internal` names; any other with `--allow-host`.

use std::net::IpAddr;
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

/// Suffixes of names only a local network resolves.
const LOCAL_SUFFIXES: [&str; 4] = [".local", ".lan", ".home.arpa", ".internal"];

/// The names the bridge answers to besides the local ones.
#[derive(Clone, Debug, Default)]
pub struct AllowedHosts {
    extra: Arc<[String]>,
}

impl AllowedHosts {
    /// The local names and `extra` (given with `--allow-host`, any case).
    pub fn new(extra: &[String]) -> Self {
        Self {
            extra: extra
                .iter()
                .map(|name| name.trim_end_matches('.').to_ascii_lowercase())
                .collect(),
        }
    }

    /// Whether a request with this `Host` header (`name`, `name:port`, `[v6]:port`) is answered.
    pub fn allows(&self, host: &str) -> bool {
        let name = host_name(host).trim_end_matches('.').to_ascii_lowercase();
        if name.is_empty() {
            return false;
        }
        name.parse::<IpAddr>().is_ok()
            || name == "localhost"
            || name.ends_with(".localhost")
            || !name.contains('.')
            || LOCAL_SUFFIXES.iter().any(|suffix| name.ends_with(suffix))
            || self.extra.contains(&name)
    }
}

/// The name part of a `Host` header: without its port, an IPv6 address without its brackets.
fn host_name(host: &str) -> &str {
    if let Some(rest) = host.strip_prefix('[') {
        return rest.split_once(']').map_or("", |(address, _)| address);
    }
    host.rsplit_once(':')
        .filter(|(_, port)| port.chars().all(|c| c.is_ascii_digit()))
        .map_or(host, |(name, _)| name)
}

/// Refuses a request whose `Host` the bridge does not answer to (HTTP/1.1 always sends one; a
/// request without any, from a tool, passes: no browser sends that).
pub(super) async fn check_host(
    State(allowed): State<AllowedHosts>,
    request: Request,
    next: Next,
) -> Response {
    let host = request
        .headers()
        .get(header::HOST)
        .map(|value| value.to_str().unwrap_or(""));
    match host {
        Some(host) if !allowed.allows(host) => (
            StatusCode::MISDIRECTED_REQUEST,
            format!(
                "this bridge does not answer to the name {host:?}: open it by its IP address or \
                 its machine name, or start it with --allow-host NAME"
            ),
        )
            .into_response(),
        _ => next.run(request).await,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_names_pass_and_public_ones_need_allowing() {
        let allowed = AllowedHosts::new(&["Stage.Theatre.ee".to_owned()]);
        for host in [
            "127.0.0.1:8420",
            "192.168.1.20",
            "[::1]:8420",
            "[fe80::1]",
            "localhost:8420",
            "stagepc:8420",
            "stagepc.local",
            "kehastus.lan:8420",
            "bridge.home.arpa",
            "stage.theatre.ee:8420",
            "STAGE.THEATRE.EE.",
        ] {
            assert!(allowed.allows(host), "{host}");
        }
        for host in [
            "evil.example.com:8420",
            "192.168.1.20.nip.io",
            "theatre.ee",
            "",
            "[::1",
            "local",
        ] {
            // "local" alone is a one-word name, and passes.
            assert_eq!(allowed.allows(host), host == "local", "{host}");
        }
    }
}
