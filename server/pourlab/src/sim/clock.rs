//! The fixed-rate loop: steps due at `clock + k·period` with a bounded catch-up (steps beyond
//! it are dropped and counted), inputs drained and recorded entries applied before each step,
//! each container moved by its control, grabs and trackers let go when they lapse (live only),
//! frames at the stream rate, and the per-second gauges fed. Owns time on the sim thread; what
//! a control does is `control`, what an input does is `live` and `apply`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use super::control::{GRAB_TIMEOUT, Lapse, Move, TRACKER_SILENCE};
use super::input::{MAX_STEP_REQUEST, SimError, SimInput, SimStatus};
use super::world_owner::Sim;
use crate::record::Input;

/// A long `/api/sim/step` request looks at the clock every this many steps, to publish.
const STEPS_BETWEEN_FRAME_CHECKS: u64 = 256;

impl Sim {
    pub fn run(mut self, rx: &Receiver<SimInput>, stop: &AtomicBool) {
        let rate = f64::from(self.config.rate);
        let step_period = Duration::from_secs_f64(1.0 / rate);
        let frame_period = self.frame_period();
        let max_catch_up = self.config.max_catch_up();
        // Steps are due at clock + k·period; the clock restarts on resume and after a drop.
        let mut clock = Instant::now();
        let mut done: u64 = 0;
        let mut next_frame = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            let now = Instant::now();
            if self.paused {
                self.drain(rx);
                clock = now;
                done = 0;
            } else {
                let due = ((now - clock).as_secs_f64() * rate) as u64;
                let behind = due.saturating_sub(done);
                let run = behind.min(max_catch_up);
                for _ in 0..run {
                    self.drain(rx);
                    self.apply_recorded();
                    if self.paused {
                        break;
                    }
                    self.step_once();
                    done += 1;
                }
                if !self.paused && behind > run {
                    let dropped = behind - run;
                    self.steps_dropped += dropped;
                    tracing::debug!(dropped, "behind the fixed rate: steps dropped");
                    self.metrics
                        .steps_dropped_total
                        .fetch_add(dropped, Ordering::Relaxed);
                    done += dropped;
                }
            }
            if self.replay.is_none() {
                self.let_go_of_lapsed(now);
            }
            self.gauges.update(now, &self.metrics);
            if now >= next_frame {
                self.publish();
                next_frame += frame_period;
                if next_frame <= now {
                    next_frame = now + frame_period;
                }
            }
            let next_step = if self.paused {
                next_frame
            } else {
                clock + step_period.mul_f64((done + 1) as f64)
            };
            let wait = next_step
                .min(next_frame)
                .saturating_duration_since(Instant::now());
            match rx.recv_timeout(wait) {
                Ok(input) => self.handle(input),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }
        self.record(self.stamp(), Input::End);
    }

    fn frame_period(&self) -> Duration {
        Duration::from_secs_f64(1.0 / f64::from(self.config.stream_rate))
    }

    fn drain(&mut self, rx: &Receiver<SimInput>) {
        while let Ok(input) = rx.try_recv() {
            self.handle(input);
        }
    }

    fn step_once(&mut self) {
        self.move_controlled();
        let t = Instant::now();
        self.world.step();
        let nanos = t.elapsed().as_nanos() as u64;
        self.gauges.add_step(nanos);
        self.metrics.steps_total.fetch_add(1, Ordering::Relaxed);
        self.metrics
            .step_nanos_total
            .fetch_add(nanos, Ordering::Relaxed);
        self.encoder.record(&self.world);
    }

    /// Before a step: each path, glide and tracker sets its container's pose for it.
    fn move_controlled(&mut self) {
        let next_t = self.world.time() + self.world.dt();
        for i in 0..self.controls.len() {
            match self.controls[i].advance(next_t) {
                Some(Move::Path(pose) | Move::Glide(pose)) => {
                    let applied = self.world.set_pose(i, pose);
                    debug_assert!(applied.is_ok(), "checked pose refused: {applied:?}");
                }
                Some(Move::Tracker { pose, received }) => {
                    // Targets are checked finite before they are followed; this is the last
                    // guard (the smoothing between far-apart finite poses could still overflow).
                    if let Err(e) = self.world.set_pose(i, pose) {
                        tracing::error!(
                            "the tracker's smoothed pose was refused ({e}): letting go"
                        );
                        let container = self.container_id(i);
                        self.apply_own(Input::TrackerLost { container });
                    } else if let Some(t) = received {
                        self.metrics.tracker_latency.observe(t.elapsed());
                    }
                }
                None => {}
            }
        }
    }

