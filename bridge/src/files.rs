//! The files the bridge serves: the pages of `www/` and the model library. Only regular files
//! reached without a link are served. The pages' bundles go out precompressed (brotli or gzip,
//! as `cargo xtask web` wrote them beside each file and the browser accepts) with validators
//! (`ETag`, `Last-Modified`). A bundle named after its content is cached for good (`immutable`);
//! everything else is `no-cache`, so a reload costs a 304 for the page and the bundles' loaders
//! and nothing for the bundles, not the dashboard over the theatre's Wi-Fi again.

use std::path::Path;
use std::sync::Arc;
use std::time::UNIX_EPOCH;

use axum::Router;
use axum::extract::State;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use tower_http::services::{ServeDir, ServeFile};

/// The model library: files as they are (never a precompressed variant, which could be a link a
/// user dropped beside a model).
pub fn plain_files(dir: &Path) -> Router {
    let root: Arc<Path> = Arc::from(dir);
    Router::new()
        .fallback_service(ServeDir::new(dir).append_index_html_on_directories(false))
        .layer(axum::middleware::from_fn_with_state(
            root,
            regular_files_only,
        ))
}

/// The pages' folder: [`plain_files`], precompressed where a variant exists, with validators.
pub fn pages(dir: &Path) -> Router {
    let root: Arc<Path> = Arc::from(dir);
    let files = ServeDir::new(dir)
        .append_index_html_on_directories(false)
        .precompressed_br()
        .precompressed_gzip();
    Router::new()
        .fallback_service(files)
        .layer(axum::middleware::from_fn_with_state(
            root.clone(),
            validated,
        ))
        .layer(axum::middleware::from_fn_with_state(
            root,
            regular_files_only,
        ))
}

/// One page (`stage.html` at `/`), with validators.
pub fn page(file: &Path) -> Router {
    let root: Arc<Path> = file
        .parent()
        .map_or_else(|| Arc::from(Path::new(".")), Arc::from);
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    Router::new().fallback_service(ServeFile::new(file)).layer(
        axum::middleware::from_fn_with_state((root, name), validated_page),
    )
}

async fn regular_files_only(
    State(root): State<Arc<Path>>,
    request: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    if reaches_only_plain_files(&root, request.uri().path()).await {
        next.run(request).await
    } else {
        StatusCode::NOT_FOUND.into_response()
    }
}

/// Whether every step of `uri_path` under `root` is a plain folder or file (missing ones are
/// the file server's 404). Anything it would decode or climb out with is refused outright: the
/// files served have plain names.
async fn reaches_only_plain_files(root: &Path, uri_path: &str) -> bool {
    if uri_path.contains(['%', '\\']) {
        return false;
    }
    let mut at = root.to_path_buf();
    for part in uri_path.split('/').filter(|p| !p.is_empty()) {
        if part == "." || part == ".." {
            return false;
        }
        at.push(part);
        match tokio::fs::symlink_metadata(&at).await {
            Ok(meta) if meta.file_type().is_symlink() => return false,
            Ok(meta) if !(meta.is_file() || meta.is_dir()) => return false,
            Ok(_) => {}
            Err(_) => return true,
        }
    }
    true
}

async fn validated(
    State(root): State<Arc<Path>>,
    request: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    let relative = request.uri().path().trim_start_matches('/').to_owned();
    with_validators(&root, &relative, request, next).await
}

async fn validated_page(
    State((root, name)): State<(Arc<Path>, String)>,
    request: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    with_validators(&root, &name, request, next).await
}

/// Runs the file server, then adds `ETag` (from the size and modification time of the variant
/// it sent), `Vary` and `Cache-Control`; a request whose `If-None-Match` holds that tag gets a
/// 304 without the body.
async fn with_validators(
    root: &Path,
    relative: &str,
    request: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    let if_none_match = request.headers().get(header::IF_NONE_MATCH).cloned();
    let mut response = next.run(request).await;
    let status = response.status();
    if !(status == StatusCode::OK || status == StatusCode::NOT_MODIFIED) {
        return response;
    }
    let headers = response.headers_mut();
    headers.insert(header::VARY, HeaderValue::from_static("accept-encoding"));
    headers.insert(
        header::CACHE_CONTROL,
        HeaderValue::from_static(cache_control(relative)),
    );
    let suffix = match headers
        .get(header::CONTENT_ENCODING)
        .map(HeaderValue::as_bytes)
    {
        Some(b"br") => ".br",
        Some(b"gzip") => ".gz",
        _ => "",
    };
    let Some(tag) = entity_tag(&root.join(format!("{relative}{suffix}"))).await else {
        return response;
    };
    let Ok(value) = HeaderValue::from_str(&tag) else {
        return response;
    };
    let matches = if_none_match
        .as_ref()
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.split(',').any(|t| t.trim() == tag || t.trim() == "*"));
    if matches && status == StatusCode::OK {
        let mut not_modified = StatusCode::NOT_MODIFIED.into_response();
        let kept = not_modified.headers_mut();
        for name in [header::VARY, header::CACHE_CONTROL, header::LAST_MODIFIED] {
            if let Some(v) = response.headers().get(&name) {
                kept.insert(name, v.clone());
            }
        }
        kept.insert(header::ETAG, value);
        return not_modified;
    }
    response.headers_mut().insert(header::ETAG, value);
    response
}

/// How long a browser may keep a file without asking: a bundle named after its content
/// (`pkg/operator-0123456789abcdef_bg.wasm`, as `cargo xtask web` writes them) for good, as its
/// name changes with every byte; anything else only after asking (a 304 when unchanged).
fn cache_control(relative: &str) -> &'static str {
    let Some(file) = relative.strip_prefix("pkg/") else {
        return "no-cache";
    };
    let stem = file
        .strip_suffix("_bg.wasm")
        .or_else(|| file.strip_suffix(".js"));
    let hashed = stem
        .and_then(|stem| stem.rsplit_once('-'))
        .is_some_and(|(name, hash)| {
            !name.is_empty()
                && !name.contains('/')
                && hash.len() == 16
                && hash.bytes().all(|b| b.is_ascii_hexdigit())
        });
    if hashed {
        "public, max-age=31536000, immutable"
    } else {
        "no-cache"
    }
}

/// `"size-mtime"` of a file, both hexadecimal, the modification time in nanoseconds: a file
/// rewritten with other bytes gets another tag.
async fn entity_tag(file: &Path) -> Option<String> {
    let meta = tokio::fs::metadata(file).await.ok()?;
    let modified = meta.modified().ok()?.duration_since(UNIX_EPOCH).ok()?;
    Some(format!("\"{:x}-{:x}\"", meta.len(), modified.as_nanos()))
}

#[cfg(test)]
mod tests {
    use super::cache_control;

    #[test]
    fn only_bundles_named_after_their_content_are_kept_for_good() {
        let forever = "public, max-age=31536000, immutable";
        assert_eq!(
            cache_control("pkg/operator-0123456789abcdef_bg.wasm"),
            forever
        );
        assert_eq!(
            cache_control("pkg/stage_webgl-fedcba9876543210.js"),
            forever
        );
        for other in [
            "pkg/operator.js",
            "pkg/operator_bg.wasm",
            "pkg/operator-0123456789abcde_bg.wasm",
            "pkg/operator-0123456789abcdeg.js",
            "pkg/-0123456789abcdef.js",
            "pkg/sizes.json",
            "stage-0123456789abcdef.js",
            "style.css",
            "operator",
        ] {
            assert_eq!(cache_control(other), "no-cache", "{other}");
        }
    }
}
