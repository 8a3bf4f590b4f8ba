//! `compare`: Pourlab's liquid model against salva3d (DFSPH) on the same pouring scenes
//! (issue 8). Prints a markdown table at the end and writes an error-against-cost plot (SVG)
//! to the path it prints. Run from the repository root with
//! `cargo run --release --manifest-path server/bench/Cargo.toml [-- --quick] [-- --out PATH]`;
//! `--quick` runs salva at its coarsest setting only.

mod closed_forms;
mod plot;
mod pourlab_runner;
mod report;
mod salva_runner;
mod scenes;

use closed_forms::{fall_time, tap_volume_ml, tilted_cylinder_volume};
use liquid::OutflowLaw;
use pourlab_runner::{PourlabResult, PourlabSetting};
use report::{Run, Trace};
use salva_runner::{SalvaResult, SalvaSetting};
use scenes::*;
use std::f64::consts::PI;
use std::path::PathBuf;

/// The level budgets that make liquid pick, for the 64-sided cup: no table is that good, so
/// the exact kernel (1e-6 mm); the table the default budget picks (0.5 mm); the coarsest
/// table (any budget it meets).
const BUDGETS_MM: [f64; 3] = [1e-6, 0.5, 1e3];

/// Salva's settings, coarse to fine. Particle radii a few mm are coarse for a 4 cm cup (16 to
/// 23 particles across) but keep the whole run within minutes on 2 cores.
const SALVA: [SalvaSetting; 3] = [
    SalvaSetting { particle_radius_m: 2.5e-3, dt_s: 1e-3, density_tolerance: 0.01 },
    SalvaSetting { particle_radius_m: 2.5e-3, dt_s: 0.5e-3, density_tolerance: 0.01 },
    SalvaSetting { particle_radius_m: 1.75e-3, dt_s: 0.5e-3, density_tolerance: 0.01 },
];

/// One scene's reference and the figures drawn against it.
struct Measure {
    scene: &'static str,
    reference_ml: f64,
    driven_until: f64,
    truth: fn(f64) -> f64,
}

fn full_ml() -> f64 {
    PI * CUP_RADIUS_M * CUP_RADIUS_M * CUP_HEIGHT_M * 1e6
}

fn tap_fall_s() -> f64 {
    fall_time(TAP_DROP_M, TAP_SPEED_M_PER_S, GRAVITY_M_PER_S2)
}

fn tilt_truth(t: f64) -> f64 {
    tilted_cylinder_volume(CUP_RADIUS_M, CUP_HEIGHT_M, tilt_deg(t)) * 1e6
}

fn tap_truth(t: f64) -> f64 {
    tap_volume_ml(t, TAP_RATE_ML_PER_S, TAP_ON_S, tap_fall_s())
}

fn measures() -> [Measure; 3] {
    [
        Measure { scene: "1 tilt", reference_ml: full_ml(), driven_until: TILT_DURATION_S, truth: tilt_truth },
        // Scene 2's truth is the volume it started with: `still_error` handles it.
        Measure {
            scene: "2 still",
            reference_ml: full_ml() * STILL_FILL_HEIGHT_M / CUP_HEIGHT_M,
            driven_until: 0.0,
            truth: |_| f64::NAN,
        },
        Measure {
            scene: "3 tap",
            reference_ml: TAP_RATE_ML_PER_S * TAP_ON_S,
            driven_until: TAP_ON_S + tap_fall_s(),
            truth: tap_truth,
        },
    ]
}

/// Where `judge` writes each run's trace as CSV (t, V, closed form), beside the plot.
static TRACE_DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

fn write_trace(measure: &Measure, trace: &Trace, system: &str, setting: &str) {
    let Some(dir) = TRACE_DIR.get() else { return };
    let name: String = format!("{}-{system}-{setting}", measure.scene)
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '-' { c } else { '_' })
        .collect();
    let mut csv = String::from("t_s,volume_ml,closed_form_ml\n");
    for (&t, &v) in trace.times.iter().zip(&trace.volumes_ml) {
        csv.push_str(&format!("{t:.3},{v:.3},{:.3}\n", (measure.truth)(t)));
    }
    let _ = std::fs::create_dir_all(dir);
    let _ = std::fs::write(dir.join(format!("{name}.csv")), csv);
}

fn judge(measure: &Measure, trace: &Trace, system: &'static str, setting: String, note: String) -> Run {
    write_trace(measure, trace, system, &setting);
    let error_ml = if measure.scene.starts_with('2') {
        (trace.last_ml() - trace.volumes_ml[0]).abs()
    } else {
        trace.max_error_ml(measure.truth)
    };
    Run {
        scene: measure.scene,
        system,
        setting,
        cost: trace.cost(),
        error_ml,
        error_pct: 100.0 * error_ml / measure.reference_ml,
        settle_s: trace.settle_s(measure.driven_until, SETTLE_BAND * measure.reference_ml),
        note,
    }
}

