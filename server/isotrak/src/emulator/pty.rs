//! The pseudo-terminal the emulator speaks on: creating it, keeping its slave end alive
//! between clients, pointing a symlink at it, and closing it (for `vanish`).

use std::fs::{File, OpenOptions};
use std::io;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

use serialport::{SerialPort, TTYPort};

pub(crate) struct Pty {
    pub master: TTYPort,
    /// Our own slave descriptor: without one the master reads EIO whenever no client has
    /// the port open. Opened without flock/TIOCEXCL so a client can still lock the port.
    _keepalive: File,
    pub path: PathBuf,
}

impl Pty {
    /// A new raw pseudo-terminal (serialport's `pair` sets raw mode on it).
    pub fn open() -> io::Result<Pty> {
        let (master, slave) = TTYPort::pair().map_err(io::Error::from)?;
        let path = PathBuf::from(
            slave
                .name()
                .ok_or_else(|| io::Error::other("pseudo-terminal has no name"))?,
        );
        let keepalive = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_NOCTTY)
            .open(&path)?;
        // The pair's own slave holds an exclusive lock that would keep clients out.
        drop(slave);
        Ok(Pty {
            master,
            _keepalive: keepalive,
            path,
        })
    }
}

/// Points `link` at `target`, replacing any old link atomically.
pub(crate) fn set_link(link: &Path, target: &Path) -> io::Result<()> {
    let tmp = link.with_extension("isotrak-emu-tmp");
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(target, &tmp)?;
    std::fs::rename(&tmp, link)
}

/// Removes `link` if it is there.
pub(crate) fn remove_link(link: &Path) {
    // Missing already is fine: the point is that it is gone.
    let _ = std::fs::remove_file(link);
}
