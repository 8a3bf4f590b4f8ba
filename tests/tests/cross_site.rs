//! Other sites' pages cannot use the server (issue 16): a foreign `Origin` is refused on the
//! WebSocket upgrade and on every request that changes something (a request without one, as
//! from curl, passes); bodies must be declared `application/json`, so that a cross-site form or
//! `text/plain` post does nothing; a `Host` the server does not answer to (DNS rebinding) is
//! refused.

use pourlab_e2e::{Pourlab, http};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;

fn host(server: &Pourlab) -> String {
    server.base.trim_start_matches("http://").to_string()
}

/// The status of a `/ws` handshake sent with this `Origin`.
async fn ws_status(url: &str, origin: Option<&str>) -> u16 {
    let mut request = url.into_client_request().unwrap();
    if let Some(o) = origin {
        request
            .headers_mut()
            .insert("origin", HeaderValue::from_str(o).unwrap());
    }
    match tokio_tungstenite::connect_async(request).await {
        Ok((_, response)) => response.status().as_u16(),
        Err(tokio_tungstenite::tungstenite::Error::Http(response)) => {
            let body = String::from_utf8_lossy(response.body().as_deref().unwrap_or_default());
            assert!(body.contains("foreign_origin"), "{body}");
            response.status().as_u16()
        }
        Err(e) => panic!("handshake: {e}"),
    }
}

/// `method path` with these extra header lines and body.
async fn send(
    server: &Pourlab,
    method: &str,
    path: &str,
    headers: &str,
    body: &str,
) -> http::Response {
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {}\r\n{headers}Content-Length: {}\r\n",
        host(server),
        body.len()
    );
    http::exchange(&server.base, &head, body.as_bytes()).await
}

#[tokio::test]
async fn the_websocket_takes_no_foreign_origin() {
    let server = Pourlab::start(&["--allowed-origins", "https://school.example"]);
    let url = server.ws_url(server.token.as_deref());
    let own = format!("http://{}", host(&server));
    assert_eq!(ws_status(&url, Some("https://evil.example")).await, 403);
    assert_eq!(ws_status(&url, Some("null")).await, 403);
    assert_eq!(
        ws_status(&server.ws_url(None), Some("https://evil.example")).await,
        403
    );
    assert_eq!(ws_status(&url, None).await, 101, "no Origin: a script");
    assert_eq!(
        ws_status(&url, Some(&own)).await,
        101,
        "the viewer's own page"
    );
    assert_eq!(
        ws_status(&url, Some("https://school.example")).await,
        101,
        "allowed"
    );
}

#[tokio::test]
async fn without_auth_cross_site_posts_change_nothing() {
    let server = Pourlab::start(&["--no-auth"]);
    let evil = "Origin: https://evil.example\r\n";

    let r = send(&server, "POST", "/api/sim/pause", evil, "").await;
    assert_eq!(r.status, 403, "{}", r.body);
    assert_eq!(r.error_kind(), "foreign_origin");
    assert_eq!(server.state().await["paused"], false, "still running");

    // What a page can send without a preflight: a form or text/plain, with or without Origin.
    for headers in [
        "Content-Type: text/plain\r\n".to_string(),
        "Content-Type: application/x-www-form-urlencoded\r\n".to_string(),
        format!("{evil}Content-Type: text/plain\r\n"),
    ] {
        let r = send(
            &server,
            "PUT",
            "/api/containers/cup/pose",
            &headers,
            r#"{"position":[0,0.3,0]}"#,
        )
        .await;
        assert!(matches!(r.status, 403 | 415), "{headers}: {}", r.body);
        assert!(["foreign_origin", "unsupported_media_type"].contains(&r.error_kind().as_str()));
    }
    let r = send(
        &server,
        "POST",
        "/api/tracker/calibration/capture",
        "Content-Type: text/plain\r\n",
        r#"{"station": 1}"#,
    )
    .await;
    assert_eq!(r.status, 415, "the capture's optional body too: {}", r.body);
    server.pause().await;
    let step = server.state().await["step"].clone();
    let r = send(
        &server,
        "POST",
        "/api/sim/step",
        "Content-Type: text/plain\r\n",
        r#"{"steps": 1000000}"#,
    )
    .await;
    assert_eq!(r.status, 415, "{}", r.body);
    assert_eq!(r.error_kind(), "unsupported_media_type");
    assert_eq!(server.state().await["step"], step, "not stepped");

    // The same requests from the viewer's own page, or from curl, go through.
    let own = format!(
        "Origin: http://{}\r\nContent-Type: application/json; charset=utf-8\r\n",
        host(&server)
    );
    let r = send(&server, "POST", "/api/sim/step", &own, r#"{"steps": 3}"#).await;
    assert_eq!(r.status, 200, "{}", r.body);
    let r = send(&server, "POST", "/api/sim/resume", "", "").await;
    assert_eq!(r.status, 200, "{}", r.body);
}

#[tokio::test]
async fn an_unknown_host_is_refused_on_a_loopback_server() {
    let server = Pourlab::start(&[]);
    let r = http::exchange(
        &server.base,
        "GET /api/state HTTP/1.1\r\nHost: rebound.example:8080\r\n",
        b"",
    )
    .await;
    assert_eq!(r.status, 403, "{}", r.body);
    assert_eq!(r.error_kind(), "unknown_host");
    let port = host(&server).rsplit_once(':').unwrap().1.to_string();
    for name in ["localhost", "127.0.0.1", "[::1]"] {
        let head = format!("GET /healthz HTTP/1.1\r\nHost: {name}:{port}\r\n");
        assert_eq!(
            http::exchange(&server.base, &head, b"").await.status,
            200,
            "{name}"
        );
    }

    let listed = Pourlab::start(&["--allowed-hosts", "pourlab.school.example"]);
    let r = http::exchange(
        &listed.base,
        "GET /healthz HTTP/1.1\r\nHost: pourlab.school.example\r\n",
        b"",
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.body);
    let r = http::exchange(
        &listed.base,
        "GET /healthz HTTP/1.1\r\nHost: localhost\r\n",
        b"",
    )
    .await;
    assert_eq!(r.status, 403, "only the listed names");

    let any = Pourlab::start(&["--allowed-hosts", "*"]);
    let r = http::exchange(
        &any.base,
        "GET /healthz HTTP/1.1\r\nHost: rebound.example\r\n",
        b"",
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.body);
}
