//! Bounds on what a client may give the running server: ids at most 64 bytes and every
//! length or position within ±1 km, refused with 422 naming the field, the world unchanged.

use pourlab_e2e::Pourlab;
use serde_json::{Value, json};

fn cup(id: &str) -> Value {
    json!({"id": id, "shape": {"cylinder": {"radius": 0.04, "height": 0.1, "segments": 16}},
        "pose": {"position": [0, 0, 0]}, "movable": true})
}

/// The `message` of a 422 answer, which must start with `field`.
fn refused(r: &pourlab_e2e::http::Response, field: &str) -> String {
    assert_eq!(r.status, 422, "{}", r.body);
    let message = r.json()["message"].as_str().unwrap().to_string();
    assert!(
        message.starts_with(field),
        "{message:?} should name {field}"
    );
    message
}

#[tokio::test]
async fn long_ids_and_far_lengths_in_a_scene_are_refused_naming_the_field() {
    let server = Pourlab::start(&[]);
    let generation = server.state().await["generation"].clone();
    // The attack's 3.9 MB id, under the body limit: refused before any build.
    let huge = "x".repeat(3_900_000);
    let r = server
        .send(
            "PUT",
            "/api/scene",
            Some(&json!({"containers": [cup(&huge)]}).to_string()),
        )
        .await;
    let message = refused(&r, "containers[0].id: an id is at most 64 bytes");
    assert!(message.len() < 200, "the id is not echoed back");
    let r = server
        .send(
            "PUT",
            "/api/scene",
            Some(&json!({"containers": [cup("a"), cup(&"b".repeat(65))]}).to_string()),
        )
        .await;
    refused(&r, "containers[1].id");
    let far_tap = json!({"sources": [{"id": "tap", "position": [0, 1e308, 0],
        "velocity": [0, 0, 0], "rate_ml_per_s": 5}]});
    let r = server
        .send("PUT", "/api/scene", Some(&far_tap.to_string()))
        .await;
    refused(&r, "sources[0].position: must be finite and within ±1000 m");
    let mut wide = cup("wide");
    wide["shape"]["cylinder"]["radius"] = json!(5000.0);
    let r = server
        .send(
            "PUT",
            "/api/scene",
            Some(&json!({"containers": [wide]}).to_string()),
        )
        .await;
    refused(&r, "containers[0].shape.cylinder.radius");
    assert_eq!(server.state().await["generation"], generation, "unchanged");
    let sixty_four = "c".repeat(64);
    let r = server
        .send(
            "PUT",
            "/api/scene",
            Some(&json!({"containers": [cup(&sixty_four)]}).to_string()),
        )
        .await;
    assert_eq!(r.status, 200, "64 bytes is within the bound: {}", r.body);
}

#[tokio::test]
async fn a_pose_or_path_beyond_a_kilometre_is_refused_not_frozen() {
    let server = Pourlab::start(&[]);
    let before = server.container("cup").await;
    let r = server
        .send(
            "PUT",
            "/api/containers/cup/pose",
            Some(r#"{"position": [0, 2000, 0]}"#),
        )
        .await;
    refused(
        &r,
        "pose.position: every component must be finite and within ±1000 m",
    );
    let path = json!({"keyframes": [{"t": 0.5, "position": [0, 0.2, 0]},
        {"t": 1.0, "position": [1e308, 0, 0]}]});
    let r = server
        .send("POST", "/api/containers/cup/path", Some(&path.to_string()))
        .await;
    refused(&r, "keyframes[1].position");
    let long = "z".repeat(3000);
    let r = server
        .send(
            "PUT",
            &format!("/api/containers/{long}/pose"),
            Some(r#"{"position": [0, 0.2, 0]}"#),
        )
        .await;
    assert_eq!(r.status, 404, "{}", r.body);
    assert!(r.body.len() < 300, "the id is not echoed whole: {}", r.body);
    let after = server.container("cup").await;
    assert_eq!(after["path_until"], Value::Null, "no path was set");
    assert_eq!(after["pose"], before["pose"], "the cup did not move");
}
