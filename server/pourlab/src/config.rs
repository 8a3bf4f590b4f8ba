//! What a server needs to start, as plain values (the CLI fills it; tests build it directly).

use std::net::SocketAddr;
use std::path::PathBuf;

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

/// WebSocket limits (docs/wire.md).
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub max_clients: usize,
    pub max_message_bytes: usize,
    pub max_messages_per_s: u32,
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
        }
    }
}
