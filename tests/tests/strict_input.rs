//! Strict parsing everywhere (issue 16): text after a JSON value is refused in HTTP bodies,
//! WebSocket messages and the calibration file; query strings and path parameters that do not
//! parse, and every other refusal of the HTTP layer, answer in the documented JSON error shape;
//! a WebSocket message over the limit, however big, gets close 1009 with a reason.

use futures_util::SinkExt;
use pourlab_e2e::client::{self, closed, hello, text};
use pourlab_e2e::temp::TempDir;
use pourlab_e2e::{Pourlab, binary, http};
use serde_json::json;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;
use tokio_tungstenite::tungstenite::Message;

#[tokio::test]
async fn text_after_a_json_body_is_malformed_and_changes_nothing() {
    let server = Pourlab::start(&[]);
    server.pause().await;
    let before = server.container("cup").await;
    let body = r#"{"position":[0.1,0.2,0.1]} trailing"#;
    let r = server
        .send("PUT", "/api/containers/cup/pose", Some(body))
        .await;
    assert_eq!(r.status, 400, "{}", r.body);
    assert_eq!(r.error_kind(), "malformed_json");
    assert!(r.body.contains("trailing"), "{}", r.body);
    let r = server
        .send(
            "POST",
            "/api/sim/step",
            Some(r#"{"steps": 1}{"steps": 1000000}"#),
        )
        .await;
    assert_eq!(r.status, 400, "{}", r.body);
    server.step(1).await;
    assert_eq!(
        server.container("cup").await["pose"],
        before["pose"],
        "the pose was not set"
    );
}

#[tokio::test]
async fn text_after_a_json_message_is_malformed() {
    let server = Pourlab::start(&[]);
    let mut ws = client::connect(&server.ws_url(server.token.as_deref())).await;
    hello(&mut ws).await;
    ws.stream
        .send(Message::Text(
            r#"{"type": "grab", "container": "cup"} {"type": "release", "container": "cup"}"#
                .into(),
        ))
        .await
        .unwrap();
    // Frames keep coming: a server that took the grab would never answer in text.
    let reply = tokio::time::timeout(Duration::from_secs(10), text(&mut ws))
        .await
        .expect("an error message");
    assert_eq!(reply["error"], "malformed_json", "{reply}");
    assert!(
        reply["message"].as_str().unwrap().contains("trailing"),
        "{reply}"
    );
}

#[tokio::test]
async fn refusals_of_the_http_layer_are_json() {
    let server = Pourlab::start(&[]);
    let token = server.token.clone().unwrap();
    let upgrade = "Connection: Upgrade\r\nUpgrade: websocket\r\nSec-WebSocket-Version: 13\r\n\
                   Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";
    let host = server.base.trim_start_matches("http://").to_string();
    let cases = [
        (
            format!("GET /ws?token={token}&token={token} HTTP/1.1\r\nHost: {host}\r\n{upgrade}"),
            400,
            "duplicate field `token`",
        ),
        (
            format!("GET /api/scenes/%FF%FE HTTP/1.1\r\nHost: {host}\r\n"),
            400,
            "UTF-8",
        ),
        (
            format!(
                "PUT /api/containers/%C3%28/pose HTTP/1.1\r\nHost: {host}\r\n\
                 Authorization: Bearer {token}\r\nContent-Type: application/json\r\n\
                 Content-Length: 2\r\n"
            ),
            400,
            "UTF-8",
        ),
        (
            format!("GET /ws HTTP/1.1\r\nHost: {host}\r\n"),
            400,
            "upgrade",
        ),
        (
            format!("PATCH /api/state HTTP/1.1\r\nHost: {host}\r\nContent-Length: 0\r\n"),
            405,
            "",
        ),
    ];
    for (head, status, says) in cases {
        let r = http::exchange(&server.base, &head, b"{}").await;
        assert_eq!(r.status, status, "{head}: {}", r.body);
        assert!(
            r.header("content-type")
                .is_some_and(|t| t.starts_with("application/json")),
            "{head}: {:?}",
            r.headers
        );
        assert!(
            r.json()["message"].as_str().unwrap().contains(says),
            "{head}: {}",
            r.body
        );
        assert!(r.json()["error"].is_string(), "{}", r.body);
    }
}

#[tokio::test]
async fn a_message_of_any_size_over_the_limit_gets_close_1009() {
    let server = Pourlab::start(&[]);
    for size in [70_000, 2 << 20] {
        let mut ws = client::connect(&server.ws_url(server.token.as_deref())).await;
        hello(&mut ws).await;
        let message = json!({"type": "grab", "container": "x".repeat(size)});
        // A server that stops reading must not hang the test: the close is what counts.
        let sending = ws.stream.send(Message::Text(message.to_string().into()));
        let _ = tokio::time::timeout(Duration::from_secs(10), sending).await;
        let (code, reason) = closed(&mut ws).await;
        assert_eq!(code, 1009, "{size} bytes: {reason}");
        assert!(reason.contains("65536"), "{reason}");
    }
    let r = server.get("/healthz").await;
    assert_eq!(r.status, 200);
}

#[test]
fn a_calibration_file_with_text_after_the_json_is_not_used() {
    let dir = TempDir::new("trailing-calibration");
    let file = dir.file("calibration.json");
    let moved =
        json!({"rotation": [0, 0, 0, 1], "offset": [1, 2, 3], "scale": 1, "container_axis": "y"});
    std::fs::write(&file, format!("{moved}\n{{\"offset\": [9, 9, 9]}}\n")).unwrap();
    let mut child = Command::new(binary())
        .args(["serve", "--bind", "127.0.0.1:0", "--web", "/nonexistent"])
        .arg("--calibration")
        .arg(&file)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Either the server refuses the file and stops, or it sets the file aside and starts with
    // the default calibration: never does it use the first of two values.
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    if line.is_empty() {
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success());
        assert!(err.contains("trailing characters"), "{err}");
        return;
    }
    let base = line
        .split_whitespace()
        .nth(4)
        .unwrap()
        .trim_end_matches('/');
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let calibration = runtime
        .block_on(http::request(
            base,
            "GET",
            "/api/tracker/calibration",
            None,
            None,
        ))
        .json();
    let _ = child.kill();
    let _ = child.wait();
    assert_ne!(
        calibration["offset"],
        json!([1.0, 2.0, 3.0]),
        "{calibration}"
    );
}
