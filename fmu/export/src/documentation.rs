//! `documentation/index.html`: the model's own text (equations, assumptions, how to use it)
//! wrapped in a page that adds what the declarations and the packager know — the paper cited
//! in full, the interface and platforms, the default experiment, every variable grouped as
//! parameters, inputs and outputs (with display units), and the reference result.

use crate::{units, Causality, FmuModel, VarType, Variability, VariableDecl, Variables};

/// The paper every equation number refers to.
pub const PAPER_CITATION: &str =
    "P. Vartholomeos and E. Papadopoulos, \u{201c}Analysis, Design and Control of a Planar \
     Micro-robot Driven by Two Centripetal-Force Actuators\u{201d}, Proceedings of the 2006 IEEE International \
     Conference on Robotics and Automation (ICRA 2006), Orlando, Florida, USA, May 2006";

/// Replaced by the packager ([`finish_page`]): the interface and platforms of the archive.
pub const PACKAGING_MARKER: &str = "<!-- packaging: binaries of this archive -->";
/// Replaced by the packager ([`finish_page`]): the reference result in the archive.
pub const REFERENCE_MARKER: &str = "<!-- packaging: reference result of this archive -->";

/// What the packager put into one archive, for the page.
pub struct Packaging<'a> {
    /// "2.0" or "3.0".
    pub fmi_version: &'a str,
    /// The `binaries/` folders, e.g. `linux64`, `x86_64-windows`.
    pub platforms: &'a [&'a str],
    /// The reference result's files in `documentation/` (a `.png` plot is shown).
    pub reference_files: &'a [String],
}

/// A `binaries/` folder's name, read for a person.
fn platform_name(folder: &str) -> String {
    let (os, arch) = match folder {
        "linux64" => ("Linux", "x86-64"),
        "win64" => ("Windows", "x86-64"),
        "darwin64" => ("macOS", "x86-64"),
        f => match f.split_once('-') {
            Some((arch, os)) => (os, arch),
            None => (f, ""),
        },
    };
    let os = match os {
        "linux" => "Linux",
        "windows" => "Windows",
        "darwin" => "macOS",
        o => o,
    };
    format!("<code>binaries/{folder}/</code> ({os} {})", arch.replace('_', "-")).replace(" )", ")")
}

/// The page's text for `packaging`: the interface and platforms (for "Using this FMU") and the
/// reference result section.
pub fn packaging_html(id: &str, packaging: &Packaging) -> (String, String) {
    let platforms: Vec<String> = packaging.platforms.iter().map(|p| platform_name(p)).collect();
    let mut using = format!(
        "<p>This file is an <strong>FMI {} Co-Simulation</strong> FMU with the shared libraries {}. \
         It needs no tool of its own; several instances may run in one process.</p>\n",
        packaging.fmi_version,
        platforms.join(", ")
    );
    if packaging.platforms.iter().any(|p| p.contains("darwin")) {
        using += "<p>The macOS libraries are built and checked, not run here: cross-built, then checked to be \
                  Mach-O dynamic libraries of their architecture exporting every function of the API and \
                  loading only system libraries; the project has no macOS machine to run them on.</p>\n";
    }
    if packaging.reference_files.is_empty() {
        return (using, String::new());
    }
    let links: Vec<String> =
        packaging.reference_files.iter().map(|f| format!("<a href=\"{f}\"><code>{f}</code></a>")).collect();
    let mut reference = format!(
        "<h2 id=\"reference\">Reference result</h2>\n<p>A run of this FMU with the start and step of its default \
         experiment (at most 0.1 s of it) and, where it has inputs, the typical inputs of <code>{id}_in.csv</code>, \
         made by <code>cargo microrobot crosscheck</code> (the FMI Cross-Check files of this FMU) and checked against a \
         fresh run in the project's CI. Beside this page: {}.</p>\n",
        links.join(", ")
    );
    for png in packaging.reference_files.iter().filter(|f| f.ends_with(".png")) {
        reference += &format!("<p><img src=\"{png}\" alt=\"reference result of {id}\"></p>\n");
    }
    (using, reference)
}

