//! Starting and stopping the real binary: the command line, scene files, the viewer's files,
//! and a clean exit on SIGTERM with clients connected.

use pourlab_e2e::client::{self, closed, hello};
use pourlab_e2e::temp::TempDir;
use pourlab_e2e::wait::eventually;
use pourlab_e2e::{Pourlab, run_binary};
use std::time::{Duration, Instant};

#[tokio::test]
async fn sigterm_closes_sockets_and_exits_zero() {
    let server = Pourlab::start(&[]);
    let mut ws = client::connect(&server.ws_url(None)).await;
    hello(&mut ws).await;
    let base = server.base.clone();
    let closing = tokio::spawn(async move { closed(&mut ws).await });
    let status = tokio::task::spawn_blocking(move || {
        let log = server.log();
        (server.terminate(Duration::from_secs(5)), log)
    });
    let (status, _) = status.await.unwrap();
    let status = status.expect("pourlab exits within 5 s of SIGTERM");
    assert_eq!(status.code(), Some(0), "clean exit");
    let (code, reason) = closing.await.unwrap();
    assert_eq!(code, 1001, "{reason}");
    assert!(
        tokio::net::TcpStream::connect(base.trim_start_matches("http://"))
            .await
            .is_err(),
        "no longer listening"
    );
}

#[test]
fn scenes_lists_the_built_ins_and_help_documents_every_flag() {
    let (code, out, _) = run_binary(&["scenes"]);
    assert_eq!(code, Some(0));
    for name in ["thesis", "pour", "scoop"] {
        assert!(out.lines().any(|l| l.starts_with(name)), "{name} in {out}");
    }
    let (code, help, _) = run_binary(&["serve", "--help"]);
    assert_eq!(code, Some(0));
    for flag in [
        "--bind",
        "--scene",
        "--rate",
        "--stream-rate",
        "--token",
        "--no-auth",
        "--web",
        "--max-clients",
    ] {
        assert!(help.contains(flag), "{flag} in {help}");
    }
}

#[test]
fn a_bad_scene_file_names_the_field_and_exits_non_zero() {
    let dir = TempDir::new("bad-scene");
    let file = dir.file("scene.json");
    std::fs::write(&file, r#"{"containers": [{"id": "a", "shape": {"box": {"size": [1, 2]}}, "pose": {"position": [0, 0, 0]}}]}"#).unwrap();
    let (code, _, err) = run_binary(&[
        "serve",
        "--bind",
        "127.0.0.1:0",
        "--scene",
        file.to_str().unwrap(),
    ]);
    assert_ne!(code, Some(0));
    assert!(err.contains("containers[0].shape.box.size"), "{err}");
    let (code, _, err) = run_binary(&["serve", "--scene", "no-such-scene"]);
    assert_ne!(code, Some(0));
    assert!(err.contains("not a built-in scene"), "{err}");
}

#[tokio::test]
async fn no_auth_lets_anyone_change_the_world() {
    let server = Pourlab::start(&["--no-auth"]);
    assert_eq!(server.token, None);
    let r = server.send_anonymous("POST", "/api/sim/pause", None).await;
    assert_eq!(r.status, 200, "{}", r.body);
    let mut ws = client::connect(&server.ws_url(None)).await;
    assert_eq!(hello(&mut ws).await["role"], "controller");
}

#[tokio::test]
async fn the_viewers_files_are_served_from_the_web_dir() {
    let dir = TempDir::new("web");
    std::fs::create_dir_all(dir.file("assets")).unwrap();
    std::fs::write(dir.file("index.html"), "<html>viewer</html>").unwrap();
    std::fs::write(dir.file("assets/app.js"), "console.log(1)").unwrap();
    let server = Pourlab::start(&["--web", dir.str()]);
    let index = server.get("/").await;
    assert_eq!(
        (index.status, index.body.as_str()),
        (200, "<html>viewer</html>")
    );
    assert!(
        index
            .header("content-type")
            .unwrap()
            .starts_with("text/html")
    );
    let js = server.get("/assets/app.js").await;
    assert_eq!(js.status, 200);
    assert!(
        js.header("content-type")
            .unwrap()
            .starts_with("text/javascript")
    );
    assert_eq!(server.get("/assets/missing.js").await.status, 404);
}

/// A stalled process (here: SIGSTOP for 0.6 s) comes back by dropping steps, a bounded
/// catch-up, not by running every missed step and falling further behind. Counted against the
/// steps the server ran and dropped, not timed: the stall lasts at least 0.6 s however loaded
/// the machine, so at least 0.6 s of steps less the catch-up are dropped; and from before the
/// stall to after it the world runs no more steps than the time outside the stall holds, plus
/// the catch-up (a loop that ran the missed steps would run 0.6 s of steps more). A loaded
/// machine only makes it run fewer.
#[tokio::test]
async fn a_stall_drops_steps_instead_of_spiralling() {
    const RATE: f64 = 1000.0;
    // Two frames' worth at the default 60 frames a second (`Config::max_catch_up`).
    const MAX_CATCH_UP: u64 = 33;
    const STALL: Duration = Duration::from_millis(600);
    let server = Pourlab::start(&[]);
    eventually("the world to be running", 30, || async {
        let state = server.state().await;
        (state["step"].as_u64()? >= 200).then_some(state)
    })
    .await;
    let asked = Instant::now();
    let before = server.state().await;
    let (step_before, dropped_before) = (
        before["step"].as_u64().unwrap(),
        before["report"]["steps_dropped"].as_u64().unwrap(),
    );
    let signal = |sig: &str| {
        let ok = std::process::Command::new("kill")
            .args([sig, &server.pid().to_string()])
            .status();
        assert!(ok.is_ok_and(|s| s.success()));
    };
    signal("-STOP");
    std::thread::sleep(STALL);
    signal("-CONT");
    let after = eventually("the loop to come back from the stall", 30, || async {
        let state = server.state().await;
        (state["report"]["steps_dropped"].as_u64()? > dropped_before).then_some(state)
    })
    .await;
    let answered = asked.elapsed();
    let dropped = after["report"]["steps_dropped"].as_u64().unwrap() - dropped_before;
    let stall_steps = (STALL.as_secs_f64() * RATE) as u64;
    // A step of rounding: the step under way when the signal came counts on either side.
    assert!(
        dropped + 1 >= stall_steps - MAX_CATCH_UP,
        "the stall's {stall_steps} steps less the catch-up dropped, got {dropped}"
    );
    let metrics = server.get("/metrics").await.body;
    let counted: f64 = metrics
        .lines()
        .find_map(|l| l.strip_prefix("pourlab_steps_dropped_total "))
        .unwrap()
        .parse()
        .unwrap();
    assert!(counted >= dropped as f64);
    // The steps run from before the stall to after it: at most the time outside the stall
    // (this side's time between the two answers bounds the server's), plus a catch-up each
    // for the stall and for how late the loop was before it (and a step of rounding each).
    let ran = after["step"].as_u64().unwrap() - step_before;
    let outside = (answered - STALL).as_secs_f64() * RATE;
    assert!(
        ran as f64 <= outside + 2.0 * MAX_CATCH_UP as f64 + 2.0,
        "ran {ran} steps, {outside:.0} due outside the stall: the missed steps were run"
    );
    // And it runs on.
    eventually("the world to step on", 30, || async {
        let step = server.state().await["step"].as_u64()?;
        (step >= after["step"].as_u64()? + 500).then_some(())
    })
    .await;
}
