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

use futures_util::{SinkExt, StreamExt};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

const TOKEN: &str = "soak-token";
/// The server's message rate limit is 240/s (config::Limits): flooders send twice that.
const FLOOD_PER_S: u64 = 480;
/// Over the server's 64 KiB message limit.
const OVERSIZED: usize = 100 << 10;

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

fn start_server(max_clients: usize) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pourlab"))
        .args(["serve", "--bind", "127.0.0.1:0", "--token", TOKEN])
        .args(["--max-clients", &max_clients.to_string()])
        .args(["--web", "/nonexistent"])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .spawn()
        .expect("starting pourlab");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let addr = line
        .split("http://")
        .nth(1)
        .expect("start-up line")
        .split('/')
        .next()
        .unwrap()
        .to_string();
    (child, addr)
}

fn http_get(addr: &str, path: &str) -> String {
    let mut s = TcpStream::connect(addr).expect("connect");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut response = String::new();
    s.read_to_string(&mut response).unwrap();
    response
}

fn metric(addr: &str, name: &str) -> f64 {
    http_get(addr, "/metrics")
        .lines()
        .find_map(|l| l.strip_prefix(name).and_then(|v| v.strip_prefix(' ')))
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

fn rss_mib(pid: u32) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("/proc/PID/status");
    let kib: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("VmRSS");
    kib / 1024.0
}

/// The server's CPU time so far (s): utime + stime of /proc/PID/stat, in clock ticks of 10 ms
/// (USER_HZ is 100 on Linux whatever the kernel's tick).
fn cpu_s(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("/proc/PID/stat");
    // Fields after the command name (which may hold spaces) start at state (field 3).
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap();
    ticks as f64 / 100.0
}

/// The machine's one-minute load average: the soak shares its two cores with whatever else runs.
fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN)
}

/// The movable containers' ids and positions, from `GET /api/scene`.
fn movable(addr: &str) -> Vec<(String, [f64; 3])> {
    let response = http_get(addr, "/api/scene");
    let body = response.split("\r\n\r\n").nth(1).expect("a body");
    let scene: serde_json::Value = serde_json::from_str(body).expect("scene JSON");
    scene["containers"]
        .as_array()
        .expect("containers")
        .iter()
        .filter(|c| c["movable"] == true)
        .map(|c| {
            let p = &c["pose"]["position"];
            let at = |i: usize| p[i].as_f64().unwrap_or(0.0);
            (c["id"].as_str().unwrap().to_string(), [at(0), at(1), at(2)])
        })
        .collect()
}

/// Durations in 0.1 ms buckets up to 2 s (the last bucket holds everything longer), read
/// and emptied once per interval.
struct Histogram {
    buckets: Vec<AtomicU64>,
    max_us: AtomicU64,
}

const BUCKET_US: u64 = 100;
const BUCKETS: usize = 20_000;

impl Histogram {
    fn new() -> Histogram {
        Histogram {
            buckets: (0..BUCKETS).map(|_| AtomicU64::new(0)).collect(),
            max_us: AtomicU64::new(0),
        }
    }

    fn record(&self, d: Duration) {
        let us = d.as_micros() as u64;
        let i = ((us / BUCKET_US) as usize).min(BUCKETS - 1);
        self.buckets[i].fetch_add(1, Relaxed);
        self.max_us.fetch_max(us, Relaxed);
    }

    /// (count, p50 ms, p99 ms, max ms) since the last call, which empties it.
    fn take(&self) -> (u64, f64, f64, f64) {
        let counts: Vec<u64> = self.buckets.iter().map(|b| b.swap(0, Relaxed)).collect();
        let max = self.max_us.swap(0, Relaxed) as f64 / 1e3;
        let n: u64 = counts.iter().sum();
        let quantile = |q: f64| {
            let rank = (q * n as f64).ceil().max(1.0) as u64;
            let mut seen = 0;
            for (i, c) in counts.iter().enumerate() {
                seen += c;
                if seen >= rank {
                    // The bucket's upper edge: never reads better than it was.
                    return ((i as u64 + 1) * BUCKET_US) as f64 / 1e3;
                }
            }
            f64::NAN
        };
        if n == 0 {
            return (0, f64::NAN, f64::NAN, f64::NAN);
        }
        (n, quantile(0.5), quantile(0.99), max)
    }
}

