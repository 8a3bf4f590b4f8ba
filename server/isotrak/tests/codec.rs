//! Codec at its boundary: hand-written fixtures from the protocol text, round trips, and
//! the decoder's recovery from garbage, odd lengths and truncation.

use isotrak::codec::{
    BinaryScale, Command, CommandReader, DataRecord, Decoder, DecoderConfig, Format, Item,
    OrientationSource, OutputList, Record, STATUS_LEN, Sample, Units, encode_record,
};
use isotrak::pose;
use proptest::prelude::*;

fn config(format: Format, list: &str, units: Units) -> DecoderConfig {
    DecoderConfig {
        format,
        list: list.parse().unwrap(),
        units,
        ..DecoderConfig::default()
    }
}

fn decode_all(cfg: &DecoderConfig, bytes: &[u8]) -> (Vec<Record>, Decoder) {
    let mut d = Decoder::new(cfg.clone());
    d.push(bytes);
    let out = std::iter::from_fn(|| d.next_record()).collect();
    (out, d)
}

fn samples(cfg: &DecoderConfig, bytes: &[u8]) -> Vec<Sample> {
    let mut d = Decoder::new(cfg.clone());
    d.push(bytes);
    std::iter::from_fn(|| d.next_sample()).collect()
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

fn record(station: u8, position: [f64; 3], euler: [f64; 3], list: &OutputList) -> DataRecord {
    DataRecord::from_pose(
        station,
        b' ',
        position,
        pose::quat_from_euler_deg(euler),
        list,
    )
}

fn encode(rec: &DataRecord, cfg: &DecoderConfig) -> Vec<u8> {
    let mut out = Vec::new();
    encode_record(
        rec,
        &cfg.list,
        cfg.format,
        cfg.units,
        &cfg.binary_scale,
        &mut out,
    );
    out
}

const ASCII_241: &[u8; 47] = b"01   10.28 -13.95   5.00  90.00  -0.50 180.00\r\n";
const ASCII_2111: &[u8; 54] = b"02*  -1.50   2.25  30.00 0.7071 0.0000 0.7071 0.0000\r\n";
/// x = 16384, y = -16384, z = 1, qw = 32767, qx = 0, qy = -1, qz = 0 counts, station 1.
const BINARY_211: [u8; 20] = [
    0xB0, 0x31, 0x20, 0x00, 0x40, 0x00, 0x40, 0x40, // '0' '1' ' ' x.lo x.hi y.lo y.hi | tops
    0x01, 0x00, 0x7F, 0x7F, 0x00, 0x00, 0x7F, 0x44, // z qw qx qy.lo | tops
    0x7F, 0x00, 0x00, 0x01, // qy.hi qz | tops
];

#[test]
fn ascii_241_fixture_decodes() {
    let cfg = config(Format::Ascii, "2,4,1", Units::Inches);
    let s = samples(&cfg, ASCII_241);
    assert_eq!(s.len(), 1);
    let s = &s[0];
    assert_eq!((s.station, s.status), (1, b' '));
    assert!(close(&s.position, &[10.28, -13.95, 5.0], 1e-12));
    assert!(close(
        &s.position_m,
        &[10.28 * 0.0254, -13.95 * 0.0254, 5.0 * 0.0254],
        1e-12
    ));
    assert_eq!(s.orientation_from, OrientationSource::Euler);
    let q = pose::quat_from_euler_deg([90.0, -0.5, 180.0]);
    assert!(pose::angle_between_deg(s.orientation, q) < 1e-9);
    let (recs, _) = decode_all(&cfg, ASCII_241);
    let Record::Data(d) = &recs[0] else {
        panic!("not data")
    };
    assert_eq!(encode(d, &cfg), ASCII_241);
}

#[test]
fn ascii_2111_fixture_decodes_in_centimetres() {
    let cfg = config(Format::Ascii, "2,11,1", Units::Centimetres);
    let s = samples(&cfg, ASCII_2111);
    assert_eq!(s.len(), 1);
    assert_eq!((s[0].station, s[0].status), (2, b'*'));
    assert!(close(&s[0].position_m, &[-0.015, 0.0225, 0.30], 1e-12));
    assert_eq!(s[0].orientation_from, OrientationSource::Quaternion);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(close(&s[0].orientation, &[h, 0.0, h, 0.0], 1e-4));
}

#[test]
fn binary_211_fixture_decodes() {
    let cfg = config(Format::Binary, "2,11", Units::Inches);
    let s = samples(&cfg, &BINARY_211);
    assert_eq!(s.len(), 1);
    let k = 65.48 / 32767.0;
    assert!(close(
        &s[0].position,
        &[16384.0 * k, -16384.0 * k, k],
        1e-12
    ));
    let (recs, _) = decode_all(&cfg, &BINARY_211);
    let Record::Data(d) = &recs[0] else {
        panic!("not data")
    };
    assert!(close(
        &d.quaternion.unwrap(),
        &[1.0, 0.0, -1.0 / 32767.0, 0.0],
        1e-12
    ));
    assert_eq!(encode(d, &cfg), BINARY_211);
}

#[test]
fn binary_euler_uses_the_angle_scale_setting() {
    let mut cfg = config(Format::Binary, "2,4", Units::Centimetres);
    cfg.binary_scale = BinaryScale {
        position_full_scale_in: 65.48,
        angle_deg_per_count: 0.01,
    };
    let rec = record(1, [100.0, -50.0, 3.0], [123.45, -45.0, 10.0], &cfg.list);
    let back = samples(&cfg, &encode(&rec, &cfg));
    assert!(close(
        &back[0].position,
        &rec.position.unwrap(),
        166.32 / 32767.0
    ));
    let q = pose::quat_from_euler_deg([123.45, -45.0, 10.0]);
    assert!(pose::angle_between_deg(back[0].orientation, q) < 0.02);
}

#[test]
fn status_record_is_kept_raw_only_when_expected() {
    let raw: &[u8; STATUS_LEN] = b"21S03A000ISOTRAK2  \r\n";
    let cfg = config(Format::Ascii, "2,4,1", Units::Inches);
    let mut d = Decoder::new(cfg);
    d.expect_status(true);
    d.push(raw);
    d.push(ASCII_241);
    assert!(matches!(d.next_record(), Some(Record::Status(s)) if &s.raw == raw));
    assert!(matches!(d.next_record(), Some(Record::Data(_))));
    d.expect_status(false);
    d.push(raw);
    d.push(ASCII_241);
    assert!(matches!(d.next_record(), Some(Record::Data(_))));
    assert_eq!(d.stats().garbage_bytes, STATUS_LEN as u64);
}

#[test]
fn a_status_that_is_not_text_is_noise_unless_allowed() {
    let mut raw = *b"21S03A000ISOTRAK2 \r\n ";
    raw[7] = 0x9C;
    for (text_status, want) in [(true, 0), (false, 1)] {
        let cfg = DecoderConfig {
            text_status,
            ..config(Format::Ascii, "2,4,1", Units::Inches)
        };
        let mut d = Decoder::new(cfg);
        d.expect_status(true);
        d.push(&raw);
        while d.next_record().is_some() {}
        assert_eq!(d.stats().status_records, want);
    }
}

const LISTS: [&str; 6] = ["2,4,1", "2,11,1", "2,11", "0,2,0,5,6,7,1", "4,1", "11"];

#[test]
fn every_list_format_and_unit_round_trips() {
    for list in LISTS {
        for format in [Format::Ascii, Format::Binary] {
            for units in [Units::Inches, Units::Centimetres] {
                let cfg = config(format, list, units);
                let rec = record(2, [-12.34, 56.78, 9.1], [-30.0, 15.0, 170.0], &cfg.list);
                let back = samples(&cfg, &encode(&rec, &cfg));
                assert_eq!(back.len(), 1, "{list} {format:?} {units:?}");
                let want = rec.to_sample(units, format, &cfg.list);
                assert!(
                    close(&back[0].position, &want.position, 0.01),
                    "{list} {format:?}"
                );
                assert!(pose::angle_between_deg(back[0].orientation, want.orientation) < 0.1);
                assert_eq!(back[0].orientation_from, want.orientation_from);
                assert_eq!(back[0].list, cfg.list);
            }
        }
    }
}

fn stream(cfg: &DecoderConfig, n: usize) -> (Vec<Vec<u8>>, Vec<u8>) {
    let recs: Vec<Vec<u8>> = (0..n)
        .map(|i| {
            let f = i as f64;
            encode(
                &record(1 + (i % 2) as u8, [f, -f, 2.0 * f], [f, 0.0, -f], &cfg.list),
                cfg,
            )
        })
        .collect();
    let all = recs.concat();
    (recs, all)
}

fn formats() -> [DecoderConfig; 3] {
    [
        config(Format::Ascii, "2,4,1", Units::Inches),
        config(Format::Ascii, "2,11,1", Units::Centimetres),
        config(Format::Binary, "2,11", Units::Inches),
    ]
}

#[test]
fn a_good_record_after_any_garbage_prefix_is_decoded() {
    // Garbage made of header-like bytes and pieces of records, the worst case for sync.
    for cfg in formats() {
        let (recs, _) = stream(&cfg, 2);
        let mut noise = b"0 01 1 0*\r\n  -1.00".to_vec();
        noise.extend_from_slice(&recs[1][..recs[1].len() - 1]);
        noise.extend_from_slice(&[0xB0, 0x31, 0x80, 0xFF, 0x7F]);
        for cut in 0..=noise.len() {
            let mut bytes = noise[..cut].to_vec();
            bytes.extend_from_slice(&recs[0]);
            let got = samples(&cfg, &bytes);
            let want = samples(&cfg, &recs[0]);
            assert_eq!(got.last(), want.last(), "{:?} prefix {cut}", cfg.format);
        }
    }
}

#[test]
fn garbage_at_every_position_loses_only_the_record_it_hits() {
    for cfg in formats() {
        let (recs, all) = stream(&cfg, 3);
        let clean = samples(&cfg, &all);
        let len = recs[0].len();
        for at in 0..=all.len() {
            for junk in [&b"\xff"[..], b"0", b"01 ", b"\r\n", b"\x80\x00"] {
                let mut bytes = all.clone();
                bytes.splice(at..at, junk.iter().copied());
                let got = samples(&cfg, &bytes);
                for (i, s) in clean.iter().enumerate() {
                    let hit = at > i * len && at < (i + 1) * len;
                    assert!(
                        hit || got.contains(s),
                        "{:?} junk {junk:?} at {at}: lost {i}",
                        cfg.format
                    );
                }
            }
        }
    }
}

#[test]
fn every_truncation_is_skipped_and_the_next_record_kept() {
    for cfg in formats() {
        let (recs, _) = stream(&cfg, 2);
        for cut in 0..recs[0].len() {
            let mut bytes = recs[0][..cut].to_vec();
            bytes.extend_from_slice(&recs[1]);
            let (got, d) = decode_all(&cfg, &bytes);
            assert_eq!(got.len(), 1, "{:?} cut {cut}", cfg.format);
            assert_eq!(d.stats().garbage_bytes, cut as u64);
        }
    }
}

#[test]
fn odd_lengths_one_byte_long_or_short_are_rejected_without_loss() {
    let cfg = config(Format::Ascii, "2,4,1", Units::Inches);
    let (recs, _) = stream(&cfg, 2);
    let mut long = recs[0].clone();
    long.insert(10, b'5');
    let mut short = recs[0].clone();
    short.remove(10);
    for bad in [long, short] {
        let mut bytes = bad.clone();
        bytes.extend_from_slice(&recs[1]);
        let (got, d) = decode_all(&cfg, &bytes);
        assert_eq!(got.len(), 1);
        assert!(d.stats().bad_records >= 1);
    }
    // A short record at the end of the stream waits for more bytes rather than failing.
    let (got, d) = decode_all(&cfg, &recs[0][..40]);
    assert!(got.is_empty());
    assert_eq!(d.buffered(), 40);
}

#[test]
fn byte_at_a_time_equals_all_at_once() {
    for cfg in formats() {
        let (_, all) = stream(&cfg, 5);
        let mut d = Decoder::new(cfg.clone());
        let mut got = Vec::new();
        for b in &all {
            d.push(std::slice::from_ref(b));
            got.extend(std::iter::from_fn(|| d.next_sample()));
        }
        assert_eq!(got, samples(&cfg, &all));
        assert_eq!(got.len(), 5);
    }
}

#[test]
fn list_items_fill_the_matching_fields() {
    let list: OutputList = "0,2,0,5,6,7,1".parse().unwrap();
    assert!(list.contains(Item::XCosines));
    let rec = record(1, [1.0, 2.0, 3.0], [10.0, 20.0, 30.0], &list);
    assert!(rec.euler.is_none() && rec.quaternion.is_none());
    assert_eq!(
        rec.to_sample(Units::Inches, Format::Ascii, &list)
            .orientation_from,
        OrientationSource::Cosines
    );
}

proptest! {
    #[test]
    fn command_reader_survives_random_bytes_and_still_reads_a_command(
        noise in proptest::collection::vec(any::<u8>(), 0..300),
    ) {
        let mut r = CommandReader::new();
        for &b in &noise {
            r.push(b);
        }
        // A CR ends whatever the noise left pending; then a command reads as itself.
        let mut got = Vec::new();
        for &b in b"\rO2,11,1\r" {
            got.extend(r.push(b));
        }
        prop_assert_eq!(got.last(), Some(&Command::OutputList(OutputList::position_quaternion())));
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600), status in any::<bool>()) {
        for mut cfg in formats() {
            cfg.stations = vec![1, 2];
            let mut d = Decoder::new(cfg);
            d.expect_status(status);
            for chunk in bytes.chunks(7) {
                d.push(chunk);
                while d.next_record().is_some() {}
            }
            let s = d.stats();
            prop_assert!(s.garbage_bytes + d.buffered() as u64 <= bytes.len() as u64);
        }
    }

    #[test]
    fn records_between_garbage_that_cannot_mimic_a_header_are_all_recovered(
        gaps in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..30), 1..8),
    ) {
        for cfg in formats() {
            let (recs, _) = stream(&cfg, gaps.len());
            let mut bytes = Vec::new();
            let mut junk_len = 0;
            for (gap, rec) in gaps.iter().zip(&recs) {
                let junk: Vec<u8> = match cfg.format {
                    Format::Ascii => gap.iter().map(|&b| if b == b'0' { b'x' } else { b }).collect(),
                    Format::Binary => gap.iter().map(|&b| b & 0x7f).collect(),
                };
                junk_len += junk.len();
                bytes.extend_from_slice(&junk);
                bytes.extend_from_slice(rec);
            }
            let (got, d) = decode_all(&cfg, &bytes);
            prop_assert_eq!(got.len(), recs.len());
            prop_assert_eq!(d.stats().garbage_bytes, junk_len as u64);
        }
    }

    #[test]
    fn arbitrary_garbage_never_costs_more_than_the_first_record(
        junk in proptest::collection::vec(any::<u8>(), 0..200),
    ) {
        for cfg in formats() {
            let (_, all) = stream(&cfg, 4);
            let clean = samples(&cfg, &all);
            let mut bytes = junk.clone();
            bytes.extend_from_slice(&all);
            let got = samples(&cfg, &bytes);
            prop_assert!(got.ends_with(&clean[1..]));
        }
    }
}
