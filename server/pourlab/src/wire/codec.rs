//! The wire's compact integers (docs/wire.md "Encodings"): LEB128 varints, zigzag for signed
//! values, and the fixed quanta particle events are rounded to. Owns the byte-level helpers
//! that the frame and event encoders share; knows nothing of what the numbers mean.

use bytes::BufMut;

/// Particle positions are sent in units of 0.1 mm, velocities of 1 mm/s, times of 0.1 ms.
pub const POSITION_QUANTUM_M: f64 = 1e-4;
pub const VELOCITY_QUANTUM_M_PER_S: f64 = 1e-3;
pub const TIME_QUANTUM_S: f64 = 1e-4;

/// Appends `v` as an unsigned LEB128 varint (7 bits a byte, low first).
pub fn put_varint(out: &mut impl BufMut, mut v: u64) {
    while v >= 0x80 {
        out.put_u8((v as u8) | 0x80);
        v >>= 7;
    }
    out.put_u8(v as u8);
}

/// Signed values go through zigzag (0, -1, 1, -2, ... → 0, 1, 2, 3, ...), then a varint.
pub fn put_signed(out: &mut impl BufMut, v: i64) {
    put_varint(out, ((v << 1) ^ (v >> 63)) as u64);
}

/// `x / quantum` rounded half away from zero (the viewer rounds the same way).
pub fn quantise(x: f64, quantum: f64) -> i64 {
    (x / quantum).round() as i64
}

pub fn quantise3(v: [f64; 3], quantum: f64) -> [i64; 3] {
    v.map(|x| quantise(x, quantum))
}

/// Appends a section body as `varint length, bytes`.
pub fn put_section(out: &mut impl BufMut, body: &[u8]) {
    put_varint(out, body.len() as u64);
    out.put_slice(body);
}

/// Reads a varint the server wrote itself at `at` (a catch-up re-reads its own frames).
pub fn read_varint(b: &[u8], at: &mut usize) -> u64 {
    let (mut v, mut shift) = (0u64, 0);
    loop {
        let byte = b[*at];
        *at += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte < 0x80 {
            return v;
        }
        shift += 7;
    }
}

pub fn read_signed(b: &[u8], at: &mut usize) -> i64 {
    let z = read_varint(b, at);
    (z >> 1) as i64 ^ -((z & 1) as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_and_zigzag_round_trip() {
        let mut out = Vec::new();
        let values = [
            0i64,
            -1,
            1,
            63,
            -64,
            64,
            1 << 40,
            i64::MIN / 2,
            i64::MAX / 2,
        ];
        for v in values {
            put_signed(&mut out, v);
        }
        put_varint(&mut out, u64::MAX);
        let mut at = 0;
        for v in values {
            assert_eq!(read_signed(&out, &mut at), v);
        }
        assert_eq!(read_varint(&out, &mut at), u64::MAX);
        assert_eq!(at, out.len());
        let mut one = Vec::new();
        put_signed(&mut one, -64);
        assert_eq!(one.len(), 1, "small values take one byte");
        assert_eq!(quantise(-0.00005, 1e-4), -1, "half away from zero");
    }
}
