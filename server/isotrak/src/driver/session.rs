//! One connection to the tracker: bring it up (stop output, check status, configure, start)
//! and stream until the stop flag, a read error or the watchdog ends it. Owns the open port
//! and a decoder for its lifetime; re-opening and back-off belong to `worker`.

use std::io::{self, Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError};
use std::time::{Duration, Instant};

use serialport::{ClearBuffer, SerialPort};

use super::TimedSample;
use super::config::{DriverConfig, FlowControl, Mode};
use super::status::{ErrorReason, State, StatusHandle};
use crate::codec::command::REINIT;
use crate::codec::{Command, Decoder, DecoderStats, Format, Record, Units};

/// Time for records already on the line to arrive before the input is flushed.
const SETTLE: Duration = Duration::from_millis(100);
/// Longest single sleep, so `stop` is noticed promptly.
const SLICE: Duration = Duration::from_millis(20);

/// What the worker shares with each session.
pub(crate) struct Ctx {
    pub stop: Arc<AtomicBool>,
    pub status: StatusHandle,
    pub tx: SyncSender<TimedSample>,
}

impl Ctx {
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Sleeps up to `d`; `false` if the stop flag was raised meanwhile.
    pub fn sleep(&self, d: Duration) -> bool {
        let end = Instant::now() + d;
        while !self.stopped() {
            let now = Instant::now();
            if now >= end {
                return true;
            }
            std::thread::sleep((end - now).min(SLICE));
        }
        false
    }
}

/// How a session ended.
pub(crate) enum End {
    Stopped,
    Lost(ErrorReason),
}

/// Opens the port with the configured line settings (8N1 is serialport's default).
pub(crate) fn open(cfg: &DriverConfig) -> Result<Box<dyn SerialPort>, ErrorReason> {
    let flow = match cfg.flow_control {
        FlowControl::None => serialport::FlowControl::None,
        FlowControl::Hardware => serialport::FlowControl::Hardware,
        FlowControl::Software => serialport::FlowControl::Software,
    };
    serialport::new(&cfg.path, cfg.baud)
        .flow_control(flow)
        .timeout(read_timeout(cfg))
        .open()
        .map_err(|e| ErrorReason::Open(e.to_string()))
}

fn read_timeout(cfg: &DriverConfig) -> Duration {
    match cfg.mode {
        Mode::Continuous => cfg.read_timeout,
        // Wake at least twice per poll period so `P` goes out on time.
        Mode::Poll { rate_hz } => cfg.read_timeout.min(Duration::from_secs_f64(0.5 / rate_hz)),
    }
}

pub(crate) struct Session<'a> {
    cfg: &'a DriverConfig,
    ctx: &'a Ctx,
    port: Box<dyn SerialPort>,
    decoder: Decoder,
    reported: DecoderStats,
    buf: [u8; 512],
}

impl<'a> Session<'a> {
    pub fn new(cfg: &'a DriverConfig, ctx: &'a Ctx, port: Box<dyn SerialPort>) -> Self {
        Session {
            cfg,
            ctx,
            port,
            decoder: Decoder::new(cfg.decoder_config()),
            reported: DecoderStats::default(),
            buf: [0; 512],
        }
    }

    /// Runs the session to its end; the flag says whether any record was streamed.
    pub fn run(mut self) -> (End, bool) {
        self.ctx.status.set_state(State::Initialising);
        if let Err(end) = self.initialise() {
            return (end, false);
        }
        let end = self.stream();
        if let End::Stopped = end {
            // Leave the unit quiet for whoever opens it next; failure changes nothing.
            let _ = self.port.write_all(&Command::ContinuousOff.encode());
        }
        (end, self.decoder.stats().records > 0)
    }

    fn send(&mut self, bytes: &[u8]) -> Result<(), End> {
        self.port
            .write_all(bytes)
            .map_err(|e| End::Lost(ErrorReason::Write(e.to_string())))
    }

    fn wait(&self, d: Duration) -> Result<(), End> {
        if self.ctx.sleep(d) {
            Ok(())
        } else {
            Err(End::Stopped)
        }
    }

    /// Reads what is there into the decoder; 0 on timeout.
    fn read_some(&mut self) -> Result<usize, End> {
        match self.port.read(&mut self.buf) {
            // A tty read of 0 bytes after poll said "readable" is a hang-up.
            Ok(0) => Err(End::Lost(ErrorReason::Read("end of file".into()))),
            Ok(n) => {
                self.decoder.push(&self.buf[..n]);
                Ok(n)
            }
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut
                        | io::ErrorKind::WouldBlock
                        | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(End::Lost(ErrorReason::Read(e.to_string()))),
        }
    }

    fn flush_input(&mut self) {
        // A failed flush only means more garbage for the decoder to skip.
        let _ = self.port.clear(ClearBuffer::Input);
        self.decoder.clear();
    }

