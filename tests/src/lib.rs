//! Helpers for end-to-end tests of the real `pourlab` binary (the tests are in `tests/`):
//! start it on a free port and read the address and token from its start-up line, a small
//! HTTP client, an independent decoder of the wire format of `docs/wire.md`, look-ups in
//! `/api/state` answers ([`state`]), waiting on events ([`wait`]) and temporary directories
//! ([`temp`]). They reach the server only through its processes, sockets and files.
//!
//! The binary is built with `cargo build -p pourlab` (same profile as the tests) the first
//! time a test asks for it: cargo gives no `CARGO_BIN_EXE_` for another package's binary.
//! The tracker's emulator (`isotrak-emu`) is built and started the same way ([`emulator`]).

pub mod emulator;
pub mod http;
pub mod state;
pub mod temp;
pub mod tracked;
pub mod wait;
pub mod wire;

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use temp::TempDir;

/// The `pourlab` executable, built once per test binary.
pub fn binary() -> PathBuf {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT
        .get_or_init(|| built("pourlab", "pourlab", &[]))
        .clone()
}

/// Builds `bin` of `package` with `features` in this test's profile and returns its path.
pub fn built(package: &str, bin: &str, features: &[&str]) -> PathBuf {
    // target/<profile>/deps/<test> → target/<profile>/<bin>
    let exe = std::env::current_exe().expect("test executable path");
    let profile_dir = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("target/<profile>");
    let release = profile_dir.file_name().is_some_and(|n| n == "release");
    let mut cargo = Command::new(env!("CARGO"));
    cargo.args(["build", "-q", "-p", package, "--bin", bin]);
    if !features.is_empty() {
        cargo.args(["--features", &features.join(",")]);
    }
    if release {
        cargo.arg("--release");
    }
    let status = cargo.status().expect("running cargo build");
    assert!(
        status.success(),
        "cargo build -p {package} --bin {bin} failed"
    );
    profile_dir.join(bin)
}

/// A running server, killed on drop if the test did not stop it.
pub struct Pourlab {
    child: Child,
    /// `http://127.0.0.1:PORT`
    pub base: String,
    pub token: Option<String>,
    pub stderr: PathBuf,
    /// Holds `stderr`; removed on drop.
    _files: TempDir,
}

impl Pourlab {
    /// `pourlab serve --bind 127.0.0.1:0 ARGS...`; waits for the start-up line.
    pub fn start(args: &[&str]) -> Pourlab {
        Pourlab::start_command("serve", args)
    }

    /// `pourlab COMMAND --bind 127.0.0.1:0 ARGS...` for a command that serves (`serve`,
    /// `replay`); waits for the start-up line.
    pub fn start_command(subcommand: &str, args: &[&str]) -> Pourlab {
        let mut command = Command::new(binary());
        command
            .args([subcommand, "--bind", "127.0.0.1:0"])
            // No viewer unless the test gives one: the built-in page is what tests expect.
            .args(if args.contains(&"--web") {
                &[][..]
            } else {
                &["--web", "/nonexistent-web-dir"][..]
            })
            .args(args)
            .env_remove("POURLAB_TOKEN");
        Pourlab::launch(command)
    }

