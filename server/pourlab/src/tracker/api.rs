//! `GET /api/tracker` (open) and the calibration routes (`PUT` and the capture need the
//! token). Owns their JSON and validation; changes the calibration in use and its file, never
//! the world (the next sample simply lands elsewhere). The calibration can be read and set
//! without a tracker attached (to prepare one); the capture needs a streaming tracker (or a
//! sample younger than [`CAPTURE_MAX_AGE`]).

use std::time::{Duration, Instant};

use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use axum::http::HeaderMap;
use glam::DVec3;
use isotrak::driver::State as DriverState;
use serde::{Deserialize, Serialize};
use std::sync::atomic::Ordering::Relaxed;
use utoipa::ToSchema;

use super::calibration::{Calibration, CalibrationJson, RawPose};
use super::{LastSample, TrackerView};
use crate::app_state::AppState;
use crate::auth::Controller;
use crate::errors::{ApiError, ErrorBody};
use crate::json::{self, JsonBody};
use crate::sim::SimInput;
use crate::snapshot::PoseOut;

/// `{"enabled": false}` without `--tracker`; otherwise `enabled` and every field of
/// `TrackerDetail`.
#[derive(Debug, Serialize, ToSchema)]
pub struct TrackerJson {
    pub enabled: bool,
    // A flattened `Option` documents as "null or TrackerDetail", which no object is.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Object)]
    pub tracker: Option<TrackerDetail>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct TrackerDetail {
    pub port: String,
    /// `disconnected`, `initialising`, `streaming` or `error`.
    pub state: &'static str,
    /// Why, when `state` is `error`.
    pub reason: Option<String>,
    /// Seconds since `state` last changed.
    pub state_for_s: f64,
    /// Records per second over the last second.
    pub rate_hz: f64,
    pub counts: CountsJson,
    /// From the driver's read of a record to the first world step moving towards it.
    pub latency_us: LatencyJson,
    pub bindings: Vec<BindingJson>,
    /// The last sample of each station that sent one.
    pub last_samples: Vec<SampleJson>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct CountsJson {
    /// Records decoded by the driver.
    pub records: u64,
    pub garbage_bytes: u64,
    pub bad_records: u64,
    pub reconnects: u64,
    /// Dropped by the driver because its channel to the server was full.
    pub dropped_by_driver: u64,
    /// Dropped because the world's input queue was full.
    pub dropped_busy: u64,
    /// Dropped because the driver was not streaming when the bridge took them.
    pub dropped_not_streaming: u64,
    /// Applied to the world.
    pub applied: u64,
    /// For a container the scene lacks, cannot move, or that follows another station.
    pub unbound: u64,
    /// Dropped because the calibrated target was not a finite pose.
    pub not_finite: u64,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct LatencyJson {
    pub mean: f64,
    pub max: f64,
    /// Samples measured: the newest sample before each step (`/metrics` has the histogram).
    pub steps_measured: u64,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct BindingJson {
    pub station: u8,
    /// Null: the scene's first movable container.
    pub container: Option<String>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct SampleJson {
    pub station: u8,
    /// Seconds since it was read.
    pub age_s: f64,
    /// As the tracker reports it: metres in the source frame, quaternion `[x, y, z, w]`.
    pub raw: PoseOut,
    /// After the calibration: the container's target pose.
    pub world: PoseOut,
}

fn pose_out(position: DVec3, orientation: glam::DQuat) -> PoseOut {
    PoseOut {
        position: position.to_array(),
        orientation: orientation.to_array(),
    }
}

fn state_name(state: &DriverState) -> &'static str {
    match state {
        DriverState::Disconnected => "disconnected",
        DriverState::Initialising => "initialising",
        DriverState::Streaming => "streaming",
        DriverState::Error(_) => "error",
    }
}

fn detail(view: &TrackerView, state: &AppState) -> TrackerDetail {
    let st = view.status.get();
    let name = state_name(&st.state);
    let reason = match &st.state {
        DriverState::Error(e) => Some(e.to_string()),
        _ => None,
    };
    let m = &state.metrics;
    let applied = m.tracker_samples_applied_total.load(Relaxed);
    let (mean_s, max_s) = m.tracker_latency.mean_and_max_s();
    let now = Instant::now();
    let last_samples = (1..=2u8)
        .filter_map(|station| {
            view.last(station).map(|s: LastSample| SampleJson {
                station,
                age_s: (now - s.received).as_secs_f64(),
                raw: pose_out(s.raw.position, s.raw.orientation),
                world: pose_out(s.world.position, s.world.orientation),
            })
        })
        .collect();
    TrackerDetail {
        port: view.port.clone(),
        state: name,
        reason,
        state_for_s: (now - st.since).as_secs_f64(),
        rate_hz: st.rate_hz,
        counts: CountsJson {
            records: st.records,
            garbage_bytes: st.garbage_bytes,
            bad_records: st.bad_records,
            reconnects: st.reconnects,
            dropped_by_driver: st.dropped,
            dropped_busy: view.dropped_busy.load(Relaxed),
            dropped_not_streaming: view.dropped_not_streaming.load(Relaxed),
            applied,
            unbound: m.tracker_samples_unbound_total.load(Relaxed),
            not_finite: m.tracker_samples_not_finite_total.load(Relaxed),
        },
        latency_us: LatencyJson {
            mean: mean_s * 1e6,
            max: max_s * 1e6,
            steps_measured: m.tracker_latency.count(),
        },
        bindings: view
            .bindings
            .iter()
            .map(|b| BindingJson {
                station: b.station,
                container: b.container.clone(),
            })
            .collect(),
        last_samples,
    }
}

/// The tracker's driver state, rate, counts, latency and last samples.
#[utoipa::path(get, path = "/api/tracker", tag = "tracker",
    responses((status = 200, body = TrackerJson)))]
pub async fn get_tracker(State(state): State<AppState>) -> Json<TrackerJson> {
    Json(TrackerJson {
        enabled: state.tracker.is_some(),
        tracker: state.tracker.as_ref().map(|v| detail(v, &state)),
    })
}

/// The calibration in use (the default until one is set or captured).
#[utoipa::path(get, path = "/api/tracker/calibration", tag = "tracker",
    responses((status = 200, body = CalibrationJson)))]
