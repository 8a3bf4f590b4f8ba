//! The server under soak: started from the release binary, and read from outside (its
//! `/metrics`, `/api/scene`, and /proc).

use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::Child;

use crate::clients::TOKEN;
use crate::spawn::spawn_pourlab;

pub fn start_server(max_clients: usize) -> (Child, String) {
    let max_clients = max_clients.to_string();
    spawn_pourlab(&[
        "--token",
        TOKEN,
        "--max-clients",
        &max_clients,
        "--web",
        "/nonexistent",
    ])
}

pub fn http_get(addr: &str, path: &str) -> String {
    let mut s = TcpStream::connect(addr).expect("connect");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut response = String::new();
    s.read_to_string(&mut response).unwrap();
    response
}

pub fn metric(addr: &str, name: &str) -> f64 {
    http_get(addr, "/metrics")
        .lines()
        .find_map(|l| l.strip_prefix(name).and_then(|v| v.strip_prefix(' ')))
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

pub fn rss_mib(pid: u32) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("/proc/PID/status");
    let kib: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("VmRSS");
    kib / 1024.0
}

/// The server's CPU time so far (s): utime + stime of /proc/PID/stat, in clock ticks of 10 ms
/// (USER_HZ is 100 on Linux whatever the kernel's tick).
pub fn cpu_s(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("/proc/PID/stat");
    // Fields after the command name (which may hold spaces) start at state (field 3).
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap();
    ticks as f64 / 100.0
}

/// The machine's one-minute load average: the soak shares its two cores with whatever else runs.
pub fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN)
}

/// The movable containers' ids and positions, from `GET /api/scene`.
pub fn movable(addr: &str) -> Vec<(String, [f64; 3])> {
    let response = http_get(addr, "/api/scene");
    let body = response.split("\r\n\r\n").nth(1).expect("a body");
    let scene: serde_json::Value = serde_json::from_str(body).expect("scene JSON");
    scene["containers"]
        .as_array()
        .expect("containers")
        .iter()
        .filter(|c| c["movable"] == true)
        .map(|c| {
            let p = &c["pose"]["position"];
            let at = |i: usize| p[i].as_f64().unwrap_or(0.0);
            (c["id"].as_str().unwrap().to_string(), [at(0), at(1), at(2)])
        })
        .collect()
}
