//! Arbitrary text as a controller's (or an observer's) WebSocket message, carried out by
//! `ws::command` against a real world on its own sim thread, as `/ws` does: it must never
//! panic; what it answers is an error message of the documented shape (docs/wire.md) with a
//! kind a client's mistake can cause; and after it the sim thread still answers and every
//! container's pose is finite. The first byte picks the sender: an observer or one of two
//! controller slots (so that grabs contend).
#![no_main]

use std::path::PathBuf;
use std::sync::LazyLock;

use axum::extract::ws::Message;
use libfuzzer_sys::fuzz_target;
use pourlab::config::{Config, Limits};
use pourlab::sim::SimInput;
use pourlab::{Server, ws};

/// The kinds a message can earn; `unavailable` (the sim thread stopped) or `storage` never.
const CLIENT_FAULTS: [&str; 6] = [
    "unauthorized",
    "not_found",
    "malformed_json",
    "invalid",
    "conflict",
    "busy",
];

struct Harness {
    runtime: tokio::runtime::Runtime,
    server: Server,
}

static HARNESS: LazyLock<Harness> = LazyLock::new(|| {
    let (scene, _) = pourlab::scenes::load("thesis").expect("the thesis scene");
    let nowhere = PathBuf::from("/nonexistent-pourlab-fuzz");
    let config = Config {
        bind: "127.0.0.1:0".parse().unwrap(),
        scene,
        rate: 1000,
        stream_rate: 60,
        token: None,
        web_dir: nowhere.clone(),
        data_dir: nowhere.clone(),
        limits: Limits::default(),
        calibration_file: nowhere.join("calibration.json"),
        tracker: None,
        smoothing_s: 0.04,
        record: None,
        replay: None,
        max_scene_faces: pourlab::scene_json::DEFAULT_MAX_SCENE_FACES,
    };
    Harness {
        runtime: tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("a runtime"),
        server: Server::start(&config).expect("a server"),
    }
});

fuzz_target!(|data: &[u8]| {
    let Some((&sender, text)) = data.split_first() else {
        return;
    };
    // A text message is UTF-8 by the WebSocket protocol; binary ones never reach `command`.
    let Ok(text) = std::str::from_utf8(text) else {
        return;
    };
    let slot = match sender % 3 {
        0 => None,
        n => Some(u16::from(n) - 1),
    };
    let Harness { runtime, server } = &*HARNESS;
    let state = &server.state;
    runtime.block_on(async {
        if let Some(reply) = ws::command(state, slot, text).await {
            let Message::Text(body) = reply else {
                panic!("a reply that is not text: {reply:?}");
            };
            let body: serde_json::Value = serde_json::from_str(&body).expect("a JSON reply");
            assert_eq!(body["type"], "error", "{body}");
            assert!(body["message"].is_string(), "{body}");
            let kind = body["error"].as_str().unwrap_or_default();
            assert!(CLIENT_FAULTS.contains(&kind), "{body}");
        }
        let world = state
            .sim
            .ask(|reply| SimInput::State { reply })
            .await
            .expect("the sim thread still answers");
        for c in &world.containers {
            let p = &c.pose;
            assert!(
                p.position
                    .iter()
                    .chain(&p.orientation)
                    .all(|v| v.is_finite()),
                "{} at {p:?}",
                c.id
            );
        }
    });
});
