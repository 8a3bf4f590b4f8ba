//! Level queries (eq. 2.3) on the exact kernel and on look-up tables (thesis 2.1.4). First the
//! exact kernel against face count: build time, what a new orientation costs (`V_m` with `F`,
//! then the level), a level at the same orientation, and the worst error against clipping the
//! full mesh. Then the tables: time per `level_for_volume`, worst level error against the
//! exact kernel and build time, for a small and a large container. Prints markdown tables. Run
//! with `cargo bench -p liquid --bench level_query`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use glam::DVec3;
use liquid::geometry::shapes::{bowl, cylinder, lathe};
use liquid::geometry::{Cavity, LevelBudget, LevelModel};

/// Queries per timing run: many orientations and volumes, fixed and deterministic.
fn queries(cavity: &Cavity) -> Vec<(DVec3, f64)> {
    (0..512)
        .map(|k| {
            let k = f64::from(k);
            let up = DVec3::new((k * 0.37).sin() * 0.6, 1.0, (k * 0.71).cos() * 0.6).normalize();
            (up, cavity.volume() * ((k * 0.123).fract() * 0.98 + 0.01))
        })
        .collect()
}

/// Mean time per query over repeated passes after a warm-up pass.
fn time_per_query(queries: &[(DVec3, f64)], level: impl Fn(DVec3, f64) -> f64) -> Duration {
    for &(up, v) in queries {
        black_box(level(up, v));
    }
    let mut passes = 0u32;
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(300) || passes < 3 {
        for &(up, v) in queries {
            black_box(level(black_box(up), black_box(v)));
        }
        passes += 1;
    }
    start.elapsed() / (passes * queries.len() as u32)
}

/// Worst level error (m) against the exact kernel over `queries` (not the sample `choose`
/// measures on).
fn worst_error(cavity: &Cavity, queries: &[(DVec3, f64)], model: &LevelModel) -> f64 {
    queries
        .iter()
        .map(|&(up, v)| {
            (model.level_for_volume(cavity, up, v) - cavity.level_for_volume(up, v)).abs()
        })
        .fold(0.0, f64::max)
}

/// This thread's time on a CPU (Linux's schedstat), or `None` elsewhere: on a shared machine
/// wall-clock time also counts the other processes' turns.
fn cpu_time() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let nanos = stat.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(nanos))
}

/// Mean CPU time (wall-clock time where there is no CPU clock) per call of `run` over `count`
/// calls, repeated for at least 300 ms.
fn time_per_call(count: usize, mut run: impl FnMut(usize)) -> Duration {
    (0..count).for_each(&mut run);
    let mut passes = 0u32;
    let (start, cpu_start) = (Instant::now(), cpu_time());
    while start.elapsed() < Duration::from_millis(300) || passes < 3 {
        (0..count).for_each(&mut run);
        passes += 1;
    }
    let spent = match (cpu_start, cpu_time()) {
        (Some(a), Some(b)) => b.saturating_sub(a),
        _ => start.elapsed(),
    };
    spent / (passes * count as u32)
}

/// Worst `|kernel − clipping|` over the queries' orientations: the volume below evenly spaced
/// levels and the clipped volume at each solved level against its target, both over the
/// capacity.
fn error_against_clipping(cavity: &Cavity, queries: &[(DVec3, f64)]) -> (f64, f64) {
    let capacity = cavity.volume();
    let (mut volume, mut level) = (0.0f64, 0.0f64);
    for &(up, v) in queries.iter().step_by(16) {
        let (lo, hi) = cavity.height_range(up);
        for k in 1..8 {
            let h = lo + (hi - lo) * f64::from(k) / 8.0;
            let error = cavity.volume_below(up, h) - cavity.clipped_volume_below(up, h);
            volume = volume.max(error.abs() / capacity);
        }
        let error = cavity.clipped_volume_below(up, cavity.level_for_volume(up, v)) - v;
        level = level.max(error.abs() / capacity);
    }
    (volume, level)
}

