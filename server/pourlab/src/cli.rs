//! The command line (clap): `pourlab serve` and `pourlab scenes`. Owns argument parsing and
//! turning it into a `Config`; nothing here runs the server.

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::auth::random_token;
use crate::config::{Config, Limits};
use crate::scenes;

#[derive(Debug, Parser)]
#[command(
    name = "pourlab",
    version,
    about = "Pourlab: catch, pour and scoop virtual liquid (a particle-volume model) in the browser."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the world and serve the viewer, the HTTP API and the WebSocket.
    Serve(ServeArgs),
    /// List the built-in scenes.
    Scenes,
    /// Check that a running server answers `/healthz` (exit status 0 when it does); the
    /// Docker image's health check.
    Health(HealthArgs),
}

/// Every `serve` setting can also come from the environment (`POURLAB_*`), as in the Docker
/// image; a flag wins over its variable.

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Address to listen on (port 0 picks a free port; the start-up line shows which).
    #[arg(long, default_value = "127.0.0.1:8080", env = "POURLAB_BIND")]
    pub bind: SocketAddr,
    /// A built-in scene (see `pourlab scenes`) or the path of a scene JSON file.
    #[arg(long, default_value = "thesis", env = "POURLAB_SCENE")]
    pub scene: String,
    /// World steps per second (the step Δt of the scene should match: 1000 for 1 ms).
    #[arg(long, default_value_t = 1000, env = "POURLAB_RATE", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub rate: u32,
    /// Frames per second streamed to viewers.
    #[arg(long, default_value_t = 60, env = "POURLAB_STREAM_RATE", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub stream_rate: u32,
    /// The control token for HTTP (`Authorization: Bearer`) and the WebSocket (`?token=`);
    /// default: a random one, printed at start-up.
    #[arg(long, conflicts_with = "no_auth", env = "POURLAB_TOKEN")]
    pub token: Option<String>,
    /// Let anyone change the world (no token).
    #[arg(long)]
    pub no_auth: bool,
    /// Directory of the viewer's built files.
    #[arg(long, default_value = "web-client/dist", env = "POURLAB_WEB")]
    pub web: PathBuf,
    /// Most WebSocket clients at once.
    #[arg(long, default_value_t = Limits::default().max_clients, env = "POURLAB_MAX_CLIENTS")]
    pub max_clients: usize,
    /// Directory for what the server writes (the tracker's calibration, recordings); created
    /// when first needed.
    #[arg(long, default_value = "data", env = "POURLAB_DATA")]
    pub data: PathBuf,
}

#[derive(Debug, Args)]
pub struct HealthArgs {
    /// The server's address; an unspecified address (0.0.0.0) means this machine.
    #[arg(long, default_value = "127.0.0.1:8080", env = "POURLAB_BIND")]
    pub bind: SocketAddr,
}

impl ServeArgs {
    pub fn into_config(self) -> anyhow::Result<Config> {
        let (scene, _) = scenes::load(&self.scene)?;
        let token = match (self.no_auth, self.token) {
            (true, _) => None,
            (false, Some(t)) if !t.is_empty() => Some(t),
            (false, _) => Some(random_token()?),
        };
        if self.stream_rate > self.rate {
            anyhow::bail!(
                "--stream-rate ({}) cannot exceed --rate ({})",
                self.stream_rate,
                self.rate
            );
        }
        Ok(Config {
            bind: self.bind,
            scene,
            rate: self.rate,
            stream_rate: self.stream_rate,
            token,
            web_dir: self.web,
            data_dir: self.data,
            limits: Limits {
                max_clients: self.max_clients,
                ..Limits::default()
            },
        })
    }
}