pub async fn get_calibration(State(state): State<AppState>) -> Json<CalibrationJson> {
    Json(state.calibration.get().to_json())
}

/// Saves `calibration` to the file, then puts it in use.
async fn install(state: &AppState, calibration: Calibration) -> Result<(), ApiError> {
    let store = &state.calibration;
    store.install(calibration).await.map_err(|e| {
        ApiError::Storage(format!(
            "cannot save the calibration to {}: {e}",
            store.file().display()
        ))
    })?;
    tracing::info!(file = %store.file().display(), "calibration saved");
    Ok(())
}

/// Replaces the calibration and saves it.
#[utoipa::path(put, path = "/api/tracker/calibration", tag = "tracker", request_body = CalibrationJson,
    security(("token" = [])),
    responses((status = 200, body = CalibrationJson), (status = 400, body = ErrorBody),
        (status = 401, body = ErrorBody), (status = 413, body = ErrorBody), (status = 415, body = ErrorBody),
        (status = 422, body = ErrorBody), (status = 500, body = ErrorBody)))]
pub async fn put_calibration(
    State(state): State<AppState>,
    _: Controller,
    JsonBody(json): JsonBody<CalibrationJson>,
) -> Result<Json<CalibrationJson>, ApiError> {
    let calibration = Calibration::from_json(&json).map_err(ApiError::Invalid)?;
    install(&state, calibration).await?;
    Ok(Json(calibration.to_json()))
}

/// The capture's optional body.
#[derive(Debug, Default, Deserialize, Serialize, ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CaptureBody {
    /// Which receiver is upright now (default 1).
    pub station: Option<u8>,
    /// Where it is in the world (m); default: where its container is now.
    #[schema(min_items = 3, max_items = 3)]
    pub position: Option<[f64; 3]>,
}

