//! The state every handler shares: the sim's handle, limits, the token, the WebSocket seats,
//! the tracker's view. Sits below the handlers (`api`, `ws`, `web`, `auth`, `tracker::api`),
//! which import it; it imports none of them. Must not build the router or start threads
//! (`app` does).

use std::path::PathBuf;
use std::sync::Arc;

use tokio::sync::watch;

use crate::config::Limits;
use crate::metrics::Metrics;
use crate::seats::Seats;
use crate::sim::SimHandle;
use crate::tracker::TrackerView;
use crate::tracker::calibration::CalibrationStore;

#[derive(Clone)]
pub struct AppState(Arc<Inner>);

pub struct Inner {
    pub sim: SimHandle,
    pub metrics: Arc<Metrics>,
    pub limits: Limits,
    pub web_dir: PathBuf,
    pub rate: u32,
    pub stream_rate: u32,
    /// Read through `AppState::token`, so that no handler prints it by accident.
    pub(crate) token: Option<String>,
    /// Turns true when the server stops: sockets close themselves.
    pub shutdown: watch::Receiver<bool>,
    /// The WebSocket seats and controller slots (the `holder` numbers of the wire format).
    pub seats: Seats,
    /// A replay: every request that would change the world is refused.
    pub read_only: bool,
    pub calibration: Arc<CalibrationStore>,
    pub tracker: Option<Arc<TrackerView>>,
}

impl std::ops::Deref for AppState {
    type Target = Inner;
    fn deref(&self) -> &Inner {
        &self.0
    }
}

impl AppState {
    pub fn new(inner: Inner) -> AppState {
        AppState(Arc::new(inner))
    }

    pub fn token(&self) -> Option<&str> {
        self.token.as_deref()
    }
}
