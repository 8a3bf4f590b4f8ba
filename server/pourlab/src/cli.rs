//! The command line (clap): `pourlab serve`, `pourlab replay`, `pourlab scenes` and
//! `pourlab health`. Owns argument parsing and turning it into a `Config`; nothing here runs
//! the server.

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::time::Duration;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::auth::random_token;
use crate::config::{Config, Limits};
use crate::guard::LOOPBACK_HOSTS;
use crate::scene_json::DEFAULT_MAX_SCENE_FACES;
use crate::tracker::smooth::DEFAULT_TAU_S;
use crate::tracker::{Binding, TrackerConfig, check_bindings};
use crate::{record, scenes};

#[derive(Debug, Parser)]
#[command(
    name = "pourlab",
    version,
    about = "Pourlab: catch, pour and scoop virtual liquid (a particle-volume model) in the browser."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the world and serve the viewer, the HTTP API and the WebSocket.
    Serve(ServeArgs),
    /// Play a recording (`serve --record FILE`) back for viewers: the same world step for
    /// step, read-only; it pauses at the recording's end.
    Replay(ReplayArgs),
    /// List the built-in scenes.
    Scenes,
    /// Check that a running server answers `/healthz` (exit status 0 when it does); the
    /// Docker image's health check.
    Health(HealthArgs),
}

/// Every `serve` setting can also come from the environment (`POURLAB_*`), as in the Docker
/// image; a flag wins over its variable.

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Address to listen on (port 0 picks a free port; the start-up line shows which).
    #[arg(long, default_value = "127.0.0.1:8080", env = "POURLAB_BIND")]
    pub bind: SocketAddr,
    /// A built-in scene (see `pourlab scenes`) or the path of a scene JSON file.
    #[arg(long, default_value = "thesis", env = "POURLAB_SCENE")]
    pub scene: String,
    /// World steps per second (the step Δt of the scene should match: 1000 for 1 ms).
    #[arg(long, default_value_t = 1000, env = "POURLAB_RATE", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub rate: u32,
    /// Frames per second streamed to viewers.
    #[arg(long, default_value_t = 60, env = "POURLAB_STREAM_RATE", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub stream_rate: u32,
    /// The control token for HTTP (`Authorization: Bearer`) and the WebSocket (`?token=`),
    /// without surrounding spaces; default (or empty): a random one, printed at start-up.
    #[arg(long, env = "POURLAB_TOKEN")]
    pub token: Option<String>,
    /// Let anyone change the world (no token); wins over a token from the environment.
    #[arg(long)]
    pub no_auth: bool,
    /// Directory of the viewer's built files.
    #[arg(long, default_value = "web-client/dist", env = "POURLAB_WEB")]
    pub web: PathBuf,
    /// Most WebSocket clients without the token at once (observers; every client under
    /// --no-auth); clients with the token have --max-controllers seats of their own.
    #[arg(long, default_value_t = Limits::default().max_clients, env = "POURLAB_MAX_CLIENTS")]
    pub max_clients: usize,
    /// Directory for what the server writes (the tracker's calibration, recordings); created
    /// when first needed.
    #[arg(long, default_value = "data", env = "POURLAB_DATA")]
    pub data: PathBuf,
    /// The ISOTRAK II's serial device (e.g. /dev/ttyUSB0, or an emulator's pty); empty: none.
    #[arg(long, env = "POURLAB_TRACKER")]
    pub tracker: Option<String>,
    /// The tracker's line speed (set by switches on the unit).
    #[arg(long, default_value_t = 115_200, env = "POURLAB_TRACKER_BAUD", value_parser = clap::value_parser!(u32).range(1..))]
    pub tracker_baud: u32,
    /// The tracker's record format.
    #[arg(long, value_enum, default_value_t = TrackerFormat::Ascii, env = "POURLAB_TRACKER_FORMAT")]
    pub tracker_format: TrackerFormat,
    /// Which container a receiver moves, `STATION=CONTAINER` (repeat, or comma-separated);
    /// a bare station moves the scene's first movable container. Default (or empty): 1.
    #[arg(long, env = "POURLAB_TRACKER_STATION", value_delimiter = ',')]
    pub tracker_station: Vec<String>,
    /// Time constant of the tracker pose smoothing in ms (0: none).
    #[arg(long, default_value_t = DEFAULT_TAU_S * 1e3, env = "POURLAB_TRACKER_SMOOTHING_MS")]
    pub tracker_smoothing_ms: f64,
    /// The tracker's calibration file; default `<data>/calibration.json`.
    #[arg(long, env = "POURLAB_CALIBRATION")]
    pub calibration: Option<String>,
    /// Write every input (tracker samples, poses, paths, taps, grabs, scenes) to FILE as JSON
    /// lines, for `pourlab replay`; a relative FILE is in `--data`; empty: no recording.
    #[arg(long, env = "POURLAB_RECORD")]
    pub record: Option<String>,

    // Scene builds (docs/api.md, "Scene builds").
    /// Most faces a scene's containers may have together (a cylinder of N segments has 4·N):
    /// the budget of work one scene build may take. A scene over it is refused with 422.
    #[arg(long, default_value_t = DEFAULT_MAX_SCENE_FACES, env = "POURLAB_MAX_SCENE_FACES",
        value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(12..=(1 << 24)))]
    pub max_scene_faces: usize,

    #[command(flatten)]
    pub net: NetArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TrackerFormat {
    Ascii,
    Binary,
}

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// A recording written by `pourlab serve --record FILE`.
    pub file: PathBuf,
    /// Address to listen on (port 0 picks a free port; the start-up line shows which).
    #[arg(long, default_value = "127.0.0.1:8080", env = "POURLAB_BIND")]
    pub bind: SocketAddr,
    /// World steps per second.
    #[arg(long, default_value_t = 1000, env = "POURLAB_RATE", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub rate: u32,
    /// Frames per second streamed to viewers.
    #[arg(long, default_value_t = 60, env = "POURLAB_STREAM_RATE", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub stream_rate: u32,
    /// Directory of the viewer's built files.
    #[arg(long, default_value = "web-client/dist", env = "POURLAB_WEB")]
    pub web: PathBuf,
    /// Most WebSocket clients without the token at once (observers; every client under
    /// --no-auth); clients with the token have --max-controllers seats of their own.
    #[arg(long, default_value_t = Limits::default().max_clients, env = "POURLAB_MAX_CLIENTS")]
    pub max_clients: usize,
    #[command(flatten)]
    pub net: NetArgs,
}

