//! The simulation thread: the only owner of the `World`. It steps at a fixed rate with a
//! bounded catch-up, drains a bounded input channel (`SimInput`) before each step, moves each
//! container by whatever controls it (a keyframe path, a controller's grab or a tracker,
//! glided or smoothed every step; one at a time), and publishes frames (encoded once) through a
//! latest-wins `watch` plus a short log for clients that fell a few frames behind. Every
//! input, live or replayed, becomes a recorded `record::Input` and goes through one `apply`,
//! which hands it to the recorder; a replay applies recorded inputs at the steps they were
//! recorded at. Must not: block on clients or do IO; every reply is a non-blocking oneshot send.
//!
//! Its files, each importing only those above it in this list (this one starts the thread):
//!
//! - `input`: `SimInput`, `SimError`, `SimStatus`, `PathTimes`: the thread's vocabulary.
//! - `handle`: `SimHandle` and `SceneInfo`: the handlers' side.
//! - `glide`: a controller's or the API's poses reached over one input interval.
//! - `control`: who moves each container (`Control`) and its rules.
//! - `gauges`: the loop's per-second gauges.
//! - `world_owner`: `Sim`, the state the thread owns; frames, snapshots, look-ups.
//! - `apply`: the one path by which a recorded input changes the world.
//! - `live`: a live input checked for its sender and turned into a recorded one.
//! - `replay`: a recording's entries, applied at their steps, refusals reported.
//! - `clock`: the fixed-rate loop: inputs, controlled moves, steps, lapses, frames.

mod apply;
mod clock;
mod control;
mod gauges;
mod glide;
mod handle;
mod input;
mod live;
mod replay;
mod world_owner;

#[cfg(test)]
mod testing;

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::sync_channel;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use liquid::World;
use tokio::sync::watch;

use crate::metrics::Metrics;
use crate::record::{Input, MODEL_VERSION};
use crate::scene_json::SceneJson;
use crate::wire::{FrameContext, FrameEncoder, HelloBody, NO_HOLDER, ServerRates, WorldOrigin};
use control::Control;
use gauges::StepGauges;
use world_owner::Sim;

pub use control::{GRAB_TIMEOUT, TRACKER_SILENCE};
pub use handle::{FRAME_LOG, INPUT_QUEUE, SceneInfo, SimHandle};
pub use input::{MAX_STEP_REQUEST, PathTimes, Reply, SimError, SimInput, SimStatus};
pub use world_owner::{Session, SimConfig};

/// The running thread; `stop` ends and joins it.
pub struct SimThread {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<()>,
}

impl SimThread {
    pub fn stop(self) {
        self.stop.store(true, Ordering::Relaxed);
        if self.thread.join().is_err() {
            tracing::error!("the simulation thread panicked");
        }
    }
}

/// The world's first generation: the one `start` is given.
const FIRST_GENERATION: u64 = 1;

pub fn start(
    world: World,
    scene: Arc<SceneJson>,
    config: SimConfig,
    metrics: Arc<Metrics>,
    session: Session,
) -> std::io::Result<(SimThread, SimHandle)> {
    let (tx, rx) = sync_channel(INPUT_QUEUE);
    let mut encoder = FrameEncoder::default();
    let count = world.containers().len();
    let first = encoder.publish(
        &world,
        FrameContext {
            holders: &vec![NO_HOLDER; count],
            paused: false,
            seq: 0,
            generation: FIRST_GENERATION,
            with_full: true,
            heartbeat: true,
            rates: ServerRates::default(),
        },
    );
    let (frames_tx, frames) = watch::channel(Arc::new(first));
    let info = SceneInfo::new(
        FIRST_GENERATION,
        scene.clone(),
        HelloBody::new(
            &world,
            scene.clone(),
            WorldOrigin::at_start(),
            (config.rate, config.stream_rate),
        ),
    );
    let (scene_tx, scene_rx) = watch::channel(Arc::new(info));
    let log = Arc::new(Mutex::new(VecDeque::with_capacity(FRAME_LOG)));
    let want_full = Arc::new(AtomicBool::new(false));
    let stop = Arc::new(AtomicBool::new(false));
    let (recorder, replay) = match session {
        Session::Live(recorder) => (recorder, None),
        Session::Replay(entries) => (None, Some(VecDeque::from(entries))),
    };
    let sim = Sim {
        controls: vec![Control::Free; count],
        recorder,
        replay,
        world,
        scene,
        generation: FIRST_GENERATION,
        paused: false,
        encoder,
        seq: 0,
        frames_tx,
        scene_tx,
        log: log.clone(),
        want_full: want_full.clone(),
        metrics: metrics.clone(),
        config,
        holder_buf: Vec::with_capacity(count),
        steps_dropped: 0,
        gauges: StepGauges::starting(Instant::now()),
    };
    if let Some(r) = &sim.recorder {
        // Generation 0: the world the start builds is generation 1.
        let start = Input::Start {
            scene: Box::new(sim.scene.as_ref().clone()),
            smoothing_s: config.smoothing_s,
            model_version: MODEL_VERSION,
        };
        r.record(0, 0, start);
    }
    let thread = {
        let stop = stop.clone();
        std::thread::Builder::new()
            .name("sim".into())
            .spawn(move || sim.run(&rx, &stop))?
    };
    let handle = SimHandle {
        tx,
        frames,
        scene: scene_rx,
        log,
        want_full,
        metrics,
    };
    Ok((SimThread { stop, thread }, handle))
}
