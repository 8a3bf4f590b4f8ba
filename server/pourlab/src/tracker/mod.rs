//! The ISOTRAK II in the server: starts the `isotrak` driver on its own thread and a bridge
//! thread that turns each sample into a calibrated target pose and sends it to the sim thread
//! (never waiting: a full input queue drops the sample and counts it; samples taken while the
//! driver is not streaming are dropped and counted too), and tells the sim when the driver
//! stops streaming (best effort: the sim also lets go by itself after a silence). Owns the bindings (station → container; two may not resolve to
//! one container in the starting scene), the calibration in use and the last samples for
//! `/api/tracker`. Must not touch the world: the sim thread decides who holds a container
//! (a container followed by one station ignores another's samples) and smooths the pose
//! ([`smooth`]).
//!
//! - [`calibration`]: source frame → world, the capture, the file.
//! - [`smooth`]: the per-step low-pass the sim thread applies.
//! - [`api`]: `/api/tracker` and its calibration routes.

pub mod api;
pub mod calibration;
pub mod smooth;

use std::str::FromStr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Context;
use isotrak::codec::Format;
use isotrak::driver::{Driver, DriverConfig, State, StatusHandle, TimedSample};
use liquid::Pose;

use crate::scene_json::SceneJson;
use crate::sim::{SimError, SimHandle, SimInput};
use calibration::{CalibrationStore, RawPose};

/// The tracker's settings (from `--tracker*` flags).
#[derive(Clone, Debug, PartialEq)]
pub struct TrackerConfig {
    /// Serial device, e.g. `/dev/ttyUSB0` or an emulator's pty.
    pub port: String,
    pub baud: u32,
    pub format: Format,
    pub bindings: Vec<Binding>,
}

/// Which container a station moves.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    pub station: u8,
    /// `None`: the scene's first movable container.
    pub container: Option<String>,
}

impl FromStr for Binding {
    type Err = String;

    /// `1=cup`, or just `1` for the first movable container.
    fn from_str(s: &str) -> Result<Binding, String> {
        let (station, container) = match s.split_once('=') {
            Some((st, c)) => (st, Some(c.trim())),
            None => (s, None),
        };
        let station = station
            .trim()
            .parse::<u8>()
            .ok()
            .filter(|s| (1..=2).contains(s))
            .ok_or_else(|| format!("station must be 1 or 2 in {s:?}"))?;
        if container.is_some_and(str::is_empty) {
            return Err(format!("no container id after '=' in {s:?}"));
        }
        Ok(Binding {
            station,
            container: container.map(String::from),
        })
    }
}

impl std::fmt::Display for Binding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.container {
            Some(c) => write!(f, "{}={c}", self.station),
            None => write!(f, "{}", self.station),
        }
    }
}

/// Refuses bindings that resolve to the same container in `scene` (a bare station: its first
/// movable container): two receivers would take it from each other on every sample.
pub fn check_bindings(bindings: &[Binding], scene: &SceneJson) -> Result<(), String> {
    let first_movable = scene.containers.iter().find(|c| c.movable).map(|c| &c.id);
    let resolved: Vec<Option<&String>> = bindings
        .iter()
        .map(|b| b.container.as_ref().or(first_movable))
        .collect();
    for (j, b) in bindings.iter().enumerate() {
        let Some(id) = resolved[j] else { continue };
        if let Some(i) = resolved[..j].iter().position(|r| *r == Some(id)) {
            return Err(format!(
                "{} and {b} both move container {id:?}: bind each container to one station",
                bindings[i]
            ));
        }
    }
    Ok(())
}

/// The last sample of a station, for `/api/tracker` and the capture.
#[derive(Clone, Copy, Debug)]
pub struct LastSample {
    pub received: Instant,
    pub raw: RawPose,
    pub world: Pose,
}

/// What the HTTP handlers read.
pub struct TrackerView {
    pub port: String,
    pub bindings: Vec<Binding>,
    pub status: StatusHandle,
    pub calibration: Arc<CalibrationStore>,
    /// By station − 1.
    pub last: Mutex<[Option<LastSample>; 2]>,
    /// Samples not sent because the sim's input queue was full.
    pub dropped_busy: AtomicU64,
    /// Samples not sent because the driver was not streaming when the bridge took them.
    pub dropped_not_streaming: AtomicU64,
}

impl TrackerView {
    pub fn last(&self, station: u8) -> Option<LastSample> {
        let last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        last[usize::from(station - 1)]
    }
}

/// A running driver and bridge; `stop` ends both.
pub struct Tracker {
    view: Arc<TrackerView>,
    driver: Driver,
    stop: Arc<AtomicBool>,
    bridge: JoinHandle<()>,
}

