//! The open-loop characterisation of the platform (issue: creep speed vs motor speed), and the
//! feed-forward map of the position controller, written by `microrobot characterise --out DIR`.
//!
//! Files (each written to a temporary file in `out_dir` and renamed into place):
//! - `creep_map.csv`: steady creep v_x in translation phase (w_e = -w_d, eccentrics in phase)
//!   for positive (w_d = +w) and negative (w_d = -w) spin, w = 800..=1300 rad/s in steps of
//!   10, the default robot of docs/paper-reading.md (M = 0.12 kg, CM at the origin), plus whether a leg lifted.
//! - `creep_map.png`: the same as a line plot (mm/s against rad/s).
//! - `speed_range.csv`: per platform mass, the first grid speeds with |v_x| >= 0.5 mm/s and
//!   with |v_x| >= 1.5 mm/s (the paper's range), the first speed at which a leg lifts (hop onset), and the
//!   whole-robot lift-off speed sqrt((M + m_d + m_e) g / (2 m r)). Also printed as a table.
//! - `feedforward.csv`: `microrobot_models::feedforward::feedforward_csv()`, byte for byte the
//!   format of `fmu/models/data/feedforward.csv`, so the shipped table can be regenerated
//!   (copy it over) and checked (see the test below).
//!
//! The PNG: plotters' bitmap backend renders into a buffer (the workspace builds plotters
//! without its `image` encoder), which the master's `output::encode_png` writes as a deflated
//! RGB PNG. Text uses plotters' `ttf` feature, which finds "sans-serif" through fontconfig
//! (DejaVu Sans on the project machine, Debian package fonts-dejavu-core). Without any font
//! the plot is drawn without text and a warning is printed, rather than failing.

use microrobot_models::characterise::{creep_stats, CreepStats};
use microrobot_models::feedforward::feedforward_csv;
use microrobot_models::platform::PlatformParams;
use plotters::prelude::*;
use std::path::Path;

/// Motor speeds of the creep map, rad/s.
pub fn creep_map_omegas() -> Vec<f64> {
    (0..=50).map(|i| 800.0 + 10.0 * i as f64).collect()
}

/// Platform masses of the speed-range table, kg.
pub const SPEED_RANGE_MASSES: [f64; 5] = [0.06, 0.09, 0.12, 0.18, 0.24];

/// One row of the creep map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CreepRow {
    pub omega: f64,
    pub positive: CreepStats,
    pub negative: CreepStats,
}

/// The creep map of `params` over `omegas`, both spin directions.
pub fn creep_rows(params: &PlatformParams, omegas: &[f64]) -> Vec<CreepRow> {
    omegas
        .iter()
        .map(|&w| CreepRow { omega: w, positive: creep_stats(params, w, 1.0), negative: creep_stats(params, w, -1.0) })
        .collect()
}

/// One row of the speed-range table. Speeds are NaN when not reached on the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedRange {
    /// M, kg.
    pub mass: f64,
    /// First grid speed with |v_x| >= 0.5 mm/s, rad/s.
    pub omega_0_5: f64,
    /// First grid speed with |v_x| >= 1.5 mm/s, rad/s.
    pub omega_1_5: f64,
    /// First grid speed at which a leg lifts during the averaging window, rad/s.
    pub hop_onset: f64,
    /// Whole-robot lift-off, sqrt((M + m_d + m_e) g / (2 m r)), rad/s (analytic).
    pub lift_off: f64,
}

/// Grid of the speed-range search: 700 rad/s upwards in steps of 10, up to 2000 rad/s.
const RANGE_START: f64 = 700.0;
const RANGE_STEP: f64 = 10.0;
const RANGE_END: f64 = 2000.0;

