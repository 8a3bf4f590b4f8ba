//! The viewer's files (issues 15 and 16): percent-encoded names are found, nothing outside the
//! `--web` folder is served (not through `..`, not through a symbolic link), files go out
//! compressed as the client accepts, hashed assets are cached for good and `index.html` is
//! revalidated (`If-Modified-Since` → 304), and every answer carries the security headers.

use pourlab_e2e::temp::TempDir;
use pourlab_e2e::{Pourlab, http};

/// A built viewer as Vite lays it out, and a secret beside it that must never be served.
struct Site {
    _dir: TempDir,
    web: String,
    bundle: String,
}

fn site() -> Site {
    let dir = TempDir::new("web");
    let web = dir.file("dist");
    std::fs::create_dir_all(web.join("assets")).unwrap();
    std::fs::write(
        web.join("index.html"),
        "<!doctype html><title>viewer</title>",
    )
    .unwrap();
    let bundle: String = (0..2000)
        .map(|i| format!("export const v{i} = {i} * 2;\n"))
        .collect();
    std::fs::write(web.join("assets/index-B3xq9TzA.js"), &bundle).unwrap();
    std::fs::write(web.join("read me.txt"), "spaces and all").unwrap();
    let outside = dir.file("secret");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("key.txt"), "SECRET").unwrap();
    std::os::unix::fs::symlink(outside.join("key.txt"), web.join("key.txt")).unwrap();
    std::os::unix::fs::symlink(&outside, web.join("secret")).unwrap();
    // A link that stays inside the folder is served.
    std::os::unix::fs::symlink(web.join("read me.txt"), web.join("readme.txt")).unwrap();
    Site {
        web: web.to_str().unwrap().to_string(),
        bundle,
        _dir: dir,
    }
}

fn head(server: &Pourlab, path: &str, extra: &str) -> String {
    let host = server.base.trim_start_matches("http://");
    format!("GET {path} HTTP/1.1\r\nHost: {host}\r\n{extra}")
}

#[tokio::test]
async fn only_files_inside_the_folder_are_served_and_names_are_decoded() {
    let site = site();
    let server = Pourlab::start(&["--web", &site.web]);
    let r = server.get("/read%20me.txt").await;
    assert_eq!((r.status, r.body.as_str()), (200, "spaces and all"));
    assert_eq!(server.get("/readme.txt").await.status, 200);
    for path in [
        "/key.txt",
        "/secret/key.txt",
        "/secret/",
        "/%2e%2e/secret/key.txt",
        "/assets/../../secret/key.txt",
    ] {
        let r = server.get(path).await;
        assert_eq!(r.status, 404, "{path}: {}", r.body);
        assert!(!r.body.contains("SECRET"), "{path}");
        assert_eq!(r.error_kind(), "not_found", "{path}");
    }
}

#[tokio::test]
async fn files_go_out_compressed_as_the_client_accepts() {
    let site = site();
    let server = Pourlab::start(&["--web", &site.web]);
    let path = "/assets/index-B3xq9TzA.js";
    let plain = server.get(path).await;
    assert_eq!(plain.body, site.bundle);
    assert_eq!(plain.header("content-encoding"), None);
    for (accept, sent) in [("br", "br"), ("gzip", "gzip"), ("gzip, deflate, br", "br")] {
        let raw = http::exchange_raw(
            &server.base,
            &head(&server, path, &format!("Accept-Encoding: {accept}\r\n")),
        )
        .await;
        let text = String::from_utf8_lossy(&raw).to_ascii_lowercase();
        let (headers, _) = text.split_once("\r\n\r\n").unwrap();
        assert!(
            headers.contains(&format!("content-encoding: {sent}")),
            "{accept}: {headers}"
        );
        assert!(headers.contains("vary: accept-encoding"), "{headers}");
        assert!(
            raw.len() < site.bundle.len() / 4,
            "{accept}: {} bytes sent for {}",
            raw.len(),
            site.bundle.len()
        );
    }
}

#[tokio::test]
async fn hashed_assets_are_immutable_and_the_page_is_revalidated() {
    let site = site();
    let server = Pourlab::start(&["--web", &site.web]);
    let asset = server.get("/assets/index-B3xq9TzA.js").await;
    let cache = asset.header("cache-control").unwrap_or_default();
    assert!(
        cache.contains("immutable") && cache.contains("max-age=31536000"),
        "{cache}"
    );

    let page = server.get("/").await;
    assert_eq!(page.status, 200);
    assert!(page.body.contains("viewer"), "{}", page.body);
    assert_eq!(page.header("cache-control"), Some("no-cache"));
    let modified = page
        .header("last-modified")
        .expect("Last-Modified")
        .to_string();
    let again = http::exchange(
        &server.base,
        &head(&server, "/", &format!("If-Modified-Since: {modified}\r\n")),
        b"",
    )
    .await;
    assert_eq!(again.status, 304, "{:?}", again.headers);
    assert_eq!(again.body, "");
    let old = http::exchange(
        &server.base,
        &head(
            &server,
            "/index.html",
            "If-Modified-Since: Mon, 01 Jan 2001 00:00:00 GMT\r\n",
        ),
        b"",
    )
    .await;
    assert_eq!(old.status, 200);
}

#[tokio::test]
async fn every_answer_carries_the_security_headers() {
    let site = site();
    let server = Pourlab::start(&["--web", &site.web]);
    for path in ["/", "/assets/index-B3xq9TzA.js", "/api/state", "/nowhere"] {
        let r = server.get(path).await;
        assert_eq!(r.header("referrer-policy"), Some("no-referrer"), "{path}");
        assert_eq!(
            r.header("x-content-type-options"),
            Some("nosniff"),
            "{path}"
        );
        let csp = r.header("content-security-policy").unwrap_or_default();
        assert!(csp.contains("frame-ancestors 'none'"), "{path}: {csp}");
    }
    let unbuilt = Pourlab::start(&[]);
    let r = unbuilt.get("/").await;
    assert!(r.body.contains("has not been built"), "{}", r.body);
    assert_eq!(r.header("referrer-policy"), Some("no-referrer"));
}
