//! Test helpers for the sim thread: a started thesis world, tracker samples, and waiting for
//! the world to reach a state (frame by frame, never a fixed sleep).

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{DQuat, DVec3};
use liquid::{Pose, World};

use super::{Session, SimConfig, SimHandle, SimInput, SimThread, start};
use crate::metrics::Metrics;
use crate::snapshot::{ContainerState, StateJson};
use crate::tracker::calibration::RawPose;

pub fn started(session: Session) -> (SimThread, SimHandle, Arc<Metrics>) {
    let (scene, _) = crate::scenes::load("thesis").unwrap();
    let world = World::new(&scene.to_scene().unwrap()).unwrap();
    let metrics = Arc::new(Metrics::default());
    let config = SimConfig {
        rate: 1000,
        stream_rate: 60,
        smoothing_s: 0.04,
        max_scene_faces: crate::scene_json::DEFAULT_MAX_SCENE_FACES,
    };
    let (thread, handle) = start(world, Arc::new(scene), config, metrics.clone(), session).unwrap();
    (thread, handle, metrics)
}

/// A sample from station 1 for the cup.
pub fn sample(target: Pose) -> SimInput {
    sample_from(1, target)
}

pub fn sample_from(station: u8, target: Pose) -> SimInput {
    SimInput::Tracker {
        station,
        container: Some("cup".into()),
        raw: RawPose {
            position: DVec3::ZERO,
            orientation: DQuat::IDENTITY,
        },
        target,
        received: Instant::now(),
    }
}

pub async fn state(sim: &SimHandle) -> StateJson {
    sim.ask(|reply| SimInput::State { reply }).await.unwrap()
}

pub async fn cup(sim: &SimHandle) -> ContainerState {
    state(sim)
        .await
        .containers
        .into_iter()
        .find(|c| c.id == "cup")
        .unwrap()
}

/// Waits, frame by frame, until the world's state passes `done` (panics after 10 s).
pub async fn until(sim: &SimHandle, what: &str, done: impl Fn(&StateJson) -> bool) -> StateJson {
    let mut frames = sim.frames.clone();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    loop {
        let s = state(sim).await;
        if done(&s) {
            return s;
        }
        let changed = tokio::time::timeout_at(deadline, frames.changed()).await;
        assert!(
            matches!(changed, Ok(Ok(()))),
            "never happened: {what} (at step {})",
            s.step
        );
    }
}

/// How far the cup is from `p` (m).
pub fn cup_distance(state: &StateJson, p: DVec3) -> f64 {
    let cup = state.containers.iter().find(|c| c.id == "cup").unwrap();
    (DVec3::from_array(cup.pose.position) - p).length()
}