/// The speed-range row for platform mass `mass` (other parameters docs/paper-reading.md defaults, positive
/// spin, translation phase). Stops searching once all three speeds are found.
pub fn speed_range(mass: f64) -> SpeedRange {
    let params = PlatformParams { mass, ..PlatformParams::default() };
    let m = microrobot_models::motor::MotorParams::default();
    let lift_off = (params.total_mass() * params.gravity / (2.0 * params.eccentric_mass_d * m.eccentricity)).sqrt();
    let mut row = SpeedRange { mass, omega_0_5: f64::NAN, omega_1_5: f64::NAN, hop_onset: f64::NAN, lift_off };
    let mut w = RANGE_START;
    while w <= RANGE_END + 1e-9 {
        let s = creep_stats(&params, w, 1.0);
        let v = s.v_x.abs();
        if row.omega_0_5.is_nan() && v >= 0.5e-3 {
            row.omega_0_5 = w;
        }
        if row.omega_1_5.is_nan() && v >= 1.5e-3 {
            row.omega_1_5 = w;
        }
        if row.hop_onset.is_nan() && s.lifted {
            row.hop_onset = w;
        }
        if !row.omega_0_5.is_nan() && !row.omega_1_5.is_nan() && !row.hop_onset.is_nan() {
            break;
        }
        w += RANGE_STEP;
    }
    row
}

/// Writes the creep map (CSV, PNG), the speed-range table and the feed-forward map into
/// `out_dir` (created if missing), and prints the speed-range table.
pub fn write_all(out_dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;

    let params = PlatformParams::default();
    let rows = creep_rows(&params, &creep_map_omegas());
    write_atomic(out_dir, "creep_map.csv", creep_map_csv(&rows).as_bytes())?;
    let (png, text) = creep_map_png(&rows)?;
    if !text {
        eprintln!("warning: no font found (fontconfig 'sans-serif'): creep_map.png is drawn without text");
    }
    write_atomic(out_dir, "creep_map.png", &png)?;

    let table: Vec<SpeedRange> = SPEED_RANGE_MASSES.iter().map(|&m| speed_range(m)).collect();
    write_atomic(out_dir, "speed_range.csv", speed_range_csv(&table).as_bytes())?;
    println!("{}", speed_range_text(&table));

    write_atomic(out_dir, "feedforward.csv", feedforward_csv().as_bytes())?;
    Ok(())
}

/// Writes `bytes` to `dir/name` atomically (`crate::atomic`).
fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), String> {
    let dest = dir.join(name);
    crate::atomic::write(&dest, bytes).map(|_| ()).map_err(|e| format!("cannot write {}: {e}", dest.display()))
}

/// `head` (its lines end in a newline), then one line a row as `line` writes it.
fn table_text<T>(head: &str, rows: &[T], line: impl Fn(&T) -> String) -> String {
    let mut out = String::from(head);
    for r in rows {
        out.push_str(&line(r));
        out.push('\n');
    }
    out
}

fn creep_map_csv(rows: &[CreepRow]) -> String {
    let head = "omega_rad_per_s,v_x_positive_spin_m_per_s,v_x_negative_spin_m_per_s,lifted_positive,lifted_negative\n";
    table_text(head, rows, |r| {
        format!("{},{:.6e},{:.6e},{},{}", r.omega, r.positive.v_x, r.negative.v_x, r.positive.lifted, r.negative.lifted)
    })
}

fn fmt_speed(w: f64) -> String {
    if w.is_nan() {
        String::new()
    } else {
        format!("{w}")
    }
}

fn speed_range_csv(table: &[SpeedRange]) -> String {
    let head = "mass_kg,omega_for_0_5_mm_per_s_rad_per_s,omega_for_1_5_mm_per_s_rad_per_s,hop_onset_rad_per_s,whole_robot_lift_off_rad_per_s\n";
    table_text(head, table, |r| {
        let speeds = [r.omega_0_5, r.omega_1_5, r.hop_onset].map(fmt_speed);
        format!("{},{},{},{},{:.1}", r.mass, speeds[0], speeds[1], speeds[2], r.lift_off)
    })
}

