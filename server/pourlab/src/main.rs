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
    // Listened for before the server starts: a signal that comes as soon as it answers (the
    // HTTP side runs on its own task) must stop it cleanly, not kill it.
    let stop = {
        let _context = runtime.enter();
        stop_signals()?
    };
    let served = runtime.block_on(pourlab::run(config, stop));
    // Blocking tasks still running (a calibration write) get a moment, not a wait without end.
    runtime.shutdown_timeout(RUNTIME_SHUTDOWN);
    served
}

/// What the runtime's own shutdown may add to the 2 s a SIGTERM may take.
const RUNTIME_SHUTDOWN: std::time::Duration = std::time::Duration::from_millis(200);

/// Ctrl-C (SIGINT) or SIGTERM, whichever comes first; both are caught from this call on.
fn stop_signals() -> std::io::Result<impl std::future::Future<Output = ()>> {
    use tokio::signal::unix::{SignalKind, signal};
    let mut interrupt = signal(SignalKind::interrupt())?;
    let mut terminate = signal(SignalKind::terminate())?;
    Ok(async move {
        tokio::select! {
            _ = interrupt.recv() => {}
            _ = terminate.recv() => {}
        }
    })
}
