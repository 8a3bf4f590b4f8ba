//! `pourlab`: parse the command line, set up logging, serve (or replay) until Ctrl-C or SIGTERM.

use clap::Parser;
use pourlab::cli::{Cli, Command};
use tracing_subscriber::EnvFilter;

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    match cli.command {
        Command::Scenes => {
            for scene in pourlab::scenes::BUILT_IN {
                println!("{:8} {}", scene.name, scene.about);
            }
            Ok(())
        }
        Command::Health(args) => {
            pourlab::health::check(args.bind)?;
            println!("healthy");
            Ok(())
        }
        Command::Serve(args) => serve(args.into_config()?),
        Command::Replay(args) => serve(args.into_config()?),
    }
}

fn serve(config: pourlab::Config) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    let served = runtime.block_on(pourlab::run(config, shutdown_signal()));
    // Blocking tasks still running (a calibration write) get a moment, not a wait without end.
    runtime.shutdown_timeout(RUNTIME_SHUTDOWN);
    served
}

/// What the runtime's own shutdown may add to the 2 s a SIGTERM may take.
const RUNTIME_SHUTDOWN: std::time::Duration = std::time::Duration::from_millis(200);

/// Ctrl-C or SIGTERM, whichever comes first.
async fn shutdown_signal() {
    let ctrl_c = async {
        if let Err(e) = tokio::signal::ctrl_c().await {
            tracing::error!("cannot listen for Ctrl-C: {e}");
            std::future::pending::<()>().await;
        }
    };
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(e) => {
                tracing::error!("cannot listen for SIGTERM: {e}");
                std::future::pending::<()>().await;
            }
        }
    };
    tokio::select! {
        _ = ctrl_c => {}
        _ = term => {}
    }
}
