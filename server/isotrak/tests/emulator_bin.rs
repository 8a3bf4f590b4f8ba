//! The `isotrak-emu` program itself: its help, its first line, faults on stdin, `quit`.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use isotrak::driver::{Driver, DriverConfig, State};

const EMU: &str = env!("CARGO_BIN_EXE_isotrak-emu");

#[test]
fn help_documents_every_flag_and_fault() {
    let out = Command::new(EMU).arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for word in [
        "--link",
        "--rate",
        "--stations",
        "--motion",
        "--poses",
        "--reinit-silence",
        "--format",
        "--units",
        "--list",
        "--continuous",
        "--wedged",
        "--position-scale",
        "--angle-scale",
        "--seed",
        "--fault-at",
        "garbage N",
        "truncate",
        "baud S",
        "stall S",
        "vanish S",
        "quit",
    ] {
        assert!(text.contains(word), "--help lacks {word}");
    }
    let bad = Command::new(EMU)
        .arg("--rate")
        .arg("fast")
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

fn wait_until(what: &str, f: impl Fn() -> bool) {
    let end = Instant::now() + Duration::from_secs(15);
    while !f() {
        assert!(Instant::now() < end, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn prints_its_pty_serves_the_driver_and_takes_faults_on_stdin() {
    let link: PathBuf = std::env::temp_dir().join(format!("isotrak-bin-{}", std::process::id()));
    let mut child = Command::new(EMU)
        .args(["--link", link.to_str().unwrap(), "--reinit-silence", "0.3"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    let pty = first
        .strip_prefix("pty: /dev/pts/")
        .expect("first line names the pty");
    assert!(pty.parse::<u32>().is_ok(), "{first}");
    assert_eq!(
        lines.next().unwrap().unwrap(),
        format!("link: {}", link.display())
    );
    assert!(link.exists());

    let (driver, rx) = Driver::start(DriverConfig::new(link.to_string_lossy())).unwrap();
    wait_until("streaming", || driver.status().state == State::Streaming);
    let mut stdin = child.stdin.take().unwrap();
    writeln!(stdin, "garbage 300").unwrap();
    wait_until("garbage", || driver.status().garbage_bytes >= 200);
    // A line that is no fault is reported on stderr and changes nothing.
    writeln!(stdin, "no such fault").unwrap();
    rx.try_iter().for_each(drop);
    wait_until("more samples", || rx.try_iter().count() > 0);
    assert_eq!(driver.status().state, State::Streaming);
    driver.stop();

    writeln!(stdin, "quit").unwrap();
    let status = child.wait().unwrap();
    assert!(status.success());
    assert!(!link.exists(), "quit removes the link");
}
