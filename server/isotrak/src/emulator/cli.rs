//! Command-line parsing for `isotrak-emu` (plain `std::env::args`, no parser crate), so
//! the binary stays a few lines and the parsing is testable.

use std::fmt;
use std::path::PathBuf;
use std::time::Duration;

use super::{EmulatorConfig, Fault, Motion, Script};
use crate::codec::{Format, OutputList, Units};

/// The `--help` text.
pub const USAGE: &str = "\
isotrak-emu: a Polhemus ISOTRAK II on a pseudo-terminal

Prints `pty: /dev/pts/N` as its first line (then `link: PATH` with --link), answers the
commands c C F f U u S P W O.. H.. ^Y ^S ^Q, and streams records of a scripted motion.

Options:
  --link PATH            keep a symlink at PATH pointing at the slave (kept across vanish)
  --rate HZ              records per second with one station [60]; two stations halve it
  --stations N           1 or 2 [1]; station 2 is a still reference receiver
  --motion pour|still    built-in motion [pour]: lift, carry, tilt 110 deg, set back; 10 s loop
  --poses FILE           follow a pose file instead: lines `t x y z qw qx qy qz`
                         (seconds, metres in the source frame, quaternion scalar first;
                         `#` comments; interpolated, looping)
  --reinit-silence S     seconds of silence after ^Y [2]
  --format ascii|binary  power-up record format [ascii]
  --units in|cm          power-up units [in]
  --list L               power-up output list [2,4,1]
  --continuous           power up streaming (as if `C` had been sent)
  --wedged               ignore every command but ^Y until the first ^Y
  --position-scale IN    binary position full scale in inches [65.48]
  --angle-scale DEG      binary degrees per angle count [0.0054931640625 = 180/32768]
  --seed N               seed for garbage bytes [1]
  --fault-at T:FAULT     inject FAULT T seconds after start (repeatable), e.g. `5:vanish 2`
  -h, --help             this text

Faults (also one per line on stdin, which also takes `quit`):
  garbage N   N random bytes between records
  truncate    the next record cut to half its length
  baud S      S seconds of line noise, as a wrong baud rate gives (commands ignored too)
  stall S     S seconds of silence, commands ignored (a hung unit)
  vanish S    close the pty (path gone, client sees a hang-up), new one after S seconds
";

/// What the command line asks for.
#[derive(Debug)]
pub enum Cli {
    Help,
    Run(EmulatorConfig),
}

/// A command line that cannot be run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CliError(pub String);

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CliError {}

