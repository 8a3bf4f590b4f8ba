//! `compare`: Pourlab's liquid model against salva3d (DFSPH) on the same pouring scenes
//! (issue 8). Prints a line per run as it ends, a markdown table at the end, and writes an
//! error-against-cost plot (SVG) and each run's volume trace (CSV) to the paths it prints.
//! Run from the repository root with
//! `cargo run --release --manifest-path server/bench/Cargo.toml -- [--quick] [--out PATH]`;
//! `--quick` runs salva at its cheapest setting only. For tuning: `--scene N` (one scene),
//! `--salva R_MM,DT_MS,TOL` (repeatable; replaces salva's settings), `--salva-only`,
//! `--pourlab-only`.

mod closed_forms;
mod plot;
mod pourlab_runner;
mod report;
mod salva_runner;
mod scenes;

use closed_forms::{
    bottle_kept_volume, fall_time, lathe_volume_below, tap_volume_ml, tilted_cylinder_volume,
};
use liquid::OutflowLaw;
use pourlab_runner::{PourlabResult, PourlabSetting};
use report::{Run, Trace};
use salva_runner::{SalvaResult, SalvaSetting};
use scenes::*;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The level budgets that make liquid pick, for the 64-sided cup (whose tables measure 0.9 mm
/// at 65 × 65 directions to 8.3 mm at 9 × 9): the exact kernel (no table is within 1e-6 mm),
/// the finest table (1 mm) and the coarsest (any budget it meets).
const BUDGETS_MM: [f64; 3] = [1e-6, 1.0, 1e3];

/// Salva's settings, cheapest first (`--quick` runs the first only); `docs/benchmarks.md` has
/// the tuning runs behind them. Each particle size runs at the largest time step that loses no
/// liquid in the tap scene (4 ms at 3.5 mm and 2 ms at 2.5 mm lose some), and the coarse size
/// again at half that step; the density tolerance is 1 % (5 % saved about a tenth of the cost
/// and changed nothing measurable). Radii of a few mm are coarse for a 4 cm cup (12 to 17
/// particles across) but keep the whole run near 20 minutes on 2 cores.
const SALVA: [SalvaSetting; 3] = [
    SalvaSetting {
        particle_radius_m: 3.5e-3,
        dt_s: 2e-3,
        density_tolerance: 0.01,
    },
    SalvaSetting {
        particle_radius_m: 3.5e-3,
        dt_s: 1e-3,
        density_tolerance: 0.01,
    },
    SalvaSetting {
        particle_radius_m: 2.5e-3,
        dt_s: 1e-3,
        density_tolerance: 0.01,
    },
];

/// How a scene's error is measured.
#[derive(Clone, Copy, PartialEq)]
enum Error {
    /// The largest |V(t) - truth(t)| over the run.
    Trace,
    /// |V(end) - V(0)|, or the level-read drift if larger (a still cup).
    Conserved,
    /// |V(end) - truth(end)|.
    Final,
}

/// One scene's reference and the figures drawn against it.
struct Measure {
    scene: &'static str,
    reference_ml: f64,
    driven_until: f64,
    truth: fn(f64) -> f64,
    error: Error,
}

fn full_ml() -> f64 {
    PI * CUP_RADIUS_M * CUP_RADIUS_M * CUP_HEIGHT_M * 1e6
}

fn bottle_ml() -> f64 {
    lathe_volume_below(&bottle_profile(), 0.0, f64::INFINITY) * 1e6
}

fn tap_fall_s() -> f64 {
    fall_time(TAP_DROP_M, TAP_SPEED_M_PER_S, GRAVITY_M_PER_S2)
}

fn tilt_truth(t: f64) -> f64 {
    tilted_cylinder_volume(CUP_RADIUS_M, CUP_HEIGHT_M, tilt_deg(t, TILT_FINAL_DEG)) * 1e6
}

fn tap_truth(t: f64) -> f64 {
    tap_volume_ml(t, TAP_RATE_ML_PER_S, TAP_ON_S, tap_fall_s())
}

/// Scene 4 is judged once tilted: the pool the shoulder dams.
fn bottle_truth(t: f64) -> f64 {
    if t < BOTTLE_TILT_DURATION_S {
        return f64::NAN;
    }
    bottle_kept_volume(&bottle_profile(), BOTTLE_FINAL_DEG) * 1e6
}

fn measures() -> [Measure; 4] {
    [
        Measure {
            scene: "1 tilt",
            reference_ml: full_ml(),
            driven_until: TILT_DURATION_S,
            truth: tilt_truth,
            error: Error::Trace,
        },
        Measure {
            scene: "2 still",
            reference_ml: full_ml() * STILL_FILL_HEIGHT_M / CUP_HEIGHT_M,
            driven_until: 0.0,
            truth: |_| f64::NAN,
            error: Error::Conserved,
        },
        Measure {
            scene: "3 tap",
            reference_ml: TAP_RATE_ML_PER_S * TAP_ON_S,
            driven_until: TAP_ON_S + tap_fall_s(),
            truth: tap_truth,
            error: Error::Trace,
        },
        Measure {
            scene: "4 bottle",
            reference_ml: bottle_ml(),
            driven_until: BOTTLE_TILT_DURATION_S,
            truth: bottle_truth,
            error: Error::Final,
        },
    ]
}

/// Where `judge` writes each run's trace as CSV (t, V, closed form), beside the plot.
static TRACE_DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

fn write_trace(measure: &Measure, trace: &Trace, system: &str, setting: &str) {
    let Some(dir) = TRACE_DIR.get() else { return };
    let name: String = format!("{}-{system}-{setting}", measure.scene)
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let mut csv = String::from("t_s,volume_ml,closed_form_ml\n");
    for (&t, &v) in trace.times.iter().zip(&trace.volumes_ml) {
        csv.push_str(&format!("{t:.3},{v:.3},{:.3}\n", (measure.truth)(t)));
    }
    let _ = std::fs::create_dir_all(dir);
    let _ = std::fs::write(dir.join(format!("{name}.csv")), csv);
}

/// The figures of one run; `level_drift_ml` is salva's level-read drift (scene 2), else 0.
fn judge(
    measure: &Measure,
    trace: &Trace,
    system: &'static str,
    setting: String,
    note: String,
    level_drift_ml: f64,
) -> Run {
    write_trace(measure, trace, system, &setting);
    let end = trace.times.last().copied().unwrap_or(0.0);
    let error_ml = match measure.error {
        Error::Trace => trace.max_error_ml(measure.truth),
        Error::Conserved => (trace.last_ml() - trace.volumes_ml[0])
            .abs()
            .max(level_drift_ml.abs()),
        Error::Final => (trace.last_ml() - (measure.truth)(end)).abs(),
    };
    let run = Run {
        scene: measure.scene,
        system,
        setting,
        cost: trace.cost(),
        error_ml,
        error_pct: 100.0 * error_ml / measure.reference_ml,
        settle_s: trace.settle_s(measure.driven_until, SETTLE_BAND * measure.reference_ml),
        note,
    };
    eprintln!(
        "  {} {} {}: error {:.2} mL, {:.2e} wall s per simulated s ({:.1} s wall); {}",
        run.scene, run.system, run.setting, run.error_ml, run.cost, trace.wall_s, run.note
    );
    run
}

fn selected(measure: &Measure, only: Option<&str>) -> bool {
    only.is_none_or(|n| measure.scene.starts_with(n))
}

fn pourlab_runs(runs: &mut Vec<Run>, only: Option<&str>) {
    let scenes: [fn(PourlabSetting) -> PourlabResult; 4] = [
        pourlab_runner::tilt,
        pourlab_runner::still,
        pourlab_runner::tap,
        pourlab_runner::bottle,
    ];
    for (measure, scene) in measures().iter().zip(scenes) {
        if !selected(measure, only) {
            continue;
        }
        for budget in BUDGETS_MM {
            for outflow in [OutflowLaw::Instant, OutflowLaw::DEFAULT_WEIR] {
                let setting = PourlabSetting {
                    level_error_budget_mm: budget,
                    outflow,
                };
                let result = scene(setting);
                let note = format!(
                    "{}, measured level error {:.3} mm; end {:.1} mL",
                    result.method,
                    result.level_error_mm,
                    result.trace.last_ml()
                );
                let name = format!("{}, budget {budget:e} mm", setting.outflow_name());
                runs.push(judge(measure, &result.trace, "Pourlab", name, note, 0.0));
            }
        }
    }
}

fn salva_runs(runs: &mut Vec<Run>, settings: &[SalvaSetting], only: Option<&str>) {
    let scenes: [fn(SalvaSetting) -> SalvaResult; 4] = [
        salva_runner::tilt,
        salva_runner::still,
        salva_runner::tap,
        salva_runner::bottle,
    ];
    for (measure, scene) in measures().iter().zip(scenes) {
        if !selected(measure, only) {
            continue;
        }
        for &setting in settings {
            eprintln!("salva {} {}: running", measure.scene, setting.name());
            let result = scene(setting);
            let mut note = format!(
                "{} fluid, {} wall particles; start {:.1} mL, end {:.1} mL",
                result.particles,
                result.boundary_particles,
                result.trace.volumes_ml[0],
                result.trace.last_ml()
            );
            if measure.error == Error::Conserved {
                note.push_str(&format!(
                    "; level-read drift {:+.1} mL",
                    result.level_drift_ml
                ));
            }
            let drift = result.level_drift_ml;
            runs.push(judge(
                measure,
                &result.trace,
                "salva",
                setting.name(),
                note,
                drift,
            ));
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |name: &str| args.iter().any(|a| a == name);
    let value = |name: &str| args.windows(2).find(|w| w[0] == name).map(|w| w[1].clone());
    let out = value("--out").map_or_else(
        || PathBuf::from("target/bench/error-vs-cost.svg"),
        PathBuf::from,
    );
    let custom: Vec<SalvaSetting> = args
        .windows(2)
        .filter(|w| w[0] == "--salva")
        .map(|w| {
            let n: Vec<f64> = w[1]
                .split(',')
                .map(|x| x.parse().expect("--salva R_MM,DT_MS,TOL"))
                .collect();
            SalvaSetting {
                particle_radius_m: n[0] * 1e-3,
                dt_s: n[1] * 1e-3,
                density_tolerance: n[2],
            }
        })
        .collect();
    let salva = if !custom.is_empty() {
        &custom[..]
    } else if flag("--quick") {
        &SALVA[..1]
    } else {
        &SALVA[..]
    };
    let scene = value("--scene");

    let _ = TRACE_DIR.set(out.parent().unwrap_or(Path::new(".")).join("traces"));
    let started = Instant::now();
    let mut runs = Vec::new();
    if !flag("--salva-only") {
        eprintln!(
            "Pourlab: 4 scenes × {} budgets × 2 outflow laws",
            BUDGETS_MM.len()
        );
        pourlab_runs(&mut runs, scene.as_deref());
    }
    if !flag("--pourlab-only") {
        salva_runs(&mut runs, salva, scene.as_deref());
    }

    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).expect("can create the plot's folder");
    }
    std::fs::write(&out, plot::error_vs_cost_svg(&runs)).expect("can write the plot");

    println!("\n## Pourlab against salva3d (DFSPH)\n");
    println!(
        "Cup: radius {} cm, height {} cm ({:.2} mL brim-full; Pourlab's {CUP_SEGMENTS}-sided prism \
         holds {:.2} mL). Bottle: body radius {} cm × {} cm, shoulder {} cm, neck radius {} cm × \
         {} cm ({:.2} mL; Pourlab's holds {:.2} mL); tilted at {TILT_RATE_DEG_PER_S}°/s, held {TILT_HOLD_S} s. \
         Errors: scene 1 the largest |V − closed form| over the tilt and hold; scene 2 |V(end) − V(0)|, \
         or for salva the drift of the volume read from its level if larger; scene 3 the largest \
         |V − 60 (t − {:.3} s)| over the run; scene 4 |V(end) − {:.2} mL|, the pool below the neck. \
         Error % is of the scene's volume (full cup, 80 % cup, 300 mL, full bottle). Settling band \
         ±{} % of it.\n",
        CUP_RADIUS_M * 100.0,
        CUP_HEIGHT_M * 100.0,
        full_ml(),
        pourlab_runner::capacity_ml(),
        BOTTLE_BODY_RADIUS_M * 100.0,
        BOTTLE_BODY_HEIGHT_M * 100.0,
        BOTTLE_SHOULDER_HEIGHT_M * 100.0,
        BOTTLE_NECK_RADIUS_M * 100.0,
        BOTTLE_NECK_HEIGHT_M * 100.0,
        bottle_ml(),
        pourlab_runner::bottle_capacity_ml(),
        tap_fall_s(),
        bottle_truth(BOTTLE_TILT_DURATION_S),
        SETTLE_BAND * 100.0
    );
    print!("{}", report::markdown_table(&runs));
    println!("\nPlot of error against cost: {}", out.display());
    if let Some(dir) = TRACE_DIR.get() {
        println!("Volume traces (CSV): {}", dir.display());
    }
    println!("Whole run: {:.0} s wall.", started.elapsed().as_secs_f64());
}
