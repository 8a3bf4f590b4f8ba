//! The WebSocket of the real binary, decoded per docs/wire.md by an independent decoder.

use pourlab_e2e::client::{self, closed, frame, hello, send};
use pourlab_e2e::state::container;
use pourlab_e2e::temp::TempDir;
use pourlab_e2e::wait::eventually;
use pourlab_e2e::wire::{Frame, Particles, Viewer};
use pourlab_e2e::{Pourlab, http};
use serde_json::json;
use std::time::{Duration, Instant};

#[tokio::test]
async fn an_observer_gets_the_hello_then_frames_it_can_decode() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    let mut ws = client::connect(&server.ws_url(None)).await;
    let hello = hello(&mut ws).await;
    assert_eq!(
        (hello["type"].as_str(), hello["protocol"].as_u64()),
        (Some("hello"), Some(3))
    );
    assert_eq!(hello["role"], "observer");
    assert_eq!(hello["scene_name"], "thesis");
    assert_eq!(hello["scene"], server.get("/api/scene").await.json());
    assert_eq!(
        (hello["rate"].as_u64(), hello["stream_rate"].as_u64()),
        (Some(1000), Some(60))
    );
    let containers = hello["containers"].as_array().unwrap();
    assert_eq!(containers.len(), 2);
    for c in containers {
        let mesh = &c["mesh"];
        let vertices = mesh["vertices"].as_array().unwrap().len() as u64;
        assert!(
            vertices > 0 && !mesh["mouth"].as_array().unwrap().is_empty(),
            "{c}"
        );
        for t in mesh["triangles"].as_array().unwrap() {
            assert!(
                t.as_array()
                    .unwrap()
                    .iter()
                    .all(|i| i.as_u64().unwrap() < vertices)
            );
        }
    }

    let first = frame(&mut ws).await.unwrap();
    assert!(
        first.resync(),
        "the first frame carries every particle in flight"
    );
    assert_eq!(first.containers.len(), 2);
    let started = Instant::now();
    let mut last = first.step;
    let mut particles = Particles::default();
    particles.apply(&first);
    for _ in 0..30 {
        let f = frame(&mut ws).await.unwrap();
        assert!(f.step >= last, "steps go forward");
        last = f.step;
        particles.apply(&f);
        let cup = &f.containers[1];
        assert!(
            cup.volume_ml > 0.0 || f.step < 500,
            "the tap fills the cup under it"
        );
        assert_eq!(cup.holder, 0xFFFF);
        let [_, emitted, held, flight, spilled, _] = f.ledger;
        assert!(
            (emitted - (held + flight + spilled)).abs() < 1e-6,
            "ledger {:?}",
            f.ledger
        );
    }
    let rate = 30.0 / started.elapsed().as_secs_f64();
    assert!(rate > 20.0, "about 60 frames/s, got {rate:.1}");
    assert!(
        !particles.live.is_empty(),
        "a running tap has particles in flight"
    );
}

/// Emissions and ends applied by a viewer give exactly the server's particles in flight.
#[tokio::test]
async fn particle_events_track_the_world_exactly() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    eventually("the tap's first particles", 5, || async {
        (server.state().await["particles_in_flight"].as_u64()? > 0).then_some(())
    })
    .await;
    server.pause().await;
    let mut ws = client::connect(&server.ws_url(None)).await;
    hello(&mut ws).await;
    let mut particles = Particles::default();
    let first = frame(&mut ws).await.unwrap();
    particles.apply(&first);
    let state = server.state().await;
    assert_eq!(
        particles.live.len() as u64,
        state["particles_in_flight"].as_u64().unwrap()
    );
    assert!(!particles.live.is_empty());

    let stepped = server.step(700).await;
    let target = stepped["step"].as_u64().unwrap();
    let mut captured = 0;
    loop {
        let f = frame(&mut ws).await.unwrap();
        particles.apply(&f);
        captured += f.ends.iter().filter(|e| e.reason == 0).count();
        assert!(
            f.ends.iter().all(|e| e.reason == 1 || e.container < 2),
            "{:?}",
            f.ends
        );
        if f.step == target {
            assert!(f.paused());
            break;
        }
    }
    let state = server.state().await;
    assert_eq!(
        particles.live.len() as u64,
        state["particles_in_flight"].as_u64().unwrap()
    );
    assert!(captured > 0, "the cup under the tap caught particles");
}