/// The table as printed by `write_all`.
pub fn speed_range_text(table: &[SpeedRange]) -> String {
    let head = "speed range (translation phase, positive spin, grid 700..2000 step 10 rad/s; '-' = not reached)\n\
                M [kg]   w(0.5 mm/s)  w(1.5 mm/s)  hop onset  whole lift-off [rad/s]\n";
    let f = |w: f64| if w.is_nan() { "-".to_string() } else { format!("{w:.0}") };
    table_text(head, table, |r| {
        let speeds = [r.omega_0_5, r.omega_1_5, r.hop_onset].map(f);
        format!("{:<8} {:>11}  {:>11}  {:>9}  {:>9.0}", r.mass, speeds[0], speeds[1], speeds[2], r.lift_off)
    })
}

/// Size of the PNG, pixels.
const PNG_SIZE: (u32, u32) = (900, 600);

/// Renders the creep map; returns the PNG and whether text could be drawn.
fn creep_map_png(rows: &[CreepRow]) -> Result<(Vec<u8>, bool), String> {
    let series: Vec<(&str, Vec<(f64, f64)>)> = vec![
        ("positive spin (w_d = +w, w_e = -w)", rows.iter().map(|r| (r.omega, r.positive.v_x * 1e3)).collect()),
        ("negative spin (w_d = -w, w_e = +w)", rows.iter().map(|r| (r.omega, r.negative.v_x * 1e3)).collect()),
    ];
    let (w, h) = PNG_SIZE;
    let (buf, with_text) = match render(&series, true) {
        Ok(buf) => (buf, true),
        Err(_) => (render(&series, false)?, false),
    };
    let png = crate::master::output::encode_png(&buf, w, h).map_err(|e| format!("creep_map.png: {e}"))?;
    Ok((png, with_text))
}

