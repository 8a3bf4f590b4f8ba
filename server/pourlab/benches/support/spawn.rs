//! Starting the release `pourlab serve` for a bench: on a free loopback port, its address read
//! from the start-up line. Shared by the load and soak benches; each passes its own arguments.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

/// `pourlab serve --bind 127.0.0.1:0 ARGS`, quiet; the child and its `host:port`.
pub fn spawn_pourlab(args: &[&str]) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pourlab"))
        .args(["serve", "--bind", "127.0.0.1:0"])
        .args(args)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .spawn()
        .expect("starting pourlab");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let addr = line
        .split("http://")
        .nth(1)
        .expect("start-up line")
        .split('/')
        .next()
        .unwrap()
        .to_string();
    (child, addr)
}
