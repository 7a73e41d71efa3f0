//! The learning-curve plot (SVG): training loss terms on top, held-out reconstruction below.

use std::path::Path;

use plotters::prelude::*;

use crate::train::CurvePoint;

/// A named, coloured quantity read off each curve point.
type Series = (&'static str, RGBColor, fn(&CurvePoint) -> f64);

/// Draws `curve` to an SVG file; `title` names the run.
pub fn learning_curve(curve: &[CurvePoint], title: &str, path: &Path) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| format!("plot {}: {e}", path.display());
    let root = SVGBackend::new(path, (900, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let (top, bottom) = root.split_vertically(380);
    let max_step = curve.last().map_or(1, |p| p.step).max(1) as f64;
    let max_loss = curve
        .iter()
        .map(|p| p.loss.max(p.recon).max(p.kl))
        .fold(1.0, f64::max);
    let mut chart = ChartBuilder::on(&top)
        .caption(format!("{title}: training objective"), ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..max_step, 0.0..max_loss * 1.05)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("step")
        .y_desc("nats per formula")
        .draw()
        .map_err(|e| fail(&e))?;
    let series: [Series; 3] = [
        ("loss", BLACK, |p| p.loss),
        ("reconstruction NLL", BLUE, |p| p.recon),
        ("KL", RED, |p| p.kl),
    ];
    for (name, color, get) in series {
        chart
            .draw_series(LineSeries::new(
                curve.iter().map(|p| (p.step as f64, get(p))),
                color,
            ))
            .map_err(|e| fail(&e))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    let mut acc = ChartBuilder::on(&bottom)
        .caption(
            "held-out reconstruction (z = μ, greedy masked decoding)",
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..max_step, 0.0..1.0)
        .map_err(|e| fail(&e))?;
    acc.configure_mesh()
        .x_desc("step")
        .y_desc("share")
        .draw()
        .map_err(|e| fail(&e))?;
    let evals: Vec<&CurvePoint> = curve
        .iter()
        .filter(|p| p.heldout_token_exact.is_some())
        .collect();
    let held: [Series; 2] = [
        ("token-exact", GREEN, |p| {
            p.heldout_token_exact.unwrap_or(0.0)
        }),
        ("formula-exact", MAGENTA, |p| {
            p.heldout_formula_exact.unwrap_or(0.0)
        }),
    ];
    for (name, color, get) in held {
        acc.draw_series(LineSeries::new(
            evals.iter().map(|p| (p.step as f64, get(p))),
            color,
        ))
        .map_err(|e| fail(&e))?
        .label(name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        acc.draw_series(
            evals
                .iter()
                .map(|p| Circle::new((p.step as f64, get(p)), 3, color.filled())),
        )
        .map_err(|e| fail(&e))?;
    }
    acc.configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}
