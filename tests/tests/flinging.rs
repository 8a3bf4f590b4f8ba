//! Liquid must not be flung (issue 12), through the running server: a `PUT` pose far away
//! moves the jug without handing its jump to the liquid it pours, and a controller's 60 Hz
//! drag hands the drag's speed. Particle speeds are read from the wire's emissions (each
//! particle's first parabola: what it left the jug with). The world is paused and stepped
//! over HTTP, so the steps between inputs are exact.

use std::collections::HashMap;

use pourlab_e2e::Pourlab;
use pourlab_e2e::client::{self, Socket, hello, send};
use pourlab_e2e::wire::Emission;
use serde_json::json;
use tokio_tungstenite::tungstenite::Message;

/// Reads the socket's frames until one at or after `step`, keeping each particle's first
/// emission in `first`; returns the text messages met on the way.
async fn read_until(
    ws: &mut Socket,
    step: u64,
    first: &mut HashMap<u32, Emission>,
) -> Vec<serde_json::Value> {
    let mut texts = Vec::new();
    loop {
        match client::next(ws, 10).await {
            Some(Message::Binary(b)) => {
                let frame = ws.viewer.apply(&b).expect("a frame per docs/wire.md");
                for e in frame.emissions {
                    first.entry(e.id).or_insert(e);
                }
                if frame.step >= step {
                    return texts;
                }
            }
            Some(Message::Text(t)) => texts.push(serde_json::from_str(&t).unwrap()),
            other => panic!("expected frames, got {other:?}"),
        }
    }
}

fn speed(e: &Emission) -> f64 {
    e.v0.iter().map(|v| v.powi(2)).sum::<f64>().sqrt()
}

async fn put_pose(server: &Pourlab, pose: serde_json::Value) {
    let r = server
        .send("PUT", "/api/containers/jug/pose", Some(&pose.to_string()))
        .await;
    assert_eq!(r.status, 204, "{}", r.body);
}

async fn step_count(server: &Pourlab) -> u64 {
    server.state().await["step"].as_u64().unwrap()
}

#[tokio::test]
async fn a_put_pose_far_away_pours_without_flinging() {
    let server = Pourlab::start(&["--scene", "pour"]);
    // The instant law pours all of the excess in the jump's own step (2.18-2.19).
    let mut scene = server.get("/api/scene").await.json();
    scene["outflow"] = json!("instant");
    let r = server
        .send("PUT", "/api/scene", Some(&scene.to_string()))
        .await;
    assert!(r.status < 300, "{}", r.body);
    let mut ws = client::connect(&server.ws_url(None)).await;
    hello(&mut ws).await;
    server.pause().await;
    let start = step_count(&server).await;
    put_pose(
        &server,
        json!({"position": [0.6, 0.3, 0.0], "tilt_deg": {"theta": 90}}),
    )
    .await;
    // A few steps at a time, so that the events fit in the frames between them.
    let mut first = HashMap::new();
    for k in 1..=30 {
        server.step(10).await;
        read_until(&mut ws, start + 10 * k, &mut first).await;
    }
    let jug = server.container("jug").await;
    assert_eq!(
        jug["pose"]["position"],
        json!([0.6, 0.3, 0.0]),
        "it is there"
    );
    assert!(
        jug["volume_ml"].as_f64().unwrap() < 450.0,
        "the new pose pours"
    );
    assert!(!first.is_empty(), "poured particles were emitted");
    let fastest = first.values().map(speed).fold(0.0, f64::max);
    assert!(fastest < 0.1, "a jump flung the liquid at {fastest} m/s");
}

#[tokio::test]
async fn a_sixty_hertz_drag_hands_the_drags_speed() {
    let server = Pourlab::start(&["--scene", "pour"]);
    let token = server.token.clone().unwrap();
    let mut ws = client::connect(&server.ws_url(Some(&token))).await;
    hello(&mut ws).await;
    server.pause().await;
    // Tilted so that it pours, and at rest there before the drag.
    let tilt = json!({"theta": 60});
    put_pose(
        &server,
        json!({"position": [0.1, 0.3, 0.0], "tilt_deg": tilt}),
    )
    .await;
    server.step(200).await;
    let orientation = server.container("jug").await["pose"]["orientation"].clone();
    send(&mut ws, json!({"type": "grab", "container": "jug"})).await;
    // 2 m/s along x, one pose every 17 steps (60 Hz into 1 kHz).
    let (speed_x, interval) = (2.0, 17u64);
    let drag_start = step_count(&server).await;
    let mut first = HashMap::new();
    for k in 1..=12u64 {
        let x = 0.1 + speed_x * (k * interval) as f64 * 1e-3;
        send(&mut ws, json!({"type": "pose", "container": "jug", "position": [x, 0.3, 0.0], "orientation": orientation})).await;
        // The socket answers messages in order: this one's error means the pose is in.
        send(&mut ws, json!({"type": "grab", "container": "no such jug"})).await;
        loop {
            let texts = read_until(&mut ws, 0, &mut first).await;
            if texts.iter().any(|t| t["error"] == "not_found") {
                break;
            }
        }
        server.step(interval).await;
    }
    let drag_end = step_count(&server).await;
    read_until(&mut ws, drag_end, &mut first).await;
    let dt = 1e-3;
    let (t_from, t_to) = (drag_start as f64 * dt, drag_end as f64 * dt);
    let during: Vec<_> = first
        .values()
        .filter(|e| e.t0 > t_from + dt && e.t0 < t_to - dt)
        .collect();
    assert!(
        during.len() > 20,
        "it pours while dragged: {}",
        during.len()
    );
    for e in during {
        let v = e.v0;
        let off = ((v[0] - speed_x).powi(2) + v[1].powi(2) + v[2].powi(2)).sqrt();
        assert!(
            off < 0.1 * speed_x,
            "poured at {v:?} during a {speed_x} m/s drag (t0 {})",
            e.t0
        );
    }
}
