//! What a server needs to start, as plain values (the CLI fills it; tests build it directly).

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::time::Duration;

use crate::record::Entry;
use crate::scene_json::SceneJson;
use crate::tracker::TrackerConfig;

#[derive(Clone, Debug)]
pub struct Config {
    pub bind: SocketAddr,
    /// The starting scene, already parsed (and checked by `World::new` at start).
    pub scene: SceneJson,
    /// World steps per second.
    pub rate: u32,
    /// Frames per second to viewers.
    pub stream_rate: u32,
    /// `None`: no auth, every client may change the world.
    pub token: Option<String>,
    /// The viewer's built files; a built-in page when there is no `index.html`.
    pub web_dir: PathBuf,
    /// Where the server writes its files (calibration, recordings).
    pub data_dir: PathBuf,
    pub limits: Limits,
    /// The tracker's calibration file (default `<data_dir>/calibration.json`).
    pub calibration_file: PathBuf,
    /// The ISOTRAK II, if one is attached.
    pub tracker: Option<TrackerConfig>,
    /// Time constant of the tracker pose smoothing (s); 0 turns it off.
    pub smoothing_s: f64,
    /// Write every input to this file (JSON lines, `record`).
    pub record: Option<PathBuf>,
    /// Show a recording instead of taking inputs: nothing may change the world.
    pub replay: Option<Vec<Entry>>,
    /// Most faces a scene's containers may have together (`scene_json::faces`): the budget
    /// of work a scene build may take.
    pub max_scene_faces: usize,
}

/// What clients may do: WebSocket seats, HTTP connections and timeouts, and which origins and
/// hosts are served (docs/security.md, "Settings and limits").
#[derive(Clone, Debug)]
pub struct Limits {
    /// Most clients without the token at once (observers; everyone under `--no-auth`).
    pub max_clients: usize,
    pub max_message_bytes: usize,
    pub max_messages_per_s: u32,

    /// Seats kept for clients with the token, outside `max_clients`: observers never take them.
    pub max_controllers: usize,
    /// Most clients without the token from one address (a class behind one NAT shares one).
    pub max_clients_per_address: usize,
    /// Most open TCP connections (HTTP and WebSocket); more wait in the listen backlog.
    pub max_connections: usize,
    /// How long a request's head may take, counted from when the server waits for it (so
    /// also how long a kept-alive connection may sit idle between requests).
    pub header_timeout: Duration,
    /// How long a request body may take to arrive.
    pub body_timeout: Duration,
    /// How long a write to a client may wait for it to read before the connection is closed.
    pub write_stall_timeout: Duration,
    /// Origins (`https://host:port`) allowed besides the server's own.
    pub allowed_origins: Vec<String>,
    /// Host names (without port) the server answers to; `None`: any.
    pub allowed_hosts: Option<Vec<String>>,
    /// Proxies whose `X-Forwarded-For` names the client's address.
    pub trusted_proxies: Vec<IpAddr>,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            // A classroom or two of viewers, well within two cores at 60 frames/s.
            max_clients: 512,
            // A pose is ~150 bytes; 64 KiB leaves room without letting a client push megabytes.
            max_message_bytes: 64 << 10,
            // A tracker at 120 Hz plus grabs and taps, twice over.
            max_messages_per_s: 240,
            // A teacher's few tabs and a tracker bridge or two.
            max_controllers: 32,
            // Every viewer of a big class behind one school NAT, two tabs each.
            max_clients_per_address: 128,
            // Below the common 1024 open files, with room for the server's own.
            max_connections: 900,
            header_timeout: Duration::from_secs(10),
            body_timeout: Duration::from_secs(30),
            write_stall_timeout: Duration::from_secs(30),
            allowed_origins: Vec::new(),
            allowed_hosts: None,
            trusted_proxies: Vec::new(),
        }
    }
}