    /// Stop output, check status (escalating to CR `c`, then ^Y), configure, start.
    fn initialise(&mut self) -> Result<(), End> {
        for attempt in 0..3 {
            match attempt {
                0 => self.send(b"c")?,
                1 => self.send(b"\rc")?,
                _ => {
                    self.send(&[b'\r', REINIT])?;
                    self.wait(self.cfg.reinit_delay)?;
                    self.send(b"c")?;
                }
            }
            self.wait(SETTLE)?;
            self.flush_input();
            self.decoder.expect_status(true);
            self.send(&Command::Status.encode())?;
            let answered = self.await_status()?;
            self.decoder.expect_status(false);
            if answered {
                return self.configure();
            }
        }
        Err(End::Lost(ErrorReason::NoStatus))
    }

    fn await_status(&mut self) -> Result<bool, End> {
        let deadline = Instant::now() + self.cfg.status_timeout;
        while Instant::now() < deadline {
            if self.ctx.stopped() {
                return Err(End::Stopped);
            }
            self.read_some()?;
            while let Some(rec) = self.decoder.next_record() {
                if let Record::Status(_) = rec {
                    return Ok(true);
                }
            }
        }
        Ok(false)
    }

    fn configure(&mut self) -> Result<(), End> {
        let cfg = self.cfg;
        let mut cmds = vec![Command::OutputList(cfg.list.clone())];
        if let Some(vector) = cfg.hemisphere {
            cmds.extend(
                cfg.stations
                    .iter()
                    .map(|&station| Command::Hemisphere { station, vector }),
            );
        }
        cmds.push(match cfg.units {
            Units::Inches => Command::Inches,
            Units::Centimetres => Command::Centimetres,
        });
        cmds.push(match cfg.format {
            Format::Ascii => Command::Ascii,
            Format::Binary => Command::Binary,
        });
        for cmd in &cmds {
            self.send(&cmd.encode())?;
        }
        self.wait(SETTLE)?;
        self.flush_input();
        if cfg.mode == Mode::Continuous {
            self.send(&Command::ContinuousOn.encode())?;
        }
        Ok(())
    }

    fn stream(&mut self) -> End {
        let start = Instant::now();
        let mut last_record = start;
        let period = match self.cfg.mode {
            Mode::Poll { rate_hz } => Some(Duration::from_secs_f64(1.0 / rate_hz)),
            Mode::Continuous => None,
        };
        let mut next_poll = start;
        let mut rate = RateWindow { start, count: 0 };
        loop {
            if self.ctx.stopped() {
                return End::Stopped;
            }
            if let Some(period) = period {
                let now = Instant::now();
                if now >= next_poll {
                    if let Err(end) = self.send(&Command::Poll.encode()) {
                        return end;
                    }
                    next_poll = (next_poll + period).max(now);
                }
            }
            if let Err(end) = self.read_some() {
                return end;
            }
            let received = Instant::now();
            let mut delivered = 0;
            let mut dropped = 0;
            while let Some(sample) = self.decoder.next_sample() {
                delivered += 1;
                match self.ctx.tx.try_send(TimedSample { received, sample }) {
                    Ok(()) | Err(TrySendError::Disconnected(_)) => {}
                    Err(TrySendError::Full(_)) => dropped += 1,
                }
            }
            if delivered > 0 {
                last_record = received;
                rate.count += delivered;
            }
            self.report(received, dropped, &mut rate);
            if delivered > 0 {
                self.ctx.status.set_state(State::Streaming);
            }
            if received.duration_since(last_record) > self.cfg.silence_timeout {
                return End::Lost(ErrorReason::Silent);
            }
        }
    }

    /// Folds the decoder's new counts and the rate into the shared status.
    fn report(&mut self, now: Instant, dropped: u64, rate: &mut RateWindow) {
        let stats = self.decoder.stats();
        let mut s = self.ctx.status.lock();
        s.records += stats.records - self.reported.records;
        s.garbage_bytes += stats.garbage_bytes - self.reported.garbage_bytes;
        s.bad_records += stats.bad_records - self.reported.bad_records;
        s.dropped += dropped;
        if let Some(hz) = rate.roll(now) {
            s.rate_hz = hz;
        }
        self.reported = stats;
    }
}

/// Records counted over windows of about a second.
struct RateWindow {
    start: Instant,
    count: u32,
}

impl RateWindow {
    /// The rate of the window just closed, once a second has passed.
    fn roll(&mut self, now: Instant) -> Option<f64> {
        let elapsed = now.duration_since(self.start);
        if elapsed < Duration::from_secs(1) {
            return None;
        }
        let hz = f64::from(self.count) / elapsed.as_secs_f64();
        self.start = now;
        self.count = 0;
        Some(hz)
    }
}
