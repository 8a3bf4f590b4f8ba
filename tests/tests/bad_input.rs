//! Every kind of bad input is answered with the right status and a JSON error that says what
//! is wrong, and none of it disturbs the world.

use pourlab_e2e::{Pourlab, http};
use serde_json::{Value, json};

/// The parts of the state that bad input must not change (the world is paused).
fn fingerprint(state: &Value) -> Value {
    json!({
        "step": state["step"],
        "generation": state["generation"],
        "containers": state["containers"],
        "sources": state["sources"],
        "ledger": state["ledger"],
    })
}

async fn check(
    server: &Pourlab,
    method: &str,
    path: &str,
    body: Option<&str>,
    status: u16,
    kind: &str,
    says: &str,
) {
    let r = server.send(method, path, body).await;
    assert_eq!(r.status, status, "{method} {path} {body:?}: {}", r.body);
    assert_eq!(r.error_kind(), kind, "{method} {path}: {}", r.body);
    let message = r.json()["message"].as_str().unwrap().to_string();
    assert!(
        message.contains(says),
        "{method} {path}: {message:?} should say {says:?}"
    );
}

#[tokio::test]
async fn every_change_needs_the_token() {
    let server = Pourlab::start(&[]);
    let pose = r#"{"position": [0, 0, 0]}"#;
    let cases = [
        ("PUT", "/api/scene", Some("{}")),
        ("PUT", "/api/containers/cup/pose", Some(pose)),
        (
            "POST",
            "/api/containers/cup/path",
            Some(r#"{"keyframes": [{"t": 1, "position": [0, 0, 0]}]}"#),
        ),
        ("DELETE", "/api/containers/cup/path", None),
        ("PUT", "/api/sources/tap", Some(r#"{"on": false}"#)),
        ("POST", "/api/sim/pause", None),
        ("POST", "/api/sim/resume", None),
        ("POST", "/api/sim/reset", None),
        ("POST", "/api/sim/step", Some(r#"{"steps": 1}"#)),
    ];
    for (method, path, body) in cases {
        let r = server.send_anonymous(method, path, body).await;
        assert_eq!(r.status, 401, "{method} {path}: {}", r.body);
        assert_eq!(r.error_kind(), "unauthorized");
        let wrong = http::request(&server.base, method, path, Some("not-the-token"), body).await;
        assert_eq!(wrong.status, 401, "{method} {path} with a wrong token");
    }
    let state = server.state().await;
    assert_eq!(state["paused"], false, "the anonymous pause did nothing");
    assert_eq!(state["generation"], 1);
    assert_eq!(state["sources"][0]["on"], true);
    // Reading needs nothing.
    assert_eq!(server.get("/api/scene").await.status, 200);
}

#[tokio::test]
async fn bad_input_is_refused_and_the_world_is_unharmed() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    assert_eq!(
        server.send("POST", "/api/sim/pause", None).await.status,
        200
    );
    let before = fingerprint(&server.state().await);

    let pose = "/api/containers/cup/pose";
    let path = "/api/containers/cup/path";
    check(
        &server,
        "PUT",
        "/api/containers/nope/pose",
        Some(r#"{"position": [0,0,0]}"#),
        404,
        "not_found",
        "nope",
    )
    .await;
    check(
        &server,
        "PUT",
        "/api/sources/nope",
        Some(r#"{"on": true}"#),
        404,
        "not_found",
        "nope",
    )
    .await;
    check(
        &server,
        "DELETE",
        "/api/containers/nope/path",
        None,
        404,
        "not_found",
        "nope",
    )
    .await;
    check(
        &server,
        "PUT",
        pose,
        Some(r#"{"position": [0, 0"#),
        400,
        "malformed_json",
        "EOF",
    )
    .await;
    check(
        &server,
        "PUT",
        pose,
        Some(r#"{"position": [NaN, 0, 0]}"#),
        400,
        "malformed_json",
        "",
    )
    .await;
    check(
        &server,
        "PUT",
        pose,
        Some(r#"{"position": [1e999, 0, 0]}"#),
        400,
        "malformed_json",
        "out of range",
    )
    .await;
    check(
        &server,
        "PUT",
        pose,
        Some(r#"{"position": [0, 0, 0], "orientation": [0, 0, 0, 0]}"#),
        422,
        "invalid",
        "pose.orientation",
    )
    .await;
    check(
        &server,
        "PUT",
        pose,
        Some(r#"{"position": [0, 0, 0], "orientation": [0, 0, 1e308, 1e308]}"#),
        422,
        "invalid",
        "pose.orientation",
    )
    .await;
    check(
        &server,
        "PUT",
        pose,
        Some(r#"{"position": "here"}"#),
        422,
        "invalid",
        "position: invalid type",
    )
    .await;
    check(
        &server,
        "PUT",
        pose,
        Some(r#"{"position": [0, 0, 0], "tilt_deg": {"theta": 1}, "orientation": [0, 0, 0, 1]}"#),
        422,
        "invalid",
        "not both",
    )
    .await;
    check(
        &server,
        "PUT",
        "/api/containers/fixed/pose",
        Some(r#"{"position": [0, 0, 0]}"#),
        409,
        "conflict",
        "fixed",
    )
    .await;
    check(
        &server,
        "PUT",
        "/api/sources/tap",
        Some(r#"{"rate_ml_per_s": -1}"#),
        422,
        "invalid",
        "rate_ml_per_s",
    )
    .await;

    let many: Vec<Value> = (0..1001)
        .map(|i| json!({"t": f64::from(i) * 0.01 + 0.01, "position": [0, 0, 0]}))
        .collect();
    check(
        &server,
        "POST",
        path,
        Some(&json!({"keyframes": many}).to_string()),
        422,
        "invalid",
        "1 to 1000",
    )
    .await;
    check(
        &server,
        "POST",
        path,
        Some(r#"{"keyframes": []}"#),
        422,
        "invalid",
        "1 to 1000",
    )
    .await;
    let backwards =
        r#"{"keyframes": [{"t": 1, "position": [0,0,0]}, {"t": 0.5, "position": [0,0,0]}]}"#;
    check(
        &server,
        "POST",
        path,
        Some(backwards),
        422,
        "invalid",
        "keyframes[1].t",
    )
    .await;
    check(
        &server,
        "POST",
        path,
        Some(r#"{"keyframes": [{"t": -1, "position": [0,0,0]}]}"#),
        422,
        "invalid",
        "keyframes[0].t",
    )
    .await;

    check(
        &server,
        "POST",
        "/api/sim/step",
        Some(r#"{"steps": 0}"#),
        422,
        "invalid",
        "steps",
    )
    .await;
    check(
        &server,
        "POST",
        "/api/sim/step",
        Some(r#"{"steps": 2000000}"#),
        422,
        "invalid",
        "steps",
    )
    .await;
    check(
        &server,
        "POST",
        "/api/sim/step",
        Some(r#"{"steps": -5}"#),
        422,
        "invalid",
        "steps",
    )
    .await;

    let big = format!(
        r#"{{"position": [0, 0, 0], "pad": "{}"}}"#,
        "x".repeat(2 << 20)
    );
    let r = server.send("PUT", pose, Some(&big)).await;
    assert_eq!(
        (r.status, r.error_kind().as_str()),
        (413, "too_large"),
        "{}",
        r.body
    );

    let scene = "/api/scene";
    let huge = format!(r#"{{"containers": [], "pad": "{}"}}"#, "x".repeat(5 << 20));
    let r = server.send("PUT", scene, Some(&huge)).await;
    assert_eq!(
        (r.status, r.error_kind().as_str()),
        (413, "too_large"),
        "{}",
        r.body
    );
    let wrong_type = r#"{"containers": [{"id": "a", "shape": {"cylinder": {"radius": "wide", "height": 0.1, "segments": 8}}, "pose": {"position": [0,0,0]}}]}"#;
    check(
        &server,
        "PUT",
        scene,
        Some(wrong_type),
        422,
        "invalid",
        "containers[0].shape.cylinder.radius: invalid type",
    )
    .await;
    let negative = r#"{"containers": [{"id": "a", "shape": {"box": {"size": [0.1,0.1,0.1]}}, "pose": {"position": [0,0,0]}, "volume_ml": -3}]}"#;
    check(
        &server,
        "PUT",
        scene,
        Some(negative),
        422,
        "invalid",
        "containers[0].volume_ml",
    )
    .await;
    let bad_shape = r#"{"containers": [{"id": "a", "shape": {"cylinder": {"radius": -0.1, "height": 0.1, "segments": 8}}, "pose": {"position": [0,0,0]}}]}"#;
    check(
        &server,
        "PUT",
        scene,
        Some(bad_shape),
        422,
        "invalid",
        "\"a\"",
    )
    .await;
    let duplicate = r#"{"containers": [
        {"id": "a", "shape": {"box": {"size": [0.1,0.1,0.1]}}, "pose": {"position": [0,0,0]}},
        {"id": "a", "shape": {"box": {"size": [0.1,0.1,0.1]}}, "pose": {"position": [1,0,0]}}]}"#;
    check(
        &server,
        "PUT",
        scene,
        Some(duplicate),
        422,
        "invalid",
        "\"a\"",
    )
    .await;
    check(
        &server,
        "PUT",
        scene,
        Some(r#"{"gravty": [0, -9.8, 0]}"#),
        422,
        "invalid",
        "unknown field",
    )
    .await;
    check(
        &server,
        "PUT",
        scene,
        Some(r#"{"gravity": [0, -9.8"#),
        400,
        "malformed_json",
        "EOF",
    )
    .await;

    let after = server.state().await;
    assert_eq!(
        fingerprint(&after),
        before,
        "a paused world is exactly as it was"
    );
    assert_eq!(after["ledger"]["balanced"], true);
    assert!(after["ledger"]["drift_ml"].as_f64().unwrap().abs() < 1e-6);

    assert_eq!(
        server.send("POST", "/api/sim/resume", None).await.status,
        200
    );
    check(
        &server,
        "POST",
        "/api/sim/step",
        Some(r#"{"steps": 10}"#),
        409,
        "conflict",
        "pause",
    )
    .await;
}

#[tokio::test]
async fn unknown_routes_answer_json_404() {
    let server = Pourlab::start(&[]);
    let r = server.send("POST", "/api/nothing", Some("{}")).await;
    assert_eq!((r.status, r.error_kind().as_str()), (404, "not_found"));
}
