//! `/healthz` of the running server: 200 while the simulation's loop goes round (running or
//! paused), 503 `stalled` when it has not for a second; `pourlab health` follows it.

use std::time::Duration;

use pourlab_e2e::temp::TempDir;
use pourlab_e2e::wait::eventually;
use pourlab_e2e::{Pourlab, run_binary};
use serde_json::{Value, json};

#[tokio::test]
async fn a_paused_world_is_healthy_even_at_one_frame_a_second() {
    // A paused loop waits for inputs up to the next frame, a second away here.
    let server = Pourlab::start(&["--stream-rate", "1"]);
    let r = server.get("/healthz").await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.json()["status"], "ok");
    server.pause().await;
    // Past the stall limit, asked every 100 ms: a paused loop still goes round.
    for _ in 0..15 {
        tokio::time::sleep(Duration::from_millis(100)).await;
        let r = server.get("/healthz").await;
        assert_eq!(r.status, 200, "{}", r.body);
    }
    let bind = server.base.trim_start_matches("http://").to_string();
    let (code, out, err) = run_binary(&["health", "--bind", &bind]);
    assert_eq!(code, Some(0), "{out}{err}");
}

/// A recording whose second scene is slow to build (a curved lathe of 32,768 faces, over the
/// exact kernel's face limit, so its level tables are swept finely): a replay builds it on the
/// sim thread at its step (so that the replay is exact), which stalls the loop for real.
fn recording_with_a_slow_scene(dir: &TempDir) -> std::path::PathBuf {
    let profile: Vec<[f64; 2]> = (0..64)
        .map(|k| {
            let a = 0.1 + 1.4 * f64::from(k) / 64.0;
            [0.01 + 0.05 * a.sin(), 0.1 * f64::from(k) / 64.0]
        })
        .collect();
    let slow = json!({"containers": [{"id": "vase", "shape": {"lathe": {"profile": profile,
        "segments": 256}}, "pose": {"position": [0, 0, 0]}}]});
    let lines: Vec<Value> = vec![
        json!({"generation": 0, "step": 0, "ms": 0,
            "input": {"start": {"scene": {}, "smoothing_s": 0.04, "model_version": 2}}}),
        json!({"generation": 1, "step": 5, "ms": 0, "input": {"scene": slow}}),
        json!({"generation": 2, "step": 10, "ms": 0, "input": "end"}),
    ];
    let file = dir.file("slow.jsonl");
    let text: Vec<String> = lines.iter().map(Value::to_string).collect();
    std::fs::write(&file, text.join("\n") + "\n").unwrap();
    file
}

#[tokio::test]
async fn a_stalled_simulation_is_unhealthy_and_sigterm_still_ends_it() {
    let dir = TempDir::new("stall");
    let file = recording_with_a_slow_scene(&dir);
    let server = Pourlab::start_command("replay", &[file.to_str().unwrap()]);
    let stalled = eventually("/healthz to say stalled", 60, || async {
        let r = server.get("/healthz").await;
        (r.status == 503).then_some(r)
    })
    .await;
    assert_eq!(stalled.json()["status"], "stalled", "{}", stalled.body);
    assert!(stalled.json()["since_sim_ms"].as_u64().unwrap() >= 1000);
    let bind = server.base.trim_start_matches("http://").to_string();
    let (code, _, err) = run_binary(&["health", "--bind", &bind]);
    assert_ne!(code, Some(0), "pourlab health fails: {err}");
    let status = tokio::task::spawn_blocking(move || server.terminate(Duration::from_secs(2)))
        .await
        .unwrap();
    assert!(
        status.is_some(),
        "exits within 2 s of SIGTERM, mid-build on the sim thread"
    );
}
