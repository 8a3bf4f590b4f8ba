//! A recording kept as a fixture: a scripted session (a controller's grab, drag and tilt over
//! the WebSocket and its release, which settles the cup upright; API poses, a path, a tap
//! switched, a scene change) recorded once, and the digest of the world its replay ends in. A
//! change that keeps the model's behaviour replays it to the
//! same digest; one that changes behaviour bumps the model version and regenerates both:
//!
//! `POURLAB_REGENERATE_FIXTURE=1 cargo test -p pourlab-e2e --test recording_fixture`

use std::path::PathBuf;
use std::time::Duration;

use pourlab_e2e::state::container;
use pourlab_e2e::wait::eventually;
use pourlab_e2e::{Pourlab, client};
use serde_json::{Value, json};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

/// FNV-1a over the canonical JSON of the final world (keys sorted, numbers as serde_json
/// writes them, which round-trips exactly), without what depends on the machine.
fn digest(mut state: Value) -> String {
    // Steps dropped by the fixed-rate loop depend on the machine, not on the inputs.
    state["report"]["steps_dropped"] = Value::Null;
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in state.to_string().bytes() {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{hash:016x}")
}

async fn replay_to_end(recording: &str) -> Value {
    let replay = Pourlab::start_command("replay", &[recording]);
    eventually("the replay to reach its end", 60, || async {
        let state = replay.state().await;
        (state["paused"] == true).then_some(state)
    })
    .await
}

#[tokio::test]
async fn the_fixture_recording_replays_to_its_digest() {
    let recording = fixture("session.jsonl");
    if std::env::var_os("POURLAB_REGENERATE_FIXTURE").is_some() {
        record_session(&recording).await;
    }
    let state = replay_to_end(recording.to_str().unwrap()).await;
    let got = digest(state.clone());
    if std::env::var_os("POURLAB_REGENERATE_FIXTURE").is_some() {
        std::fs::write(fixture("session.digest"), format!("{got}\n")).unwrap();
    }
    let want = std::fs::read_to_string(fixture("session.digest")).unwrap();
    assert_eq!(
        got,
        want.trim(),
        "the fixture replays to another world:\n{state:#}"
    );
    assert_eq!(
        (&state["generation"], &state["step"]),
        (&json!(2), &json!(800))
    );
    let glass = container(&state, "glass");
    assert!(glass["volume_ml"].as_f64().unwrap() > 10.0, "{glass}");
}

async fn send_ok(server: &Pourlab, method: &str, path: &str, body: Value) {
    let r = server.send(method, path, Some(&body.to_string())).await;
    assert!(r.status < 300, "{method} {path}: {} {}", r.status, r.body);
}

/// Waits until the sim thread has applied what the socket sent before: the socket's messages
/// are applied in order, and a pose for no container comes back as an error.
async fn applied(socket: &mut client::Socket) {
    client::send(
        socket,
        json!({"type": "pose", "container": "no-such", "position": [0.0, 0.0, 0.0],
               "orientation": [0.0, 0.0, 0.0, 1.0]}),
    )
    .await;
    let reply = client::text(socket).await;
    assert_eq!(reply["type"], "error", "{reply}");
}

/// The scripted session, driven on a paused world so that it is the same on any machine.
async fn record_session(recording: &std::path::Path) {
    let _ = std::fs::remove_file(recording);
    let server = Pourlab::start(&["--scene", "thesis", "--record", recording.to_str().unwrap()]);
    server.pause().await;
    send_ok(
        &server,
        "PUT",
        "/api/sources/tap",
        json!({"on": true, "rate_ml_per_s": 120}),
    )
    .await;
    server.step(300).await;

    let mut socket = client::connect(&server.ws_url(server.token.as_deref())).await;
    client::hello(&mut socket).await;
    client::send(&mut socket, json!({"type": "grab", "container": "cup"})).await;
    // Dragged and tilted a little more with each pose (6° about z), so that the release
    // finds it tilted by 30° and it settles upright.
    for k in 1..=5 {
        let x = 0.02 * f64::from(k);
        let half = (3.0 * f64::from(k)).to_radians();
        client::send(
            &mut socket,
            json!({"type": "pose", "container": "cup", "position": [x, 0.15, 0.0],
                   "orientation": [0.0, 0.0, half.sin(), half.cos()]}),
        )
        .await;
        applied(&mut socket).await;
        server.step(16).await;
    }
    client::send(&mut socket, json!({"type": "release", "container": "cup"})).await;
    applied(&mut socket).await;
    server.step(200).await;

    send_ok(
        &server,
        "PUT",
        "/api/containers/cup/pose",
        json!({"position": [0.0, 0.15, 0.0], "tilt_deg": {"theta": 20}}),
    )
    .await;
    server.step(300).await;
    send_ok(
        &server,
        "POST",
        "/api/containers/cup/path",
        json!({"keyframes": [
            {"t": 0.3, "position": [0.12, 0.1, 0.0]},
            {"t": 0.8, "position": [0.12, 0.1, 0.0], "tilt_deg": {"theta": 110}}]}),
    )
    .await;
    server.step(500).await;
    send_ok(&server, "PUT", "/api/sources/tap", json!({"on": false})).await;
    server.step(400).await;

    let scene = server.get("/api/scenes/pour").await;
    assert_eq!(scene.status, 200, "{}", scene.body);
    // A tap over the glass, so that the world the digest is taken of holds emitted particles
    // (their jitter), not only poured ones.
    let mut scene: Value = serde_json::from_str(&scene.body).unwrap();
    scene["sources"] = json!([{"id": "drip", "position": [-0.05, 0.3, 0.0],
        "velocity": [0.0, -0.3, 0.0], "rate_ml_per_s": 30.0, "on": true}]);
    let r = server
        .send("PUT", "/api/scene", Some(&scene.to_string()))
        .await;
    assert_eq!(r.status, 200, "{}", r.body);
    send_ok(
        &server,
        "POST",
        "/api/containers/jug/path",
        json!({"keyframes": [
            {"t": 0.2, "position": [0.02, 0.17, 0.0]},
            {"t": 0.6, "position": [0.02, 0.17, 0.0], "tilt_deg": {"theta": 100}}]}),
    )
    .await;
    server.step(800).await;
    drop(socket);
    let status = server.terminate(Duration::from_secs(10));
    assert_eq!(status.and_then(|s| s.code()), Some(0));
}
