//! Binary record layout (`f`), the 3SPACE packed format. The logical record is `0`,
//! station, status, then 16-bit little-endian two's-complement values in list order. On
//! the wire it goes in groups of up to 7 bytes: each byte's low 7 bits, then one byte whose
//! bit i is the top bit of byte i of the group. The first wire byte of a record has its top
//! bit set as a sync mark; every other wire byte has it clear.

use super::list::{Item, OutputList};
use super::record::{BinaryScale, DataRecord, RecordError, Units, valid_status};

/// The sync mark on a record's first wire byte.
pub const SYNC: u8 = 0x80;

/// Packs logical bytes into wire bytes (appended to `out`) and sets the sync mark.
pub fn pack(logical: &[u8], out: &mut Vec<u8>) {
    let start = out.len();
    for group in logical.chunks(7) {
        let mut tops = 0u8;
        for (i, &b) in group.iter().enumerate() {
            out.push(b & 0x7f);
            tops |= (b >> 7) << i;
        }
        out.push(tops);
    }
    if let Some(first) = out.get_mut(start) {
        *first |= SYNC;
    }
}

/// Unpacks a whole wire record; the sync mark is dropped from the first byte.
pub fn unpack(wire: &[u8]) -> Result<Vec<u8>, RecordError> {
    match wire.first() {
        Some(&b) if b & SYNC != 0 => {}
        _ => return Err(RecordError::Sync(0)),
    }
    if let Some(i) = wire.iter().skip(1).position(|&b| b & SYNC != 0) {
        return Err(RecordError::Sync(i + 1));
    }
    let mut logical = Vec::with_capacity(wire.len());
    let mut at = 0;
    while at < wire.len() {
        let rest = wire.len() - at;
        // A group is 1..=7 data bytes and its top-bits byte.
        let n = (rest - 1).min(7);
        if n == 0 {
            return Err(RecordError::Sync(at));
        }
        let tops = wire[at + n];
        if tops >> n != 0 {
            return Err(RecordError::Sync(at + n));
        }
        for i in 0..n {
            let low = if at + i == 0 {
                wire[0] & !SYNC
            } else {
                wire[at + i]
            };
            logical.push(low | ((tops >> i) & 1) << 7);
        }
        at += n + 1;
    }
    Ok(logical)
}

fn per_count(item: Item, units: Units, scale: &BinaryScale) -> f64 {
    match item {
        Item::Position => scale.position_per_count(units),
        Item::Euler => scale.angle_deg_per_count,
        _ => 1.0 / 32767.0,
    }
}

/// Appends `rec` as a binary wire record laid out by `list`.
pub fn encode(
    rec: &DataRecord,
    list: &OutputList,
    units: Units,
    scale: &BinaryScale,
    out: &mut Vec<u8>,
) {
    let mut logical = vec![b'0', b'0' + rec.station.min(9), rec.status];
    for &item in list.items() {
        let k = per_count(item, units, scale);
        for &v in rec.values(item) {
            let counts = if v.is_finite() { (v / k).round() } else { 0.0 };
            let counts = counts.clamp(i16::MIN as f64, i16::MAX as f64) as i16;
            logical.extend_from_slice(&counts.to_le_bytes());
        }
    }
    pack(&logical, out);
}

/// Parses a whole binary wire record of exactly `list.binary_wire_len()` bytes.
pub fn parse(
    wire: &[u8],
    list: &OutputList,
    units: Units,
    scale: &BinaryScale,
    stations: &[u8],
) -> Result<DataRecord, RecordError> {
    let expected = list.binary_wire_len();
    if wire.len() != expected {
        return Err(RecordError::Length {
            expected,
            got: wire.len(),
        });
    }
    let logical = unpack(wire)?;
    let (header, mut values) = logical.split_at(3);
    if header[0] != b'0' {
        return Err(RecordError::Header(header[0]));
    }
    let station = header[1].wrapping_sub(b'0');
    if !stations.contains(&station) {
        return Err(RecordError::Station(header[1]));
    }
    if !valid_status(header[2]) {
        return Err(RecordError::Status(header[2]));
    }
    let mut rec = DataRecord {
        station,
        status: header[2],
        ..DataRecord::default()
    };
    for &item in list.items() {
        let n = item.value_count();
        if n == 0 {
            continue;
        }
        let k = per_count(item, units, scale);
        let mut v = [0.0; 4];
        for (slot, pair) in v.iter_mut().zip(values.chunks_exact(2).take(n)) {
            *slot = f64::from(i16::from_le_bytes([pair[0], pair[1]])) * k;
        }
        rec.set_values(item, &v[..n]);
        values = values.get(2 * n..).unwrap_or_default();
    }
    Ok(rec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_marks_only_the_first_byte_and_unpacks_back() {
        let logical: Vec<u8> = (0..17u8).map(|i| i.wrapping_mul(37) | 0x80).collect();
        let mut wire = Vec::new();
        pack(&logical, &mut wire);
        assert_eq!(wire.len(), 20);
        assert!(wire[0] & SYNC != 0);
        assert!(wire[1..].iter().all(|b| b & SYNC == 0));
        assert_eq!(unpack(&wire).unwrap(), logical);
    }
}
