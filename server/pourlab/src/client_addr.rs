//! The client's address, for the per-address cap of `seats`: the peer of the connection (the
//! serve loop records it), or, when the peer is a configured proxy (`--trusted-proxies`), the
//! address that proxy wrote last into `X-Forwarded-For`. Anyone else's `X-Forwarded-For` is
//! ignored: it is whatever the client chose to send.

use std::net::{IpAddr, SocketAddr};

use axum::extract::{ConnectInfo, FromRequestParts};
use axum::http::HeaderMap;
use axum::http::request::Parts;

use crate::app_state::AppState;

/// `None` when the request came without a connection (a router called in-process).
pub struct ClientAddr(pub Option<IpAddr>);

impl FromRequestParts<AppState> for ClientAddr {
    type Rejection = std::convert::Infallible;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<ClientAddr, Self::Rejection> {
        let peer = parts
            .extensions
            .get::<ConnectInfo<SocketAddr>>()
            .map(|c| c.0.ip());
        Ok(ClientAddr(peer.map(|peer| {
            client_of(peer, &parts.headers, &state.limits.trusted_proxies)
        })))
    }
}

fn client_of(peer: IpAddr, headers: &HeaderMap, trusted: &[IpAddr]) -> IpAddr {
    if !trusted.contains(&peer) {
        return peer;
    }
    headers
        .get_all("x-forwarded-for")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .next_back()
        .and_then(|a| a.trim().parse().ok())
        .unwrap_or(peer)
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    #[test]
    fn forwarded_for_counts_only_from_a_trusted_proxy() {
        let proxy: IpAddr = "10.0.0.9".parse().unwrap();
        let mut headers = HeaderMap::new();
        headers.append(
            "x-forwarded-for",
            HeaderValue::from_static("1.2.3.4, 5.6.7.8"),
        );
        assert_eq!(client_of(proxy, &headers, &[]), proxy);
        assert_eq!(
            client_of(proxy, &headers, &[proxy]),
            "5.6.7.8".parse::<IpAddr>().unwrap(),
            "the entry the proxy wrote"
        );
        headers.append("x-forwarded-for", HeaderValue::from_static("9.9.9.9"));
        assert_eq!(
            client_of(proxy, &headers, &[proxy]),
            "9.9.9.9".parse::<IpAddr>().unwrap()
        );
        let garbage: HeaderMap = [(
            "x-forwarded-for".parse().unwrap(),
            HeaderValue::from_static("nope"),
        )]
        .into_iter()
        .collect();
        assert_eq!(client_of(proxy, &garbage, &[proxy]), proxy);
    }
}
