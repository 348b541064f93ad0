//! Draws a benchmark report as the paper's Figure 4: frames per second against force (4a) or
//! mesh size (4b), one line per method, into a PNG with a bundled font (no system library).

use crate::bench::{Figure, Report};
use plotters::prelude::*;
use std::path::Path;

/// Bundled DejaVu Sans, so plots render the same on every machine.
static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Errors from drawing or writing a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The plot could not be drawn or the file not written.
    #[error("could not draw plot {path}: {message}")]
    Draw {
        /// The output path.
        path: String,
        /// What went wrong.
        message: String,
    },
}

fn colour(method: &str) -> RGBColor {
    match method {
        "paper" => RGBColor(214, 69, 65),
        "provot" => RGBColor(52, 101, 164),
        _ => RGBColor(115, 115, 115),
    }
}

/// Make the bundled font plotters' "sans-serif" (harmless to repeat: same bytes).
pub fn register_bundled_font() -> Result<(), PlotError> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).map_err(|_| {
        PlotError::Draw {
            path: String::new(),
            message: "the bundled font is invalid".into(),
        }
    })
}

/// Write `report` as a line chart to `path` (PNG).
pub fn plot(report: &Report, path: &Path) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    register_bundled_font().map_err(|_| err(&"bundled font is invalid"))?;
    let figure = report.scenario.figure;
    let x_of = |r: &crate::bench::Row| match figure {
        Figure::Fig4a => r.force as f64,
        Figure::Fig4b => r.nx as f64,
    };
    let mut methods: Vec<&str> = Vec::new();
    for r in &report.rows {
        if !methods.contains(&r.method.as_str()) {
            methods.push(&r.method);
        }
    }
    let (x_min, x_max) = report
        .rows
        .iter()
        .map(x_of)
        .fold((f64::MAX, f64::MIN), |a, x| (a.0.min(x), a.1.max(x)));
    let y_max = report
        .rows
        .iter()
        .map(|r| r.frames_per_sec)
        .fold(1.0f64, f64::max);
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (title, x_label) = match figure {
        Figure::Fig4a => (
            "Figure 4a: 50x50 cloth, frames/s vs force",
            "force (x 1 mN)",
        ),
        Figure::Fig4b => (
            "Figure 4b: force 20, frames/s vs mesh size",
            "mesh n (n x n)",
        ),
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x_min..x_max, (1.0..y_max * 1.5).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("solver frames/s (log)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| err(&e))?;
    for m in methods {
        let c = colour(m);
        let points: Vec<(f64, f64)> = report
            .rows
            .iter()
            .filter(|r| r.method == m)
            .map(|r| (x_of(r), r.frames_per_sec.max(1.0)))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), c.stroke_width(3)))
            .map_err(|e| err(&e))?
            .label(m)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
        chart
            .draw_series(points.into_iter().map(|p| Circle::new(p, 4, c.filled())))
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Write `drape bench scale` results as frames/s against mesh size, one line per thread
/// count (log-log), to `path` (PNG).
pub fn scale_plot(reports: &[crate::bench::ScaleReport], path: &Path) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    register_bundled_font().map_err(|_| err(&"bundled font is invalid"))?;
    let rows = reports.iter().flat_map(|r| r.rows.iter());
    let (n_max, fps_max, fps_min) = rows.fold((1.0f64, 1.0f64, f64::MAX), |a, r| {
        (
            a.0.max(r.nx as f64),
            a.1.max(r.frames_per_sec),
            a.2.min(r.frames_per_sec),
        )
    });
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "paper method: solver frames/s against mesh size",
            ("sans-serif", 24),
        )
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(
            (30.0..n_max * 1.3).log_scale(),
            ((fps_min * 0.5).max(0.1)..fps_max * 2.0).log_scale(),
        )
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("mesh n (n x n, log)")
        .y_desc("solver frames/s (log)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| err(&e))?;
    let colours = [
        RGBColor(214, 69, 65),
        RGBColor(52, 101, 164),
        RGBColor(115, 115, 115),
    ];
    for (k, report) in reports.iter().enumerate() {
        let c = colours[k % colours.len()];
        let threads = report.rows.first().map_or(1, |r| r.threads);
        let points: Vec<(f64, f64)> = report
            .rows
            .iter()
            .map(|r| (r.nx as f64, r.frames_per_sec))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), c.stroke_width(3)))
            .map_err(|e| err(&e))?
            .label(format!(
                "{threads} thread{}",
                if threads == 1 { "" } else { "s" }
            ))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
        chart
            .draw_series(points.into_iter().map(|p| Circle::new(p, 4, c.filled())))
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
