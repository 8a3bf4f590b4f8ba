//! The tracker end to end: the real `isotrak-emu` on a real pseudo-terminal drives the cup of
//! a running `pourlab serve --tracker`; the port vanishes and comes back; a short stall frees
//! the cup; a recorded session replays to the same world. The calibration's tests are in
//! `tracker_calibration.rs`.

use std::time::Duration;

use futures_util::StreamExt;
use pourlab_e2e::client::{self, hello, send};
use pourlab_e2e::emulator::Emulator;
use pourlab_e2e::state::position;
use pourlab_e2e::temp::TempDir;
use pourlab_e2e::tracked::{distance, filled_thesis, serve_tracked, streaming, tracker};
use pourlab_e2e::wait::eventually;
use pourlab_e2e::{Pourlab, run_binary};
use serde_json::{Value, json};

/// The scripted pour lifts the cup, carries it, tilts it: the cup follows, pours (its volume
/// falls), refuses other movers while the tracker streams; the port vanishes: the server keeps
/// running, says so, the cup stays and the API may move it; the port comes back: the tracker
/// takes the cup back.
#[tokio::test]
async fn the_scripted_pour_moves_the_cup_and_survives_a_vanished_port() {
    let dir = TempDir::new("pour");
    let scene = filled_thesis(&dir);
    let mut emu = Emulator::start(&["--rate", "60", "--motion", "pour"]);
    let server = serve_tracked(&emu, &dir, scene.to_str().unwrap(), &[]);
    let t = streaming(&server).await;
    assert_eq!(t["enabled"], true);
    assert_eq!(t["bindings"], json!([{"station": 1, "container": "cup"}]));
    // The first streaming answer may come before any latency is measured: read a later one.
    let t = eventually("the rate to be measured", 5, || async {
        let t = tracker(&server).await;
        (t["rate_hz"].as_f64()? > 30.0).then_some(t)
    })
    .await;
    assert!(t["latency_us"]["mean"].as_f64().unwrap() > 0.0, "{t}");
    assert_eq!(t["last_samples"][0]["station"], 1);

    // The pour lifts the cup 15 cm above its rest, then tilts it 110°.
    eventually("the cup to be lifted", 15, || async {
        (position(&server.container("cup").await)[1] > 0.10).then_some(())
    })
    .await;
    let r = server
        .send(
            "PUT",
            "/api/containers/cup/pose",
            Some(r#"{"position": [0, 0.3, 0]}"#),
        )
        .await;
    assert_eq!(r.status, 409, "the tracker holds the cup: {}", r.body);
    assert!(r.body.contains("tracker"), "{}", r.body);
    let poured = eventually("the cup to pour", 15, || async {
        let c = server.container("cup").await;
        (c["volume_ml"].as_f64().unwrap() < 250.0).then_some(c)
    })
    .await;
    assert!(poured["volume_ml"].as_f64().unwrap() >= 0.0);
    let state = server.state().await;
    assert_eq!(state["ledger"]["balanced"], true);

    emu.fault("vanish 3");
    let lost = eventually("the server to see the port gone", 10, || async {
        let t = tracker(&server).await;
        (t["state"] == "error" || t["state"] == "disconnected").then_some(t)
    })
    .await;
    assert!(
        lost["state"] == "disconnected" || lost["reason"].is_string(),
        "{lost}"
    );
    // Without the tracker the cup stays where it was (once the bridge, polling every 20 ms,
    // has told the world)...
    tokio::time::sleep(Duration::from_millis(200)).await;
    let before = position(&server.container("cup").await);
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(
        position(&server.container("cup").await),
        before,
        "the cup stays"
    );
    // ...and the API may move it.
    let r = server
        .send(
            "PUT",
            "/api/containers/cup/pose",
            Some(r#"{"position": [0, 0.3, 0]}"#),
        )
        .await;
    assert_eq!(r.status, 204, "{}", r.body);
    // A pose is applied from the next step.
    eventually("the API pose", 5, || async {
        (position(&server.container("cup").await) == [0.0, 0.3, 0.0]).then_some(())
    })
    .await;
    // ...and so may a mouse: a controller grabs it and keeps moving it (which keeps its grab
    // from lapsing), reading its frames as a viewer does.
    let token = server.token.clone().unwrap();
    let mut ws = client::connect(&server.ws_url(Some(&token))).await;
    let slot = hello(&mut ws).await["slot"].as_u64().unwrap();
    send(&mut ws, json!({"type": "grab", "container": "cup"})).await;
    let mouse = tokio::spawn(async move {
        let mut tick = tokio::time::interval(Duration::from_millis(300));
        let pose = json!({"type": "pose", "container": "cup", "position": [0.0, 0.3, 0.05],
            "orientation": [0, 0, 0, 1]});
        loop {
            tokio::select! {
                _ = tick.tick() => send(&mut ws, pose.clone()).await,
                m = ws.stream.next() => if m.is_none() { break },
            }
        }
    });
    eventually("the mouse to hold the cup", 5, || async {
        let c = server.container("cup").await;
        (c["holder"].as_u64() == Some(slot) && position(&c) == [0.0, 0.3, 0.05]).then_some(())
    })
    .await;

    // The port comes back: streaming again, and the tracker takes the cup from the mouse.
    let back = streaming(&server).await;
    assert!(
        back["counts"]["reconnects"].as_u64().unwrap() >= 1,
        "{back}"
    );
    eventually("the cup to follow again", 10, || async {
        let t = tracker(&server).await;
        let target: Vec<f64> = t["last_samples"][0]["world"]["position"]
            .as_array()?
            .iter()
            .filter_map(Value::as_f64)
            .collect();
        let c = server.container("cup").await;
        let now = position(&c);
        (c["holder"].is_null()
            && distance(now, [0.0, 0.3, 0.05]) > 0.05
            && distance(now, [target[0], target[1], target[2]]) < 0.05)
            .then_some(())
    })
    .await;
    assert!(
        server
            .log()
            .contains("the tracker takes the container from a controller"),
        "taken from the mouse, not lapsed"
    );
    mouse.abort();
    assert_eq!(server.get("/healthz").await.status, 200);
}

/// A stall shorter than the driver's 2 s watchdog: the driver still says `streaming`, but the
/// world lets go of the cup after half a second without a sample, so the API may move it;
/// when the records resume, the tracker takes it back.
#[tokio::test]
async fn a_silent_tracker_lets_go_of_the_cup_before_the_driver_gives_up() {
    let dir = TempDir::new("silence");
    let mut emu = Emulator::start(&["--rate", "60", "--motion", "still"]);
    let server = serve_tracked(&emu, &dir, "thesis", &[]);
    streaming(&server).await;
    let rest = [0.15, 0.0, 0.0];
    eventually("the cup at rest on its place", 5, || async {
        (distance(position(&server.container("cup").await), rest) < 1e-3).then_some(())
    })
    .await;
    let moved = r#"{"position": [0, 0.3, 0]}"#;
    let r = server
        .send("PUT", "/api/containers/cup/pose", Some(moved))
        .await;
    assert_eq!(r.status, 409, "the tracker has the cup: {}", r.body);

    emu.fault("stall 1.5");
    let t = eventually("the cup to be let go in the stall", 3, || async {
        let r = server
            .send("PUT", "/api/containers/cup/pose", Some(moved))
            .await;
        if r.status == 204 {
            Some(tracker(&server).await)
        } else {
            None
        }
    })
    .await;
    assert_eq!(
        t["state"], "streaming",
        "let go by the world's silence timeout, before the driver's watchdog: {t}"
    );
    assert!(
        server.log().contains("no tracker sample for"),
        "{}",
        server.log()
    );
    eventually("the API pose", 5, || async {
        (position(&server.container("cup").await) == [0.0, 0.3, 0.0]).then_some(())
    })
    .await;
    // The records resume: the tracker takes the cup back to its place.
    eventually("the cup to follow again", 10, || async {
        (distance(position(&server.container("cup").await), rest) < 1e-3).then_some(())
    })
    .await;
    let t = tracker(&server).await;
    assert_eq!(
        t["counts"]["reconnects"], 0,
        "the driver rode the stall out: {t}"
    );
    assert!(t["counts"]["dropped_not_streaming"].is_u64(), "{t}");
}

/// Without `--tracker`: `/api/tracker` says so, the capture has nothing to capture from.
#[tokio::test]
async fn without_a_tracker_the_api_says_so() {
    let dir = TempDir::new("none");
    let server = Pourlab::start(&["--data", dir.str()]);
    assert_eq!(tracker(&server).await, json!({"enabled": false}));
    let r = server
        .send("POST", "/api/tracker/calibration/capture", None)
        .await;
    assert_eq!(r.status, 409, "{}", r.body);
    assert_eq!(
        server.get("/api/tracker/calibration").await.status,
        200,
        "the calibration can be prepared before a tracker is attached"
    );
}

/// Waits for the running world's clock, not the wall's: on a slow machine it runs late.
async fn world_reaches_step(server: &Pourlab, step: u64) {
    eventually(&format!("the world to reach step {step}"), 30, || async {
        (server.state().await["step"].as_u64()? >= step).then_some(())
    })
    .await;
}

fn without_wall_clock(mut state: Value) -> Value {
    // Steps dropped by the fixed-rate loop depend on the machine, not on the inputs.
    state["report"]["steps_dropped"] = Value::Null;
    state
}

/// A session driven by the tracker, with a tap change and a reset, is recorded; `pourlab
/// replay` of the recording reaches the same world at the same step, bit for bit, and
/// refuses control.
#[tokio::test]
async fn a_recorded_session_replays_to_the_same_world() {
    let dir = TempDir::new("record");
    let recording = dir.file("session.jsonl");
    let emu = Emulator::start(&["--rate", "60", "--motion", "pour"]);
    let server = serve_tracked(
        &emu,
        &dir,
        "thesis",
        &["--record", recording.to_str().unwrap()],
    );
    streaming(&server).await;
    let r = server
        .send("PUT", "/api/sources/tap", Some(r#"{"rate_ml_per_s": 120}"#))
        .await;
    assert_eq!(r.status, 204);
    let r = server
        .send(
            "POST",
            "/api/containers/cup/path",
            Some(r#"{"keyframes": [{"t": 0.5, "position": [0, 0.3, 0]}]}"#),
        )
        .await;
    assert_eq!(r.status, 409, "the tracker has the cup: {}", r.body);
    let followed_from = server.state().await["step"].as_u64().unwrap();
    world_reaches_step(&server, followed_from + 1500).await;
    // A reset and a tap change while paused: the change lands at step 0 of the new world, and
    // the replay must apply it there, before that world's first step.
    server.pause().await;
    let r = server.send("POST", "/api/sim/reset", None).await;
    assert_eq!(r.status, 200, "{}", r.body);
    let r = server
        .send("PUT", "/api/sources/tap", Some(r#"{"rate_ml_per_s": 90}"#))
        .await;
    assert_eq!(r.status, 204);
    assert_eq!(
        server.send("POST", "/api/sim/resume", None).await.status,
        200
    );
    world_reaches_step(&server, 2500).await;
    server.pause().await;
    let recorded = server.state().await;
    assert_eq!(recorded["generation"], 2);
    assert!(recorded["ledger"]["emitted_ml"].as_f64().unwrap() > 50.0);
    let status = server.terminate(Duration::from_secs(10));
    assert_eq!(status.and_then(|s| s.code()), Some(0));
    drop(emu);

    let lines = std::fs::read_to_string(&recording).unwrap();
    assert!(lines.lines().next().unwrap().contains("\"start\""));
    assert!(lines.lines().last().unwrap().contains("\"end\""));
    let samples = lines.lines().filter(|l| l.contains("\"tracker\"")).count();
    assert!(samples > 30, "{samples} tracker samples recorded");

    let replay = Pourlab::start_command("replay", &[recording.to_str().unwrap()]);
    let replayed = eventually("the replay to reach the end", 30, || async {
        let s = replay.state().await;
        (s["paused"] == true).then_some(s)
    })
    .await;
    assert_eq!(replayed["step"], recorded["step"]);
    assert_eq!(without_wall_clock(replayed), without_wall_clock(recorded));
    let r = replay.send_anonymous("POST", "/api/sim/resume", None).await;
    assert_eq!(r.status, 403, "{}", r.body);
    assert_eq!(r.error_kind(), "read_only");
}

/// The tracker's flags are documented, wrong ones refused with the reason, and the
/// environment works as compose uses it: a port in `POURLAB_TRACKER` attaches the tracker
/// (here asking for binary records), an empty one means none.
#[tokio::test]
async fn flags_and_environment() {
    let (code, help, _) = run_binary(&["serve", "--help"]);
    assert_eq!(code, Some(0));
    for flag in [
        "--tracker ",
        "--tracker-baud",
        "--tracker-format",
        "--tracker-station",
        "--tracker-smoothing-ms",
        "--calibration",
        "--record",
        "POURLAB_TRACKER=",
        "POURLAB_TRACKER_BAUD",
    ] {
        assert!(help.contains(flag), "{flag} in {help}");
    }
    let (code, help, _) = run_binary(&["replay", "--help"]);
    assert_eq!(code, Some(0), "{help}");
    let refused: &[(&[&str], &str)] = &[
        (
            &["serve", "--tracker-station", "3=cup"],
            "station must be 1 or 2",
        ),
        (
            &["serve", "--tracker-station", "1,2=cup"],
            "1 and 2=cup both move container \"cup\"",
        ),
        (&["serve", "--tracker-format", "hex"], "hex"),
        (&["serve", "--tracker-baud", "0"], "--tracker-baud"),
        (
            &["serve", "--tracker-smoothing-ms=-1"],
            "--tracker-smoothing-ms",
        ),
        (
            &["serve", "--tracker-smoothing-ms", "NaN"],
            "--tracker-smoothing-ms",
        ),
        (
            &["replay", "/nonexistent/session.jsonl"],
            "cannot open the recording",
        ),
    ];
    for (args, mention) in refused {
        let (code, _, err) = run_binary(args);
        assert_ne!(code, Some(0), "{args:?}");
        assert!(err.contains(mention), "{args:?}: {err}");
    }
    let dir = TempDir::new("flags");
    let bad = dir.file("bad.jsonl");
    std::fs::write(
        &bad,
        "{\"generation\": 0, \"step\": 0, \"ms\": 0, \"input\": \"end\"}\n",
    )
    .unwrap();
    let (code, _, err) = run_binary(&["replay", bad.to_str().unwrap()]);
    assert_ne!(code, Some(0));
    assert!(err.contains("starts with its `start` line"), "{err}");

    let emu = Emulator::start(&["--rate", "60", "--motion", "still"]);
    let with_env = |port: &str| {
        let mut command = std::process::Command::new(pourlab_e2e::binary());
        command
            .args([
                "serve",
                "--bind",
                "127.0.0.1:0",
                "--web",
                "/nonexistent-web-dir",
            ])
            .args(["--data", dir.str()])
            .env_remove("POURLAB_TOKEN")
            .env("POURLAB_TRACKER", port)
            .env("POURLAB_TRACKER_BAUD", "115200")
            .env("POURLAB_TRACKER_STATION", "")
            .env("POURLAB_TRACKER_FORMAT", "binary")
            .env("POURLAB_RECORD", "");
        Pourlab::launch(command)
    };
    let server = with_env(emu.link());
    let t = streaming(&server).await;
    assert_eq!(t["bindings"], json!([{"station": 1, "container": null}]));
    // Binary records of the resting cup land where ASCII ones do, and they are binary: the
    // rest's y of -0.1 m is -1970 counts of 65.48 in / 32767 (within 7 µm), where ASCII's
    // hundredths of an inch give -3.94 in (76 µm off).
    eventually("the cup at rest on its place", 5, || async {
        (distance(position(&server.container("cup").await), [0.15, 0.0, 0.0]) < 1e-3).then_some(())
    })
    .await;
    let raw_y = tracker(&server).await["last_samples"][0]["raw"]["position"][1]
        .as_f64()
        .unwrap();
    assert!((raw_y + 0.1).abs() < 2e-5, "binary records: {raw_y}");
    drop(server);
    let server = with_env("");
    assert_eq!(tracker(&server).await, json!({"enabled": false}));
}