    /// Lets go of grabs and trackers that lapsed (live only: a replay lets go where the
    /// recording says). Recorded, so a replay lets go at the same step.
    fn let_go_of_lapsed(&mut self, now: Instant) {
        for i in 0..self.controls.len() {
            let container = || self.container_id(i);
            let input = match self.controls[i].lapsed(now) {
                None => continue,
                Some(Lapse::Grab { slot }) => {
                    tracing::info!(slot, "grab lapsed after {GRAB_TIMEOUT:?} of silence");
                    Input::Hold {
                        container: container(),
                        slot: None,
                    }
                }
                Some(Lapse::Tracker { station }) => {
                    tracing::info!(
                        station,
                        "no tracker sample for {TRACKER_SILENCE:?}: letting go"
                    );
                    Input::TrackerLost {
                        container: container(),
                    }
                }
            };
            self.apply_own(input);
        }
    }

    /// `/api/sim/step`: runs `steps` steps now, as fast as it can; only while paused.
    pub fn run_steps(&mut self, steps: u64) -> Result<SimStatus, SimError> {
        if !self.paused {
            return Err(SimError::NotPaused);
        }
        if steps == 0 || steps > MAX_STEP_REQUEST {
            return Err(SimError::Invalid(format!(
                "steps: must be 1 to {MAX_STEP_REQUEST}"
            )));
        }
        let frame_period = self.frame_period();
        let mut last_frame = Instant::now();
        for k in 0..steps {
            self.step_once();
            // Viewers keep seeing progress during a long request.
            if k % STEPS_BETWEEN_FRAME_CHECKS == STEPS_BETWEEN_FRAME_CHECKS - 1
                && last_frame.elapsed() >= frame_period
            {
                self.publish();
                last_frame = Instant::now();
            }
        }
        Ok(self.status())
    }
}

#[cfg(test)]
mod tests {
    use std::time::{Duration, Instant};

    use glam::{DQuat, DVec3};
    use liquid::Pose;

    use crate::record::Input;
    use crate::sim::TRACKER_SILENCE;
    use crate::sim::testing::{sample, started};
    use crate::sim::{Session, SimError, SimInput};

    #[tokio::test]
    async fn a_silent_station_lets_go_after_the_timeout_and_it_is_recorded() {
        let dir = pourlab_e2e::temp::TempDir::new("silence");
        let path = dir.file("session.jsonl");
        let (recorder, writer) = crate::record::start(&path).unwrap();
        let (thread, sim, _) = started(Session::Live(Some(recorder)));
        let set_pose = || {
            sim.ask(|reply| SimInput::SetPose {
                container: "cup".into(),
                pose: Pose::new(DVec3::new(0.0, 0.3, 0.0), DQuat::IDENTITY),
                slot: None,
                reply,
            })
        };
        let target = Pose::new(DVec3::new(0.1, 0.2, 0.0), DQuat::IDENTITY);
        // A 10 Hz tracker keeps it followed past the timeout...
        let start = Instant::now();
        let mut last_sent = start;
        while start.elapsed() < TRACKER_SILENCE * 2 {
            sim.send(sample(target)).unwrap();
            last_sent = Instant::now();
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        assert!(matches!(set_pose().await, Err(SimError::Tracked { .. })));
        // ...and silence lets go (no TrackerLost is ever sent here), frame by frame.
        let mut frames = sim.frames.clone();
        while set_pose().await.is_err() {
            assert!(
                last_sent.elapsed() < TRACKER_SILENCE * 10,
                "it never let go"
            );
            frames.changed().await.unwrap();
        }
        assert!(
            last_sent.elapsed() >= TRACKER_SILENCE,
            "not before the timeout"
        );
        thread.stop();
        drop(sim);
        writer.finish();
        let recording = crate::record::load(&path).unwrap();
        let lost = recording
            .entries
            .iter()
            .filter(|e| matches!(&e.input, Input::TrackerLost { container } if container == "cup"))
            .count();
        assert_eq!(lost, 1, "{:?}", recording.entries);
    }
}