/// The exact kernel against face count (issue 13's bench for builds and level queries).
fn exact_kernel_against_faces() {
    println!("## The exact kernel against face count (CPU time per call)\n");
    println!(
        "| container | faces | build (mesh + choose) | new orientation: V_m and F | then its level | level, same orientation | error against clipping: volume, level (of capacity) |"
    );
    println!("|---|---|---|---|---|---|---|");
    let budget = LevelBudget {
        relative: 0.005,
        absolute_m: None,
        exact_face_limit: liquid::geometry::EXACT_FACE_LIMIT,
    };
    type Build = Box<dyn Fn() -> Cavity>;
    let banded = [(0.035, 0.0), (0.04, 0.03), (0.042, 0.07), (0.043, 0.1)];
    let shapes: Vec<(String, Build)> = [32u32, 256, 1024, 4096]
        .into_iter()
        .map(|n| {
            let shape: Build = Box::new(move || cylinder(0.04, 0.1, n).unwrap());
            (format!("cylinder, {n} segments"), shape)
        })
        .chain([
            (
                "cup of 3 bands, 2,500 segments".to_string(),
                Box::new(move || lathe(&banded, 2500).unwrap()) as Build,
            ),
            (
                "bowl, 200 segments × 50 rings".to_string(),
                Box::new(|| bowl(0.06, 0.05, 200, 50).unwrap()) as Build,
            ),
        ])
        .collect();
    for (name, shape) in shapes {
        let build = time_per_call(1, |_| {
            black_box(LevelModel::choose(&shape(), &budget));
        });
        let cavity = shape();
        let model = LevelModel::choose(&cavity, &budget);
        assert_eq!(model.method(), liquid::geometry::LevelMethod::Exact);
        let qs = queries(&cavity);
        let n = qs.len();
        // A new orientation each call, as for a container moving every step.
        let orientation = time_per_call(n, |k| {
            let up = qs[k].0;
            black_box(cavity.max_volume(black_box(up)));
            black_box(cavity.outflow_point(up));
        });
        let step = time_per_call(n, |k| {
            let (up, v) = qs[k];
            black_box(cavity.max_volume(black_box(up)));
            black_box(cavity.level_for_volume(up, black_box(v)));
        });
        let same_up = qs[0].0;
        let level = time_per_call(n, |k| {
            black_box(cavity.level_for_volume(same_up, black_box(qs[k].1)));
        });
        let (volume_error, level_error) = error_against_clipping(&cavity, &qs);
        println!(
            "| {name} | {} | {build:.2?} | {orientation:.2?} | {:.2?} | {level:.2?} | {volume_error:.1e}, {level_error:.1e} |",
            cavity.triangles().len(),
            step.saturating_sub(orientation),
        );
    }
    println!();
}

fn main() {
    exact_kernel_against_faces();
    println!("## Tables against the exact kernel\n");
    let small = cylinder(0.04, 0.1, 4).unwrap();
    // A vase of revolution: 2,000 faces from 10 rings of 100 segments (pointed bottom).
    let profile: Vec<(f64, f64)> = (0..=10)
        .map(|k| f64::from(k) / 10.0)
        .map(|t| (0.045 * (1.0 - (1.0 - t).powi(3)), 0.12 * t))
        .collect();
    let large = lathe(&profile, 100).unwrap();
    println!(
        "| container | faces | method | build | per query | worst level error (mm) | measured by the check (mm, %) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, cavity) in [("cylinder, 4 segments", &small), ("lathe vase", &large)] {
        let qs = queries(cavity);
        let faces = cavity.triangles().len();
        let exact = time_per_query(&qs, |up, v| cavity.level_for_volume(up, v));
        println!("| {name} | {faces} | exact | - | {exact:.2?} | 0 | 0 |");
        for (side, levels) in [(9, 33), (17, 65), (33, 65), (33, 129), (65, 65)] {
            let start = Instant::now();
            let model = LevelModel::table(cavity, side, levels);
            let build = start.elapsed();
            let per = time_per_query(&qs, |up, v| model.level_for_volume(cavity, up, v));
            let error = worst_error(cavity, &qs, &model) * 1e3;
            let (measured, relative) = (
                model.measured_error_m() * 1e3,
                model.measured_relative_error() * 1e2,
            );
            println!(
                "| {name} | {faces} | table {side}×{side} dirs × {levels} levels | {build:.2?} | {per:.2?} | {error:.4} | {measured:.4}, {relative:.3} |"
            );
        }
        for percent in [1.0, 0.5] {
            let budget = LevelBudget {
                relative: percent * 1e-2,
                absolute_m: None,
                exact_face_limit: 64,
            };
            let start = Instant::now();
            let chosen = LevelModel::choose(cavity, &budget);
            println!(
                "| {name} | {faces} | choose({percent} %) → {:?}, {} nodes swept | {:.2?} | - | - | {:.4}, {:.3} |",
                chosen.method(),
                chosen.nodes_swept(),
                start.elapsed(),
                chosen.measured_error_m() * 1e3,
                chosen.measured_relative_error() * 1e2
            );
        }
    }
    for segments in [8, 16, 32, 64, 128] {
        let cup = cylinder(0.04, 0.1, segments).unwrap();
        let qs = queries(&cup);
        let exact = time_per_query(&qs, |up, v| cup.level_for_volume(up, v));
        println!(
            "| cylinder, {segments} segments | {} | exact | - | {exact:.2?} | 0 | 0 |",
            cup.triangles().len()
        );
    }
}
