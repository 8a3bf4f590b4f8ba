//! Driver settings, each default with the reason for it. Pure data plus validation; the
//! driver's thread reads it and nothing else writes it.

use std::fmt;
use std::time::Duration;

use crate::codec::{BinaryScale, DecoderConfig, Format, OutputList, Units};

/// Serial flow control.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FlowControl {
    /// VRPN and PyIsotrack use none.
    #[default]
    None,
    /// RTS/CTS, as OpenTracker uses.
    Hardware,
    /// XON/XOFF.
    Software,
}

/// How records are asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// `C`: the tracker streams on its own.
    Continuous,
    /// `P` at this rate (Hz); one record per active station each time.
    Poll { rate_hz: f64 },
}

/// Everything the driver needs; `DriverConfig::new(path)` gives the defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverConfig {
    /// Serial device, e.g. `/dev/ttyUSB0` or an emulator's link.
    pub path: String,
    /// 115200: what every ISOTRAK II driver uses (the unit's rate is set by switches).
    pub baud: u32,
    pub flow_control: FlowControl,
    /// ASCII by default: self-describing and the format all fixtures were checked in.
    pub format: Format,
    pub units: Units,
    /// 2,11,1 by default: the quaternion avoids the Euler convention question entirely.
    pub list: OutputList,
    pub mode: Mode,
    /// Stations that records may name (1 and/or 2).
    pub stations: Vec<u8>,
    /// Hemisphere vector sent to every station with `H`, if set.
    pub hemisphere: Option<[f64; 3]>,
    pub binary_scale: BinaryScale,
    /// Status answers must be text (see `DecoderConfig::text_status`); turn off for a unit
    /// whose status record turns out to hold binary bytes.
    pub text_status: bool,
    /// 2 s: the open drivers' watchdog; ten times the slowest two-station frame period.
    pub silence_timeout: Duration,
    /// 1 s for a status answer; a live unit answers within milliseconds.
    pub status_timeout: Duration,
    /// 2 s after ^Y: most drivers wait 2 s (VRPN waits 20 s; raise it for such a unit).
    pub reinit_delay: Duration,
    /// First wait before reopening: 100 ms, short enough that a USB re-plug costs little.
    pub backoff_initial: Duration,
    /// Longest wait between reopen attempts: 5 s keeps a missing device cheap to poll.
    pub backoff_max: Duration,
    /// 20 ms read timeout: how often the thread looks at the stop flag and the watchdog.
    pub read_timeout: Duration,
    /// Samples held for a slow consumer before new ones are dropped (and counted).
    pub channel_capacity: usize,
}

impl DriverConfig {
    /// Defaults for the device at `path`.
    pub fn new(path: impl Into<String>) -> Self {
        DriverConfig {
            path: path.into(),
            baud: 115_200,
            flow_control: FlowControl::None,
            format: Format::Ascii,
            units: Units::Inches,
            list: OutputList::position_quaternion(),
            mode: Mode::Continuous,
            stations: vec![1],
            hemisphere: None,
            binary_scale: BinaryScale::default(),
            text_status: true,
            silence_timeout: Duration::from_secs(2),
            status_timeout: Duration::from_secs(1),
            reinit_delay: Duration::from_secs(2),
            backoff_initial: Duration::from_millis(100),
            backoff_max: Duration::from_secs(5),
            read_timeout: Duration::from_millis(20),
            channel_capacity: 1024,
        }
    }

    /// Checks what cannot work, once, before the thread starts.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.stations.is_empty() || self.stations.iter().any(|s| !(1..=2).contains(s)) {
            return Err(ConfigError::Stations(self.stations.clone()));
        }
        match self.mode {
            Mode::Poll { rate_hz }
                if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1000.0) =>
            {
                return Err(ConfigError::PollRate(rate_hz));
            }
            _ => {}
        }
        if self.read_timeout.is_zero() || self.silence_timeout <= self.read_timeout {
            return Err(ConfigError::Timeouts);
        }
        if self.backoff_initial.is_zero() || self.backoff_max < self.backoff_initial {
            return Err(ConfigError::Backoff);
        }
        if self.channel_capacity == 0 {
            return Err(ConfigError::Capacity);
        }
        Ok(())
    }

    pub(crate) fn decoder_config(&self) -> DecoderConfig {
        DecoderConfig {
            format: self.format,
            list: self.list.clone(),
            units: self.units,
            stations: self.stations.clone(),
            binary_scale: self.binary_scale,
            text_status: self.text_status,
        }
    }
}

/// A setting that cannot work.
#[derive(Clone, Debug, PartialEq)]
pub enum ConfigError {
    Stations(Vec<u8>),
    PollRate(f64),
    Timeouts,
    Backoff,
    Capacity,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Stations(s) => write!(f, "stations must be 1 and/or 2, got {s:?}"),
            ConfigError::PollRate(r) => write!(f, "poll rate must be in (0, 1000] Hz, got {r}"),
            ConfigError::Timeouts => {
                write!(
                    f,
                    "read timeout must be positive and shorter than the silence timeout"
                )
            }
            ConfigError::Backoff => write!(f, "back-off must be positive and initial <= max"),
            ConfigError::Capacity => write!(f, "channel capacity must be positive"),
        }
    }
}

impl std::error::Error for ConfigError {}
