//! `pourlab health`: one plain HTTP/1.1 `GET /healthz` over a std socket, so that the Docker
//! image's health check needs no curl. Owns only that request; knows nothing of the server.

use std::io::{Read, Write};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, TcpStream};
use std::time::Duration;

use anyhow::{Context, bail};

/// Long enough for a loaded two-core machine, short enough for Docker's 3 s timeout.
const TIMEOUT: Duration = Duration::from_secs(2);

/// The address to ask: a server bound to every interface is asked on loopback.
pub fn target(bind: SocketAddr) -> SocketAddr {
    let ip = match bind.ip() {
        IpAddr::V4(ip) if ip.is_unspecified() => IpAddr::V4(Ipv4Addr::LOCALHOST),
        IpAddr::V6(ip) if ip.is_unspecified() => IpAddr::V6(Ipv6Addr::LOCALHOST),
        ip => ip,
    };
    SocketAddr::new(ip, bind.port())
}

/// `Ok` when the server at `bind` answers `/healthz` with 200.
pub fn check(bind: SocketAddr) -> anyhow::Result<()> {
    let addr = target(bind);
    let mut stream = TcpStream::connect_timeout(&addr, TIMEOUT)
        .with_context(|| format!("no server at {addr}"))?;
    stream.set_read_timeout(Some(TIMEOUT))?;
    stream.set_write_timeout(Some(TIMEOUT))?;
    write!(
        stream,
        "GET /healthz HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )?;
    let mut reply = Vec::new();
    stream
        .take(64 << 10)
        .read_to_end(&mut reply)
        .with_context(|| format!("{addr} did not answer"))?;
    let reply = String::from_utf8_lossy(&reply);
    let status = reply.lines().next().unwrap_or_default();
    if status.split_whitespace().nth(1) != Some("200") {
        bail!("{addr} answered {status:?}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unspecified_binds_are_asked_on_loopback() {
        let t = target("0.0.0.0:8080".parse().unwrap());
        assert_eq!(t, "127.0.0.1:8080".parse().unwrap());
        let t = target("[::]:9".parse().unwrap());
        assert_eq!(t, "[::1]:9".parse().unwrap());
        let t = target("10.1.2.3:80".parse().unwrap());
        assert_eq!(t, "10.1.2.3:80".parse().unwrap());
    }
}
