//! The in-process server of the integration tests beside the code: the `thesis` scene, a
//! token, no files and no tracker, and its router called with `oneshot` (no socket).

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use pourlab::config::{Config, Limits};
use pourlab::{Server, app, scenes};
use tower::ServiceExt;

/// The control token of [`server`].
pub const TOKEN: &str = "secret";

pub fn server() -> Server {
    let (scene, _) = scenes::load("thesis").unwrap();
    let config = Config {
        bind: "127.0.0.1:0".parse().unwrap(),
        scene,
        rate: 1000,
        stream_rate: 60,
        token: Some(TOKEN.into()),
        web_dir: "/nonexistent".into(),
        data_dir: "/nonexistent".into(),
        limits: Limits::default(),
        calibration_file: "/nonexistent/calibration.json".into(),
        tracker: None,
        smoothing_s: 0.04,
        record: None,
        replay: None,
        max_scene_faces: pourlab::scene_json::DEFAULT_MAX_SCENE_FACES,
    };
    Server::start(&config).unwrap()
}

/// One request through the router: its status and body.
pub async fn call(
    server: &Server,
    method: Method,
    uri: &str,
    token: Option<&str>,
    body: Option<&str>,
) -> (StatusCode, String) {
    let mut req = Request::builder().method(method).uri(uri);
    if let Some(t) = token {
        req = req.header("authorization", format!("Bearer {t}"));
    }
    let body = match body {
        Some(json) => {
            req = req.header("content-type", "application/json");
            Body::from(json.to_owned())
        }
        None => Body::empty(),
    };
    let response = app(server.state.clone())
        .oneshot(req.body(body).unwrap())
        .await
        .unwrap();
    let status = response.status();
    let body = axum::body::to_bytes(response.into_body(), 1 << 24)
        .await
        .unwrap();
    (status, String::from_utf8_lossy(&body).into_owned())
}
