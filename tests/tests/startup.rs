//! Starting the real binary over what a crash or an operator left in `--data`: a bad
//! calibration file is renamed aside and the default used (even without `--tracker`, a bad
//! file must not stop the server), stale temporary files are removed, and a relative
//! `--record` file is written in `--data`.

use pourlab_e2e::Pourlab;
use pourlab_e2e::temp::TempDir;

#[tokio::test]
async fn a_bad_calibration_is_set_aside_and_stale_temporaries_removed() {
    let data = TempDir::new("startup");
    std::fs::write(data.file("calibration.json"), b"{\"scale\": ").unwrap();
    std::fs::write(data.file("calibration.json.tmp4000001"), b"{").unwrap();
    std::fs::write(data.file("calibration.json.tmpnotes"), b"kept").unwrap();
    let server = Pourlab::start(&["--data", data.path().to_str().unwrap()]);
    let calibration = server.get("/api/tracker/calibration").await;
    assert_eq!(calibration.status, 200, "{}", calibration.body);
    assert_eq!(calibration.json()["scale"], 1.0, "the default");
    let mut names: Vec<String> = std::fs::read_dir(data.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(names[0].starts_with("calibration.json.bad."), "{names:?}");
    assert_eq!(
        names[1], "calibration.json.tmpnotes",
        "not a temporary of ours"
    );
    let aside = std::fs::read(data.path().join(&names[0])).unwrap();
    assert_eq!(aside, b"{\"scale\": ", "kept as it was");
    let log = server.log();
    assert!(log.contains("renamed aside"), "{log}");
}

#[tokio::test]
async fn a_relative_record_file_is_in_data() {
    let data = TempDir::new("record-data");
    let work = TempDir::new("record-cwd");
    let mut command = std::process::Command::new(pourlab_e2e::binary());
    command.current_dir(work.path()).args([
        "serve",
        "--bind",
        "127.0.0.1:0",
        "--web",
        "/nonexistent-web-dir",
        "--data",
        data.path().to_str().unwrap(),
        "--record",
        "sessions/today.jsonl",
    ]);
    let server = Pourlab::launch(command);
    server.pause().await;
    let status = server.terminate(std::time::Duration::from_secs(5));
    assert_eq!(status.and_then(|s| s.code()), Some(0));
    let recording = std::fs::read_to_string(data.path().join("sessions/today.jsonl")).unwrap();
    assert!(recording.lines().count() >= 2, "{recording}");
    assert_eq!(
        std::fs::read_dir(work.path()).unwrap().count(),
        0,
        "nothing in the working directory"
    );
}
