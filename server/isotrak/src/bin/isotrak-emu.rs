//! `isotrak-emu`: the emulator as a program. See `--help`; the logic is in
//! `isotrak::emulator`, this file only wires arguments, stdout and stdin to it.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use isotrak::emulator::cli::{self, Cli};
use isotrak::emulator::{Emulator, Fault};

fn main() -> ExitCode {
    let cfg = match cli::parse(std::env::args().skip(1)) {
        Ok(Cli::Help) => {
            print!("{}", cli::USAGE);
            return ExitCode::SUCCESS;
        }
        Ok(Cli::Run(cfg)) => cfg,
        Err(e) => {
            eprintln!("isotrak-emu: {e}\n\n{}", cli::USAGE);
            return ExitCode::from(2);
        }
    };
    let link = cfg.link.clone();
    let emu = match Emulator::start(cfg) {
        Ok(emu) => emu,
        Err(e) => {
            eprintln!("isotrak-emu: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut out = std::io::stdout().lock();
    let pty = emu.pty_path().unwrap_or_default();
    // Whoever started us waits for these lines; if stdout is gone, carry on regardless.
    let _ = writeln!(out, "pty: {}", pty.display());
    if let Some(link) = &link {
        let _ = writeln!(out, "link: {}", link.display());
    }
    let _ = out.flush();
    drop(out);
    for line in std::io::stdin().lock().lines() {
        let Ok(line) = line else { break };
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if line == "quit" {
            emu.stop();
            return ExitCode::SUCCESS;
        }
        match line.parse::<Fault>() {
            Ok(f) => {
                eprintln!("isotrak-emu: injecting {f:?}");
                emu.inject(f);
            }
            Err(e) => eprintln!("isotrak-emu: {e}"),
        }
    }
    // Stdin closed (e.g. started with </dev/null): keep serving until killed.
    loop {
        std::thread::park();
    }
}
