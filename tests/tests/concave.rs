//! Concave containers (section 4) through the real binary: the built-in scenes, the scene
//! JSON's concave shapes, per-region state over HTTP, tilting, bad input, and the WebSocket's
//! region meshes and records.

use pourlab_e2e::client::{self, frame, hello};
use pourlab_e2e::state::container;
use pourlab_e2e::{Pourlab, run_binary};
use serde_json::{Value, json};

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn region_volumes(c: &Value) -> Vec<f64> {
    c["regions"]
        .as_array()
        .unwrap_or_else(|| panic!("no regions in {c}"))
        .iter()
        .map(|r| f(&r["volume_ml"]))
        .collect()
}

/// The regions hold the container's volume, to rounding, and it is within the capacity: the
/// fraction of a particle the outflow owes has left the cavity (issue 12).
fn assert_regions_add_up(c: &Value) {
    let (sum, volume) = (region_volumes(c).iter().sum::<f64>(), f(&c["volume_ml"]));
    assert!(
        (sum - volume).abs() <= 1e-9 * volume.max(1.0),
        "regions {sum} vs {volume}: {c}"
    );
    assert!(volume <= f(&c["capacity_ml"]), "over capacity: {c}");
}

fn assert_balanced(state: &Value) {
    let l = &state["ledger"];
    let lhs = f(&l["initial_ml"]) + f(&l["emitted_ml"]);
    let rhs = f(&l["in_containers_ml"]) + f(&l["in_flight_ml"]) + f(&l["spilled_ml"]);
    assert!((lhs - rhs).abs() < 1e-6, "ledger: {l}");
    assert_eq!(l["balanced"], true, "{l}");
}

async fn ok(server: &Pourlab, method: &str, path: &str, body: Option<Value>) -> Value {
    let body = body.map(|b| b.to_string());
    let r = server.send(method, path, body.as_deref()).await;
    assert!(
        r.status / 100 == 2,
        "{method} {path}: {} {}",
        r.status,
        r.body
    );
    if r.body.is_empty() {
        Value::Null
    } else {
        r.json()
    }
}

/// Two stacked 10 × 5 × 10 cm boxes as explicit region meshes: the top one (the mouth region)
/// open at its top, the bottom one joined to it by its top face.
fn box_mesh(y0: f64, y1: f64) -> Value {
    let v: Vec<[f64; 3]> = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { 0.0 } else { 0.1 },
                if i & 2 == 0 { y0 } else { y1 },
                if i & 4 == 0 { 0.0 } else { 0.1 },
            ]
        })
        .collect();
    // Outward faces; the first two triangles are the top (+y) face.
    let triangles = [
        [2, 6, 7],
        [2, 7, 3],
        [0, 1, 5],
        [0, 5, 4],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
    ];
    json!({"vertices": v, "triangles": triangles})
}

fn every_concave_shape() -> Value {
    let top = box_mesh(0.05, 0.1);
    let bottom = box_mesh(0.0, 0.05);
    let upright = |x: f64| json!({"position": [x, 0.0, 0.0]});
    json!({
        "outflow": "instant",
        "containers": [
            {"id": "flask", "movable": true, "shape": {"volumetric_flask": {"bulb_radius": 0.05, "neck_radius": 0.015,
                "neck_height": 0.06, "segments": 12}}, "pose": upright(0.0), "volume_ml": 300.0},
            {"id": "bottle", "movable": true, "gas_tight_walls": true,
                "shape": {"bottle": {"body_radius": 0.03, "body_height": 0.08, "shoulder_height": 0.02,
                "neck_radius": 0.01, "neck_height": 0.03, "segments": 8}}, "pose": upright(0.2), "volume_ml": 100.0},
            {"id": "u", "movable": true, "shape": {"u_tube": {"width": 0.02, "height": 0.15, "gap": 0.04,
                "bottom_height": 0.02}}, "pose": upright(0.4), "volume_ml": 40.0},
            {"id": "l", "shape": {"l_vessel": {"arm_width": 0.03, "height": 0.1, "foot_length": 0.05,
                "foot_height": 0.02}}, "pose": upright(0.6)},
            {"id": "branched", "shape": {"branched_flask": {"bulb_radius": 0.04, "neck_radius": 0.012,
                "neck_height": 0.1, "arm_height": 0.03, "arm_width": 0.02, "arm_length": 0.05,
                "segments": 8}}, "pose": upright(0.8)},
            {"id": "boxes", "shape": {"box_tree": {"boxes": [
                {"min": [-0.02, 0.0, -0.02], "max": [0.02, 0.1, 0.02]},
                {"min": [0.02, 0.0, -0.02], "max": [0.06, 0.03, 0.02], "parent": 0}],
                "mouth": [[-0.01, -0.01], [0.01, 0.01]]}}, "pose": upright(1.0)},
            {"id": "stack", "shape": {"regions": {"regions": [
                {"vertices": top["vertices"], "triangles": top["triangles"], "parent_faces": [0, 1]},
                {"vertices": bottom["vertices"], "triangles": bottom["triangles"], "parent_faces": [0, 1],
                 "parent": 0}]}}, "pose": upright(1.2), "volume_ml": 600.0},
            {"id": "vase", "shape": {"lathe": {"profile": [[0.04, 0.0], [0.04, 0.05], [0.015, 0.08],
                [0.015, 0.1], [0.03, 0.13]], "segments": 12}}, "pose": upright(1.4)}
        ]
    })
}

