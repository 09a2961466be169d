//! Results: a CSV file that FMPy's `fmpy.util.read_csv` reads (first column `time`, then one
//! column per signal named `Component.variable`, numbers only, Booleans as 0/1), written to a
//! temp file in the target folder and renamed when done, and a PNG plot (plotters).

use super::system::{SignalRef, System, VarType};
use super::{Error, FmuError};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Which signals are recorded, resolved and grouped per instance for one Get call each.
pub struct Recording {
    pub columns: Vec<String>,
    /// Per instance: (node, real vrs, real columns, integer vrs/cols, boolean vrs/cols).
    groups: Vec<Group>,
    real_buf: Vec<f64>,
    int_buf: Vec<i32>,
    row: Vec<f64>,
    /// Recorded values, one Vec per column (time first), kept for the plot and summaries.
    pub data: Vec<Vec<f64>>,
}

struct Group {
    node: usize,
    real: (Vec<u32>, Vec<usize>),
    integer: (Vec<u32>, Vec<usize>),
    boolean: (Vec<u32>, Vec<usize>),
}

impl Recording {
    pub fn new(system: &System, names: &[String]) -> Result<Recording, Error> {
        let mut groups: Vec<Group> = Vec::new();
        let mut columns = vec!["time".to_string()];
        for name in names {
            let s: SignalRef = system.signal(name)?;
            let (node, vr, ty) = System::signal_parts(&s);
            let col = columns.len();
            columns.push(name.clone());
            let g = match groups.iter_mut().position(|g| g.node == node) {
                Some(i) => &mut groups[i],
                None => {
                    groups.push(Group { node, real: Default::default(), integer: Default::default(), boolean: Default::default() });
                    groups.last_mut().unwrap()
                }
            };
            let list = match ty {
                VarType::Real => &mut g.real,
                VarType::Integer | VarType::Enumeration => &mut g.integer,
                VarType::Boolean => &mut g.boolean,
                VarType::String => return Err(Error::Config(format!("cannot record String signal {name}"))),
            };
            list.0.push(vr);
            list.1.push(col);
        }
        let max = groups.iter().map(|g| g.real.0.len().max(g.integer.0.len()).max(g.boolean.0.len())).max().unwrap_or(0);
        let n = columns.len();
        Ok(Recording { columns, groups, real_buf: vec![0.0; max], int_buf: vec![0; max], row: vec![0.0; n], data: vec![Vec::new(); n] })
    }

    /// Samples every recorded signal at the system's current time.
    pub fn sample(&mut self, system: &mut System) -> Result<&[f64], FmuError> {
        self.row[0] = system.time();
        for g in &self.groups {
            let n = g.real.0.len();
            system.read_real(g.node, &g.real.0, &mut self.real_buf[..n])?;
            for (k, &c) in g.real.1.iter().enumerate() {
                self.row[c] = self.real_buf[k];
            }
            let n = g.integer.0.len();
            system.read_integer(g.node, &g.integer.0, &mut self.int_buf[..n])?;
            for (k, &c) in g.integer.1.iter().enumerate() {
                self.row[c] = self.int_buf[k] as f64;
            }
            let n = g.boolean.0.len();
            system.read_boolean(g.node, &g.boolean.0, &mut self.int_buf[..n])?;
            for (k, &c) in g.boolean.1.iter().enumerate() {
                self.row[c] = (self.int_buf[k] != 0) as i32 as f64;
            }
        }
        for (d, &v) in self.data.iter_mut().zip(&self.row) {
            d.push(v);
        }
        Ok(&self.row)
    }

    pub fn rows(&self) -> usize {
        self.data[0].len()
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().position(|c| c == name).map(|i| self.data[i].as_slice())
    }
}

/// Formats a number so Python's float() reads it back exactly (shortest round trip).
pub fn format_number(out: &mut String, v: f64) {
    if v == 0.0 {
        out.push('0');
    } else if v.is_finite() {
        // ryu: shortest round trip, exponent form where shorter ("1.5e-7"); the trailing
        // ".0" of integral values is dropped.
        let mut buf = ryu::Buffer::new();
        let s = buf.format_finite(v);
        out.push_str(s.strip_suffix(".0").unwrap_or(s));
    } else if v.is_nan() {
        out.push_str("nan");
    } else if v > 0.0 {
        out.push_str("inf");
    } else {
        out.push_str("-inf");
    }
}

/// A CSV file being written: a temp file beside the target, renamed on `finish`.
pub struct CsvWriter {
    target: PathBuf,
    file: std::io::BufWriter<crate::atomic::AtomicFile>,
    line: String,
}

impl CsvWriter {
    pub fn create(target: &Path, columns: &[String]) -> Result<CsvWriter, Error> {
        let dir = target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let tmp = crate::atomic::AtomicFile::create(target).map_err(|e| Error::Io(format!("{}: {e}", dir.display())))?;
        let mut w = CsvWriter { target: target.to_path_buf(), file: std::io::BufWriter::new(tmp), line: String::new() };
        let mut header = csv::WriterBuilder::new().from_writer(Vec::new());
        header.write_record(columns).map_err(|e| Error::Io(e.to_string()))?;
        let header = header.into_inner().map_err(|e| Error::Io(e.to_string()))?;
        w.file.write_all(&header).map_err(|e| Error::Io(format!("{}: {e}", target.display())))?;
        Ok(w)
    }

