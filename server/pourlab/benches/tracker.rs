//! Tracker figures (not a test): the in-process emulator on a real pseudo-terminal feeding the
//! real driver and a started `Server` (sim thread, bridge, smoothing; no HTTP needed).
//!
//! `cargo bench -p pourlab --bench tracker [-- --rate 60 --seconds 5]`
//!
//! Printed:
//! - latency, stage 1: the emulator writing a record's last byte → the driver's read that
//!   completes it (per record, matched by order; as `isotrak`'s driver test measures it);
//! - latency, stage 2: that read → the first world step that moves the container towards the
//!   sample (the server's histogram, `pourlab_tracker_latency_seconds`), mean, max and the
//!   buckets holding the median and the 99th percentile;
//! - per fault, with the server's production driver settings (2 s watchdog, 2 s re-init, back-off
//!   to 5 s): records the emulator sent intact in the window from the injection to 0.5 s after
//!   the first sample after the fault reached the world, how many reached the world, the share
//!   lost, the shortfall against the nominal rate over the window (which counts the outage
//!   itself), the time from the injection to that first sample, and whether the driver reopened
//!   the port (outages shorter than the watchdog are ridden out without a reconnect), and the
//!   samples dropped between the driver and the world (its full channel, a busy input queue).

use std::path::PathBuf;
use std::sync::atomic::Ordering::Relaxed;
use std::time::{Duration, Instant};

use isotrak::driver::{Driver, DriverConfig, State};
use isotrak::emulator::{Emulator, EmulatorConfig, Fault, Motion};
use pourlab::config::{Config, Limits};
use pourlab::metrics::LATENCY_BUCKETS_S;
use pourlab::tracker::{Binding, TrackerConfig};
use pourlab::{Server, scenes};

struct Args {
    rate: f64,
    seconds: f64,
}

fn args() -> Args {
    let mut a = Args {
        rate: 60.0,
        seconds: 5.0,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or_else(|| panic!("{flag} needs a number"))
        };
        match flag.as_str() {
            "--rate" => a.rate = value(),
            "--seconds" => a.seconds = value(),
            // cargo bench passes --bench.
            _ => {}
        }
    }
    a
}

fn link(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("pourlab-bench-{name}-{}", std::process::id()))
}

fn emulator(name: &str, rate: f64) -> (Emulator, PathBuf) {
    let link = link(name);
    let emu = Emulator::start(EmulatorConfig {
        link: Some(link.clone()),
        rate_hz: rate,
        motion: Motion::Pour,
        log_records: true,
        ..EmulatorConfig::default()
    })
    .expect("the emulator starts");
    (emu, link)
}