#[tokio::test]
async fn the_concave_scene_loads_and_is_listed() {
    let (code, out, _) = run_binary(&["scenes"]);
    assert_eq!(code, Some(0));
    assert!(out.contains("concave") && out.contains("glug"), "{out}");

    let server = Pourlab::start(&["--scene", "concave"]);
    let state = server.state().await;
    for (id, regions) in [("flask", 2), ("bottle", 3), ("u_tube", 3)] {
        let c = container(&state, id);
        assert_eq!(region_volumes(c).len(), regions, "{c}");
        let sum: f64 = c["regions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| f(&r["capacity_ml"]))
            .sum();
        assert!((sum - f(&c["capacity_ml"])).abs() < 1e-6, "{c}");
    }
    let bottle = container(&state, "bottle");
    assert!((region_volumes(bottle).iter().sum::<f64>() - 250.0).abs() < 1e-6);
    assert_eq!(
        server.get("/api/scene").await.json()["containers"][0]["shape"]["volumetric_flask"]["segments"],
        16
    );
}

#[tokio::test]
async fn every_concave_shape_round_trips_and_reports_its_regions() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    ok(&server, "POST", "/api/sim/pause", None).await;
    let put = ok(&server, "PUT", "/api/scene", Some(every_concave_shape())).await;
    let got = server.get("/api/scene").await.json();
    assert_eq!(got, put);
    assert_eq!(got["containers"][1]["gas_tight_walls"], true);
    assert_eq!(got["containers"][0]["gas_tight_walls"], false);
    // The scene as returned goes back in unchanged.
    let again = ok(&server, "PUT", "/api/scene", Some(got.clone())).await;
    assert_eq!(again, got);

    let state = server.state().await;
    for (id, regions) in [
        ("flask", 2),
        ("bottle", 3),
        ("u", 3),
        ("l", 2),
        ("branched", 3),
        ("boxes", 2),
        ("stack", 2),
        ("vase", 3),
    ] {
        let c = container(&state, id);
        let volumes = region_volumes(c);
        assert_eq!(volumes.len(), regions, "{id}: {c}");
        let sum: f64 = volumes.iter().sum();
        assert!(
            (sum - f(&c["volume_ml"])).abs() < 1e-6,
            "{id}: regions {volumes:?} vs {}",
            c["volume_ml"]
        );
    }
    // 300 mL upright in the flask: the bulb (region 1) holds it, the neck none.
    let flask = container(&state, "flask");
    let v = region_volumes(flask);
    assert!((v[1] - 300.0).abs() < 1e-6 && v[0].abs() < 1e-9, "{v:?}");
    assert_eq!(flask["regions"][1]["has_surface"], true);
    assert_eq!(flask["regions"][0]["has_surface"], false);
    assert!(flask["regions"][0]["level"].is_null());
    assert!(f(&flask["regions"][1]["level"]) > 0.0);
    // Both boxes of the stack share the 600 mL level (unification, 3.3-3.5); only the top one
    // (the bottom is covered) shows a surface.
    let stack = container(&state, "stack");
    assert_eq!(
        stack["regions"][0]["level_group"],
        stack["regions"][1]["level_group"]
    );
    assert!(
        (f(&stack["regions"][0]["level"]) - 0.06).abs() < 1e-9,
        "{stack}"
    );
    assert_eq!(stack["regions"][1]["has_surface"], false);
    // A convex container has no region list.
    let put = ok(
        &server,
        "PUT",
        "/api/scene",
        Some(
            json!({"containers": [{"id": "cup", "shape": {"cylinder": {"radius": 0.04,
            "height": 0.1, "segments": 12}}, "pose": {"position": [0, 0, 0]}}]}),
        ),
    )
    .await;
    assert_eq!(put["containers"][0]["gas_tight_walls"], false);
    assert!(
        container(&server.state().await, "cup")
            .get("regions")
            .is_none()
    );
}

