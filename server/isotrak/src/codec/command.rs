//! Host-to-tracker commands: encoding for the driver and an incremental reader for the
//! emulator. Single letters go bare and act at once; commands with parameters end with CR.

use super::list::OutputList;

/// ^Y: reinitialise.
pub const REINIT: u8 = 0x19;
/// ^S: suspend output (XOFF).
pub const SUSPEND: u8 = 0x13;
/// ^Q: resume output (XON).
pub const RESUME: u8 = 0x11;
const CR: u8 = b'\r';
const LF: u8 = b'\n';

/// Longest parametrised command the reader keeps; a longer one is line noise and dropped.
const MAX_PARAMS: usize = 64;

/// A command the host sends.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// `P`: one record per active station.
    Poll,
    /// `C`: continuous output on.
    ContinuousOn,
    /// `c`: continuous output off.
    ContinuousOff,
    /// `F`: ASCII records.
    Ascii,
    /// `f`: binary records.
    Binary,
    /// `U`: inches.
    Inches,
    /// `u`: centimetres.
    Centimetres,
    /// `S`: status record.
    Status,
    /// `W`: factory defaults (not known to exist on the ISOTRAK II).
    FactoryDefaults,
    /// ^Y: reinitialise; the unit is silent for a while afterwards.
    Reinit,
    /// ^S: suspend output.
    Suspend,
    /// ^Q: resume output.
    Resume,
    /// `O2,11,1\r`: one output list for all stations.
    OutputList(OutputList),
    /// `H1,1,0,0\r`: hemisphere of a station given by a vector.
    Hemisphere { station: u8, vector: [f64; 3] },
    /// Any other parametrised command (`A`, `R`, `B`, `b`, `l`, `x`, `v`, ...), kept verbatim.
    Other { letter: u8, params: String },
}

impl Command {
    /// The bytes to send.
    pub fn encode(&self) -> Vec<u8> {
        let bare = |b: u8| vec![b];
        match self {
            Command::Poll => bare(b'P'),
            Command::ContinuousOn => bare(b'C'),
            Command::ContinuousOff => bare(b'c'),
            Command::Ascii => bare(b'F'),
            Command::Binary => bare(b'f'),
            Command::Inches => bare(b'U'),
            Command::Centimetres => bare(b'u'),
            Command::Status => bare(b'S'),
            Command::FactoryDefaults => bare(b'W'),
            Command::Reinit => bare(REINIT),
            Command::Suspend => bare(SUSPEND),
            Command::Resume => bare(RESUME),
            Command::OutputList(list) => format!("O{list}\r").into_bytes(),
            Command::Hemisphere { station, vector } => {
                format!("H{station},{},{},{}\r", vector[0], vector[1], vector[2]).into_bytes()
            }
            Command::Other { letter, params } => {
                let mut v = vec![*letter];
                v.extend_from_slice(params.as_bytes());
                v.push(CR);
                v
            }
        }
    }
}

/// Turns a byte stream from the host into commands. Extra CRs and LFs are ignored; bytes
/// that start no known command are counted and dropped.
#[derive(Debug, Default)]
pub struct CommandReader {
    pending: Option<Vec<u8>>,
    ignored: u64,
}

impl CommandReader {
    /// A reader with nothing pending.
    pub fn new() -> Self {
        Self::default()
    }

    /// Bytes that belonged to no command (or to a malformed one).
    pub fn ignored(&self) -> u64 {
        self.ignored
    }

    /// Feeds one byte; returns a command when one is complete.
    pub fn push(&mut self, byte: u8) -> Option<Command> {
        if let Some(buf) = &mut self.pending {
            if byte == CR || byte == LF {
                let buf = self.pending.take().unwrap_or_default();
                return self.finish(&buf);
            }
            if buf.len() >= MAX_PARAMS {
                self.ignored += buf.len() as u64 + 1;
                self.pending = None;
            } else {
                buf.push(byte);
            }
            return None;
        }
        let single = match byte {
            b'P' => Command::Poll,
            b'C' => Command::ContinuousOn,
            b'c' => Command::ContinuousOff,
            b'F' => Command::Ascii,
            b'f' => Command::Binary,
            b'U' => Command::Inches,
            b'u' => Command::Centimetres,
            b'S' => Command::Status,
            b'W' => Command::FactoryDefaults,
            REINIT => Command::Reinit,
            SUSPEND => Command::Suspend,
            RESUME => Command::Resume,
            CR | LF => return None,
            b if b.is_ascii_alphabetic() => {
                self.pending = Some(vec![b]);
                return None;
            }
            _ => {
                self.ignored += 1;
                return None;
            }
        };
        Some(single)
    }

    fn finish(&mut self, buf: &[u8]) -> Option<Command> {
        let (&letter, params) = buf.split_first()?;
        let Ok(params) = std::str::from_utf8(params) else {
            self.ignored += buf.len() as u64;
            return None;
        };
        let parsed = match letter {
            b'O' => params.parse().ok().map(Command::OutputList),
            b'H' => parse_hemisphere(params),
            _ => Some(Command::Other {
                letter,
                params: params.to_string(),
            }),
        };
        if parsed.is_none() {
            self.ignored += buf.len() as u64;
        }
        parsed
    }
}

fn parse_hemisphere(params: &str) -> Option<Command> {
    let mut parts = params.split(',').map(str::trim);
    let station = parts.next()?.parse().ok()?;
    let mut vector = [0.0; 3];
    for v in &mut vector {
        *v = parts.next()?.parse().ok()?;
    }
    parts
        .next()
        .is_none()
        .then_some(Command::Hemisphere { station, vector })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_all(bytes: &[u8]) -> Vec<Command> {
        let mut r = CommandReader::new();
        bytes.iter().filter_map(|&b| r.push(b)).collect()
    }

    #[test]
    fn encodes_bare_and_parametrised_commands() {
        assert_eq!(Command::ContinuousOff.encode(), b"c");
        assert_eq!(Command::Reinit.encode(), [0x19]);
        let list = OutputList::position_quaternion();
        assert_eq!(Command::OutputList(list).encode(), b"O2,11,1\r");
        let h = Command::Hemisphere {
            station: 1,
            vector: [1.0, 0.0, 0.0],
        };
        assert_eq!(h.encode(), b"H1,1,0,0\r");
    }

    #[test]
    fn every_command_reads_back() {
        let cmds = vec![
            Command::Poll,
            Command::ContinuousOn,
            Command::ContinuousOff,
            Command::Ascii,
            Command::Binary,
            Command::Inches,
            Command::Centimetres,
            Command::Status,
            Command::FactoryDefaults,
            Command::Reinit,
            Command::Suspend,
            Command::Resume,
            Command::OutputList(OutputList::position_euler()),
            Command::Hemisphere {
                station: 2,
                vector: [0.0, 0.0, 1.0],
            },
            Command::Other {
                letter: b'x',
                params: "0.2,0.2,0.8,0.8".into(),
            },
        ];
        let bytes: Vec<u8> = cmds.iter().flat_map(|c| c.encode()).collect();
        assert_eq!(read_all(&bytes), cmds);
    }

    #[test]
    fn tolerates_extra_line_ends_and_noise() {
        assert_eq!(
            read_all(b"\r\n\rc\r\x00C"),
            vec![Command::ContinuousOff, Command::ContinuousOn]
        );
        assert_eq!(read_all(b"O2,99\rP"), vec![Command::Poll]);
    }
}
