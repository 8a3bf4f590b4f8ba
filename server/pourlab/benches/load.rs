//! Load bench (not a test): N observer sockets on loopback against the real `pourlab` binary,
//! a few of them deliberately slow readers and one that never reads. The sockets live in
//! `--client-processes` child processes of the bench (`support/client_processes.rs`), not in
//! the process that measures.
//!
//! `cargo bench -p pourlab --bench load [-- --clients 10,100,500 --seconds 5 --slow 3
//! --wire-seconds 30 --client-processes 4]`
//!
//! First the wire's cost (protocol 3, docs/wire.md): bytes per viewer (WebSocket payloads,
//! everything after the hello) for the built-in `thesis` scene from its start over
//! `--wire-seconds` (the cup under the tap fills and overflows, so its overflow is included),
//! for the built-in `mixing` scene (two taps of two species, so the contents fields are
//! included), and for one still 256-segment cup holding liquid (the heartbeat alone), each on a fresh
//! server with 10 viewers.
//!
//! Then the fan-out, reported per N, over the fast clients:
//! - frames/s received per client, and kB/s per client (WebSocket payload bytes);
//! - frame latency percentiles, as the fan-out delay: a frame's arrival at a client minus its
//!   first arrival at any client (frames are identified by their step; arrivals are stamped
//!   with the system clock, one clock for every client process). Frames carry no wall
//!   time, and simulated time drifts from wall time whenever the loop drops steps, so this is
//!   the part of the latency that grows with clients: queueing behind other sockets;
//! - the server's CPU from /proc/PID/stat (utime + stime) over the run, in % of one core;
//! - frames the slow readers received per second (the server skips frames for them: latest wins)
//!   and how many frames the server counted as dropped (`/metrics`);
//! - steps the server's loop dropped (bounded catch-up) during the run: 0 means the world kept
//!   real time under the load.

use std::collections::HashMap;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command};
use std::time::Duration;

#[path = "support/spawn.rs"]
mod spawn;
use spawn::spawn_pourlab;
#[path = "support/client_processes.rs"]
mod client_processes;
use client_processes::{CLIENT_PROCESS, Reader, Seen, client_process, now_ns, run_clients};

struct Args {
    clients: Vec<usize>,
    seconds: f64,
    slow: usize,
    wire_seconds: f64,
    client_processes: usize,
}