/// An empty value (as compose passes for an unset variable) means "not set"; such settings
/// are strings because clap refuses an empty path.
fn non_empty(v: Option<String>) -> Option<String> {
    v.filter(|v| !v.trim().is_empty())
}

#[derive(Debug, Args)]
pub struct HealthArgs {
    /// The server's address; an unspecified address (0.0.0.0) means this machine.
    #[arg(long, default_value = "127.0.0.1:8080", env = "POURLAB_BIND")]
    pub bind: SocketAddr,
}

impl ServeArgs {
    pub fn into_config(self) -> anyhow::Result<Config> {
        let (scene, _) = scenes::load(&self.scene)?;
        // Trimmed: a token pasted with a newline must still match the header, which is trimmed.
        let token = self.token.map(|t| t.trim().to_string());
        let token = match (self.no_auth, token) {
            (true, _) => None,
            (false, Some(t)) if !t.is_empty() => Some(t),
            (false, _) => Some(random_token()?),
        };
        if self.stream_rate > self.rate {
            anyhow::bail!(
                "--stream-rate ({}) cannot exceed --rate ({})",
                self.stream_rate,
                self.rate
            );
        }
        let ms = self.tracker_smoothing_ms;
        if !(ms.is_finite() && (0.0..=10_000.0).contains(&ms)) {
            anyhow::bail!("--tracker-smoothing-ms must be 0 to 10000 (got {ms})");
        }
        let mut bindings = self
            .tracker_station
            .iter()
            .filter(|s| !s.trim().is_empty())
            .map(|s| s.parse::<Binding>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| anyhow::anyhow!("--tracker-station: {e}"))?;
        if bindings.is_empty() {
            bindings.push(Binding {
                station: 1,
                container: None,
            });
        }
        check_bindings(&bindings, &scene).map_err(|e| anyhow::anyhow!("--tracker-station: {e}"))?;
        let tracker = non_empty(self.tracker).map(|port| TrackerConfig {
            port,
            baud: self.tracker_baud,
            format: match self.tracker_format {
                TrackerFormat::Ascii => isotrak::codec::Format::Ascii,
                TrackerFormat::Binary => isotrak::codec::Format::Binary,
            },
            bindings,
        });
        // `join` keeps an absolute FILE as it is.
        let record = non_empty(self.record).map(|file| self.data.join(file));
        let calibration_file = non_empty(self.calibration)
            .map_or_else(|| self.data.join("calibration.json"), PathBuf::from);
        Ok(Config {
            bind: self.bind,
            scene,
            rate: self.rate,
            stream_rate: self.stream_rate,
            token,
            web_dir: self.web,
            data_dir: self.data,
            limits: self.net.limits(self.bind, self.max_clients)?,
            calibration_file,
            tracker,
            smoothing_s: ms / 1e3,
            record,
            replay: None,
            max_scene_faces: self.max_scene_faces,
        })
    }
}

impl ReplayArgs {
    pub fn into_config(self) -> anyhow::Result<Config> {
        let recording = record::load(&self.file)?;
        if let Some(difference) = record::model_version_difference(recording.model_version) {
            tracing::warn!(file = %self.file.display(), "{difference}");
        }
        if self.stream_rate > self.rate {
            anyhow::bail!(
                "--stream-rate ({}) cannot exceed --rate ({})",
                self.stream_rate,
                self.rate
            );
        }
        Ok(Config {
            bind: self.bind,
            scene: recording.scene,
            rate: self.rate,
            stream_rate: self.stream_rate,
            token: None,
            web_dir: self.web,
            // A replay writes nothing.
            data_dir: PathBuf::new(),
            limits: self.net.limits(self.bind, self.max_clients)?,
            calibration_file: PathBuf::new(),
            tracker: None,
            smoothing_s: recording.smoothing_s,
            record: None,
            replay: Some(recording.entries),
            // A replay takes no scenes.
            max_scene_faces: DEFAULT_MAX_SCENE_FACES,
        })
    }
}