/// Parses the arguments after the program name.
pub fn parse(args: impl IntoIterator<Item = String>) -> Result<Cli, CliError> {
    let mut cfg = EmulatorConfig::default();
    let mut args = args.into_iter();
    while let Some(flag) = args.next() {
        if flag == "-h" || flag == "--help" {
            return Ok(Cli::Help);
        }
        if flag == "--continuous" {
            cfg.power_up.continuous = true;
            continue;
        }
        if flag == "--wedged" {
            cfg.wedged = true;
            continue;
        }
        let value = args
            .next()
            .ok_or_else(|| CliError(format!("{flag} needs a value")))?;
        let bad = || CliError(format!("bad value for {flag}: {value:?}"));
        let num = |v: &str| v.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0);
        match flag.as_str() {
            "--link" => cfg.link = Some(PathBuf::from(&value)),
            "--rate" => cfg.rate_hz = num(&value).filter(|r| *r > 0.0).ok_or_else(bad)?,
            "--stations" => {
                cfg.stations = value
                    .parse()
                    .ok()
                    .filter(|s| (1..=2).contains(s))
                    .ok_or_else(bad)?
            }
            "--motion" => {
                cfg.motion = match value.as_str() {
                    "pour" => Motion::Pour,
                    "still" => Motion::Still(Motion::Pour.pose(1, 0.0)),
                    _ => return Err(bad()),
                }
            }
            "--poses" => {
                let script = Script::load(value.as_ref()).map_err(|e| CliError(e.to_string()))?;
                cfg.motion = Motion::Script(script);
            }
            "--reinit-silence" => {
                cfg.reinit_silence = Duration::from_secs_f64(num(&value).ok_or_else(bad)?)
            }
            "--format" => {
                cfg.power_up.format = match value.as_str() {
                    "ascii" => Format::Ascii,
                    "binary" => Format::Binary,
                    _ => return Err(bad()),
                }
            }
            "--units" => {
                cfg.power_up.units = match value.as_str() {
                    "in" => Units::Inches,
                    "cm" => Units::Centimetres,
                    _ => return Err(bad()),
                }
            }
            "--list" => {
                cfg.power_up.list = value
                    .parse::<OutputList>()
                    .map_err(|e| CliError(e.to_string()))?
            }
            "--position-scale" => {
                cfg.binary_scale.position_full_scale_in =
                    num(&value).filter(|v| *v > 0.0).ok_or_else(bad)?
            }
            "--angle-scale" => {
                cfg.binary_scale.angle_deg_per_count =
                    num(&value).filter(|v| *v > 0.0).ok_or_else(bad)?
            }
            "--seed" => cfg.seed = value.parse().map_err(|_| bad())?,
            "--fault-at" => {
                let (at, fault) = value.split_once(':').ok_or_else(bad)?;
                let at = Duration::from_secs_f64(num(at).ok_or_else(bad)?);
                let fault: Fault = fault
                    .parse()
                    .map_err(|e: super::fault::FaultParseError| CliError(e.to_string()))?;
                cfg.scheduled.push((at, fault));
            }
            _ => return Err(CliError(format!("unknown option {flag}"))),
        }
    }
    Ok(Cli::Run(cfg))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn parses_every_flag() {
        let cli = parse(args(
            "--link /tmp/x --rate 120 --stations 2 --motion still --reinit-silence 0.5 --format binary \
             --units cm --list 2,11 --continuous --position-scale 70 --angle-scale 0.01 --seed 9 --fault-at 5:stall",
        ));
        assert!(cli.is_err(), "fault needs its argument");
        let mut a = args(
            "--link /tmp/x --rate 120 --stations 2 --motion still --reinit-silence 0.5 --format binary",
        );
        a.extend(args(
            "--units cm --list 2,11 --continuous --position-scale 70 --angle-scale 0.01 --seed 9",
        ));
        a.extend(["--fault-at".to_string(), "5:vanish 2".to_string()]);
        let Ok(Cli::Run(cfg)) = parse(a) else {
            panic!("did not parse")
        };
        assert_eq!(cfg.rate_hz, 120.0);
        assert_eq!(cfg.stations, 2);
        assert_eq!(cfg.power_up.format, Format::Binary);
        assert!(cfg.power_up.continuous);
        assert_eq!(
            cfg.scheduled,
            vec![(
                Duration::from_secs(5),
                Fault::Vanish(Duration::from_secs(2))
            )]
        );
        assert!(matches!(parse(args("--help")), Ok(Cli::Help)));
        assert!(parse(args("--rate")).is_err());
        assert!(parse(args("--bogus 1")).is_err());
        assert!(parse(args("--stations 3")).is_err());
    }

    #[test]
    fn loads_a_pose_file() {
        let path = std::env::temp_dir().join(format!("isotrak-poses-{}.txt", std::process::id()));
        std::fs::write(&path, "0 0.1 0 0 1 0 0 0\n1 0.2 0 0 0 1 0 0\n").unwrap();
        let parsed = parse(["--poses".to_string(), path.to_string_lossy().into_owned()]);
        std::fs::remove_file(&path).unwrap();
        let Ok(Cli::Run(cfg)) = parsed else {
            panic!("did not parse")
        };
        assert!(matches!(cfg.motion, Motion::Script(_)));
        assert!((cfg.motion.pose(1, 0.0).position[0] - 0.1).abs() < 1e-12);
        assert!(parse(args("--poses /nonexistent/poses.txt")).is_err());
    }
}