/// What every client adds to; the sampler reads it once per interval.
struct Stats {
    round_trip: Histogram,
    frame_gap: Histogram,
    messages: AtomicU64,
    bytes: AtomicU64,
    connects: AtomicU64,
    /// Connections the server ended (a close, an error or a reset), not the client.
    closed_by_server: AtomicU64,
    error_replies: AtomicU64,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Viewer,
    SlowViewer,
    StuckViewer,
    Flapper,
    RudeObserver,
    Mover,
    Probe,
    Flooder,
    Oversized,
    Garbage,
}

/// Who the clients are: fixed shares of each group, the rest the ordinary kind.
fn cast(viewers: usize, controllers: usize) -> Vec<Kind> {
    let share = |n: usize, per: usize| n.div_ceil(per);
    let mut kinds = Vec::new();
    let mut group = |n: usize, special: &[(Kind, usize)], ordinary: Kind| {
        let mut left = n;
        for &(kind, count) in special {
            let count = count.min(left);
            kinds.extend(std::iter::repeat_n(kind, count));
            left -= count;
        }
        kinds.extend(std::iter::repeat_n(ordinary, left));
    };
    group(
        viewers,
        &[
            (Kind::SlowViewer, share(viewers, 50)),
            (Kind::StuckViewer, share(viewers, 100)),
            (Kind::Flapper, share(viewers, 50)),
            (Kind::RudeObserver, share(viewers, 100)),
        ],
        Kind::Viewer,
    );
    group(
        controllers,
        &[
            (Kind::Probe, share(controllers, 5)),
            (Kind::Flooder, share(controllers, 10)),
            (Kind::Oversized, 1),
            (Kind::Garbage, 1),
        ],
        Kind::Mover,
    );
    kinds
}

struct Ctx {
    url: String,
    stats: Arc<Stats>,
    movable: Vec<(String, [f64; 3])>,
    until: Instant,
}

impl Ctx {
    fn left(&self) -> bool {
        Instant::now() < self.until
    }
}

type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn connect(ctx: &Ctx, controller: bool) -> Option<Socket> {
    let url = if controller {
        format!("{}?token={TOKEN}", ctx.url)
    } else {
        ctx.url.clone()
    };
    let (ws, _) = tokio_tungstenite::connect_async(&url).await.ok()?;
    ctx.stats.connects.fetch_add(1, Relaxed);
    Some(ws)
}

/// Counts a message; false when the server ended the connection.
fn count(
    stats: &Stats,
    m: &Option<Result<Message, tokio_tungstenite::tungstenite::Error>>,
) -> bool {
    match m {
        Some(Ok(Message::Close(_))) | Some(Err(_)) | None => {
            stats.closed_by_server.fetch_add(1, Relaxed);
            false
        }
        Some(Ok(m)) => {
            stats.messages.fetch_add(1, Relaxed);
            stats.bytes.fetch_add(m.len() as u64, Relaxed);
            if let Message::Text(t) = m
                && t.contains("\"error\"")
            {
                stats.error_replies.fetch_add(1, Relaxed);
            }
            true
        }
    }
}