#[tokio::test]
async fn tilting_moves_liquid_between_regions_and_conserves_the_ledger() {
    let server = Pourlab::start(&["--scene", "thesis"]);
    ok(&server, "POST", "/api/sim/pause", None).await;
    ok(&server, "PUT", "/api/scene", Some(every_concave_shape())).await;
    ok(&server, "POST", "/api/sim/step", Some(json!({"steps": 1}))).await;
    let before = server.state().await;
    let u_before = region_volumes(container(&before, "u"));
    // Upright, the U-tube's arms (0 and 2) hold the same level.
    let levels: Vec<f64> = (0..3)
        .map(|r| f(&container(&before, "u")["regions"][r]["level"]))
        .collect();
    assert!(
        (levels[0] - levels[2]).abs() < 1e-9,
        "one level upright: {levels:?}"
    );

    // +θ tips the right arm (+x) up: liquid runs into the open left arm (region 0).
    ok(
        &server,
        "PUT",
        "/api/containers/u/pose",
        Some(json!({"position": [0.4, 0.0, 0.0], "tilt_deg": {"theta": 10.0}})),
    )
    .await;
    // The bottle, upturned: its gas-tight walls let the liquid out only as air gets in.
    ok(
        &server,
        "PUT",
        "/api/containers/bottle/pose",
        Some(json!({"position": [0.2, 0.3, 0.0], "tilt_deg": {"theta": 180.0}})),
    )
    .await;
    ok(
        &server,
        "POST",
        "/api/sim/step",
        Some(json!({"steps": 200})),
    )
    .await;
    let after = server.state().await;
    let u_after = region_volumes(container(&after, "u"));
    assert!(
        u_after[0] > u_before[0] + 1.0 && u_after[2] < u_before[2] - 1.0,
        "left arm gains, right arm loses: {u_before:?} → {u_after:?}"
    );
    let total = |v: &[f64]| v.iter().sum::<f64>();
    assert!(
        (total(&u_after) - 40.0).abs() < 1e-6,
        "nothing pours at 10°"
    );
    let bottle = container(&after, "bottle");
    let b = f(&bottle["volume_ml"]);
    assert!(b < 100.0 - 1.0, "the upturned bottle gives liquid: {b}");
    assert_regions_add_up(bottle);
    assert_balanced(&after);
    assert!(f(&after["ledger"]["in_flight_ml"]) + f(&after["ledger"]["spilled_ml"]) > 1.0);
}

