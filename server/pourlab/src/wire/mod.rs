//! The WebSocket wire format of `docs/wire.md`: the JSON hello ([`hello`]) and the binary
//! frames ([`frame`]). Owns encoding only (the serialisable counterparts of model types live
//! here): frames are encoded once by the sim thread and the same `Bytes` go to every socket;
//! `merge` joins the frames a lagging client missed without re-encoding them.

pub mod frame;
pub mod hello;

pub use frame::{FrameContext, FrameEncoder};
pub use hello::{
    HelloBody, HelloContainer, HelloMesh, HelloRegion, HelloSource, ResetBy, ResetReason,
    WorldOrigin, WorldReset, level_method_name, scene_name,
};

use bytes::{BufMut, Bytes, BytesMut};
use std::sync::Arc;

/// 2: container records end with per-region records (concave containers, section 4).
pub const PROTOCOL: u8 = 2;
pub const KIND_FRAME: u8 = 1;
pub const FLAG_PAUSED: u32 = 1;
/// The frame lists every particle in flight: drop all particles first.
pub const FLAG_RESYNC: u32 = 2;
/// Bytes before the first container record.
pub const HEADER_LEN: usize = 72;
pub const EMISSION_LEN: usize = 36;
pub const END_LEN: usize = 8;
pub const NO_HOLDER: u16 = 0xFFFF;
/// A region's surface group when it has no surface.
pub const NO_GROUP: u16 = 0xFFFF;
/// Bytes of a region record before its surface polygon.
pub const REGION_LEN: usize = 16;
pub const REGION_HAS_SURFACE: u8 = 1;
pub const END_CAPTURED: u8 = 0;
pub const END_LANDED: u8 = 1;
/// Event bytes kept between two frames before the sim gives up on deltas and publishes a
/// full frame instead (a long `/api/sim/step` with a running tap would otherwise grow it
/// without bound).
pub const MAX_PENDING_EVENT_BYTES: usize = 4 << 20;

/// One published frame, encoded once.
#[derive(Debug)]
pub struct Frame {
    pub seq: u64,
    /// Which scene (hello) the frame belongs to.
    pub generation: u64,
    pub step: u64,
    pub time: f64,
    /// The whole frame as published: a delta, or a full frame when `resync`.
    pub message: Bytes,
    pub resync: bool,
    /// Length of header and container records within `message`.
    pub head_len: usize,
    pub emission_count: u32,
    pub end_count: u32,
    /// A full version of this frame for clients that asked for one (new or lagging).
    pub full: Option<Bytes>,
}

impl Frame {
    fn emissions(&self) -> &[u8] {
        let start = self.head_len + 4;
        &self.message[start..start + self.emission_count as usize * EMISSION_LEN]
    }
    fn ends(&self) -> &[u8] {
        let start = self.head_len + 4 + self.emission_count as usize * EMISSION_LEN + 4;
        &self.message[start..start + self.end_count as usize * END_LEN]
    }
}

/// Joins consecutive frames into one: the last frame's header and containers, everyone's
/// emissions then everyone's ends. `frames[0]` follows what the client has, or is a resync.
pub fn merge(frames: &[Arc<Frame>]) -> Bytes {
    let last = frames.last().expect("merge of no frames");
    let emissions: u32 = frames.iter().map(|f| f.emission_count).sum();
    let ends: u32 = frames.iter().map(|f| f.end_count).sum();
    let mut out = BytesMut::with_capacity(
        last.head_len + 8 + emissions as usize * EMISSION_LEN + ends as usize * END_LEN,
    );
    out.put_slice(&last.message[..last.head_len]);
    if frames[0].resync {
        let flags = u32::from_le_bytes(out[4..8].try_into().expect("4 bytes")) | FLAG_RESYNC;
        out[4..8].copy_from_slice(&flags.to_le_bytes());
    }
    out.put_u32_le(emissions);
    frames.iter().for_each(|f| out.put_slice(f.emissions()));
    out.put_u32_le(ends);
    frames.iter().for_each(|f| out.put_slice(f.ends()));
    out.freeze()
}

/// What the tests of the wire format share: a world with particles in flight and a walk over
/// a frame per docs/wire.md.
#[cfg(test)]
pub(crate) mod testing {
    use super::*;
    use crate::scenes;
    use liquid::World;

    /// A running (unpaused) world's frame, nobody holding anything, no full version.
    pub fn running(seq: u64) -> FrameContext<'static> {
        FrameContext {
            holders: &[],
            paused: false,
            seq,
            generation: 1,
            with_full: false,
        }
    }

    pub fn world() -> World {
        let (_, scene) = scenes::load("thesis").unwrap();
        let mut w = World::new(&scene).unwrap();
        for _ in 0..200 {
            w.step();
        }
        w
    }

    pub fn u32_at(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }

    /// Walks a frame per docs/wire.md; returns (flags, emissions, ends).
    pub fn decode_counts(b: &[u8]) -> (u32, u32, u32) {
        assert_eq!((b[0], b[1]), (PROTOCOL, KIND_FRAME));
        let containers = u16::from_le_bytes([b[2], b[3]]);
        let mut at = HEADER_LEN;
        for _ in 0..containers {
            let s = u16::from_le_bytes([b[at + 40], b[at + 41]]) as usize;
            at += 44 + s * 12;
            let regions = u16::from_le_bytes([b[at], b[at + 1]]);
            at += 4;
            for _ in 0..regions {
                let s = u16::from_le_bytes([b[at + 14], b[at + 15]]) as usize;
                at += REGION_LEN + s * 12;
            }
        }
        let e = u32_at(b, at);
        at += 4 + e as usize * EMISSION_LEN;
        let k = u32_at(b, at);
        at += 4 + k as usize * END_LEN;
        assert_eq!(at, b.len(), "frame length");
        (u32_at(b, 4), e, k)
    }
}

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;

    #[test]
    fn merge_sums_events_and_keeps_the_latest_head() {
        let mut w = world();
        let mut enc = FrameEncoder::default();
        let mut frames = Vec::new();
        for seq in 0..3 {
            for _ in 0..10 {
                w.step();
                enc.record(w.events());
            }
            frames.push(Arc::new(enc.publish(&w, running(seq))));
        }
        let merged = merge(&frames);
        let (_, e, k) = decode_counts(&merged);
        assert_eq!(e, frames.iter().map(|f| f.emission_count).sum::<u32>());
        assert_eq!(k, frames.iter().map(|f| f.end_count).sum::<u32>());
        assert_eq!(
            merged[..frames[2].head_len],
            frames[2].message[..frames[2].head_len]
        );
    }
}
