//! The top of the HTTP layer: the router (`app(state)`, also for tests with `oneshot`) and
//! `Server::start`, which builds the world and its thread, the tracker and the recorder. Owns
//! wiring only; the handlers below it share `app_state::AppState`, never this module.

use std::sync::Arc;

use anyhow::Context;
use axum::http::{HeaderName, HeaderValue};
use axum::{Extension, Router, middleware};
use tokio::sync::watch;
use tower_http::set_header::SetResponseHeaderLayer;

use crate::app_state::{AppState, Inner};
use crate::config::Config;
use crate::json::BodyTimeout;
use crate::metrics::Metrics;
use crate::record::{self, RecorderThread};
use crate::seats::Seats;
use crate::sim::{self, Session, SimConfig, SimThread};
use crate::tracker::Tracker;
use crate::tracker::calibration::CalibrationStore;
use crate::{api, errors, guard, web};

/// Sent with every answer (docs/security.md): no token in a `Referer`, no guessing a type
/// from content, no framing of the viewer by another page (clickjacking the cup).
const SECURITY_HEADERS: [(&str, &str); 4] = [
    ("referrer-policy", "no-referrer"),
    ("x-content-type-options", "nosniff"),
    ("content-security-policy", "frame-ancestors 'none'"),
    ("x-frame-options", "DENY"),
];

/// The whole HTTP surface: API, WebSocket, and the viewer's files as the fallback; every
/// request passes the `Host` and `Origin` checks, every refusal is answered as JSON.
pub fn app(state: AppState) -> Router {
    let (router, _) = api::routes().split_for_parts();
    let body_timeout = BodyTimeout(state.limits.body_timeout);
    let mut router = router
        .fallback(web::static_files)
        .layer(Extension(body_timeout))
        .layer(middleware::from_fn_with_state(
            state.clone(),
            guard::check_host_and_origin,
        ))
        .layer(middleware::from_fn(errors::plain_errors_as_json));
    for (name, value) in SECURITY_HEADERS {
        router = router.layer(SetResponseHeaderLayer::if_not_present(
            HeaderName::from_static(name),
            HeaderValue::from_static(value),
        ));
    }
    router.with_state(state)
}

/// A started world: its thread and the state the router serves.
pub struct Server {
    pub state: AppState,
    sim: SimThread,
    tracker: Option<Tracker>,
    recorder: Option<RecorderThread>,
    shutdown: watch::Sender<bool>,
}

impl Server {
    pub fn start(config: &Config) -> anyhow::Result<Server> {
        // A replay's scene was within the limits of the server that recorded it.
        if config.replay.is_none() {
            config
                .scene
                .check_limits(config.max_scene_faces)
                .map_err(|e| anyhow::anyhow!("scene: {e}"))?;
        }
        let world = config
            .scene
            .build_world()
            .map_err(|e| anyhow::anyhow!("scene: {e}"))?;
        let metrics = Arc::new(Metrics::default());
        let sim_config = SimConfig {
            rate: config.rate,
            stream_rate: config.stream_rate,
            smoothing_s: config.smoothing_s,
            max_scene_faces: config.max_scene_faces,
        };
        let calibration = Arc::new(CalibrationStore::open(config.calibration_file.clone())?);
        let (session, recorder) = match (&config.replay, &config.record) {
            (Some(entries), _) => (Session::Replay(entries.clone()), None),
            (None, Some(file)) => {
                let (recorder, thread) = record::start(file)?;
                tracing::info!(file = %file.display(), "recording every input");
                (Session::Live(Some(recorder)), Some(thread))
            }
            (None, None) => (Session::Live(None), None),
        };
        let (sim, handle) = sim::start(
            world,
            Arc::new(config.scene.clone()),
            sim_config,
            metrics.clone(),
            session,
        )
        .context("starting the simulation thread")?;
        let tracker = match (&config.tracker, &config.replay) {
            (Some(t), None) => Some(Tracker::start(t, handle.clone(), calibration.clone())?),
            _ => None,
        };
        let (shutdown, shutdown_rx) = watch::channel(false);
        let state = AppState::new(Inner {
            sim: handle,
            metrics,
            limits: config.limits.clone(),
            web_dir: config.web_dir.clone(),
            rate: config.rate,
            stream_rate: config.stream_rate,
            token: config.token.clone(),
            shutdown: shutdown_rx,
            // Under --no-auth every client controls; in a replay none does.
            seats: Seats::new(
                &config.limits,
                config.token.is_none() && config.replay.is_none(),
            ),
            read_only: config.replay.is_some(),
            calibration,
            tracker: tracker.as_ref().map(Tracker::view),
        });
        Ok(Server {
            state,
            sim,
            tracker,
            recorder,
            shutdown,
        })
    }

    /// Tells sockets to close (they watch `shutdown`) and a scene build in progress to give
    /// up, answering its request.
    pub fn begin_shutdown(&self) {
        self.state.sim.stop_builds();
        self.shutdown.send_replace(true);
    }

    /// Stops the tracker, then the simulation thread (which writes the recording's `end`),
    /// then waits for the recording to be written out (the writer ends once the sim thread
    /// has, so not if the sim thread was left busy).
    pub fn stop(self) {
        self.begin_shutdown();
        if let Some(t) = self.tracker {
            t.stop();
        }
        let ended = self.sim.stop();
        if let Some(r) = self.recorder.filter(|_| ended) {
            r.finish();
        }
    }
}