/// Unless the driver streams, the capture refuses a sample older than this: it would
/// calibrate against where the receiver was, not where it is.
pub const CAPTURE_MAX_AGE: Duration = Duration::from_secs(1);

/// "This is upright, here": from the station's last sample, tilts the calibration so the
/// receiver's container is upright and moves it so the container is at `position`. Saved.
#[utoipa::path(post, path = "/api/tracker/calibration/capture", tag = "tracker",
    request_body(content = Option<CaptureBody>, description = "optional; an empty body takes the defaults"),
    security(("token" = [])),
    responses((status = 200, body = CalibrationJson), (status = 400, body = ErrorBody),
        (status = 401, body = ErrorBody), (status = 409, body = ErrorBody), (status = 415, body = ErrorBody),
        (status = 422, body = ErrorBody), (status = 500, body = ErrorBody)))]
pub async fn capture(
    State(state): State<AppState>,
    _: Controller,
    headers: HeaderMap,
    body: Bytes,
) -> Result<Json<CalibrationJson>, ApiError> {
    let empty = body.iter().all(u8::is_ascii_whitespace);
    if !empty && !json::body::declares_json(&headers) {
        return Err(ApiError::UnsupportedMediaType);
    }
    let Some(view) = state.tracker.clone() else {
        return Err(ApiError::Conflict(
            "no tracker to capture from: start the server with --tracker PATH".into(),
        ));
    };
    let body: CaptureBody = if empty {
        CaptureBody::default()
    } else {
        json::from_json(&body)?
    };
    let station = body.station.unwrap_or(1);
    if !(1..=2).contains(&station) {
        return Err(ApiError::Invalid(format!(
            "station: must be 1 or 2 (got {station})"
        )));
    }
    let here = match body.position {
        Some(p) if p.iter().all(|v| v.is_finite()) => DVec3::from_array(p),
        Some(_) => {
            return Err(ApiError::Invalid(
                "position: every component must be finite".into(),
            ));
        }
        None => bound_position(&state, &view, station).await?,
    };
    let Some(last) = view.last(station) else {
        return Err(ApiError::Conflict(format!(
            "no sample from station {station} yet: the tracker must stream first"
        )));
    };
    let age = last.received.elapsed();
    let driver = view.status.get().state;
    if !matches!(driver, DriverState::Streaming) && age > CAPTURE_MAX_AGE {
        return Err(ApiError::Conflict(format!(
            "station {station}'s last sample is {:.1} s old and the tracker is not streaming \
             ({}): capture while it streams",
            age.as_secs_f64(),
            state_name(&driver)
        )));
    }
    let raw: RawPose = last.raw;
    let calibration = state.calibration.get().capture(&raw, here);
    // A far `position` gives a far offset: refuse what `PUT` (and the next start's load of
    // the file) would refuse.
    Calibration::from_json(&calibration.to_json()).map_err(|e| {
        ApiError::Invalid(format!(
            "position: the captured calibration is out of bounds ({e})"
        ))
    })?;
    install(&state, calibration).await?;
    Ok(Json(calibration.to_json()))
}

/// Where the container bound to `station` is now.
async fn bound_position(
    state: &AppState,
    view: &TrackerView,
    station: u8,
) -> Result<DVec3, ApiError> {
    let binding = view.bindings.iter().find(|b| b.station == station);
    let Some(binding) = binding else {
        return Err(ApiError::Invalid(format!(
            "station {station} is not bound to a container: give a position"
        )));
    };
    let world = state.sim.ask(|reply| SimInput::State { reply }).await?;
    let container = match &binding.container {
        Some(id) => world.containers.iter().find(|c| &c.id == id),
        None => world.containers.iter().find(|c| c.movable),
    };
    container
        .map(|c| DVec3::from_array(c.pose.position))
        .ok_or_else(|| {
            ApiError::Conflict(format!(
                "the scene has no container for station {station}: give a position"
            ))
        })
}
