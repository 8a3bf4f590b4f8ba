//! The viewer's built files (`--web DIR`, a Vite build), served for any path no route takes,
//! by tower-http's `ServeDir` (percent-decoding, `..` refused, ranges, `Last-Modified` and 304)
//! under its compression (brotli or gzip, as the client accepts), with cache headers: Vite's
//! hashed files under `assets/` are immutable, everything else (`index.html`) is revalidated.
//! A small built-in page answers `/` when the viewer has not been built. Owns file lookup and
//! its confinement: `ServeDir` follows symbolic links, so a file whose real path is outside the
//! folder is refused here first. The security headers of every response are `app`'s.

use std::path::{Component, Path, PathBuf};

use axum::extract::{Request, State};
use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::response::{Html, IntoResponse, Response};
use tower::ServiceExt;
use tower_http::compression::CompressionLayer;
use tower_http::services::ServeDir;

use crate::app_state::AppState;
use crate::errors::ApiError;

const NOT_BUILT: &str = r#"<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Pourlab</title></head>
<body style="font-family: sans-serif; max-width: 40em; margin: 3em auto">
<h1>Pourlab is running</h1>
<p>The 3-D viewer has not been built, so there is nothing to draw here yet.
Build it with <code>./scripts/serve</code> (which builds <code>web-client/</code> when needed) or
start the server with <code>--web DIR</code> pointing at a built viewer.</p>
<p>The world is running all the same: see <a href="/api/state">/api/state</a>,
<a href="/api/openapi.json">/api/openapi.json</a> and <a href="/metrics">/metrics</a>.</p>
</body></html>
"#;

/// Where Vite writes the files whose names carry a hash of their content.
const HASHED_DIR: &str = "assets/";
const IMMUTABLE: &str = "public, max-age=31536000, immutable";
/// Cached, but asked about again (`If-Modified-Since`) before each use.
const REVALIDATE: &str = "no-cache";

pub async fn static_files(State(state): State<AppState>, request: Request) -> Response {
    let path = request.uri().path().to_string();
    let not_found = || ApiError::NotFound(format!("no route or file at {path}")).into_response();
    if request.method() != Method::GET && request.method() != Method::HEAD {
        return not_found();
    }
    let Some(relative) = relative_path(&path) else {
        return not_found();
    };
    if !is_inside(&state.web_dir, &relative).await {
        return not_found();
    }
    let is_index = relative.as_os_str().is_empty();
    let files = ServeDir::new(&state.web_dir).append_index_html_on_directories(true);
    let served = serve_compressed(files, request).await;
    match served.status() {
        StatusCode::NOT_FOUND if is_index => (StatusCode::OK, Html(NOT_BUILT)).into_response(),
        StatusCode::NOT_FOUND => not_found(),
        _ => with_cache_control(served, &path),
    }
}

/// `ServeDir` under the compression layer. Neither fails: errors are 404 or 500 responses.
async fn serve_compressed(files: ServeDir, request: Request) -> Response {
    let service = tower::ServiceBuilder::new()
        .layer(CompressionLayer::new().br(true).gzip(true))
        .service(files);
    match service.oneshot(request).await {
        Ok(response) => response.map(axum::body::Body::new),
        Err(never) => match never {},
    }
}

fn with_cache_control(mut response: Response, path: &str) -> Response {
    if response.status().is_success() || response.status() == StatusCode::NOT_MODIFIED {
        let policy = if path.trim_start_matches('/').starts_with(HASHED_DIR) {
            IMMUTABLE
        } else {
            REVALIDATE
        };
        response
            .headers_mut()
            .insert(header::CACHE_CONTROL, HeaderValue::from_static(policy));
    }
    response
}

/// The request path as `ServeDir` reads it (percent-decoded, `.` skipped), or `None` for one
/// it refuses anyway (`..`, a root, not UTF-8).
fn relative_path(path: &str) -> Option<PathBuf> {
    let decoded = percent_encoding::percent_decode_str(path.trim_start_matches('/'))
        .decode_utf8()
        .ok()?;
    let mut relative = PathBuf::new();
    for component in Path::new(&*decoded).components() {
        match component {
            Component::Normal(c) => relative.push(c),
            Component::CurDir => {}
            Component::ParentDir | Component::RootDir | Component::Prefix(_) => return None,
        }
    }
    Some(relative)
}

/// False when the file's real path (symbolic links followed) is outside the folder. A file that
/// does not exist is inside: `ServeDir` answers 404 for it.
async fn is_inside(web_dir: &Path, relative: &Path) -> bool {
    let (Ok(root), Ok(file)) = (
        tokio::fs::canonicalize(web_dir).await,
        tokio::fs::canonicalize(web_dir.join(relative)).await,
    ) else {
        return true;
    };
    file.starts_with(root)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_decoded_and_climbing_is_refused() {
        assert_eq!(relative_path("/"), Some(PathBuf::new()));
        assert_eq!(
            relative_path("/assets/a%20b.js"),
            Some(PathBuf::from("assets/a b.js"))
        );
        assert_eq!(relative_path("/./x.css"), Some(PathBuf::from("x.css")));
        assert_eq!(relative_path("/%2e%2e/etc/passwd"), None);
        assert_eq!(relative_path("/a/../../b"), None);
        assert_eq!(relative_path("/%FF"), None);
    }
}