/// The page with the packager's parts filled in.
pub fn finish_page(page: &str, id: &str, packaging: &Packaging) -> String {
    let (using, reference) = packaging_html(id, packaging);
    page.replace(PACKAGING_MARKER, &using).replace(REFERENCE_MARKER, &reference)
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A number as a person writes it: `pi/2` for pi/2, `1e7`, `1.5e-4`, `0.0072`, `1250`.
pub fn readable(v: f64) -> String {
    use std::f64::consts::PI;
    for (value, text) in [(PI, "pi"), (PI / 2.0, "pi/2"), (PI / 4.0, "pi/4"), (2.0 * PI, "2 pi")] {
        if v == value {
            return text.into();
        }
        if v == -value {
            return format!("-{text}");
        }
    }
    // Six significant digits are plenty to read; the XML keeps the exact value.
    let v: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The start value of a declaration, with its unit and the value in its display unit.
fn start_cell(d: &VariableDecl, start: &str) -> String {
    if !d.has_exact_start() {
        return String::new();
    }
    match d.var_type {
        VarType::Real => {
            let v: f64 = start.parse().unwrap_or(f64::NAN);
            let unit = if d.unit == "1" { String::new() } else { format!(" {}", escape(d.unit)) };
            let shown = units::to_display(v, d.unit, d.display_unit)
                .filter(|_| v != 0.0)
                .map(|x| format!(" = {} {}", readable(x), escape(d.display_unit)))
                .unwrap_or_default();
            format!("{}{unit}{shown}", readable(v))
        }
        VarType::String => format!("<code>\"{}\"</code>", escape(start)),
        _ => format!("<code>{}</code>", escape(start)),
    }
}

fn unit_cell(d: &VariableDecl) -> String {
    match (d.unit, d.display_unit) {
        ("", _) => String::new(),
        (u, "") => escape(u),
        (u, shown) => format!("{}, shown in {}", escape(u), escape(shown)),
    }
}

fn range_cell(d: &VariableDecl) -> &'static str {
    match (d.range.min(), d.range) {
        (Some(_), crate::Range::Positive) => "&gt; 0",
        (Some(_), _) => "&ge; 0",
        _ => "",
    }
}

/// One table of the variables `group` selects; `columns` are its header cells, `cells` a row.
fn table(
    title: &str,
    decls: &[(&VariableDecl, &String)],
    columns: &[&str],
    cells: impl Fn(&VariableDecl, &str) -> Vec<String>,
) -> String {
    if decls.is_empty() {
        return String::new();
    }
    let head: String = columns.iter().map(|c| format!("<th>{c}</th>")).collect();
    let rows: String = decls
        .iter()
        .map(|(d, start)| {
            let cells: String = cells(d, start).iter().map(|c| format!("<td>{c}</td>")).collect();
            format!(
                "<tr><td><code>{}</code></td><td>{}</td><td>{:?}</td>{cells}</tr>\n",
                d.name, d.value_reference, d.var_type
            )
        })
        .collect();
    format!(
        "<h3>{title}</h3>\n<div class=\"scroll\"><table>\n<tr><th>name</th><th>vr</th><th>type</th>{head}</tr>\n{rows}</table></div>\n"
    )
}

/// The variables, grouped as parameters, inputs, outputs (and any others).
fn variable_tables<M: FmuModel>() -> String {
    let starts = M::Vars::default().start_texts();
    let all: Vec<(&VariableDecl, &String)> = M::Vars::declarations().iter().zip(&starts).collect();
    let of = |c: Causality| all.iter().filter(|(d, _)| d.causality == c).copied().collect::<Vec<_>>();
    let others: Vec<_> = all
        .iter()
        .filter(|(d, _)| !matches!(d.causality, Causality::Parameter | Causality::Input | Causality::Output))
        .copied()
        .collect();
    let description = |d: &VariableDecl| escape(d.description);
    let parameters =
        table("Parameters", &of(Causality::Parameter), &["default", "unit", "range", "description"], |d, s| {
            let tunable = if d.variability == Variability::Tunable { " (tunable)" } else { "" };
            vec![start_cell(d, s), unit_cell(d), range_cell(d).into(), format!("{}{tunable}", description(d))]
        });
    let inputs = table("Inputs", &of(Causality::Input), &["start", "unit", "description"], |d, s| {
        vec![start_cell(d, s), unit_cell(d), description(d)]
    });
    let outputs = table("Outputs", &of(Causality::Output), &["unit", "depends on", "description"], |d, _| {
        vec![unit_cell(d), d.depends_on.join(", "), description(d)]
    });
    let others = table("Other variables", &others, &["causality", "unit", "description"], |d, _| {
        vec![d.causality.as_str().into(), unit_cell(d), description(d)]
    });
    format!("{parameters}{inputs}{outputs}{others}")
}

const STYLE: &str = "body{font-family:sans-serif;line-height:1.45;max-width:62em;margin:0 auto;padding:0 1em 2em}\
    pre{background:#f4f4f4;padding:.5em .8em;overflow-x:auto}\
    .scroll{overflow-x:auto}\
    table{border-collapse:collapse;margin:.3em 0}\
    td,th{border:1px solid #ccc;padding:2px 6px;vertical-align:top;text-align:left}\
    img{max-width:100%;height:auto}\
    .cite{font-size:.95em;color:#333}";

/// `documentation/index.html` of `M`, with [`PACKAGING_MARKER`] and [`REFERENCE_MARKER`] for the
/// packager to fill in ([`finish_page`]).
pub fn documentation_html<M: FmuModel>() -> String {
    let info = M::info();
    let de = info.default_experiment;
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{id}</title>\n\
         <style>{STYLE}</style></head>\n<body>\n<h1>{id}</h1>\n<p>{desc}.</p>\n\
         <p class=\"cite\">Equation, figure and section numbers are those of the paper: {PAPER_CITATION}.</p>\n\
         <h2 id=\"using\">Using this FMU</h2>\n{PACKAGING_MARKER}\n\
         <p>Default experiment: start {start} s, stop {stop} s, communication step {step} s. \
         Values are SI; modelDescription.xml gives each variable a display unit where a person reads another \
         (um, urad, deg, rpm, mm/s), shown in the tables below.</p>\n\
         {body}\n<h2 id=\"variables\">Variables</h2>\n{tables}{REFERENCE_MARKER}\n\
         <p>GUID <code>{guid}</code>, generated by {generator}.</p>\n</body></html>\n",
        id = info.model_identifier,
        desc = escape(info.description),
        start = readable(de.start_time),
        stop = readable(de.stop_time),
        step = readable(de.step_size),
        body = info.documentation_html,
        tables = variable_tables::<M>(),
        guid = crate::guid::<M>(),
        generator = crate::description::GENERATOR,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_as_a_person_writes_them() {
        assert_eq!(readable(1e7), "1e7");
        assert_eq!(readable(std::f64::consts::FRAC_PI_2), "pi/2");
        assert_eq!(readable(-std::f64::consts::FRAC_PI_2), "-pi/2");
        assert_eq!(readable(1.5e-4), "1.5e-4");
        assert_eq!(readable(0.0072), "0.0072");
        assert_eq!(readable(1250.0), "1250");
        assert_eq!(readable(0.0), "0");
        assert_eq!(readable(1.77e-3 * 1e3), "1.77", "display conversions lose their rounding noise");
        assert_eq!(readable(9.81), "9.81");
    }

    #[test]
    fn platform_folders_read_as_os_and_architecture() {
        assert_eq!(platform_name("linux64"), "<code>binaries/linux64/</code> (Linux x86-64)");
        assert_eq!(platform_name("aarch64-linux"), "<code>binaries/aarch64-linux/</code> (Linux aarch64)");
        assert_eq!(platform_name("x86_64-windows"), "<code>binaries/x86_64-windows/</code> (Windows x86-64)");
        let files = ["X_ref.csv".to_string(), "X_ref.png".to_string()];
        let p = Packaging { fmi_version: "2.0", platforms: &["linux64", "win64"], reference_files: &files };
        let html = finish_page(&format!("a{PACKAGING_MARKER}b{REFERENCE_MARKER}c"), "X", &p);
        assert!(html.contains("FMI 2.0 Co-Simulation") && html.contains("(Windows x86-64)"), "{html}");
        assert!(html.contains("<img src=\"X_ref.png\"") && !html.contains("<!-- packaging"), "{html}");
        assert!(!html.contains("not run here"), "{html}");
        let mac = Packaging { platforms: &["x86_64-darwin", "aarch64-darwin"], ..p };
        let html = finish_page(&format!("a{PACKAGING_MARKER}b"), "X", &mac);
        assert!(html.contains("(macOS aarch64)") && html.contains("built and checked, not run here"), "{html}");
        let none = Packaging { reference_files: &[], ..p };
        assert!(!finish_page(REFERENCE_MARKER, "X", &none).contains("Reference result"));
    }
}
