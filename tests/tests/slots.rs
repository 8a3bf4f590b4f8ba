//! WebSocket seats (issue 16): observers filling every seat cannot lock the controller out (the
//! token is checked before the count, and controllers have slots of their own); one address
//! gets at most its share of the observers' seats; `X-Forwarded-For` names the address only
//! when it comes from a configured proxy.

use pourlab_e2e::Pourlab;
use pourlab_e2e::client::{self, Socket, closed, hello};
use tokio::net::TcpSocket;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::{HeaderName, HeaderValue};

/// A WebSocket from `local` (any 127.x address is this machine), with these extra headers.
async fn connect_from(url: &str, local: &str, headers: &[(&str, &str)]) -> Socket {
    let mut request = url.into_client_request().unwrap();
    for (k, v) in headers {
        request.headers_mut().insert(
            HeaderName::from_bytes(k.as_bytes()).unwrap(),
            HeaderValue::from_str(v).unwrap(),
        );
    }
    let server = url
        .trim_start_matches("ws://")
        .split('/')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let socket = TcpSocket::new_v4().unwrap();
    socket.bind(format!("{local}:0").parse().unwrap()).unwrap();
    let tcp = socket.connect(server).await.unwrap();
    let stream =
        tokio_tungstenite::client_async(request, tokio_tungstenite::MaybeTlsStream::Plain(tcp))
            .await
            .unwrap()
            .0;
    Socket::new(stream)
}

/// The close reason when the server refuses the seat.
async fn refused(ws: &mut Socket) -> String {
    let (code, reason) = closed(ws).await;
    assert_eq!(code, 1008, "{reason}");
    reason
}

#[tokio::test]
async fn observers_filling_every_seat_leave_the_controller_its_slot() {
    let server = Pourlab::start(&["--max-clients", "4", "--max-controllers", "2"]);
    let token = server.token.clone().unwrap();
    let mut observers = Vec::new();
    for _ in 0..4 {
        let mut ws = client::connect(&server.ws_url(None)).await;
        assert_eq!(hello(&mut ws).await["role"], "observer");
        observers.push(ws);
    }
    let mut fifth = client::connect(&server.ws_url(None)).await;
    assert!(refused(&mut fifth).await.contains("server full: 4 clients"));

    let mut controllers = Vec::new();
    for _ in 0..2 {
        let mut ws = client::connect(&server.ws_url(Some(&token))).await;
        assert_eq!(hello(&mut ws).await["role"], "controller");
        controllers.push(ws);
    }
    let mut third = client::connect(&server.ws_url(Some(&token))).await;
    assert!(
        refused(&mut third)
            .await
            .contains("no controller slot free")
    );
    // A wrong token is refused before any seat is counted.
    let wrong = tokio_tungstenite::connect_async(server.ws_url(Some("wrong"))).await;
    assert!(
        matches!(&wrong, Err(tokio_tungstenite::tungstenite::Error::Http(r)) if r.status() == 401),
        "{wrong:?}"
    );
}

#[tokio::test]
async fn one_address_gets_at_most_its_share() {
    let server = Pourlab::start(&["--max-clients-per-address", "2"]);
    let url = server.ws_url(None);
    let mut kept = Vec::new();
    for _ in 0..2 {
        let mut ws = connect_from(&url, "127.0.0.1", &[]).await;
        hello(&mut ws).await;
        kept.push(ws);
    }
    let mut third = connect_from(&url, "127.0.0.1", &[]).await;
    assert!(refused(&mut third).await.contains("one address: 2"));
    // Anything it claims in X-Forwarded-For is ignored: no proxy is configured.
    let mut claims = connect_from(&url, "127.0.0.1", &[("x-forwarded-for", "192.0.2.7")]).await;
    assert!(refused(&mut claims).await.contains("one address"));
    let mut elsewhere = connect_from(&url, "127.0.0.2", &[]).await;
    assert_eq!(hello(&mut elsewhere).await["role"], "observer");
    // The controller is not counted against its address.
    let mut controller =
        connect_from(&server.ws_url(server.token.as_deref()), "127.0.0.1", &[]).await;
    assert_eq!(hello(&mut controller).await["role"], "controller");
}

#[tokio::test]
async fn behind_a_trusted_proxy_the_forwarded_address_counts() {
    let server = Pourlab::start(&[
        "--max-clients-per-address",
        "1",
        "--trusted-proxies",
        "127.0.0.1",
    ]);
    let url = server.ws_url(None);
    let mut a = connect_from(&url, "127.0.0.1", &[("x-forwarded-for", "192.0.2.1")]).await;
    hello(&mut a).await;
    let mut b = connect_from(
        &url,
        "127.0.0.1",
        &[("x-forwarded-for", "203.0.113.5, 192.0.2.2")],
    )
    .await;
    hello(&mut b).await;
    let mut again = connect_from(&url, "127.0.0.1", &[("x-forwarded-for", "192.0.2.1")]).await;
    assert!(refused(&mut again).await.contains("one address"));
}
