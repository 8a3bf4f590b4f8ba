//! SIGTERM ends the running server within 2 s whatever it is doing, here a million-step
//! `/api/sim/step` on the simulation thread: viewers get close 1001 and the recording its
//! `end` line (a scene build in progress: `scene_builds`; a replay's build: `health`), and
//! a SIGTERM the moment it has started.

use std::time::Duration;

use pourlab_e2e::Pourlab;
use pourlab_e2e::client::{self, closed, hello};
use pourlab_e2e::temp::TempDir;
use pourlab_e2e::wait::eventually;
use serde_json::Value;

/// `pourlab_steps_total` from `/metrics`, which answers while the sim thread is busy.
async fn steps_total(server: &Pourlab) -> u64 {
    let metrics = server.get("/metrics").await.body;
    metrics
        .lines()
        .find_map(|l| l.strip_prefix("pourlab_steps_total "))
        .and_then(|v| v.trim().parse().ok())
        .expect("pourlab_steps_total in /metrics")
}

#[tokio::test]
async fn sigterm_ends_a_long_step_request_within_two_seconds() {
    let data = TempDir::new("shutdown");
    let server = Pourlab::start(&[
        "--data",
        data.path().to_str().unwrap(),
        "--record",
        "session.jsonl",
    ]);
    let mut viewer = client::connect(&server.ws_url(None)).await;
    hello(&mut viewer).await;
    server.pause().await;
    let before = steps_total(&server).await;
    let (base, token) = (server.base.clone(), server.token.clone());
    let stepping = tokio::spawn(async move {
        let body = r#"{"steps": 1000000}"#;
        pourlab_e2e::http::request(&base, "POST", "/api/sim/step", token.as_deref(), Some(body))
            .await
    });
    eventually("the million steps to be under way", 30, || async {
        (steps_total(&server).await > before + 1000).then_some(())
    })
    .await;
    assert!(!stepping.is_finished(), "the steps finished before SIGTERM");
    let closing = tokio::spawn(async move { closed(&mut viewer).await });
    let status = tokio::task::spawn_blocking(move || server.terminate(Duration::from_secs(2)))
        .await
        .unwrap();
    assert_eq!(status.expect("exits within 2 s of SIGTERM").code(), Some(0));
    assert_eq!(closing.await.unwrap().0, 1001);
    let recording = std::fs::read_to_string(data.path().join("session.jsonl")).unwrap();
    let last: Value = serde_json::from_str(recording.lines().last().unwrap()).unwrap();
    assert_eq!(last["input"], "end", "{recording}");
    let _ = stepping.await;
}

/// The signal handlers are in place before the start-up line is printed: a SIGTERM the moment
/// the server says it runs is a clean stop (exit 0), not death by the signal's default action.
#[test]
fn sigterm_at_once_after_start_up_is_a_clean_exit() {
    for _ in 0..5 {
        let server = Pourlab::start(&[]);
        let status = server
            .terminate(Duration::from_secs(2))
            .expect("exits within 2 s");
        assert_eq!(status.code(), Some(0), "{status:?}");
    }
}
