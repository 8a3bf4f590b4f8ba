//! The one error type of the HTTP API, answered as `{"error": kind, "message": text}`.
//! Owns the mapping from every refusal (bad input, unknown id, busy world) to a status code;
//! bad input is answered here, never logged as a server fault.

use axum::Json;
use axum::extract::Request;
use axum::http::{StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::sim::SimError;

/// The body of every error response.
#[derive(Debug, Serialize, ToSchema)]
pub struct ErrorBody {
    /// A stable machine-readable kind, e.g. `not_found`, `invalid`.
    pub error: &'static str,
    /// What is wrong, naming the field where there is one.
    pub message: String,
}

#[derive(Debug)]
pub enum ApiError {
    /// No or wrong `Authorization: Bearer TOKEN` on a request that changes the world.
    Unauthorized,
    NotFound(String),
    /// The body is not JSON at all (syntax, truncation, wrong content).
    MalformedJson(String),
    /// JSON of the wrong shape or a value out of range; the message names the field.
    Invalid(String),
    TooLarge {
        limit: usize,
    },
    /// The request is valid but the world's state refuses it (fixed container, held, running).
    Conflict(String),
    /// The simulation's input queue is full: try again.
    Busy,
    /// Another scene is being built (one at a time): try again when it is done.
    Building,
    /// The simulation thread has stopped (shutting down).
    Unavailable,
    /// A replay is being shown: nothing may change the world.
    ReadOnly,
    /// A file the request had to write could not be written (the change was not made).
    Storage(String),
    /// A body that is not declared `application/json`.
    UnsupportedMediaType,
    /// The body did not arrive within the body timeout.
    Timeout,
    /// The `Origin` of a request that changes something (or opens the WebSocket) is another
    /// site's (docs/security.md).
    ForeignOrigin(String),
    /// The `Host` is not one this server answers to (DNS rebinding).
    UnknownHost(String),
}

impl ApiError {
    fn parts(&self) -> (StatusCode, &'static str, String) {
        match self {
            ApiError::Unauthorized => (
                StatusCode::UNAUTHORIZED,
                "unauthorized",
                "this request changes the world: send `Authorization: Bearer TOKEN` with the \
                 token printed at start-up"
                    .into(),
            ),
            ApiError::NotFound(m) => (StatusCode::NOT_FOUND, "not_found", m.clone()),
            ApiError::MalformedJson(m) => (StatusCode::BAD_REQUEST, "malformed_json", m.clone()),
            ApiError::Invalid(m) => (StatusCode::UNPROCESSABLE_ENTITY, "invalid", m.clone()),
            ApiError::TooLarge { limit } => (
                StatusCode::PAYLOAD_TOO_LARGE,
                "too_large",
                format!("the body is over the limit of {limit} bytes"),
            ),
            ApiError::Conflict(m) => (StatusCode::CONFLICT, "conflict", m.clone()),
            ApiError::Busy => (
                StatusCode::SERVICE_UNAVAILABLE,
                "busy",
                "the simulation's input queue is full; try again".into(),
            ),
            ApiError::Building => (
                StatusCode::SERVICE_UNAVAILABLE,
                "busy",
                "another scene is being built (one at a time); try again when it is done".into(),
            ),
            ApiError::Unavailable => (
                StatusCode::SERVICE_UNAVAILABLE,
                "unavailable",
                "the simulation has stopped".into(),
            ),
            ApiError::ReadOnly => (
                StatusCode::FORBIDDEN,
                "read_only",
                "this server replays a recording: it can be watched, not changed".into(),
            ),
            ApiError::Storage(m) => (StatusCode::INTERNAL_SERVER_ERROR, "storage", m.clone()),
            ApiError::UnsupportedMediaType => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported_media_type",
                "send the body as `Content-Type: application/json`".into(),
            ),
            ApiError::Timeout => (
                StatusCode::REQUEST_TIMEOUT,
                "timeout",
                "the body did not arrive in time".into(),
            ),
            ApiError::ForeignOrigin(origin) => (
                StatusCode::FORBIDDEN,
                "foreign_origin",
                format!(
                    "requests from {origin} may not change this server (see --allowed-origins)"
                ),
            ),
            ApiError::UnknownHost(host) => (
                StatusCode::FORBIDDEN,
                "unknown_host",
                format!("this server does not answer to the host {host:?} (see --allowed-hosts)"),
            ),
        }
    }
}

impl ApiError {
    /// The kind and message of the JSON body (also used for WebSocket errors).
    pub fn kind_and_message(self) -> (&'static str, String) {
        let (_, kind, message) = self.parts();
        (kind, message)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let (status, error, message) = self.parts();
        let body = Json(ErrorBody { error, message });
        match self {
            // A build within the budget takes about a second; the queue drains every step.
            ApiError::Busy | ApiError::Building => {
                (status, [(header::RETRY_AFTER, "1")], body).into_response()
            }
            _ => (status, body).into_response(),
        }
    }
}

impl From<SimError> for ApiError {
    fn from(e: SimError) -> ApiError {
        match e {
            SimError::UnknownContainer(_) | SimError::UnknownSource(_) => {
                ApiError::NotFound(e.to_string())
            }
            SimError::Fixed(_)
            | SimError::Held { .. }
            | SimError::Tracked { .. }
            | SimError::NotHeld(_)
            | SimError::NotPaused => ApiError::Conflict(e.to_string()),
            SimError::Invalid(m) => ApiError::Invalid(m),
            SimError::Busy => ApiError::Busy,
            SimError::Building => ApiError::Building,
            SimError::Stopped => ApiError::Unavailable,
        }
    }
}

/// Largest plain-text refusal read back to be answered as JSON (axum's are a line or two).
const PLAIN_ERROR_LIMIT: usize = 4096;

/// Middleware: the refusals axum and its extractors answer in plain text (a query string or
/// path parameter that does not parse, a missing upgrade header, a wrong method) are answered
/// in the JSON shape of every other error, with the same status, headers and text.
pub async fn plain_errors_as_json(request: Request, next: Next) -> Response {
    let response = next.run(request).await;
    let status = response.status();
    let is_json = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(b"application/json"));
    if !(status.is_client_error() || status.is_server_error()) || is_json {
        return response;
    }
    let (mut parts, body) = response.into_parts();
    let text = axum::body::to_bytes(body, PLAIN_ERROR_LIMIT)
        .await
        .map(|b| String::from_utf8_lossy(&b).trim().to_string())
        .unwrap_or_default();
    let message = if text.is_empty() {
        status.canonical_reason().unwrap_or("refused").to_string()
    } else {
        text
    };
    let error = match status {
        StatusCode::NOT_FOUND => "not_found",
        StatusCode::METHOD_NOT_ALLOWED => "method_not_allowed",
        StatusCode::UNSUPPORTED_MEDIA_TYPE => "unsupported_media_type",
        StatusCode::UNPROCESSABLE_ENTITY => "invalid",
        s if s.is_server_error() => "internal",
        _ => "bad_request",
    };
    let json = Json(ErrorBody { error, message }).into_response();
    parts.headers.remove(header::CONTENT_LENGTH);
    parts.headers.extend(json.headers().clone());
    Response::from_parts(parts, json.into_body())
}
