//! ASCII record layout (`F`): `0`, station digit, status character, then fixed-width
//! 7-character fields (`Sxxx.xx` for positions and angles, `Sx.xxxx` for cosines and
//! quaternion parts) and the list's separators. Fields run together, so they are cut by
//! width, never by whitespace.

use super::list::{Item, OutputList};
use super::record::{DataRecord, RecordError, valid_status};

/// Width of every numeric field.
pub const FIELD: usize = 7;

fn decimals(item: Item) -> usize {
    match item {
        Item::Position | Item::Euler => 2,
        _ => 4,
    }
}

/// The largest magnitude a 7-character field with `d` decimals can print.
fn limit(d: usize) -> f64 {
    if d == 2 { 999.99 } else { 9.9999 }
}

/// Appends `rec` as an ASCII record laid out by `list`.
pub fn encode(rec: &DataRecord, list: &OutputList, out: &mut Vec<u8>) {
    out.push(b'0');
    out.push(b'0' + rec.station.min(9));
    out.push(rec.status);
    for &item in list.items() {
        match item {
            Item::Space => out.push(b' '),
            Item::CrLf => out.extend_from_slice(b"\r\n"),
            _ => {
                let d = decimals(item);
                for &v in rec.values(item) {
                    let v = if v.is_finite() {
                        v.clamp(-limit(d), limit(d))
                    } else {
                        0.0
                    };
                    // Adding 0.0 turns -0.0 into 0.0 so zero prints without a sign.
                    out.extend_from_slice(format!("{:7.*}", d, v + 0.0).as_bytes());
                }
            }
        }
    }
}

/// Parses one 7-character field: leading spaces, an optional sign, digits, a point, digits.
pub fn parse_field(field: &[u8]) -> Option<f64> {
    if field.len() != FIELD {
        return None;
    }
    let start = field.iter().position(|&b| b != b' ')?;
    let body = &field[start..];
    let digits = match body.first() {
        Some(b'-' | b'+') => &body[1..],
        _ => body,
    };
    let point = digits.iter().position(|&b| b == b'.')?;
    let (int, frac) = (&digits[..point], &digits[point + 1..]);
    let all_digits = |s: &[u8]| s.iter().all(u8::is_ascii_digit);
    if int.is_empty() || frac.is_empty() || !all_digits(int) || !all_digits(frac) {
        return None;
    }
    std::str::from_utf8(body).ok()?.parse().ok()
}

/// Parses a whole ASCII record of exactly `list.ascii_len()` bytes.
pub fn parse(bytes: &[u8], list: &OutputList, stations: &[u8]) -> Result<DataRecord, RecordError> {
    let expected = list.ascii_len();
    if bytes.len() != expected {
        return Err(RecordError::Length {
            expected,
            got: bytes.len(),
        });
    }
    parse_header(bytes, stations)?;
    let mut rec = DataRecord {
        station: bytes[1] - b'0',
        status: bytes[2],
        ..DataRecord::default()
    };
    let mut at = 3;
    for &item in list.items() {
        let len = item.ascii_len();
        let chunk = &bytes[at..at + len];
        match item {
            Item::Space if chunk != b" " => return Err(RecordError::Separator(at)),
            Item::CrLf if chunk != b"\r\n" => return Err(RecordError::Separator(at)),
            Item::Space | Item::CrLf => {}
            _ => {
                let mut values = [0.0; 4];
                for (i, field) in chunk.chunks(FIELD).enumerate() {
                    values[i] = parse_field(field).ok_or(RecordError::Field(at + i * FIELD))?;
                }
                rec.set_values(item, &values[..item.value_count()]);
            }
        }
        at += len;
    }
    Ok(rec)
}

/// Checks as much of the 3-byte header as `bytes` holds (so a decoder can reject early).
pub fn parse_header(bytes: &[u8], stations: &[u8]) -> Result<(), RecordError> {
    match bytes.first() {
        Some(b'0') | None => {}
        Some(&b) => return Err(RecordError::Header(b)),
    }
    match bytes.get(1) {
        Some(&s) if !(s.is_ascii_digit() && stations.contains(&(s - b'0'))) => {
            return Err(RecordError::Station(s));
        }
        _ => {}
    }
    match bytes.get(2) {
        Some(&c) if !valid_status(c) => Err(RecordError::Status(c)),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_parse_by_width() {
        assert_eq!(parse_field(b" -10.28"), Some(-10.28));
        assert_eq!(parse_field(b"  13.95"), Some(13.95));
        assert_eq!(parse_field(b"-0.9713"), Some(-0.9713));
        assert_eq!(parse_field(b"+1.0000"), Some(1.0));
        for bad in [
            &b"       "[..],
            b"  1 .00",
            b"  -.123",
            b"  12.3x",
            b"  12.",
            b"1.2.3 4",
            b" 1.00",
        ] {
            assert_eq!(parse_field(bad), None, "{:?}", String::from_utf8_lossy(bad));
        }
    }
}
