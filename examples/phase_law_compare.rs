//! Side-by-side plot of scenario (c) under eq (11) and under the phase-locked law (beyond the
//! paper), both from the in-process closed loop: e_x, theta (with the paper's +-10 urad band)
//! and |omega_d|, |omega_e|. `cargo run --release --example phase_law_compare -- [out.png]`
//! (default docs/angle-bound.png); prints the figures of both runs.

use microrobot::master::output::{encode_png, PAPER_THETA_BOUND};
use microrobot_models::closed_loop::{run_config, ClosedLoopConfig, Sample, Summary};
use plotters::prelude::*;

/// A panel: caption, the plotted value of a sample, an optional +-band.
type Panel = (&'static str, fn(&Sample) -> f64, Option<f64>);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let target = std::env::args().nth(1).unwrap_or_else(|| "docs/angle-bound.png".into());
    let (eq11, s11) = run_config(ClosedLoopConfig::default())?;
    let (phase, sp) = run_config(ClosedLoopConfig::phase_law())?;
    for (name, s) in [("eq (11)", &s11), ("phase law", &sp)] {
        println!("{name:10} {}", figures(s));
    }
    let (w, h) = (1400u32, 1100u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let root =
            root.titled("Scenario (c): eq (11) (red) vs the phase-locked law (blue), in-process", ("sans-serif", 24))?;
        let rows = root.split_evenly((3, 1));
        let runs = [(&eq11, RGBColor(200, 30, 30), "eq (11)"), (&phase, RGBColor(30, 60, 200), "phase law")];
        let panels: [Panel; 3] = [
            ("e_x [um]", |s| s.e_x * 1e6, None),
            ("theta [urad]; dashed: the paper's +-10 urad", |s| s.theta * 1e6, Some(PAPER_THETA_BOUND * 1e6)),
            ("|omega_d| (solid), |omega_e| (thin) [rad/s]", |s| s.w_d.abs(), None),
        ];
        for (area, (caption, f, band)) in rows.iter().zip(panels) {
            let all = runs.iter().flat_map(|(r, _, _)| {
                r.iter()
                    .map(f)
                    .chain(r.iter().map(|s| s.w_e.abs()).filter(|_| band.is_none() && caption.starts_with('|')))
            });
            let (mut lo, mut hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            if let Some(b) = band {
                (lo, hi) = (lo.min(-b), hi.max(b));
            }
            let pad = 0.05 * (hi - lo);
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .caption(caption, ("sans-serif", 19))
                .x_label_area_size(28)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..0.9, (lo - pad)..(hi + pad))?;
            chart.configure_mesh().x_desc("time [s]").y_label_formatter(&|v| format!("{v:.0}")).draw()?;
            if let Some(b) = band {
                for y in [-b, b] {
                    chart.draw_series(DashedLineSeries::new([(0.0, y), (0.9, y)], 8, 6, BLACK.stroke_width(2)))?;
                }
            }
            for (r, colour, label) in &runs {
                let colour = *colour;
                let pts = r.iter().step_by(10).map(|s| (s.time, f(s)));
                chart
                    .draw_series(LineSeries::new(pts, colour.stroke_width(2)))?
                    .label(*label)
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
                if caption.starts_with('|') {
                    chart.draw_series(LineSeries::new(
                        r.iter().step_by(10).map(|s| (s.time, s.w_e.abs())),
                        colour.stroke_width(1),
                    ))?;
                }
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()?;
        }
        root.present()?;
    }
    std::fs::write(&target, encode_png(&rgb, w, h)?)?;
    println!("plot -> {target}");
    Ok(())
}

fn figures(s: &Summary) -> String {
    format!(
        "max |theta| {:.1} urad, max |e_x| {:.2} um, e_x(0.9 s) {:+.2} um, lifted {:.4}, max |omega| {:.0} rad/s",
        s.max_abs_theta * 1e6,
        s.max_abs_e_x * 1e6,
        s.e_x_at_tf * 1e6,
        s.lifted_fraction,
        s.max_abs_omega
    )
}
