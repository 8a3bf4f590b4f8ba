//! The emulator thread: reads commands from the pty master, answers through `Device`,
//! streams records on schedule, and applies faults. Owns the pty; the public `Emulator`
//! only talks to it through the fault channel, the stop flag and the shared state.

use std::io::{self, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serialport::SerialPort;

use super::device::{Device, Reply};
use super::fault::{Fault, Rng};
use super::pty::{self, Pty};
use super::{EmulatorConfig, SentRecord, Shared};
use crate::codec::CommandReader;
use crate::codec::command::REINIT;

/// Longest wait on the master, so faults and the stop flag are seen promptly.
const POLL: Duration = Duration::from_millis(5);
/// Longest lag the record clock makes up for by sending missed records at once.
const CATCH_UP: Duration = Duration::from_millis(100);
/// Write timeout: when no client drains the pty, records are dropped rather than queued.
const WRITE_TIMEOUT: Duration = Duration::from_millis(2);

pub(crate) struct Runner {
    pub cfg: EmulatorConfig,
    pub pty: Option<Pty>,
    pub stop: Arc<AtomicBool>,
    pub faults: Receiver<Fault>,
    pub shared: Arc<Mutex<Shared>>,
}

struct Timers {
    start: Instant,
    silent_until: Instant,
    stall_until: Instant,
    baud_until: Instant,
    reappear_at: Instant,
    truncate_next: bool,
}

impl Runner {
    pub fn run(mut self) {
        let mut device = Device::new(
            self.cfg.power_up.clone(),
            self.cfg.stations,
            self.cfg.binary_scale,
        );
        let mut reader = CommandReader::new();
        let mut rng = Rng::new(self.cfg.seed);
        let now = Instant::now();
        let mut timers = Timers {
            start: now,
            silent_until: now,
            stall_until: now,
            baud_until: now,
            reappear_at: now,
            truncate_next: false,
        };
        let period = Duration::from_secs_f64(f64::from(device.stations) / self.cfg.rate_hz);
        let mut next_emit = now + period;
        let mut scheduled = std::mem::take(&mut self.cfg.scheduled);
        scheduled.sort_by_key(|(at, _)| *at);
        scheduled.reverse();
        let mut buf = [0u8; 256];
        let mut wedged = self.cfg.wedged;
        while !self.stop.load(Ordering::Relaxed) {
            let now = Instant::now();
            while scheduled
                .last()
                .is_some_and(|(at, _)| timers.start + *at <= now)
            {
                if let Some((_, f)) = scheduled.pop() {
                    self.apply(f, now, &mut timers, &mut rng);
                }
            }
            while let Ok(f) = self.faults.try_recv() {
                self.apply(f, now, &mut timers, &mut rng);
            }
            if self.pty.is_none() {
                if now >= timers.reappear_at {
                    self.reappear();
                }
                std::thread::sleep(POLL);
                continue;
            }
            let wait = next_emit
                .saturating_duration_since(now)
                .clamp(Duration::from_millis(1), POLL);
            match self.read(&mut buf, wait) {
                Ok(n) => {
                    for &b in &buf[..n] {
                        let now = Instant::now();
                        // A hung unit or a garbled line hears nothing.
                        if now < timers.stall_until
                            || now < timers.silent_until
                            || now < timers.baud_until
                        {
                            continue;
                        }
                        if wedged && b != REINIT {
                            continue;
                        }
                        let Some(cmd) = reader.push(b) else { continue };
                        self.shared_lock().stats.commands += 1;
                        match device.handle(cmd) {
                            Reply::Nothing => {}
                            Reply::Bytes(bytes) => self.send(&bytes, now, &timers, &mut rng),
                            Reply::Records => self.emit(&device, now, &mut timers, &mut rng),
                            Reply::Reinit => {
                                wedged = false;
                                self.shared_lock().stats.reinits += 1;
                                timers.silent_until = now + self.cfg.reinit_silence;
                            }
                        }
                    }
                }
                Err(_) => std::thread::sleep(wait),
            }
            let now = Instant::now();
            if now >= next_emit {
                let quiet = now < timers.stall_until || now < timers.silent_until;
                if device.streaming() && !quiet {
                    self.emit(&device, now, &mut timers, &mut rng);
                }
                next_emit += period;
                // A late turn sends the missed records back to back, as a unit's steady
                // clock would have; only a long hiccup (a stopped process) resets the clock.
                if next_emit + CATCH_UP < now {
                    next_emit = now + period;
                }
            }
        }
        if let Some(link) = &self.cfg.link {
            pty::remove_link(link);
        }
    }

    fn shared_lock(&self) -> std::sync::MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn read(&mut self, buf: &mut [u8], wait: Duration) -> io::Result<usize> {
        let Some(pty) = &mut self.pty else {
            return Ok(0);
        };
        pty.master.set_timeout(wait).map_err(io::Error::from)?;
        match pty.master.read(buf) {
            Err(e) if e.kind() == io::ErrorKind::TimedOut => Ok(0),
            other => other,
        }
    }

    fn apply(&mut self, fault: Fault, now: Instant, timers: &mut Timers, rng: &mut Rng) {
        match fault {
            Fault::Garbage(n) => {
                let bytes = rng.bytes(n);
                self.write(&bytes);
                self.shared_lock().stats.garbage_bytes += n as u64;
            }
            Fault::Truncate => timers.truncate_next = true,
            Fault::Baud(d) => timers.baud_until = now + d,
            Fault::Stall(d) => timers.stall_until = now + d,
            Fault::Vanish(d) => {
                self.pty = None;
                if let Some(link) = &self.cfg.link {
                    pty::remove_link(link);
                }
                self.shared_lock().path = None;
                timers.reappear_at = now + d;
            }
        }
    }

    fn reappear(&mut self) {
        // If a new pty cannot be had, try again on the next turn of the loop.
        let Ok(p) = Pty::open() else { return };
        if let Some(link) = &self.cfg.link {
            let _ = pty::set_link(link, &p.path);
        }
        self.shared_lock().path = Some(p.path.clone());
        self.pty = Some(p);
    }

    /// Writes raw bytes; a full or closed line drops them (a serial line does not queue).
    fn write(&mut self, bytes: &[u8]) {
        if let Some(pty) = &mut self.pty {
            let _ = pty.master.set_timeout(WRITE_TIMEOUT);
            let _ = pty.master.write_all(bytes);
        }
    }

    /// Writes bytes as the line delivers them: garbled while a wrong baud rate is on.
    fn send(&mut self, bytes: &[u8], now: Instant, timers: &Timers, rng: &mut Rng) {
        if now < timers.baud_until {
            let noise = rng.bytes(bytes.len());
            self.write(&noise);
        } else {
            self.write(bytes);
        }
    }

    fn emit(&mut self, device: &Device, now: Instant, timers: &mut Timers, rng: &mut Rng) {
        let t = now.duration_since(timers.start).as_secs_f64();
        for mut rec in device.records(&self.cfg.motion, t) {
            let mut intact = now >= timers.baud_until;
            if timers.truncate_next {
                rec.bytes.truncate(rec.bytes.len() / 2);
                timers.truncate_next = false;
                intact = false;
            }
            self.send(&rec.bytes, now, timers, rng);
            let at = Instant::now();
            let log = self.cfg.log_records;
            let mut shared = self.shared_lock();
            shared.stats.records_sent += 1;
            if !intact {
                shared.stats.records_corrupted += 1;
            }
            if log {
                shared.log.push(SentRecord {
                    at,
                    station: rec.station,
                    position_m: rec.position_m,
                    intact,
                });
            }
        }
    }
}
