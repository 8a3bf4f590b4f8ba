//! Who may ask at all: the `Host` allow-list (against DNS rebinding) on every request, and the
//! `Origin` check on the WebSocket upgrade and on every request that changes something (against
//! other sites' pages). Owns only these two header checks, as one middleware; the token is
//! `auth`'s, the seats `ws`'s. docs/security.md says why each exists.

use axum::extract::{Request, State};
use axum::http::{HeaderMap, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::app_state::AppState;
use crate::config::Limits;
use crate::errors::ApiError;

/// Host names a server on a loopback address answers to when no `--allowed-hosts` is given.
pub const LOOPBACK_HOSTS: [&str; 3] = ["localhost", "127.0.0.1", "::1"];

/// Middleware: refuses an unknown `Host`, then a foreign `Origin` where it matters.
pub async fn check_host_and_origin(
    State(state): State<AppState>,
    request: Request,
    next: Next,
) -> Response {
    let headers = request.headers();
    if let Err(e) = check_host(&state.limits, headers) {
        return e.into_response();
    }
    let changes_something = !matches!(
        *request.method(),
        Method::GET | Method::HEAD | Method::OPTIONS
    );
    if (changes_something || request.uri().path() == "/ws")
        && let Err(e) = check_origin(&state.limits, headers)
    {
        return e.into_response();
    }
    next.run(request).await
}

fn check_host(limits: &Limits, headers: &HeaderMap) -> Result<(), ApiError> {
    let (Some(allowed), Some(host)) = (&limits.allowed_hosts, headers.get(header::HOST)) else {
        return Ok(());
    };
    let host = host.to_str().unwrap_or_default();
    let name = host_name(host);
    if allowed
        .iter()
        .any(|a| host_name(a).eq_ignore_ascii_case(name))
    {
        Ok(())
    } else {
        Err(ApiError::UnknownHost(host.to_string()))
    }
}

/// A request without `Origin` (curl, a script, the tracker bridge) passes; a browser's passes
/// when it is this server's own origin (the same `Host`) or an allowed one.
fn check_origin(limits: &Limits, headers: &HeaderMap) -> Result<(), ApiError> {
    let Some(origin) = headers.get(header::ORIGIN) else {
        return Ok(());
    };
    let origin = origin.to_str().unwrap_or("(not text)");
    let authority = origin.split_once("://").map(|(_, a)| a);
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
    let same_site = authority.is_some_and(|a| host.is_some_and(|h| a.eq_ignore_ascii_case(h)));
    let allowed = limits
        .allowed_origins
        .iter()
        .any(|o| o.trim_end_matches('/').eq_ignore_ascii_case(origin));
    if same_site || allowed {
        Ok(())
    } else {
        Err(ApiError::ForeignOrigin(origin.to_string()))
    }
}

/// `example.org:8080` → `example.org`, `[::1]:80` → `::1`.
fn host_name(authority: &str) -> &str {
    let authority = authority.trim();
    if let Some(rest) = authority.strip_prefix('[') {
        return rest.split(']').next().unwrap_or(rest);
    }
    match authority.rsplit_once(':') {
        // A bare IPv6 address (a setting `::1`) has several colons and no port.
        Some((name, port)) if !name.contains(':') && port.bytes().all(|b| b.is_ascii_digit()) => {
            name
        }
        _ => authority,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    fn headers(pairs: &[(header::HeaderName, &str)]) -> HeaderMap {
        pairs
            .iter()
            .map(|(k, v)| (k.clone(), HeaderValue::from_str(v).unwrap()))
            .collect()
    }

    #[test]
    fn host_names_lose_their_port_and_brackets() {
        assert_eq!(host_name("example.org:8080"), "example.org");
        assert_eq!(host_name("example.org"), "example.org");
        assert_eq!(host_name("[::1]:80"), "::1");
        assert_eq!(host_name("::1"), "::1");
        assert_eq!(host_name("127.0.0.1:9"), "127.0.0.1");
    }

    #[test]
    fn hosts_are_checked_only_against_a_list() {
        let any = Limits::default();
        let h = headers(&[(header::HOST, "evil.example:80")]);
        assert!(check_host(&any, &h).is_ok());
        let loopback = Limits {
            allowed_hosts: Some(LOOPBACK_HOSTS.map(String::from).to_vec()),
            ..Limits::default()
        };
        assert!(check_host(&loopback, &h).is_err());
        for ok in ["localhost:8080", "127.0.0.1:1", "[::1]:2", "LocalHost"] {
            assert!(
                check_host(&loopback, &headers(&[(header::HOST, ok)])).is_ok(),
                "{ok}"
            );
        }
    }

    #[test]
    fn origins_pass_when_absent_same_or_allowed() {
        let limits = Limits {
            allowed_origins: vec!["https://school.example/".into()],
            ..Limits::default()
        };
        let host = (header::HOST, "127.0.0.1:8080");
        assert!(check_origin(&limits, &headers(std::slice::from_ref(&host))).is_ok());
        let same = headers(&[host.clone(), (header::ORIGIN, "http://127.0.0.1:8080")]);
        assert!(check_origin(&limits, &same).is_ok());
        let allowed = headers(&[host.clone(), (header::ORIGIN, "https://school.example")]);
        assert!(check_origin(&limits, &allowed).is_ok());
        for foreign in ["http://evil.example", "null", "http://127.0.0.1:8081"] {
            let h = headers(&[host.clone(), (header::ORIGIN, foreign)]);
            assert!(check_origin(&limits, &h).is_err(), "{foreign}");
        }
    }
}