#[tokio::test]
async fn a_controllers_pose_reaches_the_world() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    let token = server.token.clone().unwrap();
    let mut ws = client::connect(&server.ws_url(Some(&token))).await;
    let greeting = hello(&mut ws).await;
    assert_eq!(greeting["role"], "controller");
    let slot = greeting["slot"].as_u64().unwrap();
    send(&mut ws, json!({"type": "grab", "container": "cup"})).await;
    send(&mut ws, json!({"type": "pose", "container": "cup", "position": [0.25, 0.1, 0.0], "orientation": [0, 0, 0.2588190451, 0.9659258263]})).await;
    let cup = eventually("the pose to arrive", 5, || async {
        let cup = server.container("cup").await;
        (cup["pose"]["position"] == json!([0.25, 0.1, 0.0])).then_some(cup)
    })
    .await;
    assert_eq!(cup["holder"].as_u64(), Some(slot));
    // The frames show it there, and who holds it (older frames may still be queued).
    let mut seen = false;
    for _ in 0..300 {
        let f = frame(&mut ws).await.unwrap();
        if (f.containers[1].position[0] - 0.25).abs() < 1e-6 {
            assert_eq!(f.containers[1].holder, slot as u16);
            seen = true;
            break;
        }
    }
    assert!(seen, "a frame shows the new pose");

    // One holder at a time: another controller and HTTP are refused while it is held.
    let mut other = client::connect(&server.ws_url(Some(&token))).await;
    hello(&mut other).await;
    send(&mut other, json!({"type": "grab", "container": "cup"})).await;
    let refused = client::text(&mut other).await;
    assert_eq!(
        (refused["type"].as_str(), refused["error"].as_str()),
        (Some("error"), Some("conflict")),
        "{refused}"
    );
    let http = server
        .send(
            "PUT",
            "/api/containers/cup/pose",
            Some(r#"{"position": [0, 0, 0]}"#),
        )
        .await;
    assert_eq!(http.status, 409, "{}", http.body);

    send(&mut ws, json!({"type": "release", "container": "cup"})).await;
    // Two sockets' messages reach the world in no set order: the grab must come after the
    // release, or it is refused as above.
    eventually("the release", 5, || async {
        server.container("cup").await["holder"]
            .is_null()
            .then_some(())
    })
    .await;
    send(&mut other, json!({"type": "grab", "container": "cup"})).await;
    send(&mut other, json!({"type": "pose", "container": "cup", "position": [0.1, 0.0, 0.0], "orientation": [0, 0, 0, 1]})).await;
    send(
        &mut other,
        json!({"type": "source", "source": "tap", "on": false}),
    )
    .await;
    eventually("the second controller's pose and tap", 5, || async {
        let state = server.state().await;
        (container(&state, "cup")["pose"]["position"] == json!([0.1, 0.0, 0.0])
            && state["sources"][0]["on"] == false)
            .then_some(())
    })
    .await;
}