    pub fn row(&mut self, values: &[f64]) -> Result<(), Error> {
        self.line.clear();
        for (i, &v) in values.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            format_number(&mut self.line, v);
        }
        self.line.push('\n');
        self.file.write_all(self.line.as_bytes()).map_err(|e| Error::Io(format!("{}: {e}", self.target.display())))
    }

    /// Flushes and renames the file into place.
    pub fn finish(self) -> Result<PathBuf, Error> {
        let tmp = self.file.into_inner().map_err(|e| Error::Io(format!("{}: {e}", self.target.display())))?;
        tmp.commit().map_err(|e| Error::Io(format!("{}: {e}", self.target.display())))?;
        Ok(self.target)
    }
}

/// Plots each of `signals` (columns of `rec`) against time in its own panel, PNG, written to a
/// temp file and renamed. Text uses the system's sans-serif font through fontconfig (DejaVu
/// Sans here); if no font can be loaded the plot is drawn without text.
pub fn plot(rec: &Recording, signals: &[String], target: &Path, title: &str) -> Result<PathBuf, Error> {
    let cols: Vec<usize> = signals.iter().filter_map(|s| rec.columns.iter().position(|c| c == s)).collect();
    if cols.is_empty() || rec.rows() < 2 {
        return Err(Error::Io(format!("{}: nothing to plot", target.display())));
    }
    let (w, h) = (1200u32, 60 + 260 * cols.len() as u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    if let Err(e) = draw(rec, &cols, &mut rgb, (w, h), title, true) {
        log::warn!("plot with text failed ({e}); drawing without text");
        rgb.iter_mut().for_each(|b| *b = 0);
        draw(rec, &cols, &mut rgb, (w, h), title, false).map_err(|e| Error::Io(format!("{}: {e}", target.display())))?;
    }
    let png = encode_png(&rgb, w, h).map_err(|e| Error::Io(format!("{}: {e}", target.display())))?;
    crate::atomic::write(target, &png).map_err(|e| Error::Io(format!("{}: {e}", target.display())))?;
    Ok(target.to_path_buf())
}

/// A minimal PNG encoder: 8-bit RGB, one IDAT, filter 0 on every scanline.
pub fn encode_png(rgb: &[u8], w: u32, h: u32) -> std::io::Result<Vec<u8>> {
    let mut raw = Vec::with_capacity(rgb.len() + h as usize);
    for row in rgb.chunks(3 * w as usize) {
        raw.push(0);
        raw.extend_from_slice(row);
    }
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    z.write_all(&raw)?;
    let idat = z.finish()?;
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8; 4], data: &[u8]| {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut crc = crc32fast::Hasher::new();
        crc.update(kind);
        crc.update(data);
        out.extend_from_slice(kind);
        out.extend_from_slice(data);
        out.extend_from_slice(&crc.finalize().to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &idat);
    chunk(b"IEND", &[]);
    Ok(out)
}

fn draw(rec: &Recording, cols: &[usize], rgb: &mut [u8], size: (u32, u32), title: &str, text: bool) -> Result<(), String> {
    use plotters::prelude::*;
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let root = BitMapBackend::with_buffer(rgb, size).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = if text {
        root.titled(title, ("sans-serif", 26)).map_err(|x| e(&x))?
    } else {
        root.margin(30, 0, 0, 0)
    };
    let panels = root.split_evenly((cols.len(), 1));
    let time = &rec.data[0];
    let (t0, t1) = (time[0], *time.last().unwrap());
    for (panel, &c) in panels.iter().zip(cols) {
        let ys = &rec.data[c];
        let (mut lo, mut hi): (f64, f64) = ys.iter().filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        if !lo.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        if hi - lo <= 1e-300 + 1e-12 * hi.abs() {
            let pad = if hi == 0.0 { 1.0 } else { 0.05 * hi.abs() };
            (lo, hi) = (lo - pad, hi + pad);
        }
        let pad = 0.05 * (hi - lo);
        let mut builder = ChartBuilder::on(panel);
        builder.margin(12);
        if text {
            builder.caption(&rec.columns[c], ("sans-serif", 20)).x_label_area_size(30).y_label_area_size(90);
        }
        let mut chart = builder.build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad)).map_err(|x| e(&x))?;
        if text {
            // Enough digits that neighbouring tick labels differ.
            let span = (hi - lo).max(1e-300);
            let digits = ((hi.abs().max(lo.abs()) / span).log10().ceil().max(0.0) as usize + 2).min(9);
            let fmt = move |v: &f64| tick_label(*v, span, digits);
            chart.configure_mesh().x_desc("time [s]").y_label_formatter(&fmt).draw().map_err(|x| e(&x))?;
        }
        chart
            .draw_series(LineSeries::new(time.iter().zip(ys).filter(|(_, y)| y.is_finite()).map(|(&t, &y)| (t, y)), &BLUE))
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// A y tick label with `digits` decimals. A tick at zero comes out of plotters' tick arithmetic
/// as +-1e-20 or so for a span of 1e-4: it is shown as 0.
fn tick_label(v: f64, span: f64, digits: usize) -> String {
    let v = if v.abs() < 1e-9 * span { 0.0 } else { v };
    format!("{v:.digits$e}")
}

#[cfg(test)]
mod tests {
    use super::tick_label;

    #[test]
    fn tick_at_rounded_zero_reads_zero() {
        assert_eq!(tick_label(-1.36e-20, 1.6e-4, 2), "0.00e0");
        assert_eq!(tick_label(2.0e-5, 1.6e-4, 2), "2.00e-5");
        assert_eq!(tick_label(-5.0e-12, 1e-3, 2), "-5.00e-12");
    }
}
