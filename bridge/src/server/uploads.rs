//! `POST /api/FOLDER?name=NAME`: a file for one of the show's libraries (`models`: a glTF, GLB
//! or VRM; `takes`: a take, Kinectron or Azure Kinect JSON, KinectReader CSV, NTU RGB+D
//! `.skeleton`; `sets`: a glTF or GLB scene), the body the file, the operator token as
//! `Authorization: Bearer …` (or `&token=…`). Checked as it will be used before it is kept; the
//! answer is its listing, or why it was refused.

use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;

use super::{AppState, check_token};
use shared::library_files::LibraryName;
use shared::show_mode::ShowMode;

use crate::show::library::UploadError;

#[derive(Debug, Deserialize)]
pub(super) struct UploadQuery {
    name: String,
    token: Option<String>,
    /// Replace a file of that name that the show uses (asked of the operator first).
    #[serde(default)]
    replace: bool,
}

/// The upload into the library named in the path.
pub(super) async fn upload(
    State(state): State<AppState>,
    Path(folder): Path<String>,
    Query(query): Query<UploadQuery>,
    headers: HeaderMap,
    body: axum::body::Body,
) -> Response {
    let Some(library) = state.show.libraries().get(&folder).cloned() else {
        return (
            StatusCode::NOT_FOUND,
            format!("there is no library {folder:?} to upload to"),
        )
            .into_response();
    };
    // Refused before a byte of the body is read.
    let show = state.show.current();
    if show.mode == ShowMode::Show {
        return upload_response::<()>(Err(UploadError::Locked));
    }
    // A file the show uses is replaced only when the operator said so.
    let uses = LibraryName::ALL
        .into_iter()
        .find(|l| l.folder() == library.folder())
        .map(|l| show.uses_of(l, &query.name))
        .unwrap_or_default();
    if !uses.is_empty() && !query.replace {
        return (
            StatusCode::CONFLICT,
            format!(
                "{} is in use ({}): replacing it changes what the stage shows",
                query.name,
                shared::library_files::FileUse::list(&uses)
            ),
        )
            .into_response();
    }
    let body = match authorized_body(&state, &query, &headers, body, library.max_bytes()).await {
        Ok(body) => body,
        Err(refused) => return refused,
    };
    let stored = state
        .show
        .upload(library.folder(), query.name, body.to_vec())
        .await;
    upload_response(stored)
}

/// The upload's body, read only once the operator token is checked (a request without it is
/// answered before a byte of its body is kept), and only up to `max` bytes.
async fn authorized_body(
    state: &AppState,
    query: &UploadQuery,
    headers: &HeaderMap,
    body: axum::body::Body,
    max: usize,
) -> Result<Bytes, Response> {
    check_token(state, query.token.as_deref(), headers, "upload")?;
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    let too_large = |detail: String| {
        let reason = format!("upload refused: the file is larger than {max} bytes{detail}");
        (StatusCode::PAYLOAD_TOO_LARGE, reason).into_response()
    };
    if declared.is_some_and(|len| len > max as u64) {
        return Err(too_large(String::new()));
    }
    axum::body::to_bytes(body, max)
        .await
        .map_err(|err| too_large(format!(" or was cut off ({err})")))
}

fn upload_response<T: serde::Serialize>(stored: Result<T, UploadError>) -> Response {
    match stored {
        Ok(info) => (StatusCode::CREATED, Json(info)).into_response(),
        Err(err @ UploadError::TooLarge { .. }) => {
            (StatusCode::PAYLOAD_TOO_LARGE, err.to_string()).into_response()
        }
        Err(err @ UploadError::Locked) => (StatusCode::LOCKED, err.to_string()).into_response(),
        Err(err @ UploadError::Io { .. }) => {
            tracing::error!("{err}");
            (StatusCode::INTERNAL_SERVER_ERROR, err.to_string()).into_response()
        }
        Err(err) => (StatusCode::UNPROCESSABLE_ENTITY, err.to_string()).into_response(),
    }
}