#[tokio::test]
async fn controller_mistakes_get_an_error_and_the_socket_stays_open() {
    let server = Pourlab::start(&[]);
    let token = server.token.clone().unwrap();
    let mut ws = client::connect(&server.ws_url(Some(&token))).await;
    hello(&mut ws).await;
    let cases = [
        (
            json!({"type": "pose", "container": "cup", "position": [0, 0, 0], "orientation": [0, 0, 0, 1]}),
            "conflict",
        ),
        (json!({"type": "grab", "container": "nope"}), "not_found"),
        (json!({"type": "grab", "container": "fixed"}), "conflict"),
        (json!({"type": "fly", "container": "cup"}), "invalid"),
        (
            json!({"type": "source", "source": "tap", "rate_ml_per_s": -4}),
            "invalid",
        ),
    ];
    for (message, kind) in cases {
        send(&mut ws, message.clone()).await;
        let reply = client::text(&mut ws).await;
        assert_eq!(reply["error"], kind, "{message} → {reply}");
    }
    send(&mut ws, json!({"type": "grab", "container": "cup"})).await;
    send(&mut ws, json!({"type": "pose", "container": "cup", "position": [0, 0, 0], "orientation": [0, 0, 0, 0]})).await;
    assert_eq!(client::text(&mut ws).await["error"], "invalid");
    assert!(frame(&mut ws).await.is_ok(), "still streaming");

    let mut observer = client::connect(&server.ws_url(None)).await;
    hello(&mut observer).await;
    send(&mut observer, json!({"type": "grab", "container": "cup"})).await;
    assert_eq!(client::text(&mut observer).await["error"], "unauthorized");
}

#[tokio::test]
async fn a_grab_lapses_after_five_silent_seconds() {
    let server = Pourlab::start(&[]);
    let token = server.token.clone().unwrap();
    let mut ws = client::connect(&server.ws_url(Some(&token))).await;
    hello(&mut ws).await;
    let grabbed = Instant::now();
    send(&mut ws, json!({"type": "grab", "container": "cup"})).await;
    eventually("the grab", 5, || async {
        server.container("cup").await["holder"]
            .is_u64()
            .then_some(())
    })
    .await;
    eventually("the grab to lapse", 10, || async {
        server.container("cup").await["holder"]
            .is_null()
            .then_some(())
    })
    .await;
    assert!(
        grabbed.elapsed() >= Duration::from_secs(5),
        "the grab lapsed, but only after five seconds: {:?}",
        grabbed.elapsed()
    );
}

#[tokio::test]
async fn limits_are_refused_with_a_close_code_and_reason() {
    let server = Pourlab::start(&["--max-clients", "3"]);
    let token = server.token.clone().unwrap();

    let mut big = client::connect(&server.ws_url(Some(&token))).await;
    hello(&mut big).await;
    send(
        &mut big,
        json!({"type": "grab", "container": "x".repeat(70_000)}),
    )
    .await;
    let (code, reason) = closed(&mut big).await;
    assert_eq!(code, 1009, "{reason}");
    assert!(reason.contains("65536"), "{reason}");
    drop(big);

    let mut flood = client::connect(&server.ws_url(Some(&token))).await;
    hello(&mut flood).await;
    for _ in 0..300 {
        send(&mut flood, json!({"type": "release", "container": "cup"})).await;
    }
    let (code, reason) = closed(&mut flood).await;
    assert_eq!(code, 1008);
    assert!(reason.contains("240 messages per second"), "{reason}");
    drop(flood);
    eventually(
        "the server to count both closed clients gone",
        5,
        || async {
            let metrics = server.get("/metrics").await.body;
            metrics.contains("pourlab_clients 0").then_some(())
        },
    )
    .await;

    let mut kept = Vec::new();
    for _ in 0..3 {
        let mut ws = client::connect(&server.ws_url(None)).await;
        hello(&mut ws).await;
        kept.push(ws);
    }
    let mut fourth = client::connect(&server.ws_url(None)).await;
    let (code, reason) = closed(&mut fourth).await;
    assert_eq!(code, 1008);
    assert!(reason.contains("3 clients"), "{reason}");
    for ws in &mut kept {
        assert!(frame(ws).await.is_ok(), "the others keep streaming");
    }

    let wrong = tokio_tungstenite::connect_async(server.ws_url(Some("wrong"))).await;
    match wrong {
        Err(tokio_tungstenite::tungstenite::Error::Http(r)) => assert_eq!(r.status(), 401),
        other => panic!("a wrong token must be refused with 401, got {other:?}"),
    }
    let metrics = http::request(&server.base, "GET", "/metrics", None, None)
        .await
        .body;
    assert!(metrics.contains("pourlab_clients 3"), "{metrics}");
}