#[tokio::test]
async fn bad_concave_shapes_are_refused_naming_the_field_and_leave_the_world_alone() {
    let server = Pourlab::start(&["--scene", "concave"]);
    let generation = server.state().await["generation"].clone();
    let mut bad_number = every_concave_shape();
    bad_number["containers"][1]["shape"]["bottle"]["neck_radius"] = json!(-0.01);
    let mut bad_relation = every_concave_shape();
    bad_relation["containers"][2]["shape"]["u_tube"]["bottom_height"] = json!(0.2);
    let mut apart = every_concave_shape();
    apart["containers"][5]["shape"]["box_tree"]["boxes"][1]["min"][0] = json!(0.03);
    let mut not_convex = every_concave_shape();
    // Pull one corner of the bottom box inward: its faces no longer bound a convex solid.
    not_convex["containers"][6]["shape"]["regions"]["regions"][1]["vertices"][0] =
        json!([0.03, 0.0, 0.03]);
    let mut orphan = every_concave_shape();
    orphan["containers"][6]["shape"]["regions"]["regions"][1]["parent"] = json!(7);
    let mut out_of_range = every_concave_shape();
    out_of_range["containers"][6]["shape"]["regions"]["regions"][0]["triangles"][3] =
        json!([0, 1, 999]);
    let mut cycle = every_concave_shape();
    cycle["containers"][6]["shape"]["regions"]["regions"][0]["parent"] = json!(1);
    let mut whole = every_concave_shape();
    // The whole cavity given as the top box only: half the regions' volume.
    let top = box_mesh(0.05, 0.1);
    whole["containers"][6]["shape"]["regions"]["whole"] = top;
    let mut whole_out_of_range = every_concave_shape();
    let mut joined = box_mesh(0.0, 0.1);
    joined["triangles"][5] = json!([0, 6, 8]);
    whole_out_of_range["containers"][6]["shape"]["regions"]["whole"] = joined;
    let mut huge = every_concave_shape();
    huge["containers"][0]["shape"]["volumetric_flask"]["segments"] = json!(4_000_000_000u32);
    let mut too_many = every_concave_shape();
    too_many["containers"][5]["shape"]["box_tree"]["boxes"] = (0..65)
        .map(|i| {
            let y = f64::from(i) * 0.001;
            json!({"min": [0.0, y, 0.0], "max": [0.01, y + 0.001, 0.01],
                   "parent": if i == 0 { Value::Null } else { json!(i - 1) }})
        })
        .collect();
    let mut wrong_type = every_concave_shape();
    wrong_type["containers"][0]["shape"]["volumetric_flask"]["neck_height"] = json!("tall");
    let cases = [
        (
            bad_number,
            "containers[1].shape.bottle.neck_radius: must be finite and > 0",
        ),
        (
            bad_relation,
            "containers[2].shape.u_tube.bottom_height: must be < height",
        ),
        (apart, "containers[5].shape.box_tree.boxes[1]: "),
        (not_convex, "containers[6].shape.regions.regions[1]: "),
        (orphan, "containers[6].shape.regions.regions[1]: "),
        (out_of_range, "containers[6].shape.regions.regions[0]: "),
        (cycle, "containers[6].shape.regions: "),
        (whole, "containers[6].shape.regions: "),
        (
            whole_out_of_range,
            "containers[6].shape.regions.whole.triangles[5]: uses vertex 8 of 8 (container \"stack\")",
        ),
        (
            huge,
            "containers[0].shape.volumetric_flask.segments: must be 3 to 4096 (got 4000000000) (container \"flask\")",
        ),
        (
            too_many,
            "containers[5].shape.box_tree.boxes: at most 64 regions per container (got 65)",
        ),
        (
            wrong_type,
            "containers[0].shape.volumetric_flask.neck_height: invalid type",
        ),
    ];
    for (body, says) in cases {
        let r = server
            .send("PUT", "/api/scene", Some(&body.to_string()))
            .await;
        assert_eq!(r.status, 422, "{says}: {}", r.body);
        let message = r.json()["message"].as_str().unwrap().to_string();
        assert!(
            message.starts_with(says),
            "{message:?} should start with {says:?}"
        );
    }
    let state = server.state().await;
    assert_eq!(
        state["generation"], generation,
        "the world was not replaced"
    );
    assert_eq!(region_volumes(container(&state, "flask")).len(), 2);
}

#[tokio::test]
async fn an_observer_gets_region_meshes_and_region_records() {
    let server = Pourlab::start(&["--scene", "concave"]);
    let mut ws = client::connect(&server.ws_url(None)).await;
    let hello = hello(&mut ws).await;
    assert_eq!(hello["protocol"], 3);
    let containers = hello["containers"].as_array().unwrap();
    let regions: Vec<usize> = containers
        .iter()
        .map(|c| c["regions"].as_array().unwrap().len())
        .collect();
    assert_eq!(regions, [2, 3, 3]);
    for c in containers {
        for (r, region) in c["regions"].as_array().unwrap().iter().enumerate() {
            let mesh = &region["mesh"];
            let vertices = mesh["vertices"].as_array().unwrap().len() as u64;
            let triangles = mesh["triangles"].as_array().unwrap();
            assert!(vertices >= 4 && triangles.len() >= 4, "{}", c["id"]);
            assert!(
                triangles
                    .iter()
                    .flat_map(|t| t.as_array().unwrap())
                    .all(|i| i.as_u64().unwrap() < vertices)
            );
            assert_eq!(
                region["parent"].is_null(),
                r == 0,
                "{}: region {r}",
                c["id"]
            );
            assert!(!region["connection_faces"].as_array().unwrap().is_empty());
            assert!(!mesh["mouth"].as_array().unwrap().is_empty());
        }
    }
    // Frames carry one record per region, whose volumes add up to the container's, and a
    // surface group exactly for the regions with a surface.
    for _ in 0..5 {
        let frame = frame(&mut ws).await.expect("a frame");
        for (c, record) in frame.containers.iter().enumerate() {
            assert_eq!(record.regions.len(), regions[c]);
            assert!(!record.has_surface, "surfaces are per region");
            let sum: f32 = record.regions.iter().map(|r| r.volume_ml).sum();
            assert!((sum - record.volume_ml).abs() < 1e-3, "{record:?}");
            for r in &record.regions {
                assert_eq!(r.has_surface, r.surface_group != 0xFFFF, "{r:?}");
            }
        }
        let bottle = &frame.containers[1];
        assert!((bottle.volume_ml - 250.0).abs() < 1e-3);
        assert!(bottle.regions.iter().any(|r| r.has_surface));
    }
}
