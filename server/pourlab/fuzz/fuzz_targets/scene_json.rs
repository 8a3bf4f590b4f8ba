//! Arbitrary bytes as a scene file (`PUT /api/scene`, `--scene FILE`): parsing must answer
//! `Ok` or an error, never panic; a scene that parses must write back to JSON that parses to
//! the same scene; a world it builds must step without panicking and keep its liquid ledger
//! balanced (the build runs with debug assertions, so the model's own checks run too).
#![no_main]

use libfuzzer_sys::fuzz_target;
use pourlab::scene_json::{SceneJson, parse_scene};

/// Larger inputs mostly spend the fuzzer's time in the JSON tokenizer.
const MAX_INPUT: usize = 16 << 10;
/// Steps per built world: enough for taps to emit and particles to land somewhere.
const STEPS: usize = 20;
/// A scene's taps may ask for any rate: bound what twenty steps can allocate.
const MAX_PARTICLES: usize = 20_000;

fuzz_target!(|data: &[u8]| {
    if data.len() > MAX_INPUT {
        return;
    }
    let Ok((json, _)) = parse_scene(data) else {
        return;
    };
    let written = serde_json::to_vec(&json).expect("a parsed scene serialises");
    let (again, _) = parse_scene(&written).expect("a written scene parses");
    assert_eq!(again, json, "a scene reads back as it was written");
    let Ok(mut world) = SceneJson::build_world(&json) else {
        return;
    };
    assert_eq!(world.containers().len(), json.containers.len());
    world.set_max_particles(MAX_PARTICLES);
    for _ in 0..STEPS {
        world.step();
    }
    let ledger = world.ledger();
    assert!(ledger.balances(), "the ledger drifted: {ledger:?}");
});
