//! The emulated unit's settings and its answers to commands, as pure functions of time and
//! motion: no IO, no clock. The runner feeds it commands and writes what it returns.

use super::motion::Motion;
use crate::codec::{
    BinaryScale, Command, DataRecord, Format, OutputList, STATUS_LEN, Units, encode_record,
};

/// Settings a command can change; `Device::defaults` is what ^Y and `W` restore.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub format: Format,
    pub units: Units,
    pub list: OutputList,
    pub continuous: bool,
}

impl Default for Settings {
    /// ASCII, inches, 2,4,1, not streaming: the assumed power-up state.
    fn default() -> Self {
        Settings {
            format: Format::Ascii,
            units: Units::Inches,
            list: OutputList::default(),
            continuous: false,
        }
    }
}

/// What the runner must do after a command.
#[derive(Clone, Debug, PartialEq)]
pub enum Reply {
    Nothing,
    /// Write these bytes.
    Bytes(Vec<u8>),
    /// Write one record per station now (`P`).
    Records,
    /// Go silent for the reinit time (^Y); settings are already back to defaults.
    Reinit,
}

/// One record ready for the wire, and the pose it carries.
#[derive(Clone, Debug, PartialEq)]
pub struct Outgoing {
    pub station: u8,
    pub bytes: Vec<u8>,
    pub position_m: [f64; 3],
}

#[derive(Clone, Debug)]
pub struct Device {
    pub settings: Settings,
    pub defaults: Settings,
    pub stations: u8,
    pub scale: BinaryScale,
    /// ^S received and no ^Q yet.
    pub suspended: bool,
}

impl Device {
    pub fn new(defaults: Settings, stations: u8, scale: BinaryScale) -> Self {
        Device {
            settings: defaults.clone(),
            defaults,
            stations: stations.clamp(1, 2),
            scale,
            suspended: false,
        }
    }

    pub fn handle(&mut self, cmd: Command) -> Reply {
        let s = &mut self.settings;
        match cmd {
            Command::Poll => return Reply::Records,
            Command::ContinuousOn => s.continuous = true,
            Command::ContinuousOff => s.continuous = false,
            Command::Ascii => s.format = Format::Ascii,
            Command::Binary => s.format = Format::Binary,
            Command::Inches => s.units = Units::Inches,
            Command::Centimetres => s.units = Units::Centimetres,
            Command::Status => return Reply::Bytes(self.status_record().to_vec()),
            Command::FactoryDefaults => *s = self.defaults.clone(),
            Command::Reinit => {
                *s = self.defaults.clone();
                self.suspended = false;
                return Reply::Reinit;
            }
            Command::Suspend => self.suspended = true,
            Command::Resume => self.suspended = false,
            Command::OutputList(list) => s.list = list,
            Command::Hemisphere { .. } | Command::Other { .. } => {}
        }
        Reply::Nothing
    }

    /// Whether continuous output is flowing now.
    pub fn streaming(&self) -> bool {
        self.settings.continuous && !self.suspended
    }

    /// The 21-byte status record: `2`, station, `S`, three hex flag characters (FASTRAK's
    /// order: binary, cm, -, continuous), a self-test field, a name, CR LF. Only the leading
    /// `2` is known for the ISOTRAK II; the rest is the emulator's own choice.
    pub fn status_record(&self) -> [u8; STATUS_LEN] {
        let s = &self.settings;
        let flags = u8::from(s.format == Format::Binary)
            | u8::from(s.units == Units::Centimetres) << 1
            | u8::from(s.continuous) << 3;
        let text = format!("21S{flags:03X}000ISOTRAK2  \r\n");
        let mut raw = [b' '; STATUS_LEN];
        for (slot, b) in raw.iter_mut().zip(text.bytes()) {
            *slot = b;
        }
        raw
    }

    /// One record per station for time `t`, in the current format, units and list.
    pub fn records(&self, motion: &Motion, t: f64) -> Vec<Outgoing> {
        let s = &self.settings;
        (1..=self.stations)
            .map(|station| {
                let p = motion.pose(station, t);
                let k = 1.0 / s.units.metres();
                let pos = [p.position[0] * k, p.position[1] * k, p.position[2] * k];
                let rec = DataRecord::from_pose(station, b' ', pos, p.orientation, &s.list);
                let mut bytes = Vec::new();
                encode_record(&rec, &s.list, s.format, s.units, &self.scale, &mut bytes);
                Outgoing {
                    station,
                    bytes,
                    position_m: p.position,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_change_settings_and_reinit_restores_defaults() {
        let mut d = Device::new(Settings::default(), 2, BinaryScale::default());
        d.handle(Command::Binary);
        d.handle(Command::OutputList(OutputList::position_quaternion()));
        d.handle(Command::ContinuousOn);
        assert_eq!(d.status_record()[..6], *b"21S009");
        assert_eq!(d.records(&Motion::Pour, 0.0)[0].bytes.len(), 20);
        assert_eq!(d.handle(Command::Reinit), Reply::Reinit);
        assert_eq!(d.settings, Settings::default());
        assert_eq!(d.records(&Motion::Pour, 0.0).len(), 2);
        assert_eq!(d.records(&Motion::Pour, 0.0)[1].bytes.len(), 47);
        d.handle(Command::ContinuousOn);
        d.handle(Command::Suspend);
        assert!(!d.streaming());
        d.handle(Command::Resume);
        assert!(d.streaming());
    }
}
