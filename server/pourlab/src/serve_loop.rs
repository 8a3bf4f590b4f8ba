//! The accept loop (in place of `axum::serve`, which has neither): at most `max_connections`
//! open connections, each counted until its socket closes (also after a WebSocket upgrade);
//! a header-read timeout, which also ends kept-alive connections that sit idle, and a deadline
//! on writes that make no progress (a client that stopped reading); accept errors
//! such as "too many open files" back off instead of spinning; the peer's address goes with
//! every request (`ConnectInfo`). Owns connections only: what a request does is the router's.

use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::ConnectInfo;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{OwnedSemaphorePermit, Semaphore, watch};
use tokio::task::JoinSet;
use tower::ServiceExt;

use crate::config::Limits;

/// The longest wait between accepts while they fail (out of file descriptors).
const MAX_BACKOFF: Duration = Duration::from_secs(1);
const MIN_BACKOFF: Duration = Duration::from_millis(10);
/// How long a connection gets to finish its request once the server stops.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(1);
/// During a run of failing accepts, one log line per this long.
const ERROR_LOG_EVERY: Duration = Duration::from_secs(30);

/// Serves `router` on `listener` until `stopping` turns true, then gives open HTTP requests
/// [`SHUTDOWN_GRACE`] to finish (WebSockets close themselves on the same signal) and returns.
pub async fn serve(
    listener: TcpListener,
    router: Router,
    limits: Limits,
    mut stopping: watch::Receiver<bool>,
) {
    let permits = Arc::new(Semaphore::new(limits.max_connections));
    let mut http = hyper::server::conn::http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout);
    let mut connections = JoinSet::new();
    let mut backoff = Backoff::default();
    loop {
        let permit = tokio::select! {
            permit = permits.clone().acquire_owned() => permit.expect("never closed"),
            _ = stopped(&mut stopping) => break,
        };
        let accepted = tokio::select! {
            accepted = listener.accept() => accepted,
            _ = stopped(&mut stopping) => break,
        };
        // Reap finished connection tasks as we go, so the set holds only open ones.
        while connections.try_join_next().is_some() {}
        let (tcp, peer) = match accepted {
            Ok(a) => {
                backoff.reset();
                a
            }
            Err(e) if is_this_connections_fault(&e) => continue,
            Err(e) => {
                tokio::time::sleep(backoff.failed(&e)).await;
                continue;
            }
        };
        // Frames are small and latency matters more than packing them: no Nagle delay.
        if let Err(e) = tcp.set_nodelay(true) {
            tracing::debug!("TCP_NODELAY: {e}");
        }
        let service = router
            .clone()
            .map_request(move |mut request: axum::extract::Request<_>| {
                request.extensions_mut().insert(ConnectInfo(peer));
                request
            });
        let io = TokioIo::new(Counted::new(tcp, permit, limits.write_stall_timeout));
        let connection = http
            .serve_connection(io, TowerToHyperService::new(service))
            .with_upgrades();
        let mut stopping = stopping.clone();
        connections.spawn(async move {
            tokio::pin!(connection);
            tokio::select! {
                _ = connection.as_mut() => {}
                _ = stopped(&mut stopping) => {
                    connection.as_mut().graceful_shutdown();
                    // A request in flight finishes; a head still arriving is not waited for.
                    let _ = tokio::time::timeout(SHUTDOWN_GRACE, connection).await;
                }
            }
        });
    }
    while connections.join_next().await.is_some() {}
}

async fn stopped(stopping: &mut watch::Receiver<bool>) {
    let _ = stopping.wait_for(|stop| *stop).await;
}

/// Errors of the one connection being accepted (it went away first): accept the next at once.
fn is_this_connections_fault(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionAborted
            | io::ErrorKind::ConnectionReset
            | io::ErrorKind::ConnectionRefused
            | io::ErrorKind::Interrupted
    )
}

/// Doubling waits while accepting fails, and a log line at the start of a run of failures and
/// then at most every [`ERROR_LOG_EVERY`], with how many there were.
#[derive(Default)]
struct Backoff {
    wait: Duration,
    failures: u64,
    logged: Option<Instant>,
}

impl Backoff {
    fn failed(&mut self, e: &io::Error) -> Duration {
        self.failures += 1;
        self.wait = (self.wait * 2).clamp(MIN_BACKOFF, MAX_BACKOFF);
        if self.logged.is_none_or(|t| t.elapsed() >= ERROR_LOG_EVERY) {
            tracing::warn!(
                failures = self.failures,
                "cannot accept connections: {e}; retrying in up to {MAX_BACKOFF:?}"
            );
            self.logged = Some(Instant::now());
        }
        self.wait
    }

    fn reset(&mut self) {
        if self.failures > 0 {
            tracing::info!(failures = self.failures, "accepting connections again");
        }
        *self = Backoff::default();
    }
}

/// A connection's socket with its place under the cap, given back when the socket closes, and
/// a deadline on writes that make no progress (a client that stopped reading its answer): past
/// `write_stall` the write fails and the connection closes.
struct Counted {
    tcp: TcpStream,
    _permit: OwnedSemaphorePermit,
    write_stall: Duration,
    /// Runs while a write waits for the client to read.
    stalled: Option<Pin<Box<tokio::time::Sleep>>>,
}

impl Counted {
    fn new(tcp: TcpStream, permit: OwnedSemaphorePermit, write_stall: Duration) -> Counted {
        Counted {
            tcp,
            _permit: permit,
            write_stall,
            stalled: None,
        }
    }

    /// A write's outcome through the stall deadline: progress clears it, waiting starts it, and
    /// waiting past it is an error.
    fn deadline<T>(
        &mut self,
        cx: &mut Context<'_>,
        poll: Poll<io::Result<T>>,
    ) -> Poll<io::Result<T>> {
        if poll.is_ready() {
            self.stalled = None;
            return poll;
        }
        let stall = self.write_stall;
        let timer = self
            .stalled
            .get_or_insert_with(|| Box::pin(tokio::time::sleep(stall)));
        match timer.as_mut().poll(cx) {
            Poll::Ready(()) => Poll::Ready(Err(io::Error::new(
                io::ErrorKind::TimedOut,
                "the client stopped reading",
            ))),
            Poll::Pending => Poll::Pending,
        }
    }
}

impl AsyncRead for Counted {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.tcp).poll_read(cx, buf)
    }
}

impl AsyncWrite for Counted {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let poll = Pin::new(&mut self.tcp).poll_write(cx, buf);
        self.deadline(cx, poll)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.tcp).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.tcp).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let poll = Pin::new(&mut self.tcp).poll_write_vectored(cx, bufs);
        self.deadline(cx, poll)
    }

    fn is_write_vectored(&self) -> bool {
        self.tcp.is_write_vectored()
    }
}