/// The HTTP and WebSocket layer's caps, timeouts and allow-lists (docs/security.md, "Settings
/// and limits"), shared by `serve` and `replay`.
#[derive(Debug, Args)]
pub struct NetArgs {
    /// WebSocket seats kept for clients with the token; observers never take them.
    #[arg(long, default_value_t = Limits::default().max_controllers as u64, env = "POURLAB_MAX_CONTROLLERS", value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub max_controllers: u64,
    /// Most WebSocket clients without the token from one address (a class behind one NAT
    /// shares one).
    #[arg(long, default_value_t = Limits::default().max_clients_per_address, env = "POURLAB_MAX_CLIENTS_PER_ADDRESS")]
    pub max_clients_per_address: usize,
    /// Most open connections (HTTP and WebSocket); more wait to be accepted. Keep it below
    /// the open-file limit (`ulimit -n`).
    #[arg(long, default_value_t = Limits::default().max_connections as u64, env = "POURLAB_MAX_CONNECTIONS", value_parser = clap::value_parser!(u64).range(1..=1 << 20))]
    pub max_connections: u64,
    /// How long a request's head may take (ms), and so how long a kept-alive connection may
    /// sit idle between requests.
    #[arg(long, default_value_t = Limits::default().header_timeout.as_millis() as u64, env = "POURLAB_HEADER_TIMEOUT_MS", value_parser = clap::value_parser!(u64).range(1..))]
    pub header_timeout_ms: u64,
    /// How long a request's body may take to arrive (ms).
    #[arg(long, default_value_t = Limits::default().body_timeout.as_millis() as u64, env = "POURLAB_BODY_TIMEOUT_MS", value_parser = clap::value_parser!(u64).range(1..))]
    pub body_timeout_ms: u64,
    /// How long a write may wait for the client to read (ms) before the connection is closed.
    #[arg(long, default_value_t = Limits::default().write_stall_timeout.as_millis() as u64, env = "POURLAB_WRITE_STALL_TIMEOUT_MS", value_parser = clap::value_parser!(u64).range(1..))]
    pub write_stall_timeout_ms: u64,
    /// Other sites' origins (`https://host[:port]`) whose pages may use the API and the
    /// WebSocket, comma-separated; the server's own origin always may.
    #[arg(long, env = "POURLAB_ALLOWED_ORIGINS", value_delimiter = ',')]
    pub allowed_origins: Vec<String>,
    /// Host names the server answers to, comma-separated, `*` for any. Default: `localhost`,
    /// `127.0.0.1` and `::1` on a loopback --bind, any otherwise.
    #[arg(long, env = "POURLAB_ALLOWED_HOSTS", value_delimiter = ',')]
    pub allowed_hosts: Vec<String>,
    /// Reverse proxies (IP addresses, comma-separated) whose `X-Forwarded-For` names the
    /// client's address for --max-clients-per-address.
    #[arg(long, env = "POURLAB_TRUSTED_PROXIES", value_delimiter = ',')]
    pub trusted_proxies: Vec<String>,
}

impl NetArgs {
    fn limits(self, bind: SocketAddr, max_clients: usize) -> anyhow::Result<Limits> {
        let listed = |v: Vec<String>| -> Vec<String> {
            v.into_iter()
                .map(|s| s.trim().to_ascii_lowercase())
                .filter(|s| !s.is_empty())
                .collect()
        };
        let hosts = listed(self.allowed_hosts);
        let allowed_hosts = if hosts.iter().any(|h| h == "*") {
            None
        } else if !hosts.is_empty() {
            Some(hosts)
        } else if bind.ip().is_loopback() {
            Some(LOOPBACK_HOSTS.map(String::from).to_vec())
        } else {
            None
        };
        let trusted_proxies = listed(self.trusted_proxies)
            .iter()
            .map(|p| {
                p.parse::<IpAddr>()
                    .map_err(|e| anyhow::anyhow!("--trusted-proxies: {p:?}: {e}"))
            })
            .collect::<anyhow::Result<_>>()?;
        Ok(Limits {
            max_clients,
            max_controllers: self.max_controllers as usize,
            max_clients_per_address: self.max_clients_per_address,
            max_connections: self.max_connections as usize,
            header_timeout: Duration::from_millis(self.header_timeout_ms),
            body_timeout: Duration::from_millis(self.body_timeout_ms),
            write_stall_timeout: Duration::from_millis(self.write_stall_timeout_ms),
            allowed_origins: listed(self.allowed_origins),
            allowed_hosts,
            trusted_proxies,
            ..Limits::default()
        })
    }
}
