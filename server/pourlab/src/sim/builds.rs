//! Scene builds for the live world (`PUT /api/scene`, a reset): checked against the server's
//! limits first (ids, lengths, a budget of faces), then built on a thread of their own, one
//! at a time (another asks while one runs: `SimError::Building`), and swapped in by the sim
//! thread, which keeps stepping meanwhile. At shutdown (`stop_all`) a build in progress gives
//! up, its asker is answered at once, and none starts. Owns the build thread and its slot;
//! must not touch the world (the swap is a `SimInput::Replace`).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::SyncSender;

use tokio::sync::{oneshot, watch};

use super::input::{SimError, SimInput, SimStatus};
use crate::metrics::Metrics;
use crate::scene_json::SceneJson;

/// The builds' shared state: the one slot, the budget, and the shutdown flag.
pub struct Builds {
    /// Taken from the start of a build until its world is swapped in (or it fails).
    running: AtomicBool,
    /// Most faces a scene may give (`scene_json::faces`).
    max_faces: usize,
    /// Set once, at shutdown: a build gives up at its next container or region, and a long
    /// `/api/sim/step` at its next frame check.
    stopping: Arc<AtomicBool>,
    /// The same, for askers waiting on a build: they are answered at once.
    stopped: watch::Sender<bool>,
    metrics: Arc<Metrics>,
}

impl Builds {
    pub fn new(max_faces: usize, metrics: Arc<Metrics>) -> Builds {
        Builds {
            running: AtomicBool::new(false),
            max_faces,
            stopping: Arc::new(AtomicBool::new(false)),
            stopped: watch::Sender::new(false),
            metrics,
        }
    }

    /// The flag the sim thread and its builds look at (set by [`Builds::stop_all`]).
    pub fn stopping(&self) -> Arc<AtomicBool> {
        self.stopping.clone()
    }

    pub fn stop_all(&self) {
        self.stopping.store(true, Ordering::Relaxed);
        self.stopped.send_replace(true);
    }

    /// The slot, if no build holds it.
    fn claim(self: &Arc<Self>) -> Result<Slot, SimError> {
        let claimed =
            self.running
                .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed);
        if claimed.is_err() {
            self.metrics
                .scene_builds_refused_busy_total
                .fetch_add(1, Ordering::Relaxed);
            return Err(SimError::Building);
        }
        self.metrics.scene_build_running.store(1, Ordering::Relaxed);
        Ok(Slot(self.clone()))
    }
}

/// The one build slot, given back when dropped (by the build thread, after the swap).
struct Slot(Arc<Builds>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0
            .metrics
            .scene_build_running
            .store(0, Ordering::Relaxed);
        self.0.running.store(false, Ordering::Release);
    }
}

/// Checks `scene`, builds its world off the sim thread and has the sim thread swap it in.
/// The slot stays taken until the swap is done even if the asker goes away, so that two
/// builds never run at once.
pub(super) async fn build_and_swap(
    builds: &Arc<Builds>,
    tx: &SyncSender<SimInput>,
    scene: Arc<SceneJson>,
) -> Result<SimStatus, SimError> {
    scene
        .check_limits(builds.max_faces)
        .map_err(|e| SimError::Invalid(e.to_string()))?;
    let slot = builds.claim()?;
    if builds.stopping.load(Ordering::Relaxed) {
        return Err(SimError::Stopped);
    }
    let (done_tx, done) = oneshot::channel();
    let tx = tx.clone();
    std::thread::Builder::new()
        .name("build".into())
        .spawn(move || {
            let result = build_then_swap(&slot.0.stopping, &tx, scene);
            drop(slot);
            // The asker may have gone (timed out, or the server is stopping).
            let _ = done_tx.send(result);
        })
        .map_err(|e| {
            tracing::error!("cannot start a build thread: {e}");
            SimError::Stopped
        })?;
    let mut stopped = builds.stopped.subscribe();
    tokio::select! {
        result = done => result.unwrap_or(Err(SimError::Stopped)),
        _ = stopped.wait_for(|s| *s) => Err(SimError::Stopped),
    }
}

/// On the build thread: the world, then the swap, waited for.
fn build_then_swap(
    stopping: &AtomicBool,
    tx: &SyncSender<SimInput>,
    scene: Arc<SceneJson>,
) -> Result<SimStatus, SimError> {
    let world = match scene.build_world_cancellable(stopping) {
        Ok(world) => Box::new(world),
        Err(e) if e.is_cancelled() => return Err(SimError::Stopped),
        Err(e) => return Err(SimError::Invalid(e.to_string())),
    };
    let (reply, answer) = oneshot::channel();
    // Blocking here is this thread's own wait: the sim thread drains the queue every step.
    tx.send(SimInput::Replace {
        world,
        scene,
        reply,
    })
    .map_err(|_| SimError::Stopped)?;
    answer.blocking_recv().unwrap_or(Err(SimError::Stopped))
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use crate::record::Input;
    use crate::sim::testing::{started, state, until};
    use crate::sim::{Session, SimInput};

    /// The state without what depends on the machine (steps the loop dropped).
    fn comparable(state: &crate::snapshot::StateJson) -> serde_json::Value {
        let mut value = serde_json::to_value(state).unwrap();
        value["report"]["steps_dropped"] = serde_json::Value::Null;
        value
    }

    /// A world built off the sim thread enters at whatever step the build ends; the recording
    /// notes that step, so the replay, which builds it on the sim thread at that step, ends in
    /// the same world bit for bit.
    #[tokio::test]
    async fn a_swapped_in_world_is_recorded_at_its_step_and_replays_exactly() {
        let dir = pourlab_e2e::temp::TempDir::new("swap-step");
        let path = dir.file("session.jsonl");
        let (recorder, writer) = crate::record::start(&path).unwrap();
        let (thread, sim, _) = started(Session::Live(Some(recorder)));
        until(&sim, "the first world to run a while", |s| s.step > 50).await;
        let (pour, _) = crate::scenes::load("pour").unwrap();
        let swapped = sim.replace(Arc::new(pour)).await.unwrap();
        assert_eq!(swapped.generation, 2);
        until(&sim, "the new world to run a while", |s| {
            s.generation == 2 && s.step > 300
        })
        .await;
        sim.ask(|reply| SimInput::Pause { reply }).await.unwrap();
        let live = state(&sim).await;
        assert!(thread.stop());
        drop(sim);
        writer.finish();

        let recording = crate::record::load(&path).unwrap();
        let scene = recording
            .entries
            .iter()
            .find(|e| matches!(e.input, Input::Scene(_)))
            .expect("the new scene is recorded");
        assert!(
            scene.generation == 1 && scene.step > 50,
            "stamped where it was swapped in: {scene:?}"
        );
        let (thread, replay, _) = started(Session::Replay(recording.entries));
        let replayed = until(&replay, "the replay to end", |s| s.paused).await;
        assert_eq!(comparable(&replayed), comparable(&live));
        thread.stop();
    }
}
