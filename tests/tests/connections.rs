//! Connections cannot wear the server down (issue 16): a half-sent request head or an idle
//! connection is closed after the header timeout, a body that stalls gets 408, connections over
//! the cap wait instead of taking file descriptors, and when the descriptors run out anyway
//! accepting backs off (a log line, not one per attempt) and `/healthz` answers again once the
//! idle connections are gone; a client that stops reading its answer is dropped. A server with
//! such connections open still stops on SIGTERM.

use std::process::Command;
use std::time::Duration;

use pourlab_e2e::temp::TempDir;
use pourlab_e2e::wait::eventually;
use pourlab_e2e::{Pourlab, binary, http};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

async fn open(server: &Pourlab, n: usize, first_bytes: &[u8]) -> Vec<TcpStream> {
    let mut held = Vec::new();
    for _ in 0..n {
        let mut tcp = TcpStream::connect(server.base.trim_start_matches("http://"))
            .await
            .unwrap();
        if !first_bytes.is_empty() {
            tcp.write_all(first_bytes).await.unwrap();
        }
        held.push(tcp);
    }
    held
}

/// True when the server has closed `tcp` (end of stream or reset), within `secs`.
async fn closed_within(tcp: &mut TcpStream, secs: u64) -> bool {
    let mut buf = [0u8; 1024];
    let read = async {
        loop {
            match tcp.read(&mut buf).await {
                Ok(0) | Err(_) => return,
                Ok(_) => continue,
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(secs), read)
        .await
        .is_ok()
}

#[tokio::test]
async fn half_sent_heads_and_idle_connections_are_closed_after_the_header_timeout() {
    let server = Pourlab::start(&["--header-timeout-ms", "500"]);
    let mut half = open(&server, 3, b"GET /api/state HTTP/1.1\r\nHost: x").await;
    let mut idle = open(&server, 3, b"").await;
    for tcp in half.iter_mut().chain(idle.iter_mut()) {
        assert!(closed_within(tcp, 10).await, "closed by the server");
    }
    // A kept-alive connection is closed when it sits idle as long after its request.
    let mut kept = TcpStream::connect(server.base.trim_start_matches("http://"))
        .await
        .unwrap();
    kept.write_all(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        .await
        .unwrap();
    assert!(closed_within(&mut kept, 10).await);
    assert_eq!(server.get("/healthz").await.status, 200);
}

#[tokio::test]
async fn a_body_that_stalls_gets_408() {
    let server = Pourlab::start(&["--no-auth", "--body-timeout-ms", "500"]);
    let host = server.base.trim_start_matches("http://");
    let head = format!(
        "PUT /api/containers/cup/pose HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n\
         Content-Length: 100\r\n"
    );
    let r = http::exchange(&server.base, &head, br#"{"position": [0,"#).await;
    assert_eq!(r.status, 408, "{}", r.body);
    assert_eq!(r.error_kind(), "timeout");
}

#[tokio::test]
async fn connections_over_the_cap_wait_and_healthz_answers_when_they_time_out() {
    let server = Pourlab::start(&["--max-connections", "20", "--header-timeout-ms", "1000"]);
    let _idle = open(&server, 40, b"").await;
    eventually(
        "/healthz to answer past the idle connections",
        20,
        || async {
            let answered =
                tokio::time::timeout(Duration::from_secs(5), server.get("/healthz")).await;
            answered.ok().filter(|r| r.status == 200).map(|_| ())
        },
    )
    .await;
}

#[tokio::test]
async fn out_of_file_descriptors_the_server_backs_off_and_recovers() {
    // 64 descriptors: the runtime, the listener and the log take a dozen, 150 clients the rest.
    let mut command = Command::new("prlimit");
    command
        .arg("--nofile=64")
        .arg(binary())
        .args(["serve", "--bind", "127.0.0.1:0", "--web", "/nonexistent"])
        .args(["--header-timeout-ms", "1500"]);
    let server = Pourlab::launch(command);
    let _idle = open(&server, 150, b"").await;
    tokio::time::sleep(Duration::from_secs(3)).await;
    eventually(
        "/healthz to answer once the idle connections are closed",
        30,
        || async {
            let answered =
                tokio::time::timeout(Duration::from_secs(5), server.get("/healthz")).await;
            answered.ok().filter(|r| r.status == 200).map(|_| ())
        },
    )
    .await;
    let log = server.log();
    let complaints = log.matches("cannot accept connections").count();
    assert!(
        (1..=3).contains(&complaints),
        "one line per run of failures, not one per attempt ({complaints}):\n{log}"
    );
    assert!(log.contains("Too many open files"), "{log}");
}

#[tokio::test]
async fn a_client_that_stops_reading_its_answer_is_dropped() {
    let dir = TempDir::new("big-web");
    // Far more than the loopback socket buffers hold, so the server's writes must wait.
    let size = 48 << 20;
    std::fs::write(dir.file("big.bin"), vec![7u8; size]).unwrap();
    let web = dir.path().to_str().unwrap().to_string();
    let server = Pourlab::start(&["--web", &web, "--write-stall-timeout-ms", "500"]);
    let mut tcp = TcpStream::connect(server.base.trim_start_matches("http://"))
        .await
        .unwrap();
    tcp.write_all(b"GET /big.bin HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_secs(3)).await;
    let mut received = 0;
    let mut buf = vec![0u8; 1 << 16];
    let read_all = async {
        loop {
            match tcp.read(&mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(n) => received += n,
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(20), read_all)
        .await
        .expect("the server closed the connection");
    assert!(received < size, "cut off: {received} of {size} bytes");
    assert_eq!(server.get("/healthz").await.status, 200);
}

#[tokio::test]
async fn sigterm_stops_a_server_with_connections_half_open() {
    let server = Pourlab::start(&[]);
    let _half = open(&server, 5, b"GET /api/state HTTP/1.1\r\nHost: x").await;
    let _idle = open(&server, 5, b"").await;
    let mut ws = pourlab_e2e::client::connect(&server.ws_url(None)).await;
    pourlab_e2e::client::hello(&mut ws).await;
    let status = server.terminate(Duration::from_secs(2));
    assert!(
        status.is_some_and(|s| s.success()),
        "exited in time: {status:?}"
    );
}
