//! Arbitrary bytes into the decoder, in every format and with status records on and off,
//! split at a point the input chooses: it must never panic, and the bytes it reports as
//! skipped plus those it still holds can never exceed what it was given.
#![no_main]

use isotrak::codec::{Decoder, DecoderConfig, Format, OutputList, Units};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&selector, bytes)) = data.split_first() else {
        return;
    };
    let lists = ["2,4,1", "2,11,1", "2,11", "0,2,0,5,6,7,1", "4"];
    let list: OutputList = lists[usize::from(selector) % lists.len()].parse().unwrap();
    let cfg = DecoderConfig {
        format: if selector & 0x10 != 0 {
            Format::Binary
        } else {
            Format::Ascii
        },
        list,
        units: if selector & 0x20 != 0 {
            Units::Centimetres
        } else {
            Units::Inches
        },
        text_status: selector & 0x80 == 0,
        ..DecoderConfig::default()
    };
    let mut d = Decoder::new(cfg);
    d.expect_status(selector & 0x40 != 0);
    let split = usize::from(selector) * bytes.len() / 256;
    let (a, b) = bytes.split_at(split);
    for part in [a, b] {
        d.push(part);
        while let Some(s) = d.next_sample() {
            assert!(s.orientation.iter().all(|v| v.is_finite()));
            assert!(s.position_m.iter().all(|v| v.is_finite()));
        }
    }
    let stats = d.stats();
    assert!(stats.garbage_bytes + d.buffered() as u64 <= bytes.len() as u64);
});