fn pourlab_runs(runs: &mut Vec<Run>, only: Option<&str>) {
    let scenes: [fn(PourlabSetting) -> PourlabResult; 3] =
        [pourlab_runner::tilt, pourlab_runner::still, pourlab_runner::tap];
    for (measure, scene) in measures().iter().zip(scenes) {
        if only.is_some_and(|n| !measure.scene.starts_with(n)) {
            continue;
        }
        for budget in BUDGETS_MM {
            for outflow in [OutflowLaw::Instant, OutflowLaw::DEFAULT_WEIR] {
                let setting = PourlabSetting { level_error_budget_mm: budget, outflow };
                let result = scene(setting);
                let note = format!(
                    "{}, measured level error {:.3} mm; end {:.1} mL",
                    result.method,
                    result.level_error_mm,
                    result.trace.last_ml()
                );
                let name = format!("{}, budget {budget:e} mm", setting.outflow_name());
                eprintln!("Pourlab {} {name}: {note}", measure.scene);
                runs.push(judge(measure, &result.trace, "Pourlab", name, note));
            }
        }
    }
}

fn salva_runs(runs: &mut Vec<Run>, settings: &[SalvaSetting], only: Option<&str>) {
    let scenes: [fn(SalvaSetting) -> SalvaResult; 3] =
        [salva_runner::tilt, salva_runner::still, salva_runner::tap];
    for (measure, scene) in measures().iter().zip(scenes) {
        if only.is_some_and(|n| !measure.scene.starts_with(n)) {
            continue;
        }
        for &setting in settings {
            let result = scene(setting);
            let mut note = format!(
                "{} fluid, {} wall particles; start {:.1} mL, end {:.1} mL",
                result.particles,
                result.boundary_particles,
                result.trace.volumes_ml[0],
                result.trace.last_ml()
            );
            if measure.scene.starts_with('2') {
                note.push_str(&format!("; level-read volume drift {:+.1} mL", result.level_drift_ml));
            }
            eprintln!(
                "salva {} {}: {note} ({:.1} s wall)",
                measure.scene,
                setting.name(),
                result.trace.wall_s
            );
            runs.push(judge(measure, &result.trace, "salva", setting.name(), note));
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    let out = args
        .iter()
        .position(|a| a == "--out")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/bench/error-vs-cost.svg"));

    // `--salva R_MM,DT_MS,TOL` (repeatable) replaces salva's settings, for tuning them.
    let custom: Vec<SalvaSetting> = args
        .windows(2)
        .filter(|w| w[0] == "--salva")
        .map(|w| {
            let n: Vec<f64> = w[1].split(',').map(|x| x.parse().expect("--salva R_MM,DT_MS,TOL")).collect();
            SalvaSetting { particle_radius_m: n[0] * 1e-3, dt_s: n[1] * 1e-3, density_tolerance: n[2] }
        })
        .collect();
    let salva = if !custom.is_empty() {
        &custom[..]
    } else if quick {
        &SALVA[..1]
    } else {
        &SALVA[..]
    };
    // `--scene N` runs one scene only; `--salva-only` skips Pourlab.
    let scene = args.windows(2).find(|w| w[0] == "--scene").map(|w| w[1].clone());

    let _ = TRACE_DIR.set(out.parent().unwrap_or(std::path::Path::new(".")).join("traces"));
    let mut runs = Vec::new();
    if !args.iter().any(|a| a == "--salva-only") {
        pourlab_runs(&mut runs, scene.as_deref());
    }
    salva_runs(&mut runs, salva, scene.as_deref());

    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).expect("can create the plot's folder");
    }
    std::fs::write(&out, plot::error_vs_cost_svg(&runs)).expect("can write the plot");

    println!("\n## Pourlab against salva3d (DFSPH)\n");
    println!(
        "Cup: radius {} cm, height {} cm ({:.2} mL brim-full; Pourlab's {}-sided prism holds {:.2} mL). \
         Errors: scene 1 the largest |V − closed form| over the tilt and hold, scene 2 |V(end) − V(0)|, \
         scene 3 the largest |V − 60 (t − {:.3} s)| over the run. Settling band ±{} % of the scene's volume.\n",
        CUP_RADIUS_M * 100.0,
        CUP_HEIGHT_M * 100.0,
        full_ml(),
        CUP_SEGMENTS,
        pourlab_runner::capacity_ml(),
        tap_fall_s(),
        SETTLE_BAND * 100.0
    );
    print!("{}", report::markdown_table(&runs));
    println!("\n{SKIPPED}");
    println!("\nPlot of error against cost: {}", out.display());
    if let Some(dir) = TRACE_DIR.get() {
        println!("Volume traces (CSV): {}", dir.display());
    }
}