#[tokio::test]
async fn a_new_scene_sends_a_new_hello_then_a_full_frame() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    let mut ws = client::connect(&server.ws_url(None)).await;
    hello(&mut ws).await;
    frame(&mut ws).await.unwrap();
    let mut scene = server.get("/api/scene").await.json();
    scene["containers"].as_array_mut().unwrap().truncate(1);
    assert_eq!(
        server
            .send("PUT", "/api/scene", Some(&scene.to_string()))
            .await
            .status,
        200
    );
    let again = client::text(&mut ws).await;
    assert_eq!(again["type"], "hello");
    assert_eq!(again["containers"].as_array().unwrap().len(), 1);
    let first = frame(&mut ws).await.unwrap();
    assert!(first.resync(), "drop everything and start again");
    assert_eq!(first.containers.len(), 1);
    assert!(
        first.step < 200,
        "the new world starts from step 0: {}",
        first.step
    );
}

/// A client that never reads fills its socket until the server drops it as too slow (a send
/// that waits 10 s, `SEND_TIMEOUT` in `ws.rs`); all that while the world steps and another
/// client gets the ticks as frames or catch-ups, never so far behind that it needs a full
/// state. Counted against the steps and frames the server reports, not against the clock (how
/// fast the fan-out is belongs to the load bench): a world or a reader held up by the stuck
/// socket would show no progress while it was stuck.
#[tokio::test]
async fn a_stuck_client_slows_neither_the_world_nor_others() {
    const SEND_TIMEOUT: Duration = Duration::from_secs(10);
    let server = Pourlab::start(&["--scene", "thesis"]);
    // A fire hose: ~1.8 MB/s of emissions, so the stuck socket's buffers fill in seconds.
    let r = server
        .send(
            "PUT",
            "/api/sources/tap",
            Some(r#"{"rate_ml_per_s": 5000}"#),
        )
        .await;
    assert_eq!(r.status, 204);
    // Out of the stream: the hose lands on the ground (an emission and a landing per
    // particle) instead of overflowing the cup, which would double the world's work.
    let r = server
        .send(
            "PUT",
            "/api/containers/cup/pose",
            Some(r#"{"position": [0.35, 0, 0]}"#),
        )
        .await;
    assert_eq!(r.status, 204);
    let _stuck = client::connect(&server.ws_url(None)).await;
    let mut reader = client::connect(&server.ws_url(None)).await;
    hello(&mut reader).await;
    // Samples until the server drops the stuck client: (when, the world's step, the reader's
    // frames so far, the newest step the reader got).
    let mut samples: Vec<(Instant, u64, u64, u64)> = Vec::new();
    let (mut frames, mut newest, mut full_states) = (0u64, 0u64, 0u64);
    let deadline = Instant::now() + Duration::from_secs(120);
    let dropped_at = loop {
        // Half a second of ticks, counted from their headers, not decoded: the test is of
        // the server, not of this decoder.
        for _ in 0..30 {
            if let Some(tokio_tungstenite::tungstenite::Message::Binary(b)) =
                client::next(&mut reader, 10).await
            {
                let (flags, step) = header(&b);
                frames += 1;
                full_states += u64::from(flags & FLAG_RESYNC != 0);
                newest = newest.max(step);
            }
        }
        let step = server.state().await["step"].as_u64().unwrap();
        samples.push((Instant::now(), step, frames, newest));
        if refused(&server).await >= 1 {
            break Instant::now();
        }
        assert!(
            Instant::now() < deadline,
            "the stuck client was never dropped"
        );
    };
    assert_eq!(
        full_states, 1,
        "the reader needed one full state, on joining"
    );
    // The drop came after the last sample that had not seen it, the stuck send began
    // SEND_TIMEOUT before the drop: the samples between are taken while it was stuck.
    let stuck_from = dropped_at - SEND_TIMEOUT;
    let stuck: Vec<_> = samples[..samples.len() - 1]
        .iter()
        .filter(|s| s.0 >= stuck_from)
        .collect();
    assert!(
        stuck.len() >= 2,
        "samples while the client was stuck: {samples:?}"
    );
    let (first, last) = (stuck[0], stuck[stuck.len() - 1]);
    assert!(
        last.1 > first.1,
        "the world stepped while the client was stuck: {stuck:?}"
    );
    assert!(
        last.2 > first.2 && last.3 > first.3,
        "the reader got new ticks while the client was stuck: {stuck:?}"
    );
}

const FLAG_RESYNC: u64 = 2;

/// A frame's header flags and step (docs/wire.md "Frames").
fn header(frame: &[u8]) -> (u64, u64) {
    assert_eq!(&frame[..2], &[3, 1], "a protocol-3 frame");
    let mut at = 2;
    let mut varint = || {
        let (mut v, mut shift) = (0u64, 0);
        loop {
            let byte = frame[at];
            at += 1;
            v |= u64::from(byte & 0x7f) << shift;
            if byte < 0x80 {
                return v;
            }
            shift += 7;
        }
    };
    let flags = varint();
    let _sections = varint();
    (flags, varint())
}

/// Sockets the server closed for breaking a limit (`pourlab_clients_refused_total`).
async fn refused(server: &Pourlab) -> u64 {
    let metrics = server.get("/metrics").await.body;
    metrics
        .lines()
        .find_map(|l| l.strip_prefix("pourlab_clients_refused_total "))
        .unwrap()
        .parse()
        .unwrap()
}

/// One still 256-segment cup holding liquid, nothing else.
fn still_cup_scene(dir: &TempDir) -> String {
    let scene = json!({
        "gravity": [0, -9.81, 0], "particles_per_ml": 10, "ground_y": 0, "sources": [],
        "containers": [{ "id": "cup", "movable": true,
            "shape": { "cylinder": { "radius": 0.04, "height": 0.1, "segments": 256 } },
            "pose": { "position": [0, 0, 0] }, "volume_ml": 200 }]
    });
    let path = dir.file("still.json");
    std::fs::write(&path, scene.to_string()).unwrap();
    path.to_string_lossy().into_owned()
}

/// The heartbeat's sections: ledger, rates and clock.
const SECTION_LEDGER_AND_RATES: u32 = 4 | 8 | 16;

#[tokio::test]
async fn a_still_scene_sends_only_heartbeats_after_the_full_state() {
    let dir = TempDir::new("still");
    let server = Pourlab::start(&["--scene", &still_cup_scene(&dir)]);
    let mut ws = client::connect(&server.ws_url(None)).await;
    let hello = hello(&mut ws).await;
    assert_eq!(hello["scene_name"], "custom");
    let first = frame(&mut ws).await.unwrap();
    assert!(first.resync() && first.updated == [0], "a full state first");
    assert!((first.containers[0].volume_ml - 200.0).abs() < 1e-3);
    assert!(first.containers[0].has_surface);
    let mut heartbeats = 0;
    let mut last_step = first.step;
    while heartbeats < 3 {
        let f = frame(&mut ws).await.unwrap();
        assert_eq!(
            (f.sections, f.emissions.len(), f.ends.len()),
            (SECTION_LEDGER_AND_RATES, 0, 0),
            "nothing but the heartbeat: {f:?}"
        );
        assert!(f.step > last_step, "time goes on");
        last_step = f.step;
        heartbeats += 1;
    }
}

/// Everything a viewer holds agrees with `/api/state` (at the wire's f32 precision).
fn assert_agrees(viewer: &Viewer, last: &Frame, state: &serde_json::Value) {
    assert_eq!(last.step, state["step"].as_u64().unwrap());
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN) as f32;
    for (c, json) in viewer
        .containers
        .iter()
        .zip(state["containers"].as_array().unwrap())
    {
        let position = json["pose"]["position"].as_array().unwrap();
        let orientation = json["pose"]["orientation"].as_array().unwrap();
        assert_eq!(
            c.position.to_vec(),
            position.iter().map(f).collect::<Vec<_>>(),
            "{json}"
        );
        assert_eq!(
            c.orientation.to_vec(),
            orientation.iter().map(f).collect::<Vec<_>>()
        );
        assert_eq!(c.volume_ml, f(&json["volume_ml"]), "{json}");
        assert_eq!(c.max_volume_ml, f(&json["max_volume_ml"]), "{json}");
        assert_eq!(
            c.surface_y.to_bits(),
            f(&json["surface_y"]).to_bits(),
            "{json}"
        );
        assert_eq!(
            c.holder,
            json["holder"].as_u64().map_or(0xFFFF, |h| h as u16)
        );
        let normal = json["surface_normal"].as_array().unwrap();
        assert_eq!(
            c.surface_normal.to_vec(),
            normal.iter().map(f).collect::<Vec<_>>()
        );
        if let Some(regions) = json["regions"].as_array() {
            for (r, j) in c.regions.iter().zip(regions) {
                assert_eq!(r.volume_ml, f(&j["volume_ml"]));
                assert_eq!(r.level.to_bits(), f(&j["level"]).to_bits());
                assert_eq!(r.has_surface, j["has_surface"] == true);
                assert_eq!(u64::from(r.level_group), j["level_group"].as_u64().unwrap());
                assert_eq!(
                    r.surface_group,
                    j["surface_group"].as_u64().map_or(0xFFFF, |g| g as u32)
                );
            }
        }
    }
    assert_eq!(
        viewer.particles.live.len() as u64,
        state["particles_in_flight"].as_u64().unwrap()
    );
}

/// Reads frames until the paused world's step, then until a heartbeat brings its ledger.
async fn read_to_paused(ws: &mut client::Socket, step: u64) -> Frame {
    loop {
        let f = frame(ws).await.unwrap();
        if f.step == step && f.paused() && f.heartbeat() {
            return f;
        }
    }
}

#[tokio::test]
async fn deltas_applied_reproduce_the_full_state() {
    for scene in ["thesis", "concave"] {
        let server = Pourlab::start(&["--scene", scene]);
        let mut ws = client::connect(&server.ws_url(None)).await;
        hello(&mut ws).await;
        let movable = if scene == "thesis" { "cup" } else { "bottle" };
        let path = json!({"keyframes": [
            {"t": 0.6, "position": [0.2, 0.12, 0.0], "orientation": [0, 0, 0.342, 0.9397]},
            {"t": 1.2, "position": [0.1, 0.2, 0.0], "orientation": [0, 0, 0.766, 0.6428]}]});
        let r = server
            .send(
                "POST",
                &format!("/api/containers/{movable}/path"),
                Some(&path.to_string()),
            )
            .await;
        assert_eq!(r.status, 200, "{}", r.body);
        let started = Instant::now();
        while started.elapsed() < Duration::from_millis(1500) {
            frame(&mut ws).await.unwrap();
        }
        server.pause().await;
        let state = server.state().await;
        let last = read_to_paused(&mut ws, state["step"].as_u64().unwrap()).await;
        assert_agrees(&ws.viewer, &last, &state);
        let l = &state["ledger"];
        let names = [
            "initial_ml",
            "emitted_ml",
            "in_containers_ml",
            "in_flight_ml",
            "spilled_ml",
            "drift_ml",
        ];
        for (v, name) in last.ledger.iter().zip(names) {
            assert_eq!(*v, l[name].as_f64().unwrap(), "{scene}: {name}");
        }
    }
}

#[tokio::test]
async fn a_late_joiner_gets_a_full_state() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    let mut early = client::connect(&server.ws_url(None)).await;
    hello(&mut early).await;
    let started = Instant::now();
    while started.elapsed() < Duration::from_millis(800) {
        frame(&mut early).await.unwrap();
    }
    let mut late = client::connect(&server.ws_url(None)).await;
    hello(&mut late).await;
    let first = frame(&mut late).await.unwrap();
    assert!(first.resync(), "a full state");
    assert_eq!(first.updated, [0, 1], "every container");
    assert!(first.heartbeat(), "with the ledger and rates");
    assert!(!first.emissions.is_empty(), "and every particle in flight");
    server.pause().await;
    let state = server.state().await;
    let step = state["step"].as_u64().unwrap();
    for ws in [&mut early, &mut late] {
        let last = read_to_paused(ws, step).await;
        assert_agrees(&ws.viewer, &last, &state);
    }
}

