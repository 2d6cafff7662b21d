//! The WebSocket opening handshake on `/ws` (RFC 6455 §4.2), done here rather than by axum's
//! extractor so that the session gets the TCP socket itself: after the upgrade, hyper hands
//! back the connection it served ([`crate::door::Guarded`]), and the fan-out writes each frame
//! to that socket directly.

use axum::extract::Request;
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::response::{IntoResponse as _, Response};
use bytes::Bytes;
use hyper::upgrade::OnUpgrade;
use hyper_util::rt::TokioIo;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::handshake::derive_accept_key;

use crate::door::{Guarded, Ticket};

/// An upgraded connection: its socket, its place at the door, and what the client sent after
/// its request (the start of its first WebSocket message, perhaps).
pub(super) struct Upgraded {
    pub stream: TcpStream,
    pub place: Ticket,
    pub read_ahead: Bytes,
}

/// Checks that `request` asks for a WebSocket; the 101 answer and the connection to come,
/// or the refusal to send (with a sentence saying what was wrong).
pub(super) fn accept(request: &mut Request) -> Result<(Response, OnUpgrade), Response> {
    let refuse = |status: StatusCode, why: &str| (status, why.to_owned()).into_response();
    if request.method() != Method::GET {
        return Err(refuse(
            StatusCode::METHOD_NOT_ALLOWED,
            "/ws is a WebSocket: open it with a GET request",
        ));
    }
    let headers = request.headers();
    if !has_token(headers, header::CONNECTION, "upgrade")
        || !has_token(headers, header::UPGRADE, "websocket")
    {
        return Err(refuse(
            StatusCode::UPGRADE_REQUIRED,
            "/ws is a WebSocket: the request must say `Connection: Upgrade` and \
             `Upgrade: websocket`",
        ));
    }
    if headers
        .get(header::SEC_WEBSOCKET_VERSION)
        .is_none_or(|version| version.as_bytes() != b"13")
    {
        return Err(refuse(
            StatusCode::BAD_REQUEST,
            "this bridge speaks WebSocket version 13 (`Sec-WebSocket-Version: 13`)",
        ));
    }
    let Some(key) = headers.get(header::SEC_WEBSOCKET_KEY) else {
        return Err(refuse(
            StatusCode::BAD_REQUEST,
            "a WebSocket request needs a `Sec-WebSocket-Key`",
        ));
    };
    let accept = derive_accept_key(key.as_bytes());
    let Some(on_upgrade) = request.extensions_mut().remove::<OnUpgrade>() else {
        return Err(refuse(
            StatusCode::UPGRADE_REQUIRED,
            "this connection cannot be upgraded to a WebSocket",
        ));
    };
    let Ok(accept) = HeaderValue::from_str(&accept) else {
        return Err(refuse(StatusCode::INTERNAL_SERVER_ERROR, "bad accept key"));
    };
    let response = Response::builder()
        .status(StatusCode::SWITCHING_PROTOCOLS)
        .header(header::CONNECTION, "upgrade")
        .header(header::UPGRADE, "websocket")
        .header(header::SEC_WEBSOCKET_ACCEPT, accept)
        .body(axum::body::Body::empty())
        .map_err(|err| refuse(StatusCode::INTERNAL_SERVER_ERROR, &err.to_string()))?;
    Ok((response, on_upgrade))
}

/// The socket under an upgraded connection, once hyper has sent the 101.
pub(super) async fn socket(on_upgrade: OnUpgrade) -> Result<Upgraded, String> {
    let upgraded = on_upgrade
        .await
        .map_err(|err| format!("the upgrade failed: {err}"))?;
    let parts = upgraded
        .downcast::<TokioIo<Guarded>>()
        .map_err(|_| "the upgraded connection is not one the door let in".to_owned())?;
    let (stream, place) = parts.io.into_inner().into_socket();
    Ok(Upgraded {
        stream,
        place,
        read_ahead: parts.read_buf,
    })
}

/// Whether header `name` lists `token` (comma-separated, any case).
fn has_token(headers: &HeaderMap, name: header::HeaderName, token: &str) -> bool {
    headers
        .get_all(name)
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(','))
        .any(|part| part.trim().eq_ignore_ascii_case(token))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(headers: &[(&str, &str)]) -> Request {
        let mut builder = Request::builder().method(Method::GET).uri("/ws");
        for (name, value) in headers {
            builder = builder.header(*name, *value);
        }
        builder.body(axum::body::Body::empty()).unwrap()
    }

    #[test]
    fn a_request_that_is_not_a_websocket_is_refused_with_a_reason() {
        for (headers, status, words) in [
            (vec![], StatusCode::UPGRADE_REQUIRED, "Upgrade: websocket"),
            (
                vec![
                    ("connection", "keep-alive, Upgrade"),
                    ("upgrade", "websocket"),
                ],
                StatusCode::BAD_REQUEST,
                "version 13",
            ),
            (
                vec![
                    ("connection", "Upgrade"),
                    ("upgrade", "WebSocket"),
                    ("sec-websocket-version", "13"),
                ],
                StatusCode::BAD_REQUEST,
                "Sec-WebSocket-Key",
            ),
        ] {
            let refusal = accept(&mut request(&headers)).unwrap_err();
            assert_eq!(refusal.status(), status, "{headers:?}");
            let body = futures_util::FutureExt::now_or_never(axum::body::to_bytes(
                refusal.into_body(),
                1024,
            ))
            .unwrap()
            .unwrap();
            assert!(
                String::from_utf8_lossy(&body).contains(words),
                "{headers:?}: {body:?}"
            );
        }
    }

    #[test]
    fn a_good_request_without_an_upgradable_connection_is_refused() {
        // A request built here has no connection under it to upgrade.
        let refusal = accept(&mut request(&[
            ("connection", "keep-alive, Upgrade"),
            ("upgrade", "websocket"),
            ("sec-websocket-version", "13"),
            ("sec-websocket-key", "dGhlIHNhbXBsZSBub25jZQ=="),
        ]))
        .unwrap_err();
        assert_eq!(refusal.status(), StatusCode::UPGRADE_REQUIRED);
    }
}
