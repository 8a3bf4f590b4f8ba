//! The binary run the way the Docker image runs it (docker/Dockerfile): every setting from
//! `POURLAB_*` variables, the working directory in the data folder, `pourlab health` as the
//! health check, the files it writes under the data folder, and SIGTERM (what `docker stop`
//! sends) for a clean exit.

use pourlab_e2e::temp::TempDir;
use pourlab_e2e::{Pourlab, binary, run_binary};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// The image's environment (Dockerfile `ENV`, compose.yaml `environment`), with port 0 so
/// that tests can run side by side.
fn as_the_image_runs_it(data: &Path, web: &Path) -> Command {
    let mut command = Command::new(binary());
    command
        .arg("serve")
        .current_dir(data)
        .env("POURLAB_BIND", "0.0.0.0:0")
        .env("POURLAB_WEB", web)
        .env("POURLAB_DATA", data.join("state"))
        // Relative, as a compose user would write it: a file in the data folder.
        .env("POURLAB_RECORD", "session.jsonl")
        .env("POURLAB_TOKEN", "s3cret")
        .env("POURLAB_SCENE", "pour")
        .env("POURLAB_RATE", "500")
        .env("POURLAB_STREAM_RATE", "25")
        .env("POURLAB_TRACKER", "");
    command
}

#[tokio::test]
async fn settings_come_from_the_environment_and_sigterm_stops_it_cleanly() {
    let data = TempDir::new("image-data");
    let web = TempDir::new("image-web");
    std::fs::write(
        web.file("index.html"),
        "<!doctype html><title>the image's viewer</title>",
    )
    .unwrap();
    let server = Pourlab::launch(as_the_image_runs_it(data.path(), web.path()));
    assert!(
        server.base.starts_with("http://0.0.0.0:"),
        "{}",
        server.base
    );
    assert_eq!(server.token.as_deref(), Some("s3cret"));

    let page = server.get("/").await;
    assert!(page.body.contains("the image's viewer"), "{}", page.body);
    let scene = server.get("/api/scene").await.json();
    let ids: Vec<_> = scene["containers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["id"].as_str().unwrap().to_string())
        .collect();
    let pour = server.get("/api/scenes/pour").await.json();
    assert_eq!(
        ids.len(),
        pour["containers"].as_array().unwrap().len(),
        "{ids:?}"
    );
    let pose = r#"{"position": [0.05, 0.3, 0], "tilt_deg": {"theta": 10}}"#;
    let posed = server
        .send("PUT", "/api/containers/jug/pose", Some(pose))
        .await;
    assert_eq!(
        posed.status, 204,
        "the token from POURLAB_TOKEN: {}",
        posed.body
    );

    let mut ws = pourlab_e2e::client::connect(&server.ws_url(None)).await;
    let hello = pourlab_e2e::client::hello(&mut ws).await;
    assert_eq!(hello["rate"], 500, "{hello}");
    assert_eq!(hello["stream_rate"], 25, "{hello}");

    // The calibration is saved under POURLAB_DATA, created when first needed.
    let calibration = r#"{"rotation": [0, 0, 0, 1], "offset": [0.1, 0.2, 0.3], "scale": 1, "container_axis": "z"}"#;
    let put = server
        .send("PUT", "/api/tracker/calibration", Some(calibration))
        .await;
    assert_eq!(put.status, 200, "{}", put.body);
    let saved = std::fs::read_to_string(data.path().join("state").join("calibration.json"))
        .expect("the calibration file under POURLAB_DATA");
    let saved: serde_json::Value = serde_json::from_str(&saved).unwrap();
    assert_eq!(
        saved["offset"],
        serde_json::json!([0.1, 0.2, 0.3]),
        "{saved}"
    );

    // The image's health check, with the image's POURLAB_BIND (0.0.0.0 means this machine).
    let port = server.base.rsplit(':').next().unwrap().to_string();
    let health = Command::new(binary())
        .arg("health")
        .env("POURLAB_BIND", format!("0.0.0.0:{port}"))
        .output()
        .unwrap();
    assert!(health.status.success(), "{health:?}");

    let status = tokio::task::spawn_blocking(move || server.terminate(Duration::from_secs(5)))
        .await
        .unwrap()
        .expect("pourlab exits within 5 s of SIGTERM");
    assert_eq!(status.code(), Some(0));
    // The recording, in the working directory: the start, the pose it was sent, and the end
    // that the clean stop wrote.
    let recording = std::fs::read_to_string(data.path().join("state").join("session.jsonl"))
        .expect("the recording, in POURLAB_DATA");
    let inputs: Vec<serde_json::Value> = recording
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    let kind = |v: &serde_json::Value| match &v["input"] {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Object(o) => o.keys().next().cloned().unwrap_or_default(),
        other => other.to_string(),
    };
    let kinds: Vec<String> = inputs.iter().map(kind).collect();
    assert_eq!(
        kinds.first().map(String::as_str),
        Some("start"),
        "{kinds:?}"
    );
    assert!(kinds.iter().any(|k| k == "pose"), "{kinds:?}");
    assert_eq!(kinds.last().map(String::as_str), Some("end"), "{kinds:?}");
}

#[test]
fn health_fails_clearly_when_no_server_answers() {
    // A port that was free a moment ago: nothing listens there.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let (code, _, err) = run_binary(&["health", "--bind", &format!("127.0.0.1:{port}")]);
    assert_ne!(code, Some(0));
    assert!(err.contains("no server at 127.0.0.1"), "{err}");
}

#[test]
fn a_flag_wins_over_its_variable() {
    let out = Command::new(binary())
        .args(["serve", "--rate", "100", "--stream-rate", "200"])
        .env("POURLAB_RATE", "5000")
        .env("POURLAB_BIND", "127.0.0.1:0")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--stream-rate (200) cannot exceed --rate (100)"),
        "{err}"
    );
}

/// Compose always sets POURLAB_TOKEN (empty by default): `--no-auth` must still start, and a
/// token with the newline of a pasted secret file must still match.
#[tokio::test]
async fn no_auth_wins_over_the_environment_and_tokens_are_trimmed() {
    let mut command = Command::new(binary());
    command
        .args(["serve", "--bind", "127.0.0.1:0", "--no-auth"])
        .env("POURLAB_TOKEN", "");
    let open = Pourlab::launch(command);
    assert_eq!(open.token, None);
    let r = open.send_anonymous("POST", "/api/sim/pause", None).await;
    assert_eq!(r.status, 200, "{}", r.body);

    let mut command = Command::new(binary());
    command
        .args(["serve", "--bind", "127.0.0.1:0"])
        .env("POURLAB_TOKEN", "s3cret\n");
    let server = Pourlab::launch(command);
    assert_eq!(server.token.as_deref(), Some("s3cret"));
    let r = server.send("POST", "/api/sim/pause", None).await;
    assert_eq!(r.status, 200, "{}", r.body);
}
