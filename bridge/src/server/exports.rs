//! `GET /api/takes/{take}/slot{N}.bvh` (or `.glb`): one performer of a take as a file.

use axum::extract::{Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};

use super::{AppState, check_token};

/// The query of a download: the token, if not in a header.
#[derive(Debug, serde::Deserialize)]
pub(super) struct TokenQuery {
    token: Option<String>,
}

/// `GET /api/takes/{take}/slot{N}.bvh` (or `.glb`) with the operator token: one performer of a
/// take in the takes folder as a BVH, or on the slot's model as an animated GLB, solved with the
/// show's settings (what `kehastus export` writes). One export at a time: a second while one
/// runs is told to wait.
pub(super) async fn export_take(
    State(state): State<AppState>,
    axum::extract::Path((take, file)): axum::extract::Path<(String, String)>,
    Query(query): Query<TokenQuery>,
    headers: HeaderMap,
) -> Response {
    if let Err(refused) = check_token(&state, query.token.as_deref(), &headers, "export") {
        return refused;
    }
    if let Err(why) = shared::names::validate_take_name(&take) {
        return (StatusCode::BAD_REQUEST, why).into_response();
    }
    let parsed = file.strip_prefix("slot").and_then(|rest| {
        let (n, kind) = rest.split_once('.')?;
        let n = n
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=shared::SLOT_COUNT).contains(n))?;
        matches!(kind, "bvh" | "glb").then_some((n, kind == "glb"))
    });
    let Some((slot, glb)) = parsed else {
        return (
            StatusCode::NOT_FOUND,
            format!(
                "{file:?}: a take's exports are slot1.bvh to slot{n}.bvh and slot1.glb to \
                 slot{n}.glb",
                n = shared::SLOT_COUNT
            ),
        )
            .into_response();
    };
    let path = state.show.takes_dir().join(&take);
    // A plain file of the folder, as the file servers and the scan want: a link is not
    // followed out of it.
    let plain = tokio::fs::symlink_metadata(&path)
        .await
        .is_ok_and(|meta| meta.file_type().is_file());
    if !plain {
        return (
            StatusCode::NOT_FOUND,
            format!("there is no take {take:?} in the takes folder"),
        )
            .into_response();
    }
    let Ok(_one_at_a_time) = state.exports.clone().try_acquire_owned() else {
        return (
            StatusCode::SERVICE_UNAVAILABLE,
            "another export is running; try again when it is done",
        )
            .into_response();
    };
    let show = state.show.current();
    let models_dir = state.show.models_dir().to_owned();
    let solved = tokio::task::spawn_blocking(move || {
        crate::export::download(&path, &show, slot - 1, glb, &models_dir)
    })
    .await;
    match solved {
        Ok(Ok(download)) => {
            let disposition = format!("attachment; filename=\"{}\"", download.file_name);
            (
                [
                    (header::CONTENT_TYPE, download.content_type.to_owned()),
                    (header::CONTENT_DISPOSITION, disposition),
                ],
                download.bytes,
            )
                .into_response()
        }
        Ok(Err(crate::export::ExportError::EmptySlot(_) | crate::export::ExportError::Empty)) => (
            StatusCode::NOT_FOUND,
            format!("nobody was in slot {slot} in {take}"),
        )
            .into_response(),
        Ok(Err(err)) => (StatusCode::UNPROCESSABLE_ENTITY, err.to_string()).into_response(),
        Err(err) => (
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the export failed: {err}"),
        )
            .into_response(),
    }
}
