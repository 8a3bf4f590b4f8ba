//! Faults the emulator can inject, their text form (`garbage 100`, `truncate`, `baud 2`,
//! `stall 3`, `vanish 2`, used on stdin and in `--fault-at`), and the small PRNG that makes
//! garbage reproducible for a seed.

use std::fmt;
use std::str::FromStr;
use std::time::Duration;

/// One injected fault.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// Write this many random bytes between records.
    Garbage(usize),
    /// Cut the next record to half its length.
    Truncate,
    /// For this long, every byte on the line is random, as a wrong baud rate makes it; commands
    /// from the host are garbled too, so they are ignored.
    Baud(Duration),
    /// For this long, send nothing and ignore every command (a hung unit).
    Stall(Duration),
    /// Close the pseudo-terminal (its path disappears and the open end sees a hang-up), and
    /// create a new one after this long, at the same `--link`.
    Vanish(Duration),
}

/// A fault line that did not parse.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FaultParseError(pub String);

impl fmt::Display for FaultParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "bad fault {:?}: expected garbage N | truncate | baud S | stall S | vanish S",
            self.0
        )
    }
}

impl std::error::Error for FaultParseError {}

impl FromStr for Fault {
    type Err = FaultParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = || FaultParseError(s.to_string());
        let mut words = s.split_whitespace();
        let kind = words.next().ok_or_else(err)?;
        let arg = words.next();
        if words.next().is_some() {
            return Err(err());
        }
        let secs = |a: Option<&str>| {
            a.and_then(|a| a.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v >= 0.0 && *v <= 3600.0)
                .map(Duration::from_secs_f64)
                .ok_or_else(err)
        };
        Ok(match kind {
            "garbage" => Fault::Garbage(
                arg.and_then(|a| a.parse().ok())
                    .filter(|&n| n <= 1 << 20)
                    .ok_or_else(err)?,
            ),
            "truncate" if arg.is_none() => Fault::Truncate,
            "baud" => Fault::Baud(secs(arg)?),
            "stall" => Fault::Stall(secs(arg)?),
            "vanish" => Fault::Vanish(secs(arg)?),
            _ => return Err(err()),
        })
    }
}

/// xorshift64*: tiny, seedable, good enough for line noise.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.max(1))
    }

    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    pub fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| (self.next_u64() >> 56) as u8).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_from_text() {
        assert_eq!("garbage 100".parse(), Ok(Fault::Garbage(100)));
        assert_eq!("truncate".parse(), Ok(Fault::Truncate));
        assert_eq!(
            "baud 1.5".parse(),
            Ok(Fault::Baud(Duration::from_millis(1500)))
        );
        assert_eq!(
            " stall  3 ".parse(),
            Ok(Fault::Stall(Duration::from_secs(3)))
        );
        assert_eq!(
            "vanish 2".parse(),
            Ok(Fault::Vanish(Duration::from_secs(2)))
        );
        for bad in [
            "",
            "garbage",
            "garbage x",
            "truncate 1",
            "stall -1",
            "vanish NaN",
            "boom 1",
        ] {
            assert!(bad.parse::<Fault>().is_err(), "{bad}");
        }
    }
}