/// Draws the line plot into an RGB buffer of `PNG_SIZE`.
fn render(series: &[(&str, Vec<(f64, f64)>)], with_text: bool) -> Result<Vec<u8>, String> {
    let (w, h) = PNG_SIZE;
    let mut buf = vec![0u8; (w * h * 3) as usize];
    let err = |e: &dyn std::fmt::Display| format!("creep_map.png: {e}");
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let all = series.iter().flat_map(|(_, s)| s.iter());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for &(x, y) in all {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite()) {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        let pad = ((y1 - y0) * 0.05).max(1e-3);
        let (y0, y1) = (y0 - pad, y1 + pad);
        let mut builder = ChartBuilder::on(&root);
        builder.margin(20);
        if with_text {
            builder
                .caption("Creep velocity in translation phase (M = 0.12 kg, CM at origin)", ("sans-serif", 24))
                .x_label_area_size(50)
                .y_label_area_size(70);
        } else {
            builder.x_label_area_size(10).y_label_area_size(10);
        }
        let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| err(&e))?;
        let colors = [BLUE, RED];
        if with_text {
            chart
                .configure_mesh()
                .x_desc("motor speed |omega| [rad/s]")
                .y_desc("mean creep velocity v_x [mm/s]")
                .axis_desc_style(("sans-serif", 18))
                .label_style(("sans-serif", 15))
                .draw()
                .map_err(|e| err(&e))?;
        } else {
            chart.configure_mesh().x_labels(0).y_labels(0).draw().map_err(|e| err(&e))?;
        }
        for (k, (name, pts)) in series.iter().enumerate() {
            let color = colors[k % colors.len()];
            let drawn =
                chart.draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2))).map_err(|e| err(&e))?;
            if with_text {
                drawn
                    .label(*name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(2)));
            }
        }
        if with_text {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .label_font(("sans-serif", 15))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic() -> Vec<CreepRow> {
        let stats = |w: f64, v: f64| CreepStats { omega: w, v_x: v, v_y: 0.0, omega_z: 0.0, lifted: false };
        creep_map_omegas()
            .into_iter()
            .map(|w| {
                let v = if w < 800.0 { 0.0 } else { 2e-6 * (w - 800.0) };
                CreepRow { omega: w, positive: stats(w, -v), negative: stats(w, v) }
            })
            .collect()
    }

    #[test]
    fn tables_write_one_line_a_row_with_unreached_speeds_blank_or_dashed() {
        let row =
            SpeedRange { mass: 0.5, omega_0_5: f64::NAN, omega_1_5: 1200.0, hop_onset: 1300.0, lift_off: 1234.56 };
        let csv = speed_range_csv(&[row, row]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3, "{csv}");
        assert!(lines[0].starts_with("mass_kg,omega_for_0_5"), "{csv}");
        assert_eq!(lines[1..], ["0.5,,1200,1300,1234.6"; 2], "{csv}");
        assert!(csv.ends_with('\n'));
        let text = speed_range_text(&[row]);
        assert_eq!(text.lines().count(), 3, "{text}");
        assert_eq!(text.lines().last().unwrap(), "0.5                -         1200       1300       1235", "{text}");
        let creep = creep_map_csv(&synthetic()[..2]);
        assert_eq!(creep.lines().count(), 3, "{creep}");
        assert!(creep.lines().nth(1).unwrap().starts_with(&format!("{},", creep_map_omegas()[0])), "{creep}");
    }

    #[test]
    fn plot_is_not_blank_and_has_text() {
        let series: Vec<(&str, Vec<(f64, f64)>)> =
            vec![("a", synthetic().iter().map(|r| (r.omega, r.positive.v_x * 1e3)).collect())];
        let with = render(&series, true).expect("fonts found through fontconfig (fonts-dejavu-core)");
        let without = render(&series, false).unwrap();
        let (w, h) = PNG_SIZE;
        let non_white = |b: &[u8]| b.chunks_exact(3).filter(|p| p != &[255, 255, 255]).count();
        assert!(non_white(&with) > 2000, "plot is blank");
        // Text: the bottom label strip (x_desc) has dark pixels only when fonts render.
        let strip = |b: &[u8]| {
            let mut n = 0;
            for y in (h - 30)..h {
                for x in 0..w {
                    let i = ((y * w + x) * 3) as usize;
                    if b[i] < 128 && b[i + 1] < 128 && b[i + 2] < 128 {
                        n += 1;
                    }
                }
            }
            n
        };
        assert!(strip(&with) > 100, "no x-axis label rendered: {}", strip(&with));
        // The y-axis label (rotated) in the leftmost 30 columns.
        let left = (0..h)
            .flat_map(|y| (0..30).map(move |x| ((y * w + x) * 3) as usize))
            .filter(|&i| with[i] < 128 && with[i + 1] < 128 && with[i + 2] < 128)
            .count();
        assert!(left > 100, "no y-axis label rendered: {left}");
        // The fallback without fonts still draws the curve.
        assert!(non_white(&without) > 2000);
    }

    #[test]
    #[cfg_attr(debug_assertions, ignore = "runs the plant for ~20 s of simulated time: run with --release")]
    fn write_all_writes_every_file_and_the_shipped_feedforward_map() {
        let dir = tempfile::tempdir().unwrap();
        write_all(dir.path()).unwrap();
        let names = ["creep_map.csv", "creep_map.png", "feedforward.csv", "speed_range.csv"];
        for name in names {
            let meta = std::fs::metadata(dir.path().join(name)).unwrap();
            assert!(meta.len() > 100, "{name}");
        }
        let mut present: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        present.sort();
        assert_eq!(present, names, "no temporary file is left");
        let shipped =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fmu/models/data/feedforward.csv")).unwrap();
        let written = std::fs::read_to_string(dir.path().join("feedforward.csv")).unwrap();
        assert_eq!(written, shipped, "regenerate: microrobot characterise --out DIR, copy DIR/feedforward.csv");
        let map = std::fs::read_to_string(dir.path().join("creep_map.csv")).unwrap();
        assert_eq!(map.lines().count(), 52);
        let range = std::fs::read_to_string(dir.path().join("speed_range.csv")).unwrap();
        assert_eq!(range.lines().count(), 1 + SPEED_RANGE_MASSES.len());
    }
}
