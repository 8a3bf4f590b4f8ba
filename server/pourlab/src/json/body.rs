//! The HTTP side of reading JSON: an axum extractor for request bodies declared
//! `application/json`, with a size limit and a time limit, and how a parse error answers
//! (400 malformed, 422 invalid).

use std::time::Duration;

use axum::extract::{FromRequest, Request};
use axum::http::{HeaderMap, header};
use serde::de::DeserializeOwned;

use super::{ParseError, from_json};
use crate::errors::ApiError;

/// Most request bodies: a path of 1000 keyframes is ~150 kB.
pub const BODY_LIMIT: usize = 1 << 20;

impl From<ParseError> for ApiError {
    fn from(error: ParseError) -> ApiError {
        match error {
            ParseError::Syntax(m) => ApiError::MalformedJson(m),
            ParseError::Invalid(m) => ApiError::Invalid(m),
        }
    }
}

/// How long a body may take to arrive; the router sets it from the settings (request extension).
#[derive(Clone, Copy, Debug)]
pub struct BodyTimeout(pub Duration);

/// Without the router's: the default of the settings.
const DEFAULT_BODY_TIMEOUT: Duration = Duration::from_secs(30);

/// `application/json`, with or without parameters (`; charset=utf-8`). Requiring it keeps
/// other sites' forms and `text/plain` posts (which need no preflight) out.
pub fn declares_json(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|v| v.trim().eq_ignore_ascii_case("application/json"))
}

/// A JSON body read with a size limit; errors name the field (`keyframes[3].t: ...`).
pub struct JsonBody<T, const LIMIT: usize = BODY_LIMIT>(pub T);

impl<S: Send + Sync, T: DeserializeOwned, const LIMIT: usize> FromRequest<S>
    for JsonBody<T, LIMIT>
{
    type Rejection = ApiError;

    async fn from_request(req: Request, _: &S) -> Result<Self, ApiError> {
        let declared = req
            .headers()
            .get(header::CONTENT_LENGTH)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.parse::<usize>().ok());
        if !declares_json(req.headers()) {
            return Err(ApiError::UnsupportedMediaType);
        }
        if declared.is_some_and(|n| n > LIMIT) {
            return Err(ApiError::TooLarge { limit: LIMIT });
        }
        let timeout = req
            .extensions()
            .get::<BodyTimeout>()
            .map_or(DEFAULT_BODY_TIMEOUT, |t| t.0);
        // With the length checked, a body that still fails to buffer went over the limit
        // while streaming (chunked) or broke off; either way it is not read.
        let bytes = tokio::time::timeout(timeout, axum::body::to_bytes(req.into_body(), LIMIT))
            .await
            .map_err(|_| ApiError::Timeout)?
            .map_err(|_| ApiError::TooLarge { limit: LIMIT })?;
        Ok(JsonBody(from_json(&bytes)?))
    }
}