impl Tracker {
    /// Starts the driver (it connects and reconnects on its own, so a missing device is not
    /// an error) and the bridge to `sim`, calibrating with whatever `calibration` holds.
    pub fn start(
        config: &TrackerConfig,
        sim: SimHandle,
        calibration: Arc<CalibrationStore>,
    ) -> anyhow::Result<Tracker> {
        let mut stations: Vec<u8> = config.bindings.iter().map(|b| b.station).collect();
        stations.sort_unstable();
        stations.dedup();
        let driver_config = DriverConfig {
            baud: config.baud,
            format: config.format,
            stations,
            ..DriverConfig::new(&config.port)
        };
        let (driver, samples) = Driver::start(driver_config)?;
        let view = Arc::new(TrackerView {
            port: config.port.clone(),
            bindings: config.bindings.clone(),
            status: driver.handle(),
            calibration,
            last: Mutex::new([None; 2]),
            dropped_busy: AtomicU64::new(0),
            dropped_not_streaming: AtomicU64::new(0),
        });
        let stop = Arc::new(AtomicBool::new(false));
        let bridge = {
            let (view, stop) = (view.clone(), stop.clone());
            std::thread::Builder::new()
                .name("tracker-bridge".into())
                .spawn(move || bridge(&samples, &view, &sim, &stop))
                .context("starting the tracker bridge thread")?
        };
        tracing::info!(port = %config.port, baud = config.baud, "tracker driver started");
        Ok(Tracker {
            view,
            driver,
            stop,
            bridge,
        })
    }

    pub fn view(&self) -> Arc<TrackerView> {
        self.view.clone()
    }

    pub fn stop(self) {
        self.stop.store(true, Ordering::Relaxed);
        self.driver.stop();
        if self.bridge.join().is_err() {
            tracing::error!("the tracker bridge thread panicked");
        }
    }
}

/// How often the bridge looks at the driver's state and the stop flag.
const BRIDGE_POLL: Duration = Duration::from_millis(20);

fn bridge(samples: &Receiver<TimedSample>, view: &TrackerView, sim: &SimHandle, stop: &AtomicBool) {
    let mut streaming = false;
    while !stop.load(Ordering::Relaxed) {
        match samples.recv_timeout(BRIDGE_POLL) {
            // A sample still queued when the driver stopped must not take the container
            // back after "stopped" (nor does a first batch read before the driver says it
            // streams: the next records follow within a sample period).
            Ok(_) if !matches!(view.status.get().state, State::Streaming) => {
                view.dropped_not_streaming.fetch_add(1, Ordering::Relaxed);
            }
            Ok(s) => forward(&s, view, sim),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        let now = matches!(view.status.get().state, State::Streaming);
        if streaming && !now {
            tracing::info!(state = ?view.status.get().state, "tracker stopped streaming");
            for b in &view.bindings {
                send(view, sim, SimInput::TrackerLost { station: b.station });
            }
        }
        streaming = now;
    }
}

fn forward(s: &TimedSample, view: &TrackerView, sim: &SimHandle) {
    let station = s.sample.station;
    if !(1..=2).contains(&station) {
        return;
    }
    let raw = RawPose::from_sample(&s.sample);
    let world = view.calibration.get().apply(&raw);
    view.last.lock().unwrap_or_else(|p| p.into_inner())[usize::from(station - 1)] =
        Some(LastSample {
            received: s.received,
            raw,
            world,
        });
    for b in view.bindings.iter().filter(|b| b.station == station) {
        let input = SimInput::Tracker {
            station,
            container: b.container.clone(),
            raw,
            target: world,
            received: s.received,
        };
        send(view, sim, input);
    }
}

fn send(view: &TrackerView, sim: &SimHandle, input: SimInput) {
    match sim.send(input) {
        Ok(()) | Err(SimError::Stopped) => {}
        Err(_) => {
            view.dropped_busy.fetch_add(1, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bindings_parse_and_bad_ones_say_why() {
        assert_eq!(
            "1=cup".parse::<Binding>().unwrap(),
            Binding {
                station: 1,
                container: Some("cup".into())
            }
        );
        assert_eq!("2".parse::<Binding>().unwrap().container, None);
        assert!("3=cup".parse::<Binding>().unwrap_err().contains("1 or 2"));
        assert!("1=".parse::<Binding>().unwrap_err().contains("container"));
        assert!("x=cup".parse::<Binding>().is_err());
    }

    #[test]
    fn bindings_that_resolve_to_one_container_are_refused() {
        let (scene, _) = crate::scenes::load("thesis").unwrap();
        let b = |s: &str| s.parse::<Binding>().unwrap();
        // The thesis scene's first movable container is the cup.
        let e = check_bindings(&[b("1"), b("2=cup")], &scene).unwrap_err();
        assert!(e.contains("1 and 2=cup both move container \"cup\""), "{e}");
        let e = check_bindings(&[b("1=cup"), b("2=cup")], &scene).unwrap_err();
        assert!(e.contains("both move"), "{e}");
        let e = check_bindings(&[b("1=cup"), b("1=cup")], &scene).unwrap_err();
        assert!(e.contains("both move"), "{e}");
        assert!(check_bindings(&[b("1=cup"), b("2=fixed")], &scene).is_ok());
        assert!(check_bindings(&[b("1"), b("2=jug")], &scene).is_ok());
        assert!(check_bindings(&[b("1")], &scene).is_ok());
    }
}
