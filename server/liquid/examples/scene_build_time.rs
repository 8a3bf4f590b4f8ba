//! What a scene build costs against the faces it meshes (pourlab's budget of scene work,
//! `--max-scene-faces`), and how soon a cancelled build stops: `World::new_cancellable` with
//! the flag set 50 ms in. Prints a markdown table; timings are this machine's. Run with
//! `cargo run --release -p liquid --example scene_build_time [WORD]` (only the scenes whose
//! name has WORD).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use glam::DVec3;
use liquid::{BoxRegion, ContainerSpec, Pose, Scene, Shape, World};

fn container(i: usize, shape: Shape) -> ContainerSpec {
    ContainerSpec {
        id: format!("c{i}"),
        movable: false,
        shape,
        pose: Pose::new(DVec3::new(0.3 * i as f64, 0.0, 0.0), glam::DQuat::IDENTITY),
        volume_ml: 0.0,
        gas_tight_walls: false,
    }
}

fn cylinder(segments: u32) -> Shape {
    Shape::Cylinder {
        radius: 0.04,
        height: 0.1,
        segments,
    }
}

/// A convex vase: radius a concave function of height, `points` up its profile.
fn vase(points: usize, segments: u32) -> Shape {
    let profile = (0..points)
        .map(|k| {
            let a = 0.1 + 1.4 * k as f64 / points as f64;
            (0.01 + 0.05 * a.sin(), 0.1 * k as f64 / points as f64)
        })
        .collect();
    Shape::Lathe { profile, segments }
}

fn tower(boxes: u32) -> Shape {
    let boxes = (0..boxes)
        .map(|i| {
            // Centimetres as whole numbers, so that each box's top is its parent's bottom.
            let (bottom, top) = (
                f64::from(boxes - 1 - i) / 100.0,
                f64::from(boxes - i) / 100.0,
            );
            BoxRegion {
                min: DVec3::new(0.0, bottom, 0.0),
                max: DVec3::new(0.02 + 0.001 * f64::from(i % 2), top, 0.02),
                parent: i.checked_sub(1),
            }
        })
        .collect();
    Shape::BoxTree { boxes, mouth: None }
}

fn scene(shapes: Vec<Shape>) -> Scene {
    Scene {
        containers: shapes
            .into_iter()
            .enumerate()
            .map(|(i, s)| container(i, s))
            .collect(),
        ..Scene::default()
    }
}

fn faces(world: &World) -> usize {
    world
        .containers()
        .iter()
        .flat_map(|c| c.regions().regions())
        .map(|r| r.cavity.triangles().len())
        .sum()
}

/// How long a build takes to give up when its flag is set `after` in.
fn cancel_latency(scene: &Scene, after: Duration) -> Duration {
    let cancel = AtomicBool::new(false);
    std::thread::scope(|s| {
        let build = s.spawn(|| World::new_cancellable(scene, &cancel));
        std::thread::sleep(after);
        cancel.store(true, Ordering::Relaxed);
        let set = Instant::now();
        let _ = build.join();
        set.elapsed()
    })
}

fn main() {
    let cases: Vec<(&str, Vec<Shape>)> = vec![
        ("1 cylinder, 1,024 segments", vec![cylinder(1024)]),
        ("1 cylinder, 4,096 segments", vec![cylinder(4096)]),
        (
            "8 cylinders, 1,024 segments",
            (0..8).map(|_| cylinder(1024)).collect(),
        ),
        ("1 vase, 16 points × 256 segments", vec![vase(16, 256)]),
        ("1 vase, 32 points × 256 segments", vec![vase(32, 256)]),
        ("1 vase, 64 points × 256 segments", vec![vase(64, 256)]),
        ("1 vase, 128 points × 128 segments", vec![vase(128, 128)]),
        (
            "4 vases, 16 points × 256 segments",
            (0..4).map(|_| vase(16, 256)).collect(),
        ),
        ("1 box tree, 64 boxes", vec![tower(64)]),
    ];
    println!("| scene | faces | World::new | µs a face | stops after a cancel at 50 ms |");
    println!("|---|---|---|---|---|");
    let only = std::env::args().nth(1).unwrap_or_default();
    for (name, shapes) in cases.into_iter().filter(|(name, _)| name.contains(&only)) {
        let scene = scene(shapes);
        let start = Instant::now();
        let world = World::new(&scene).expect("a valid scene");
        let took = start.elapsed();
        let faces = faces(&world);
        let latency = cancel_latency(&scene, Duration::from_millis(50));
        println!(
            "| {name} | {faces} | {took:.2?} | {:.1} | {latency:.2?} |",
            took.as_secs_f64() * 1e6 / faces as f64
        );
    }
}
