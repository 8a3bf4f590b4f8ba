//! The handlers' side of the sim thread: `SimHandle` sends inputs (bounded, never waiting for
//! room) and reads frames, the frame log and the scene's `SceneInfo`. Owns the channel's far
//! end and the shared frame log's reading; must not touch the world.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError};
use std::sync::{Arc, Mutex};

use axum::extract::ws::Utf8Bytes;
use tokio::sync::{oneshot, watch};

use super::input::{Reply, SimError, SimInput};
use crate::metrics::Metrics;
use crate::scene_json::SceneJson;
use crate::wire::{Frame, HelloBody};

/// Inputs waiting for the sim thread; beyond this, requests are answered "busy".
pub const INPUT_QUEUE: usize = 1024;
/// Frames kept for clients that fell behind; about 2 s at 60 frames/s.
pub const FRAME_LOG: usize = 128;

/// The newest frames, oldest first, at most `FRAME_LOG`: written by the sim thread.
pub type FrameLog = Arc<Mutex<VecDeque<Arc<Frame>>>>;

/// What a scene's clients need: published on every scene change.
#[derive(Debug)]
pub struct SceneInfo {
    pub generation: u64,
    pub scene: Arc<SceneJson>,
    pub hello: HelloBody,
    /// The hello's text, encoded once: every client of the scene is sent these same bytes.
    pub hello_text: Utf8Bytes,
}

impl SceneInfo {
    pub fn new(generation: u64, scene: Arc<SceneJson>, hello: HelloBody) -> SceneInfo {
        SceneInfo {
            generation,
            scene,
            hello_text: Utf8Bytes::from(hello.to_json()),
            hello,
        }
    }
}

/// The handlers' side: send inputs, read frames and scene info.
#[derive(Clone)]
pub struct SimHandle {
    pub(super) tx: SyncSender<SimInput>,
    pub frames: watch::Receiver<Arc<Frame>>,
    pub scene: watch::Receiver<Arc<SceneInfo>>,
    pub log: FrameLog,
    /// Set by a client that needs a full frame; the next publish makes one.
    pub want_full: Arc<AtomicBool>,
    pub(super) metrics: Arc<Metrics>,
}

impl SimHandle {
    /// Sends an input without waiting (bounded: refused when the queue is full).
    pub fn send(&self, input: SimInput) -> Result<(), SimError> {
        self.tx.try_send(input).map_err(|e| match e {
            TrySendError::Full(_) => {
                self.metrics
                    .inputs_refused_busy_total
                    .fetch_add(1, Ordering::Relaxed);
                SimError::Busy
            }
            TrySendError::Disconnected(_) => SimError::Stopped,
        })
    }

    /// Sends an input and waits for the sim thread's answer.
    pub async fn ask<T>(&self, make: impl FnOnce(Reply<T>) -> SimInput) -> Result<T, SimError> {
        let (tx, rx) = oneshot::channel();
        self.send(make(tx))?;
        rx.await.map_err(|_| SimError::Stopped)?
    }

    /// Frames after `seq` still in the log, oldest first (empty if none or if they are gone).
    pub fn frames_after(&self, seq: u64, upto: u64) -> Option<Vec<Arc<Frame>>> {
        let log = self.log.lock().expect("frame log poisoned");
        let first = log.front()?.seq;
        if seq + 1 < first {
            return None;
        }
        Some(
            log.iter()
                .filter(|f| f.seq > seq && f.seq <= upto)
                .cloned()
                .collect(),
        )
    }
}
