//! Soak bench (not a test): hundreds of viewers and a score of controllers on loopback against
//! the real `pourlab` binary for minutes, with slow, stuck, flapping and misbehaving clients
//! among them; one table row per interval, so that a leak or a slow-down shows as a trend.
//!
//! `cargo bench -p pourlab --bench soak [-- --viewers 500 --controllers 20 --seconds 600
//! --interval 30]`
//!
//! It speaks the wire only at the level of WebSocket messages (it counts them and their
//! bytes; it never decodes a frame), so that a change of the frame format does not touch it.
//! The clients (docs/security.md, "Fuzzing and soak"):
//! - viewers: most read everything; some read one message every 250 ms (slow); some never
//!   read (stuck: the server's send timeout drops them, and they come back); some flap
//!   (connect, read a second or two, vanish without a close); some send what observers may not
//!   (commands, binary, pings);
//! - controllers: movers grab a movable container, pose it at 60 Hz for two seconds and let
//!   go (contending for it); probes time a command's round trip (a grab of a container that
//!   does not exist: through the reader, the sim thread's queue and back); flooders send more
//!   than the message rate limit, one sends an oversized message, one sends malformed JSON and
//!   binary: the server closes the first two kinds, and they reconnect.
//!
//! Each row: the machine's load average and the server's CPU over the interval (in % of one
//! core), the server's RSS (/proc/PID/status), steps its loop dropped, frames it dropped
//! for clients that fell behind, clients connected and refused, and over the interval the
//! probes' round trip p50/p99/max and the gap between frames at the reading viewers p50/p99.

mod clients;
mod histogram;
mod server;
#[path = "../support/spawn.rs"]
mod spawn;

use std::sync::Arc;
use std::sync::atomic::Ordering::Relaxed;
use std::time::{Duration, Instant};

use clients::{Ctx, Kind, Stats, cast, run};
use server::{cpu_s, http_get, load_average, metric, movable, rss_mib, start_server};

struct Args {
    viewers: usize,
    controllers: usize,
    seconds: f64,
    interval: f64,
}

fn args() -> Args {
    let mut a = Args {
        viewers: 500,
        controllers: 20,
        seconds: 600.0,
        interval: 30.0,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| panic!("{flag} needs a value"));
        match flag.as_str() {
            "--viewers" => a.viewers = value().parse().expect("a number"),
            "--controllers" => a.controllers = value().parse().expect("a number"),
            "--seconds" => a.seconds = value().parse().expect("seconds"),
            "--interval" => a.interval = value().parse().expect("seconds"),
            // cargo bench passes --bench; anything else is a mistake worth hearing about.
            "--bench" => {}
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

fn main() {
    let args = args();
    let kinds = cast(args.viewers, args.controllers);
    let (mut server, addr) = start_server(kinds.len() + 64);
    let pid = server.id();
    let movable = movable(&addr);
    let stats = Arc::new(Stats::new());
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    let start = Instant::now();
    let until = start + Duration::from_secs_f64(args.seconds);
    let url = format!("ws://{addr}/ws");
    for (i, &kind) in kinds.iter().enumerate() {
        let ctx = Ctx {
            url: url.clone(),
            stats: stats.clone(),
            movable: movable.clone(),
            until,
        };
        runtime.spawn(async move {
            // Spread the first connects over a few seconds, as a class would arrive.
            tokio::time::sleep(Duration::from_millis(i as u64 * 5)).await;
            run(kind, i, ctx).await
        });
    }
    let counts = |k: fn(&Kind) -> bool| kinds.iter().filter(|x| k(x)).count();
    println!(
        "soak: {} viewers ({} slow, {} stuck, {} flapping, {} rude), {} controllers ({} probes, \
         {} flooders, 1 oversized, 1 garbage), {} s, server pid {pid}",
        args.viewers,
        counts(|k| matches!(k, Kind::SlowViewer)),
        counts(|k| matches!(k, Kind::StuckViewer)),
        counts(|k| matches!(k, Kind::Flapper)),
        counts(|k| matches!(k, Kind::RudeObserver)),
        args.controllers,
        counts(|k| matches!(k, Kind::Probe)),
        counts(|k| matches!(k, Kind::Flooder)),
        args.seconds,
    );
    println!(
        "{:>6} {:>6} {:>8} {:>8} {:>10} {:>10} {:>7} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "t s",
        "load",
        "srv CPU%",
        "RSS MiB",
        "steps drop",
        "fr dropped",
        "clients",
        "refused",
        "msg/s",
        "MB/s",
        "conn",
        "rtt p50",
        "rtt p99",
        "rtt max",
        "gap p50",
        "gap p99",
    );
    let steps_dropped0 = metric(&addr, "pourlab_steps_dropped_total");
    let frames_dropped0 = metric(&addr, "pourlab_frames_dropped_total");
    let mut last = Instant::now();
    let mut cpu_before = cpu_s(pid);
    let mut rss = Vec::new();
    while Instant::now() < until {
        let next = (last + Duration::from_secs_f64(args.interval)).min(until);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
        let wall = last.elapsed().as_secs_f64();
        last = Instant::now();
        let cpu = cpu_s(pid);
        let cpu_percent = (cpu - cpu_before) / wall * 100.0;
        cpu_before = cpu;
        let mib = rss_mib(pid);
        rss.push(mib);
        let (_, rtt50, rtt99, rtt_max) = stats.round_trip.take();
        let (_, gap50, gap99, _) = stats.frame_gap.take();
        println!(
            "{:>6.0} {:>6.1} {:>8.0} {:>8.1} {:>10} {:>10} {:>7} {:>8} {:>8.0} {:>8.2} {:>8} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2}",
            start.elapsed().as_secs_f64(),
            load_average(),
            cpu_percent,
            mib,
            metric(&addr, "pourlab_steps_dropped_total") - steps_dropped0,
            metric(&addr, "pourlab_frames_dropped_total") - frames_dropped0,
            metric(&addr, "pourlab_clients"),
            metric(&addr, "pourlab_clients_refused_total"),
            stats.messages.swap(0, Relaxed) as f64 / wall,
            stats.bytes.swap(0, Relaxed) as f64 / wall / 1e6,
            stats.connects.swap(0, Relaxed),
            rtt50,
            rtt99,
            rtt_max,
            gap50,
            gap99,
        );
    }
    runtime.shutdown_timeout(Duration::from_secs(5));
    let health = http_get(&addr, "/healthz");
    let alive = health.starts_with("HTTP/1.1 200");
    println!(
        "soak: done; server {}; RSS first {:.1} MiB, last {:.1} MiB, max {:.1} MiB; \
         {} connections closed by the server, {} error replies",
        if alive { "healthy" } else { "NOT healthy" },
        rss.first().copied().unwrap_or(f64::NAN),
        rss.last().copied().unwrap_or(f64::NAN),
        rss.iter().copied().fold(f64::NAN, f64::max),
        stats.closed_by_server.load(Relaxed),
        stats.error_replies.load(Relaxed),
    );
    let _ = server.kill();
    let _ = server.wait();
    assert!(alive, "the server stopped answering /healthz");
}
