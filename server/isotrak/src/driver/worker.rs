//! The driver thread's outer loop: open, run a session, and on failure wait out an
//! exponential back-off before reopening. Knows nothing of the protocol itself.

use super::config::DriverConfig;
use super::session::{self, Ctx, End, Session};
use super::status::State;

pub(crate) fn run(cfg: DriverConfig, ctx: Ctx) {
    let mut backoff = cfg.backoff_initial;
    let mut opened_before = false;
    while !ctx.stopped() {
        match session::open(&cfg) {
            Err(reason) => ctx.status.set_state(State::Error(reason)),
            Ok(port) => {
                if opened_before {
                    ctx.status.lock().reconnects += 1;
                }
                opened_before = true;
                let (end, streamed) = Session::new(&cfg, &ctx, port).run();
                match end {
                    End::Stopped => break,
                    End::Lost(reason) => {
                        ctx.status.lock().rate_hz = 0.0;
                        ctx.status.set_state(State::Error(reason));
                    }
                }
                if streamed {
                    // A session that worked resets the back-off: the next loss is news.
                    backoff = cfg.backoff_initial;
                }
            }
        }
        if !ctx.sleep(backoff) {
            break;
        }
        backoff = (backoff * 2).min(cfg.backoff_max);
    }
    ctx.status.lock().rate_hz = 0.0;
    ctx.status.set_state(State::Disconnected);
}
