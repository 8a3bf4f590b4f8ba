//! Dipping to equal levels (issue 12) through the running server, in the `scoop` scene (a
//! fixed basin holding 12 L, a movable empty cup): a cup pushed into the basin tilted 45°
//! fills until its level is the basin's, and turned upright and lifted out keeps what it
//! scooped; laid on its side wholly under it fills and draws no surface (read from the wire's
//! surface flag: `/api/state` has no per-region record for a convex cup). The world is
//! paused and stepped over HTTP, and the cup is moved by `PUT` poses close enough together
//! that each is a glide, never a teleport.

use pourlab_e2e::Pourlab;
use pourlab_e2e::client::{self, Socket, hello};
use pourlab_e2e::state::container;
use serde_json::{Value, json};

const BASIN_ML: f64 = 12_000.0;
/// The cup's base centre above the basin, where the scene puts it.
const ABOVE: [f64; 3] = [0.0, 0.25, 0.0];

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Glides the cup from `from` to `to` and from tilt `theta.0` to `theta.1` (degrees about
/// z) in `PUT` poses at most 4 cm and 15° apart, each reached (17 steps) before the next: at
/// most 2.4 m/s, a hand's speed.
async fn glide_cup(server: &Pourlab, from: [f64; 3], to: [f64; 3], theta: (f64, f64)) {
    let distance = (0..3)
        .map(|i| (to[i] - from[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let hops = (distance / 0.04)
        .max((theta.1 - theta.0).abs() / 15.0)
        .ceil()
        .max(1.0) as u32;
    for k in 1..=hops {
        let s = f64::from(k) / f64::from(hops);
        let at: Vec<f64> = (0..3).map(|i| from[i] + s * (to[i] - from[i])).collect();
        let tilt = theta.0 + s * (theta.1 - theta.0);
        let pose = json!({"position": at, "tilt_deg": {"theta": tilt}}).to_string();
        let r = server
            .send("PUT", "/api/containers/cup/pose", Some(&pose))
            .await;
        assert_eq!(r.status, 204, "{}", r.body);
        server.step(20).await;
    }
}

/// Asserts that the cup's level is the basin's within 1 mm.
fn levels_equal(state: &Value, when: &str) {
    let (basin, cup) = (container(state, "basin"), container(state, "cup"));
    let (inside, outside) = (f(&cup["surface_y"]), f(&basin["surface_y"]));
    assert!(
        (inside - outside).abs() < 1e-3,
        "{when}: the cup's level {inside} m is not the basin's {outside} m; the cup: {cup}"
    );
}

/// Asserts the ledger balances, that no liquid reached the ground, and that basin, cup and
/// what is in flight hold the basin's 12 L; returns the state.
async fn conserved(server: &Pourlab, when: &str) -> Value {
    let state = server.state().await;
    let l = &state["ledger"];
    assert!(f(&l["drift_ml"]).abs() < 1e-9, "{when}: {l}");
    assert_eq!(l["balanced"], true, "{when}: {l}");
    assert_eq!(f(&l["spilled_ml"]), 0.0, "{when}: {l}");
    let held =
        f(&container(&state, "basin")["volume_ml"]) + f(&container(&state, "cup")["volume_ml"]);
    let total = held + f(&l["in_flight_ml"]);
    assert!(
        (total - BASIN_ML).abs() < 1e-6,
        "{when}: basin, cup and flight hold {total} mL"
    );
    state
}

/// Whether the cup draws a surface (the wire's flag after its level) as of the first frame at
/// or after the world's current step.
async fn cup_draws_a_surface(server: &Pourlab, ws: &mut Socket) -> bool {
    let state = server.state().await;
    let step = state["step"].as_u64().unwrap();
    let index = state["containers"]
        .as_array()
        .unwrap()
        .iter()
        .position(|c| c["id"] == "cup")
        .expect("a cup");
    loop {
        let frame = client::frame(ws).await.expect("frames, no errors");
        if frame.step >= step {
            return frame.containers[index].has_surface;
        }
    }
}

#[tokio::test]
async fn a_cup_dipped_at_45_degrees_fills_to_the_basins_level_and_keeps_it_lifted_out() {
    let server = Pourlab::start(&["--scene", "scoop"]);
    server.pause().await;
    // Tilted above the basin, then down until the lower part of its mouth is under the
    // surface (y = 0.1 m) and the upper part above it.
    let dipped = [0.0, 0.04, 0.0];
    glide_cup(&server, ABOVE, ABOVE, (0.0, 45.0)).await;
    glide_cup(&server, ABOVE, dipped, (45.0, 45.0)).await;
    server.step(1000).await;
    let state = conserved(&server, "dipped at 45°").await;
    levels_equal(&state, "dipped at 45°");
    // Turned upright where it is, its mouth comes out above the surface and it scoops what
    // it holds then; that it keeps when lifted out.
    glide_cup(&server, dipped, dipped, (45.0, 0.0)).await;
    server.step(1000).await;
    let state = conserved(&server, "turned upright").await;
    let held = f(&container(&state, "cup")["volume_ml"]);
    glide_cup(&server, dipped, ABOVE, (0.0, 0.0)).await;
    server.step(200).await;
    let state = conserved(&server, "lifted out").await;
    let kept = f(&container(&state, "cup")["volume_ml"]);
    assert!(
        (kept - held).abs() < 1e-9,
        "lifted out it keeps what it held: {kept} of {held} mL"
    );
    assert_eq!(state["report"]["teleports"], 0, "{}", state["report"]);
}

#[tokio::test]
async fn a_sideways_cup_wholly_under_fills_and_draws_no_surface() {
    let server = Pourlab::start(&["--scene", "scoop"]);
    let mut ws = client::connect(&server.ws_url(None)).await;
    hello(&mut ws).await;
    server.pause().await;
    // Laid on its side (its mouth's highest point is its cavity's, so no air is trapped)
    // and pushed down until it is 1.5 cm under the surface (y = 0.1 m), clear of the floor.
    glide_cup(&server, ABOVE, ABOVE, (0.0, 90.0)).await;
    glide_cup(&server, ABOVE, [0.0, 0.05, 0.0], (90.0, 90.0)).await;
    server.step(1000).await;
    let state = conserved(&server, "wholly under").await;
    let cup = container(&state, "cup");
    let (held, capacity) = (f(&cup["volume_ml"]), f(&cup["capacity_ml"]));
    assert!(
        (held - capacity).abs() < 1e-3 * capacity,
        "wholly under it is full: {held} of {capacity} mL"
    );
    assert!(
        !cup_draws_a_surface(&server, &mut ws).await,
        "no surface is drawn where the cup is wholly under"
    );
    assert_eq!(state["report"]["teleports"], 0, "{}", state["report"]);
}
