//! The error-against-cost plot, as a hand-written SVG: two log axes and one marker per run.
//! No plotting crate: plotters' text needs a font stack, and the drawing is a few lines.

use crate::report::Run;
use std::fmt::Write;

/// Errors below this (percent) are drawn on the floor line: a log axis has no zero.
pub const ERROR_FLOOR_PCT: f64 = 1e-4;

const WIDTH: f64 = 900.0;
const HEIGHT: f64 = 600.0;
const MARGIN: f64 = 70.0;

fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v.log10()), hi.max(v.log10()))
    });
    (lo.floor(), hi.ceil().max(lo.floor() + 1.0))
}

fn marker(scene: &str, x: f64, y: f64, colour: &str) -> String {
    match scene {
        s if s.starts_with("1") => {
            format!(r#"<circle cx="{x:.1}" cy="{y:.1}" r="6" fill="{colour}"/>"#)
        }
        s if s.starts_with("2") => format!(
            r#"<rect x="{:.1}" y="{:.1}" width="11" height="11" fill="{colour}"/>"#,
            x - 5.5,
            y - 5.5
        ),
        s if s.starts_with("4") => format!(
            r#"<polygon points="{x:.1},{:.1} {:.1},{y:.1} {x:.1},{:.1} {:.1},{y:.1}" fill="{colour}"/>"#,
            y - 7.0,
            x + 7.0,
            y + 7.0,
            x - 7.0
        ),
        _ => format!(
            r#"<polygon points="{x:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" fill="{colour}"/>"#,
            y - 7.0,
            x - 6.5,
            y + 5.0,
            x + 6.5,
            y + 5.0
        ),
    }
}

/// The SVG of `runs`: x = wall seconds per simulated second, y = error in % (both log).
pub fn error_vs_cost_svg(runs: &[Run]) -> String {
    let error = |r: &Run| r.error_pct.max(ERROR_FLOOR_PCT);
    let (x_lo, x_hi) = decades(runs.iter().map(|r| r.cost));
    let (y_lo, y_hi) = decades(runs.iter().map(error));
    let px = |c: f64| MARGIN + (c.log10() - x_lo) / (x_hi - x_lo) * (WIDTH - 2.0 * MARGIN);
    let py =
        |e: f64| HEIGHT - MARGIN - (e.log10() - y_lo) / (y_hi - y_lo) * (HEIGHT - 2.0 * MARGIN);
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for d in x_lo as i32..=x_hi as i32 {
        let x = px(10f64.powi(d));
        let _ = writeln!(
            svg,
            r##"<line x1="{x:.1}" y1="{MARGIN}" x2="{x:.1}" y2="{:.1}" stroke="#dddddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">1e{d}</text>"##,
            HEIGHT - MARGIN,
            HEIGHT - MARGIN + 18.0
        );
    }
    for d in y_lo as i32..=y_hi as i32 {
        let y = py(10f64.powi(d));
        let _ = writeln!(
            svg,
            r##"<line x1="{MARGIN}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#dddddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">1e{d}</text>"##,
            WIDTH - MARGIN,
            MARGIN - 6.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">wall seconds per simulated second (log)</text>"#,
        WIDTH / 2.0,
        HEIGHT - 20.0
    );
    let _ = writeln!(
        svg,
        r#"<text x="18" y="{:.1}" text-anchor="middle" transform="rotate(-90 18 {:.1})">error, % of the scene's volume (log; {ERROR_FLOOR_PCT:e} = exact)</text>"#,
        HEIGHT / 2.0,
        HEIGHT / 2.0
    );
    let _ = writeln!(
        svg,
        r#"<text x="{MARGIN}" y="30" font-size="14">Pourlab (blue) and salva DFSPH (red): ● tilt, ■ still, ▲ tap, ◆ bottle. Numbers are the table's rows.</text>"#
    );
    for (i, run) in runs.iter().enumerate() {
        let colour = if run.system == "Pourlab" {
            "#1f5fbf"
        } else {
            "#c0392b"
        };
        let (x, y) = (px(run.cost), py(error(run)));
        let _ = writeln!(svg, "{}", marker(run.scene, x, y, colour));
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" font-size="10">{}</text>"#,
            x + 8.0,
            y - 6.0,
            i + 1
        );
    }
    svg.push_str("</svg>\n");
    svg
}