/// Reads until the deadline or for `at_most`, recording frame gaps when `gaps`; `pause` after
/// each message.
async fn read_for(
    ctx: &Ctx,
    ws: &mut Socket,
    at_most: Option<Duration>,
    gaps: bool,
    pause: Duration,
) -> bool {
    let end = at_most.map_or(ctx.until, |d| ctx.until.min(Instant::now() + d));
    let mut last_frame: Option<Instant> = None;
    while Instant::now() < end {
        let Ok(m) = tokio::time::timeout_at(end.into(), ws.next()).await else {
            break;
        };
        if !count(&ctx.stats, &m) {
            return false;
        }
        if gaps && let Some(Ok(Message::Binary(_))) = m {
            let now = Instant::now();
            if let Some(last) = last_frame {
                ctx.stats.frame_gap.record(now - last);
            }
            last_frame = Some(now);
        }
        if !pause.is_zero() {
            tokio::time::sleep(pause).await;
        }
    }
    true
}

/// Drains what the server sends while the client writes, so that only the kinds meant to be
/// stuck are stuck; ends when the server ends the connection.
fn drain(ws: Socket, stats: Arc<Stats>) -> futures_util::stream::SplitSink<Socket, Message> {
    let (sink, mut stream) = ws.split();
    tokio::spawn(async move {
        loop {
            let m = stream.next().await;
            if !count(&stats, &m) {
                return;
            }
        }
    });
    sink
}

async fn pause_until(ctx: &Ctx, d: Duration) {
    tokio::time::sleep_until(ctx.until.min(Instant::now() + d).into()).await;
}

fn pose(container: &str, p: [f64; 3]) -> Message {
    Message::text(format!(
        r#"{{"type":"pose","container":"{container}","position":[{},{},{}],"orientation":[0,0,0,1]}}"#,
        p[0], p[1], p[2]
    ))
}

async fn run(kind: Kind, index: usize, ctx: Ctx) {
    let controller = matches!(
        kind,
        Kind::Mover | Kind::Probe | Kind::Flooder | Kind::Oversized | Kind::Garbage
    );
    while ctx.left() {
        let Some(mut ws) = connect(&ctx, controller).await else {
            pause_until(&ctx, Duration::from_millis(500)).await;
            continue;
        };
        match kind {
            Kind::Viewer => {
                read_for(&ctx, &mut ws, None, true, Duration::ZERO).await;
            }
            Kind::SlowViewer => {
                read_for(&ctx, &mut ws, None, false, Duration::from_millis(250)).await;
            }
            Kind::StuckViewer => {
                // Never reads: the server must give up on it, not wait for it.
                pause_until(&ctx, Duration::from_secs(60)).await;
            }
            Kind::Flapper => {
                let stay = Duration::from_millis(1000 + 500 * (index % 3) as u64);
                read_for(&ctx, &mut ws, Some(stay), false, Duration::ZERO).await;
                // Dropped without a close frame: the server sees a reset.
                drop(ws);
                continue;
            }
            Kind::RudeObserver => rude_observer(&ctx, ws).await,
            Kind::Mover => mover(&ctx, ws, index).await,
            Kind::Probe => probe(&ctx, ws).await,
            Kind::Flooder => flood(&ctx, ws).await,
            Kind::Oversized => {
                let mut sink = drain(ws, ctx.stats.clone());
                let _ = sink.send(Message::text("x".repeat(OVERSIZED))).await;
                pause_until(&ctx, Duration::from_secs(2)).await;
            }
            Kind::Garbage => garbage(&ctx, ws).await,
        }
        pause_until(&ctx, Duration::from_secs(1)).await;
    }
}

