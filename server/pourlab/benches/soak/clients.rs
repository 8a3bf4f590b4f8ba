//! The soak's clients, one task each, and what they add to `Stats`: they speak the wire only
//! as WebSocket messages (counted, never decoded).

use futures_util::{SinkExt, StreamExt};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

use crate::histogram::Histogram;

/// The control token the server is started with.
pub const TOKEN: &str = "soak-token";
/// The server's message rate limit is 240/s (config::Limits): flooders send twice that.
const FLOOD_PER_S: u64 = 480;
/// Over the server's 64 KiB message limit.
const OVERSIZED: usize = 100 << 10;

/// What every client adds to; the sampler reads it once per interval.
pub struct Stats {
    pub round_trip: Histogram,
    pub frame_gap: Histogram,
    pub messages: AtomicU64,
    pub bytes: AtomicU64,
    pub connects: AtomicU64,
    /// Connections the server ended (a close, an error or a reset), not the client.
    pub closed_by_server: AtomicU64,
    pub error_replies: AtomicU64,
}

impl Stats {
    pub fn new() -> Stats {
        Stats {
            round_trip: Histogram::new(),
            frame_gap: Histogram::new(),
            messages: AtomicU64::new(0),
            bytes: AtomicU64::new(0),
            connects: AtomicU64::new(0),
            closed_by_server: AtomicU64::new(0),
            error_replies: AtomicU64::new(0),
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub enum Kind {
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
pub fn cast(viewers: usize, controllers: usize) -> Vec<Kind> {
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

pub struct Ctx {
    pub url: String,
    pub stats: Arc<Stats>,
    pub movable: Vec<(String, [f64; 3])>,
    pub until: Instant,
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

pub async fn run(kind: Kind, index: usize, ctx: Ctx) {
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
