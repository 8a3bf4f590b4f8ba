//! Scene builds through the running server: off the simulation thread (the world keeps
//! stepping), one at a time (a second gets 503 `busy` with `Retry-After`), within a budget of
//! faces refused up front naming the field, and cancelled by SIGTERM, which ends the process
//! within 2 s with viewers sent close 1001 and the recording flushed.

use std::time::{Duration, Instant};

use pourlab_e2e::Pourlab;
use pourlab_e2e::client::{self, closed, hello};
use pourlab_e2e::temp::TempDir;
use pourlab_e2e::wait::eventually;
use serde_json::{Value, json};

/// A curved lathe of 64 profile points × 256 segments: 32,768 faces, over the exact kernel's
/// face limit, so its level tables must be swept finely: seconds in a release build, far
/// longer in a debug one. Within the budget of the server that test starts.
fn slow_scene() -> Value {
    let profile: Vec<[f64; 2]> = (0..64)
        .map(|k| {
            let a = 0.1 + 1.4 * f64::from(k) / 64.0;
            [0.01 + 0.05 * a.sin(), 0.1 * f64::from(k) / 64.0]
        })
        .collect();
    json!({"containers": [{"id": "vase", "shape": {"lathe": {"profile": profile, "segments": 256}},
        "pose": {"position": [0, 0, 0]}}]})
}

/// A budget that lets `slow_scene` in.
const SLOW_SCENE_BUDGET: &str = "40000";

fn cups(segments: &[u32]) -> Value {
    let containers: Vec<Value> = segments
        .iter()
        .enumerate()
        .map(|(i, s)| {
            json!({"id": format!("cup{i}"), "shape": {"cylinder": {"radius": 0.04, "height": 0.1,
                "segments": s}}, "pose": {"position": [0.2 * i as f64, 0, 0]}})
        })
        .collect();
    json!({ "containers": containers })
}

#[tokio::test]
async fn a_build_runs_beside_the_world_one_at_a_time_and_sigterm_cancels_it() {
    let data = TempDir::new("builds");
    let data_dir = data.path().to_str().unwrap().to_string();
    let server = Pourlab::start(&[
        "--data",
        &data_dir,
        "--record",
        "session.jsonl",
        "--max-scene-faces",
        SLOW_SCENE_BUDGET,
    ]);
    let mut viewer = client::connect(&server.ws_url(None)).await;
    hello(&mut viewer).await;

    let (base, token) = (server.base.clone(), server.token.clone());
    let slow = slow_scene().to_string();
    let building = tokio::spawn(async move {
        pourlab_e2e::http::request(&base, "PUT", "/api/scene", token.as_deref(), Some(&slow)).await
    });
    // Another scene while it builds is refused, not queued.
    eventually("the slow build to start", 30, || async {
        assert!(
            !building.is_finished(),
            "the slow build finished before it was seen"
        );
        let metrics = server.get("/metrics").await.body;
        metrics
            .lines()
            .any(|l| l == "pourlab_scene_build_running 1")
            .then_some(())
    })
    .await;
    let refused = server
        .send("PUT", "/api/scene", Some(&cups(&[8]).to_string()))
        .await;
    assert_eq!(refused.status, 503, "{}", refused.body);
    assert_eq!(refused.error_kind(), "busy", "{}", refused.body);
    assert_eq!(refused.header("retry-after"), Some("1"));
    let reset = server.send("POST", "/api/sim/reset", None).await;
    assert_eq!(reset.status, 503, "a reset is a build too: {}", reset.body);
    let metrics = server.get("/metrics").await.body;
    assert!(
        metrics
            .lines()
            .any(|l| l == "pourlab_scene_builds_refused_busy_total 2"),
        "{metrics}"
    );

    // The world steps on while the build runs.
    let before = server.state().await["step"].as_u64().unwrap();
    let after = eventually("the world to step during the build", 30, || async {
        let step = server.state().await["step"].as_u64().unwrap();
        (step > before).then_some(step)
    })
    .await;
    assert!(after > before);
    assert_eq!(
        server.get("/healthz").await.status,
        200,
        "healthy while building"
    );

    let closing = tokio::spawn(async move { closed(&mut viewer).await });
    let started = Instant::now();
    let status = tokio::task::spawn_blocking(move || server.terminate(Duration::from_secs(2)))
        .await
        .unwrap();
    let status = status.unwrap_or_else(|| {
        panic!(
            "pourlab did not exit within 2 s of SIGTERM ({:?})",
            started.elapsed()
        )
    });
    assert_eq!(status.code(), Some(0), "clean exit");
    let (code, reason) = closing.await.unwrap();
    assert_eq!(code, 1001, "{reason}");
    let answer = building
        .await
        .expect("the cancelled build's request is answered");
    assert_eq!(answer.status, 503, "{}", answer.body);
    assert_eq!(answer.error_kind(), "unavailable");
    let recording = std::fs::read_to_string(data.path().join("session.jsonl")).unwrap();
    let last = recording.lines().last().expect("a recorded line");
    let last: Value = serde_json::from_str(last).unwrap();
    assert_eq!(last["input"], "end", "flushed to its end: {recording}");
    assert!(
        !recording.contains("\"vase\""),
        "the cancelled scene never entered the world"
    );
}

#[tokio::test]
async fn a_scene_over_the_budget_is_refused_up_front_naming_the_field() {
    let server = Pourlab::start(&["--max-scene-faces", "1000"]);
    let generation = server.state().await["generation"].clone();
    // 4 faces a segment: 400, then 800 more crosses 1,000 at the second cup.
    let r = server
        .send("PUT", "/api/scene", Some(&cups(&[100, 200]).to_string()))
        .await;
    assert_eq!(r.status, 422, "{}", r.body);
    assert_eq!(r.error_kind(), "invalid");
    let message = r.json()["message"].as_str().unwrap().to_string();
    assert!(
        message.starts_with("containers[1].shape.cylinder.segments: "),
        "{message}"
    );
    assert!(message.contains("1200 faces"), "{message}");
    assert!(message.contains("1000"), "{message}");
    assert_eq!(server.state().await["generation"], generation, "unchanged");
    let within = server
        .send("PUT", "/api/scene", Some(&cups(&[100, 100]).to_string()))
        .await;
    assert_eq!(within.status, 200, "{}", within.body);
}

#[test]
fn a_start_scene_over_the_budget_names_the_field_and_the_setting() {
    let dir = TempDir::new("budget-start");
    let file = dir.file("scene.json");
    std::fs::write(&file, cups(&[64, 64]).to_string()).unwrap();
    let (code, _, err) = pourlab_e2e::run_binary(&[
        "serve",
        "--bind",
        "127.0.0.1:0",
        "--scene",
        file.to_str().unwrap(),
        "--max-scene-faces",
        "300",
    ]);
    assert_ne!(code, Some(0));
    assert!(
        err.contains("containers[1].shape.cylinder.segments") && err.contains("--max-scene-faces"),
        "{err}"
    );
}