fn metric(body: &str, name: &str) -> u64 {
    body.lines()
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse::<f64>().ok())
        .map_or(0, |v| v as u64)
}

/// A client that stops reading until the server's writer for it is stuck (its socket's
/// buffers full), then reads on, gets a catch-up of its own (the frames it missed merged, or
/// a full state once they are gone) and ends up where the world is.
#[tokio::test]
async fn a_client_that_fell_behind_catches_up() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    // A fire hose onto the ground: big frames, so that the socket's buffers fill in seconds.
    let r = server
        .send(
            "PUT",
            "/api/sources/tap",
            Some(r#"{"rate_ml_per_s": 5000}"#),
        )
        .await;
    assert_eq!(r.status, 204);
    let r = server
        .send(
            "PUT",
            "/api/containers/cup/pose",
            Some(r#"{"position": [0.35, 0, 0]}"#),
        )
        .await;
    assert_eq!(r.status, 204);
    let mut ws = client::connect(&server.ws_url(None)).await;
    hello(&mut ws).await;
    let mut last = frame(&mut ws).await.unwrap().step;
    // Not reading: the only client's writer is stuck once the bytes sent stop growing.
    let mut sent = 0;
    let waiting = Instant::now();
    loop {
        tokio::time::sleep(Duration::from_millis(400)).await;
        let now = metric(
            &server.get("/metrics").await.body,
            "pourlab_bytes_out_total",
        );
        if now == sent {
            break;
        }
        sent = now;
        assert!(
            waiting.elapsed() < Duration::from_secs(60),
            "the socket never filled"
        );
    }
    // Fell behind by more than the socket held: the next frames jump.
    let before = server.get("/metrics").await.body;
    let mut jumped = false;
    let started = Instant::now();
    while !jumped && started.elapsed() < Duration::from_secs(30) {
        let f = frame(&mut ws).await.unwrap();
        jumped = f.step > last + 200;
        last = f.step;
    }
    assert!(jumped, "a catch-up skips the frames that could not be sent");
    let after = server.get("/metrics").await.body;
    let caught_up = [
        "pourlab_frames_dropped_total",
        "pourlab_frames_resync_total",
    ]
    .iter()
    .map(|m| metric(&after, m) - metric(&before, m))
    .sum::<u64>();
    assert!(caught_up > 0, "a merged catch-up or a full state");
    server.pause().await;
    let state = server.state().await;
    let last = read_to_paused(&mut ws, state["step"].as_u64().unwrap()).await;
    assert_agrees(&ws.viewer, &last, &state);
}

#[tokio::test]
async fn the_hello_says_why_the_world_was_built() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    let mut ws = client::connect(&server.ws_url(None)).await;
    let first = hello(&mut ws).await;
    assert_eq!(first["reset"], json!({"reason": "start", "by": "server"}));
    assert_eq!(first["boot_id"].as_str().unwrap().len(), 16);
    assert_eq!(
        server.send("POST", "/api/sim/reset", None).await.status,
        200
    );
    let again = client::text(&mut ws).await;
    assert_eq!(again["reset"], json!({"reason": "reset", "by": "api"}));
    assert_eq!(again["boot_id"], first["boot_id"], "the same server");
    let pour = server.get("/api/scenes/pour").await.body;
    assert_eq!(
        server.send("PUT", "/api/scene", Some(&pour)).await.status,
        200
    );
    let other = client::text(&mut ws).await;
    assert_eq!(other["reset"], json!({"reason": "scene", "by": "api"}));
    assert_eq!(other["scene_name"], "pour");
}