    /// Starts `command` (the `pourlab` binary with whatever arguments, environment and working
    /// directory the test chose) and waits for the start-up line.
    pub fn launch(mut command: Command) -> Pourlab {
        let files = TempDir::new("server");
        let stderr = files.file("stderr.log");
        let mut child = command
            .env("RUST_LOG", "info")
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(&stderr).expect("log file"))
            .spawn()
            .expect("starting pourlab");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let line = rx.recv_timeout(Duration::from_secs(30)).unwrap_or_default();
        if !line.starts_with("Pourlab is running: observe http://") {
            let _ = child.kill();
            let log = std::fs::read_to_string(&stderr).unwrap_or_default();
            panic!("no start-up line (got {line:?}); stderr:\n{log}");
        }
        let base = line
            .split_whitespace()
            .nth(4)
            .expect("observe URL")
            .trim_end_matches('/')
            .to_string();
        let token = line.split("?token=").nth(1).map(|t| t.trim().to_string());
        Pourlab {
            child,
            base,
            token,
            stderr,
            _files: files,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn ws_url(&self, token: Option<&str>) -> String {
        let base = self.base.replacen("http://", "ws://", 1);
        match token {
            Some(t) => format!("{base}/ws?token={t}"),
            None => format!("{base}/ws"),
        }
    }

    pub async fn get(&self, path: &str) -> http::Response {
        http::request(&self.base, "GET", path, None, None).await
    }

    /// A request with the control token.
    pub async fn send(&self, method: &str, path: &str, body: Option<&str>) -> http::Response {
        http::request(&self.base, method, path, self.token.as_deref(), body).await
    }

    /// A request without a token.
    pub async fn send_anonymous(
        &self,
        method: &str,
        path: &str,
        body: Option<&str>,
    ) -> http::Response {
        http::request(&self.base, method, path, None, body).await
    }

    pub async fn state(&self) -> serde_json::Value {
        let r = self.get("/api/state").await;
        assert_eq!(r.status, 200, "{}", r.body);
        r.json()
    }

    /// `POST /api/sim/pause`, which must succeed.
    pub async fn pause(&self) {
        let r = self.send("POST", "/api/sim/pause", None).await;
        assert_eq!(r.status, 200, "pause: {}", r.body);
    }

    /// `POST /api/sim/step` on a paused world, which must succeed; the status it answers.
    pub async fn step(&self, steps: u64) -> serde_json::Value {
        let body = serde_json::json!({ "steps": steps }).to_string();
        let r = self.send("POST", "/api/sim/step", Some(&body)).await;
        assert_eq!(r.status, 200, "step {steps}: {}", r.body);
        r.json()
    }

    /// Container `id` of a fresh `/api/state`.
    pub async fn container(&self, id: &str) -> serde_json::Value {
        state::container(&self.state().await, id).clone()
    }

    /// Sends SIGTERM and waits up to `within` for the exit.
    pub fn terminate(mut self, within: Duration) -> Option<ExitStatus> {
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        assert!(status.is_ok_and(|s| s.success()), "kill -TERM failed");
        let deadline = Instant::now() + within;
        while Instant::now() < deadline {
            if let Some(status) = self.child.try_wait().expect("waiting for pourlab") {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }

    pub fn log(&self) -> String {
        std::fs::read_to_string(&self.stderr).unwrap_or_default()
    }
}

impl Drop for Pourlab {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Runs the binary with arguments and returns (exit code, stdout, stderr).
pub fn run_binary(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(binary())
        .args(args)
        .output()
        .expect("running pourlab");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A WebSocket client of the wire protocol.
pub mod client {
    use futures_util::{SinkExt, StreamExt};
    use std::time::Duration;
    use tokio_tungstenite::tungstenite::Message;
    use tokio_tungstenite::tungstenite::protocol::CloseFrame;

    type Stream = tokio_tungstenite::WebSocketStream<
        tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>,
    >;

    /// A socket and the viewer that applies what arrives on it (docs/wire.md, protocol 3).
    pub struct Socket {
        pub stream: Stream,
        pub viewer: crate::wire::Viewer,
        /// The welcome (role and slot), once it arrived.
        pub welcome: Option<serde_json::Value>,
    }

    pub async fn connect(url: &str) -> Socket {
        let stream = tokio_tungstenite::connect_async(url)
            .await
            .unwrap_or_else(|e| panic!("connect {url}: {e}"))
            .0;
        Socket {
            stream,
            viewer: crate::wire::Viewer::default(),
            welcome: None,
        }
    }

    /// The next message that is not a ping or pong, within `secs`.
    pub async fn next(socket: &mut Socket, secs: u64) -> Option<Message> {
        loop {
            match tokio::time::timeout(Duration::from_secs(secs), socket.stream.next()).await {
                Ok(Some(Ok(Message::Ping(_) | Message::Pong(_)))) => continue,
                Ok(Some(Ok(m))) => return Some(m),
                _ => return None,
            }
        }
    }

    /// A text message as JSON; a hello is applied to the socket's viewer, a welcome kept.
    fn note_text(socket: &mut Socket, text: &str) -> serde_json::Value {
        let v: serde_json::Value = serde_json::from_str(text).expect("JSON text");
        match v["type"].as_str() {
            Some("hello") => socket.viewer.hello(&v),
            Some("welcome") => socket.welcome = Some(v.clone()),
            _ => {}
        }
        v
    }

    /// The hello (after the welcome), with the welcome's `role` and `slot` added to it: what
    /// a viewer knows once both arrived.
    pub async fn hello(socket: &mut Socket) -> serde_json::Value {
        loop {
            let v = match next(socket, 10).await {
                Some(Message::Text(t)) => note_text(socket, &t),
                other => panic!("expected a hello, got {other:?}"),
            };
            if v["type"] == "hello" {
                let mut hello = v;
                if let Some(w) = &socket.welcome {
                    hello["role"] = w["role"].clone();
                    if let Some(slot) = w.get("slot") {
                        hello["slot"] = slot.clone();
                    }
                }
                return hello;
            }
        }
    }

    /// The next binary frame, applied to the socket's viewer; text messages (errors, a new
    /// hello) are returned as `Err`.
    pub async fn frame(socket: &mut Socket) -> Result<crate::wire::Frame, serde_json::Value> {
        match next(socket, 10).await {
            Some(Message::Binary(b)) => {
                Ok(socket.viewer.apply(&b).expect("a frame per docs/wire.md"))
            }
            Some(Message::Text(t)) => Err(note_text(socket, &t)),
            other => panic!("expected a frame, got {other:?}"),
        }
    }

    /// The next text message, applying the frames on the way.
    pub async fn text(socket: &mut Socket) -> serde_json::Value {
        loop {
            match next(socket, 10).await {
                Some(Message::Binary(b)) => {
                    socket.viewer.apply(&b).expect("a frame per docs/wire.md");
                }
                Some(Message::Text(t)) => return note_text(socket, &t),
                other => panic!("expected text, got {other:?}"),
            }
        }
    }

    /// Reads until the server closes; the close frame (code, reason).
    pub async fn closed(socket: &mut Socket) -> (u16, String) {
        loop {
            match next(socket, 10).await {
                Some(Message::Close(Some(CloseFrame { code, reason }))) => {
                    return (code.into(), reason.to_string());
                }
                Some(Message::Close(None)) | None => panic!("closed without a close frame"),
                Some(_) => continue,
            }
        }
    }

    pub async fn send(socket: &mut Socket, json: serde_json::Value) {
        socket
            .stream
            .send(Message::Text(json.to_string().into()))
            .await
            .expect("sending");
    }
}