fn args() -> Args {
    let mut a = Args {
        clients: vec![10, 100, 500],
        seconds: 5.0,
        slow: 3,
        wire_seconds: 30.0,
        client_processes: 4,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| panic!("{flag} needs a value"));
        match flag.as_str() {
            "--clients" => {
                a.clients = value()
                    .split(',')
                    .map(|n| n.parse().expect("a number"))
                    .collect()
            }
            "--seconds" => a.seconds = value().parse().expect("seconds"),
            "--slow" => a.slow = value().parse().expect("a number"),
            "--wire-seconds" => a.wire_seconds = value().parse().expect("seconds"),
            "--client-processes" => a.client_processes = value().parse().expect("a number"),
            // cargo bench passes --bench; anything else is a mistake worth hearing about.
            "--bench" => {}
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

fn start_server(scene: &str) -> (Child, String) {
    spawn_pourlab(&[
        "--scene",
        scene,
        "--no-auth",
        "--max-clients",
        "2000",
        // Every client of the bench comes from 127.0.0.1.
        "--max-clients-per-address",
        "2000",
        "--web",
        "/nonexistent",
    ])
}

fn cpu_ticks(pid: u32) -> u64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("/proc/PID/stat");
    // Fields after the command name (which may hold spaces) start at state (field 3).
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap()
}

fn clock_ticks_per_second() -> f64 {
    let out = Command::new("getconf")
        .arg("CLK_TCK")
        .output()
        .expect("getconf");
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .unwrap_or(100.0)
}

fn metric(addr: &str, name: &str) -> f64 {
    let mut s = TcpStream::connect(addr).unwrap();
    write!(
        s,
        "GET /metrics HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut body = String::new();
    s.read_to_string(&mut body).unwrap();
    body.lines()
        .find_map(|l| l.strip_prefix(name).and_then(|v| v.strip_prefix(' ')))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// One still 256-segment cup holding liquid, nothing else (a file the server can load).
fn still_cup_scene() -> String {
    let scene = r#"{"gravity": [0, -9.81, 0], "particles_per_ml": 10, "ground_y": 0, "sources": [],
        "containers": [{ "id": "cup", "movable": true,
            "shape": { "cylinder": { "radius": 0.04, "height": 0.1, "segments": 256 } },
            "pose": { "position": [0, 0, 0] }, "volume_ml": 200 }]}"#;
    let path = std::env::temp_dir().join(format!("pourlab-load-still-{}.json", std::process::id()));
    std::fs::write(&path, scene).expect("writing the still scene");
    path.to_string_lossy().into_owned()
}

/// Bytes and frames per viewer per second for `scene`, from its start, over `seconds`.
fn wire_row(label: &str, scene: &str, seconds: f64) {
    const VIEWERS: usize = 10;
    let (mut server, addr) = start_server(scene);
    let url = format!("ws://{addr}/ws");
    let epoch = now_ns();
    // Counted from the first frame after the hello: the full state is the join's cost.
    let from = epoch + 500_000_000;
    let until = from + (seconds * 1e9) as u64;
    let seen = run_clients(&url, &[Reader::Fast; VIEWERS], 1, epoch, from, until);
    let per_viewer_s = VIEWERS as f64 * seconds;
    let bytes: u64 = seen.iter().map(|s| s.bytes).sum();
    let frames: u64 = seen.iter().map(|s| s.frames).sum();
    println!(
        "{:<34} {:>9.0} {:>12.2} {:>10.1}",
        label,
        seconds,
        bytes as f64 / per_viewer_s / 1024.0,
        frames as f64 / per_viewer_s
    );
    let _ = server.kill();
    let _ = server.wait();
}

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    if argv.get(1).map(String::as_str) == Some(CLIENT_PROCESS) {
        return client_process(&argv[2..]);
    }
    let args = args();
    println!(
        "{:<34} {:>9} {:>12} {:>10}",
        "wire (10 viewers)", "seconds", "KiB/s/viewer", "frames/s"
    );
    wire_row("thesis, from its start", "thesis", args.wire_seconds);
    wire_row("mixing, from its start", "mixing", args.wire_seconds);
    let still = still_cup_scene();
    wire_row(
        "still 256-segment cup with liquid",
        &still,
        args.wire_seconds.min(10.0),
    );
    let _ = std::fs::remove_file(&still);
    println!();
    let (mut server, addr) = start_server("thesis");
    let pid = server.id();
    let tck = clock_ticks_per_second();
    println!(
        "{:>7} {:>5} {:>10} {:>8} {:>8} {:>8} {:>10} {:>9} {:>10} {:>10} {:>10}",
        "clients",
        "slow",
        "frames/s",
        "p50 ms",
        "p95 ms",
        "p99 ms",
        "kB/s/cli",
        "srv CPU%",
        "slow fr/s",
        "fr dropped",
        "steps drop"
    );
    for &n in &args.clients {
        let slow = args.slow.min(n.saturating_sub(2));
        let stuck = usize::from(n > slow + 1);
        let url = format!("ws://{addr}/ws");
        let kinds: Vec<Reader> = (0..n)
            .map(|i| {
                if i < slow {
                    Reader::Slow
                } else if i < slow + stuck {
                    Reader::Stuck
                } else {
                    Reader::Fast
                }
            })
            .collect();
        let connect_time = Duration::from_secs_f64(1.0 + n as f64 / 250.0);
        let epoch = now_ns();
        let from = epoch + connect_time.as_nanos() as u64;
        let until = from + (args.seconds * 1e9) as u64;
        let clients = {
            let (url, processes) = (url.clone(), args.client_processes);
            std::thread::spawn(move || run_clients(&url, &kinds, processes, epoch, from, until))
        };
        // Measure once everyone is connected and past the first full frame.
        std::thread::sleep(connect_time);
        let steps_dropped0 = metric(&addr, "pourlab_steps_dropped_total");
        let (cpu0, dropped0, t0) = (
            cpu_ticks(pid),
            metric(&addr, "pourlab_frames_dropped_total"),
            std::time::Instant::now(),
        );
        let seen: Vec<Seen> = clients.join().expect("the clients");
        let wall = t0.elapsed().as_secs_f64();
        let cpu = (cpu_ticks(pid) - cpu0) as f64 / tck / wall * 100.0;
        let dropped = metric(&addr, "pourlab_frames_dropped_total") - dropped0;
        let steps_dropped = metric(&addr, "pourlab_steps_dropped_total") - steps_dropped0;
        let fast = &seen[slow + stuck..];
        let frames: u64 = fast.iter().map(|s| s.frames).sum();
        let bytes: u64 = fast.iter().map(|s| s.bytes).sum();
        let mut first: HashMap<u64, f64> = HashMap::new();
        for &(step, at) in fast.iter().flat_map(|s| &s.arrivals) {
            first
                .entry(step)
                .and_modify(|t| *t = t.min(at))
                .or_insert(at);
        }
        let mut ms: Vec<f64> = fast
            .iter()
            .flat_map(|s| &s.arrivals)
            .map(|(step, at)| (at - first[step]) * 1e3)
            .collect();
        ms.sort_by(f64::total_cmp);
        let per_client_s = fast.len() as f64 * args.seconds;
        let slow_rate = seen[..slow].iter().map(|s| s.frames).sum::<u64>() as f64
            / (slow.max(1) as f64 * args.seconds);
        println!(
            "{:>7} {:>5} {:>10.1} {:>8.2} {:>8.2} {:>8.2} {:>10.1} {:>9.1} {:>10.1} {:>10} {:>10}",
            n,
            slow,
            frames as f64 / per_client_s,
            percentile(&ms, 0.50),
            percentile(&ms, 0.95),
            percentile(&ms, 0.99),
            bytes as f64 / per_client_s / 1e3,
            cpu,
            slow_rate,
            dropped,
            steps_dropped
        );
    }
    let _ = server.kill();
    let _ = server.wait();
}