fn wait(what: &str, secs: u64, mut done: impl FnMut() -> bool) {
    let end = Instant::now() + Duration::from_secs(secs);
    while !done() {
        assert!(Instant::now() < end, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Stage 1: a driver straight on the emulator.
fn write_to_read(a: &Args) {
    let (emu, link) = emulator("stage1", a.rate);
    let (driver, rx) = Driver::start(DriverConfig::new(link.to_string_lossy())).unwrap();
    let n = (a.rate * a.seconds) as usize;
    let mut got = Vec::with_capacity(n);
    let end = Instant::now() + Duration::from_secs_f64(a.seconds * 3.0 + 10.0);
    while got.len() < n && Instant::now() < end {
        if let Ok(s) = rx.recv_timeout(Duration::from_millis(100)) {
            got.push(s.received);
        }
    }
    driver.stop();
    std::thread::sleep(Duration::from_millis(50));
    let log = emu.sent_log();
    emu.stop();
    let mut us: Vec<f64> = got
        .iter()
        .zip(&log)
        .map(|(&received, r)| {
            if received >= r.at {
                (received - r.at).as_secs_f64() * 1e6
            } else {
                -(r.at - received).as_secs_f64() * 1e6
            }
        })
        .collect();
    us.sort_by(f64::total_cmp);
    println!(
        "stage 1, last byte written -> driver read: {} records, median {:.0} us, p99 {:.0} us, max {:.0} us",
        us.len(),
        percentile(&us, 0.5),
        percentile(&us, 0.99),
        percentile(&us, 1.0)
    );
}

fn server(link: &std::path::Path, name: &str) -> Server {
    let (scene, _) = scenes::load("thesis").unwrap();
    let config = Config {
        bind: "127.0.0.1:0".parse().unwrap(),
        scene,
        rate: 1000,
        stream_rate: 60,
        token: None,
        web_dir: PathBuf::new(),
        data_dir: std::env::temp_dir(),
        limits: Limits::default(),
        calibration_file: link.with_file_name(format!("pourlab-bench-{name}-calibration.json")),
        tracker: Some(TrackerConfig {
            port: link.to_string_lossy().into_owned(),
            baud: 115_200,
            format: isotrak::codec::Format::Ascii,
            bindings: vec![Binding {
                station: 1,
                container: Some("cup".into()),
            }],
        }),
        smoothing_s: pourlab::tracker::smooth::DEFAULT_TAU_S,
        record: None,
        replay: None,
        max_scene_faces: pourlab::scene_json::DEFAULT_MAX_SCENE_FACES,
    };
    Server::start(&config).expect("the server starts")
}

fn streaming(server: &Server) -> bool {
    let view = server.state.tracker.as_ref().expect("a tracker");
    matches!(view.status.get().state, State::Streaming)
}

/// Bucket bound (s) holding the `p` quantile of the histogram's text on `/metrics`.
fn bucket_quantile(metrics: &str, p: f64) -> String {
    let counts: Vec<u64> = metrics
        .lines()
        .filter(|l| l.starts_with("pourlab_tracker_latency_seconds_bucket"))
        .filter_map(|l| l.rsplit(' ').next()?.parse().ok())
        .collect();
    let total = *counts.last().unwrap_or(&0);
    let want = (total as f64 * p).ceil() as u64;
    match counts.iter().position(|&c| c >= want) {
        Some(i) if i < LATENCY_BUCKETS_S.len() => {
            format!("<= {:.0} us", LATENCY_BUCKETS_S[i] * 1e6)
        }
        _ => "> 1 s".into(),
    }
}

/// Stage 2: the server's own histogram.
fn read_to_world(a: &Args) {
    let (emu, link) = emulator("stage2", a.rate);
    let server = server(&link, "stage2");
    wait("streaming", 20, || streaming(&server));
    std::thread::sleep(Duration::from_secs_f64(a.seconds));
    let h = &server.state.metrics.tracker_latency;
    let (mean, max) = h.mean_and_max_s();
    let text = server.state.metrics.render();
    println!(
        "stage 2, driver read -> first world step using it: {} samples, mean {:.0} us, median {}, p99 {}, max {:.0} us",
        h.count(),
        mean * 1e6,
        bucket_quantile(&text, 0.5),
        bucket_quantile(&text, 0.99),
        max * 1e6
    );
    server.stop();
    emu.stop();
}

fn losses(a: &Args) {
    println!(
        "\n{:<16} {:>12} {:>14} {:>10} {:>9} {:>14} {:>11} {:>10} {:>8}",
        "fault",
        "intact sent",
        "reached world",
        "lost",
        "nominal",
        "short of nom.",
        "recovery",
        "reconnects",
        "dropped"
    );
    let s = Duration::from_secs_f64;
    // The outages as `isotrak`'s driver test has them, then two past the 2 s watchdog.
    let faults = [
        ("garbage 400", Fault::Garbage(400), Duration::ZERO),
        ("truncate", Fault::Truncate, Duration::ZERO),
        ("baud 1.5", Fault::Baud(s(1.5)), s(1.5)),
        ("stall 1.5", Fault::Stall(s(1.5)), s(1.5)),
        ("vanish 1", Fault::Vanish(s(1.0)), s(1.0)),
        ("baud 3", Fault::Baud(s(3.0)), s(3.0)),
        ("stall 3", Fault::Stall(s(3.0)), s(3.0)),
    ];
    for (name, fault, lasts) in faults {
        let (emu, link) = emulator("loss", a.rate);
        let server = server(&link, "loss");
        let view = server.state.tracker.clone().expect("a tracker");
        wait("streaming", 20, || streaming(&server));
        std::thread::sleep(Duration::from_millis(500));
        let applied = || {
            server
                .state
                .metrics
                .tracker_samples_applied_total
                .load(Relaxed)
        };
        let before = applied();
        let t0 = Instant::now();
        emu.inject(fault);
        // Recovered: once the fault is over, a new sample reaches the world while streaming.
        std::thread::sleep(lasts);
        let after_fault = applied();
        wait("recovery", 60, || {
            streaming(&server) && applied() > after_fault
        });
        let recovery = t0.elapsed();
        let reconnects = view.status.get().reconnects;
        // Samples lost between the driver and the world, over the whole run.
        let dropped = view.status.get().dropped + view.dropped_busy.load(Relaxed);
        std::thread::sleep(Duration::from_millis(500));
        let t1 = Instant::now();
        let reached = applied() - before;
        let intact = emu
            .sent_log()
            .iter()
            .filter(|r| r.intact && r.at >= t0 && r.at < t1)
            .count() as u64;
        let nominal = ((t1 - t0).as_secs_f64() * a.rate).round() as u64;
        println!(
            "{:<16} {:>12} {:>14} {:>10} {:>9} {:>13.1}% {:>9.2} s {:>10} {:>8}",
            name,
            intact,
            reached,
            intact.saturating_sub(reached),
            nominal,
            100.0 * (1.0 - reached as f64 / nominal as f64).max(0.0),
            recovery.as_secs_f64(),
            reconnects,
            dropped,
        );
        server.stop();
        emu.stop();
    }
}

fn main() {
    let a = args();
    println!(
        "tracker figures: emulator at {} Hz, one station, ASCII 2,11,1, 115200 baud, world at 1 kHz",
        a.rate
    );
    write_to_read(&a);
    read_to_world(&a);
    losses(&a);
}