async fn rude_observer(ctx: &Ctx, ws: Socket) {
    let mut sink = drain(ws, ctx.stats.clone());
    let rude = [
        Message::text(r#"{"type":"grab","container":"cup"}"#),
        Message::binary(vec![0u8; 64]),
        Message::Ping(vec![1, 2, 3].into()),
    ];
    let mut i = 0;
    while ctx.left() {
        if sink.send(rude[i % rude.len()].clone()).await.is_err() {
            return;
        }
        i += 1;
        pause_until(ctx, Duration::from_millis(200)).await;
    }
}

async fn mover(ctx: &Ctx, ws: Socket, index: usize) {
    let Some((id, home)) = ctx.movable.get(index % ctx.movable.len().max(1)).cloned() else {
        return;
    };
    let mut sink = drain(ws, ctx.stats.clone());
    while ctx.left() {
        let grab = format!(r#"{{"type":"grab","container":"{id}"}}"#);
        if sink.send(Message::text(grab)).await.is_err() {
            return;
        }
        let mut tick = tokio::time::interval(Duration::from_millis(16));
        for k in 0..120 {
            tick.tick().await;
            let a = k as f64 / 120.0 * std::f64::consts::TAU;
            let p = [
                home[0] + 0.02 * a.cos(),
                home[1] + 0.05,
                home[2] + 0.02 * a.sin(),
            ];
            if sink.send(pose(&id, p)).await.is_err() {
                return;
            }
        }
        let release = format!(r#"{{"type":"release","container":"{id}"}}"#);
        if sink.send(Message::text(release)).await.is_err() {
            return;
        }
        pause_until(ctx, Duration::from_millis(100 * (index % 7) as u64)).await;
    }
}

/// One command a second, each answered with an error (no such container): its round trip.
async fn probe(ctx: &Ctx, mut ws: Socket) {
    let ask = Message::text(r#"{"type":"grab","container":"soak-no-such-container"}"#);
    while ctx.left() {
        let sent = Instant::now();
        if ws.send(ask.clone()).await.is_err() {
            return;
        }
        // Frames keep coming in between: the answer is the next text message.
        loop {
            let m = ws.next().await;
            if !count(&ctx.stats, &m) {
                return;
            }
            if let Some(Ok(Message::Text(_))) = m {
                ctx.stats.round_trip.record(sent.elapsed());
                break;
            }
        }
        let next = sent + Duration::from_secs(1);
        while Instant::now() < next.min(ctx.until) {
            let Ok(m) = tokio::time::timeout_at(next.min(ctx.until).into(), ws.next()).await else {
                break;
            };
            if !count(&ctx.stats, &m) {
                return;
            }
        }
    }
}

async fn flood(ctx: &Ctx, ws: Socket) {
    let mut sink = drain(ws, ctx.stats.clone());
    let mut tick = tokio::time::interval(Duration::from_micros(1_000_000 / FLOOD_PER_S));
    let ask = Message::text(r#"{"type":"release","container":"cup"}"#);
    while ctx.left() {
        tick.tick().await;
        if sink.send(ask.clone()).await.is_err() {
            return;
        }
    }
}

async fn garbage(ctx: &Ctx, ws: Socket) {
    let mut sink = drain(ws, ctx.stats.clone());
    let junk = [
        Message::text(r#"{"type":"pose","container":"cup","position":[1e999,0,0]}"#),
        Message::text("{\"type\":"),
        Message::text(r#"{"type":"teleport","container":"cup"}"#),
        Message::text(
            r#"{"type":"pose","container":"cup","position":[0,0,0],"orientation":[0,0,0,0]}"#,
        ),
        Message::binary(b"\xff\xfe not json".to_vec()),
    ];
    let mut i = 0;
    while ctx.left() {
        if sink.send(junk[i % junk.len()].clone()).await.is_err() {
            return;
        }
        i += 1;
        pause_until(ctx, Duration::from_millis(50)).await;
    }
}

fn main() {
    let args = args();
    let kinds = cast(args.viewers, args.controllers);
    let (mut server, addr) = start_server(kinds.len() + 64);
    let pid = server.id();
    let movable = movable(&addr);
    let stats = Arc::new(Stats {
        round_trip: Histogram::new(),
        frame_gap: Histogram::new(),
        messages: AtomicU64::new(0),
        bytes: AtomicU64::new(0),
        connects: AtomicU64::new(0),
        closed_by_server: AtomicU64::new(0),
        error_replies: AtomicU64::new(0),
    });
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
