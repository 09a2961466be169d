//! Issue 26: every FMU's reference experiment in fmi-rs, the engine of the FMI project's
//! current fmusim (crates.io `fmi` and `fmi-sim`; fmusim is on no package registry). For each
//! FMI 2.0 and FMI 3.0 file in out/fmus: fmi-rs reads and checks its modelDescription.xml, then
//! its Co-Simulation simulation runs the experiment of `crosscheck/<Id>/<Id>_ref.opt` with the
//! input `<Id>_in.csv` and must reproduce `<Id>_ref.csv`, whatever the committed files hold
//! (`cargo microrobot crosscheck` regenerates them). fmi-sim ends a run at the first status
//! other than OK, as the C fmusim does: a reference experiment that makes the FMU warn (the
//! Platform hopping) fails here. The experiment, its input and its reference are read back from
//! the file's own FMI-LS-REF folder (src/ls_ref.rs), checked against crosscheck/.

mod common;

use arrow::array::{Array, Float64Array};
use arrow::datatypes::DataType;
use fmi::schema::variable_counts::VariableCounts;
use fmi::traits::FmiImport;
use fmi_model_description::Causality;
use fmi_sim::options::{CoSimulationOptions, CommonOptions, FmiSimOptions, Interface};
use microrobot::ls_ref::{self, Options};
use microrobot::master::importer::FmuPackage;
use microrobot::package::FmiVersion;
use std::path::{Path, PathBuf};

/// Difference allowed between fmi-rs's run and the reference, relative to the column's peak:
/// a different importer, the same FMU and communication points, so rounding (fmi-rs
/// interpolates the inputs with its own formula)...
const RELATIVE: f64 = 1e-9;
/// ... and, where such a rounding difference flips a stick-slip decision a step earlier or
/// later (the Platform), this many steps of the column's fastest change (the bound
/// docs/compatibility.md gives the engines).
const STEPS_OF_SLOPE: f64 = 2.0;

fn reference_dir(id: &str) -> PathBuf {
    common::workspace_root().join("crosscheck").join(id)
}

/// The reference CSV: header names (time first) and rows.
fn read_reference(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("empty reference").split(',').map(|h| h.trim_matches('"').to_string()).collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(|v| v.parse().unwrap_or_else(|_| panic!("{}: {v:?}", path.display()))).collect())
        .collect();
    (header, rows)
}

/// Model-description check of fmi-rs (its schema types and their checks, as fmusim reads a
/// file before simulating), then the Co-Simulation run; returns fmi-rs's column of each name.
fn simulate(
    fmu: &Path,
    id: &str,
    version: FmiVersion,
    opt: &Options,
    input: Option<PathBuf>,
) -> Vec<(String, Vec<f64>)> {
    let description = fmi::import::peek_descr_path(fmu).unwrap_or_else(|e| panic!("{}: fmi-rs: {e}", fmu.display()));
    assert_eq!(description.fmi_version, version.number(), "{}", fmu.display());
    // fmi-rs reads the description into its schema types strictly (an unknown element or
    // attribute is refused); it must see the inputs and outputs our importer sees.
    let counts = match version {
        FmiVersion::Fmi2 => {
            let import: fmi::fmi2::import::Fmi2Import = fmi::import::from_path(fmu).unwrap();
            assert_eq!(import.model_description().model_name, id);
            import.model_description().model_variables.model_counts()
        }
        FmiVersion::Fmi3 => {
            let import: fmi::fmi3::import::Fmi3Import = fmi::import::from_path(fmu).unwrap();
            assert_eq!(import.model_description().model_name, id);
            import.model_description().model_variables.model_counts()
        }
    };
    let ours = FmuPackage::unpack(fmu).unwrap();
    let count = |c: Causality| ours.description.model_variables.variables.iter().filter(|v| v.causality() == c).count();
    assert_eq!((counts.num_inputs, counts.num_outputs), (count(Causality::Input), count(Causality::Output)), "{id}");

    let options = FmiSimOptions {
        interface: Interface::CoSimulation(CoSimulationOptions {
            common: CommonOptions {
                // fmi-sim's co-simulation steps by the output interval: every step is recorded
                output_interval: Some(opt.step),
                start_time: Some(opt.start),
                stop_time: Some(opt.stop),
                tolerance: Some(opt.tolerance),
                ..Default::default()
            },
            ..Default::default()
        }),
        model: fmu.to_path_buf(),
        input_file: input,
        ..Default::default()
    };
    let (batch, stats) = fmi_sim::simulate(&options).unwrap_or_else(|e| panic!("{}: fmi-sim: {e}", fmu.display()));
    assert!(
        (stats.end_time - opt.stop).abs() < opt.step / 2.0,
        "{}: fmi-sim ended at t = {} s, not at the experiment's stop {} s",
        fmu.display(),
        stats.end_time,
        opt.stop
    );
    let schema = batch.schema();
    schema
        .fields()
        .iter()
        .zip(batch.columns())
        .map(|(field, column)| {
            let column = arrow::compute::cast(column, &DataType::Float64).unwrap();
            let column = column.as_any().downcast_ref::<Float64Array>().unwrap();
            (field.name().clone(), (0..column.len()).map(|i| column.value(i)).collect())
        })
        .collect()
}

/// Attributes of the FMI 3.0 schema (fmi3ModelDescription.xsd) that fmi-rs 0.8.0 (crates.io;
/// its repository's head as of 2026-04-26 too) does not declare, with the XML element each is
/// on: its types are read strictly, so each one refuses the whole file, and every one of our
/// FMI 3.0 files has them (Float64 `unit`, `displayUnit`: fmi3RealVariableAttributes; BaseUnit
/// `A`, the ampere exponent).
const FMI_RS_GAPS: &[(&str, &str, &str)] =
    &[("FmiFloat64", "Float64", "unit"), ("FmiFloat64", "Float64", "displayUnit"), ("BaseUnit", "BaseUnit", "A")];

/// fmi-rs's refusal of an FMI 3.0 file, one gap at a time, is asserted (a release that reads
/// them shows up here); then the file runs with exactly those attributes taken out (a copy in
/// `dir`): the rest of the description passes fmi-rs's check and the binaries run its
/// experiment.
fn without_fmi_rs_gaps(fmu: &Path, dir: &Path) -> PathBuf {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut xml = String::new();
    std::io::Read::read_to_string(&mut archive.by_name("modelDescription.xml").unwrap(), &mut xml).unwrap();
    let copy = dir.join(fmu.file_name().unwrap());
    let write = |xml: &str, archive: &mut zip::ZipArchive<std::fs::File>| {
        let mut out = zip::ZipWriter::new(std::fs::File::create(&copy).unwrap());
        for i in 0..archive.len() {
            let mut file = archive.by_index(i).unwrap();
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut file, &mut bytes).unwrap();
            if file.name() == "modelDescription.xml" {
                bytes = xml.as_bytes().to_vec();
            }
            out.start_file(file.name(), zip::write::SimpleFileOptions::default()).unwrap();
            std::io::Write::write_all(&mut out, &bytes).unwrap();
        }
        out.finish().unwrap();
    };
    let mut dropped = vec![];
    loop {
        write(&xml, &mut archive);
        let Err(e) = fmi::import::from_path::<fmi::fmi3::import::Fmi3Import>(&copy) else { break };
        let e = format!("{e:?}");
        let gap = FMI_RS_GAPS
            .iter()
            .find(|(ty, _, attr)| e.contains(&format!("UnknownField {{ name: \"{ty}\", field: \"{attr}\" }}")))
            .unwrap_or_else(|| panic!("{}: fmi-rs refuses it for a reason not known here: {e}", fmu.display()));
        assert!(!dropped.contains(gap), "{}: {e} again after dropping it", fmu.display());
        dropped.push(*gap);
        xml = xml.lines().map(|l| drop_attribute(l, gap.1, gap.2)).collect::<Vec<_>>().join("\n");
    }
    assert!(!dropped.is_empty(), "{}: fmi-rs now reads it as it is: drop this workaround", fmu.display());
    copy
}

/// `line` without ` attr="..."` if it is an element `tag`.
fn drop_attribute(line: &str, tag: &str, attr: &str) -> String {
    let mut line = line.to_string();
    let key = format!(" {attr}=\"");
    if line.trim_start().starts_with(&format!("<{tag} ")) {
        if let Some(start) = line.find(&key) {
            let end = start + key.len() + line[start + key.len()..].find('"').unwrap() + 1;
            line.replace_range(start..end, "");
        }
    }
    line
}

/// Every element of an XML text with its attributes, in document order.
fn elements(xml: &str) -> Vec<(String, Vec<(String, String)>)> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut out = vec![];
    loop {
        match reader.read_event().unwrap() {
            quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e) => {
                let attrs = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        (String::from_utf8_lossy(a.key.as_ref()).into_owned(), a.unescape_value().unwrap().into_owned())
                    })
                    .collect();
                out.push((String::from_utf8_lossy(e.name().as_ref()).into_owned(), attrs));
            }
            quick_xml::events::Event::Eof => return out,
            _ => {}
        }
    }
}

fn attribute<'a>(element: &'a (String, Vec<(String, String)>), name: &str) -> &'a str {
    element
        .1
        .iter()
        .find(|(k, _)| k == name)
        .map(|(_, v)| v.as_str())
        .unwrap_or_else(|| panic!("{} has no {name}", element.0))
}

/// The FMU's FMI-LS-REF folder read back (src/ls_ref.rs): the manifest's name and version, each
/// related file present, the experiment's settings, stimuli and references, each file as in
/// crosscheck/<Id>/. Returns the experiment, and its reference and input files extracted to `dir`.
fn embedded_reference(fmu: &Path, id: &str, dir: &Path) -> (Options, PathBuf, Option<PathBuf>) {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut read = |name: &str| {
        let mut bytes = Vec::new();
        let path = format!("{}{name}", ls_ref::FOLDER);
        let mut file = archive.by_name(&path).unwrap_or_else(|_| panic!("{}: no {path}", fmu.display()));
        std::io::Read::read_to_end(&mut file, &mut bytes).unwrap();
        bytes
    };
    let manifest = elements(&String::from_utf8(read("fmi-ls-manifest.xml")).unwrap());
    assert_eq!(manifest[0].0, "fmiReferences", "{}", fmu.display());
    assert_eq!(attribute(&manifest[0], "xmlns:fmi-ls"), ls_ref::MANIFEST_NS);
    assert_eq!(attribute(&manifest[0], "fmi-ls:fmi-ls-name"), ls_ref::NAME);
    assert_eq!(attribute(&manifest[0], "fmi-ls:fmi-ls-version"), ls_ref::VERSION);
    let related: Vec<_> = manifest.iter().filter(|e| e.0 == "Related").collect();
    let experiments = related
        .iter()
        .find(|e| attribute(e, "role") == "experiment" && attribute(e, "type") == ls_ref::EXPERIMENTS_TYPE)
        .unwrap_or_else(|| panic!("{}: the manifest names no experiment file", fmu.display()));
    for r in &related {
        assert!(!read(attribute(r, "source")).is_empty(), "{}: {} is empty", fmu.display(), attribute(r, "source"));
    }
    let experiments = elements(&String::from_utf8(read(attribute(experiments, "source"))).unwrap());
    assert_eq!(
        (experiments[0].0.as_str(), attribute(&experiments[0], "xmlns")),
        ("Experiments", ls_ref::EXPERIMENTS_NS)
    );
    let transient = experiments.iter().find(|e| e.0 == "TransientExperiment").expect("no TransientExperiment");
    let number = |name: &str| attribute(transient, name).parse::<f64>().unwrap();
    let opt = Options {
        start: number("startTime"),
        stop: number("stopTime"),
        step: number("stepSize"),
        tolerance: number("tolerance"),
    };
    let committed = reference_dir(id);
    assert_eq!(
        opt,
        Options::parse(&std::fs::read_to_string(committed.join(format!("{id}_ref.opt"))).unwrap()).unwrap()
    );
    let mut extract = |tag: &str| {
        let source = attribute(experiments.iter().find(|e| e.0 == tag)?, "source").to_string();
        let bytes = read(&source);
        assert_eq!(bytes, std::fs::read(committed.join(&source)).unwrap(), "{}: {source}", fmu.display());
        let path = dir.join(&source);
        std::fs::write(&path, bytes).unwrap();
        Some(path)
    };
    let reference = extract("References").unwrap_or_else(|| panic!("{}: no References", fmu.display()));
    let input = extract("Stimuli");
    assert_eq!(input.is_some(), committed.join(format!("{id}_in.csv")).is_file(), "{}: Stimuli", fmu.display());
    (opt, reference, input)
}

/// The version Cargo.lock resolved for `package`.
fn locked_version(package: &str) -> String {
    let lock = std::fs::read_to_string(common::workspace_root().join("Cargo.lock")).unwrap();
    let key = format!("name = \"{package}\"\nversion = \"");
    let at = lock.find(&key).unwrap_or_else(|| panic!("{package} is not in Cargo.lock")) + key.len();
    lock[at..at + lock[at..].find('"').unwrap()].to_string()
}

/// The record `cargo microrobot compatibility` reads (src/compatibility.rs): written only once
/// the run's assertions held, with fmi-rs's output at the reference's times.
fn record(version: FmiVersion, id: &str, header: &[String], rows: &[Vec<f64>], out: &[Vec<f64>], checked: &str) {
    let dir = common::workspace_root().join("out/compatibility-records");
    std::fs::create_dir_all(&dir).unwrap();
    let stem = format!("fmi-rs_{}_{id}", version.number());
    let mut csv = header.iter().map(|h| format!("\"{h}\"")).collect::<Vec<_>>().join(",") + "\n";
    for (row, values) in rows.iter().zip(out) {
        csv += &format!("{:e}", row[0]);
        for v in values {
            csv += &format!(",{v:e}");
        }
        csv += "\n";
    }
    std::fs::write(dir.join(format!("{stem}_out.csv")), csv).unwrap();
    let json = serde_json::json!({
        "importer": "fmi-rs",
        "version": format!("{} (fmi-sim {})", locked_version("fmi"), locked_version("fmi-sim")),
        "fmi_version": version.number(),
        "platform": match version { FmiVersion::Fmi2 => "linux64", FmiVersion::Fmi3 => "x86_64-linux" },
        "model": id,
        "checked": checked,
        "out_csv": format!("{stem}_out.csv"),
    });
    std::fs::write(dir.join(format!("{stem}.json")), json.to_string()).unwrap();
}

fn check(version: FmiVersion) {
    let out = version.out_dir(&common::fmu_dir());
    let scratch = tempfile::tempdir().unwrap();
    for id in common::model_ids() {
        let fmu = out.join(format!("{id}.fmu"));
        assert!(fmu.is_file(), "{} is missing: run cargo fmus first", fmu.display());
        let embedded = scratch.path().join(format!("{id}-extra"));
        std::fs::create_dir_all(&embedded).unwrap();
        let (opt, reference, input) = embedded_reference(&fmu, id, &embedded);
        let fmu = match version {
            FmiVersion::Fmi2 => fmu,
            FmiVersion::Fmi3 => without_fmi_rs_gaps(&fmu, scratch.path()),
        };
        let (header, rows) = read_reference(&reference);
        let columns = simulate(&fmu, id, version, &opt, input);
        let column = |name: &str| {
            &columns.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("{id}: fmi-sim recorded no {name:?}")).1
        };
        let time = column("time");
        let (mut worst, mut most_used) = ((0.0f64, String::new()), 0.0f64);
        let mut out: Vec<Vec<f64>> = vec![vec![]; rows.len()];
        for (k, name) in header.iter().enumerate().skip(1) {
            let sim = column(name);
            let peak = rows.iter().fold(0.0f64, |m, r| m.max(r[k].abs())).max(f64::MIN_POSITIVE);
            // the fastest change, from fmi-rs's run (it records every step, so a jump is seen
            // as one: a friction force at stick-slip)
            let slope = sim
                .windows(2)
                .zip(time.windows(2))
                .fold(0.0f64, |m, (s, t)| m.max(((s[1] - s[0]) / (t[1] - t[0])).abs()));
            let bound = RELATIVE * peak + STEPS_OF_SLOPE * opt.step * slope;
            for (r, row) in rows.iter().enumerate() {
                let i = time.partition_point(|&t| t < row[0] - 1e-12);
                assert!(
                    i < time.len() && (time[i] - row[0]).abs() < 1e-12,
                    "{id}: fmi-sim has no row at t = {}",
                    row[0]
                );
                let relative = (sim[i] - row[k]).abs() / peak;
                assert!(
                    (sim[i] - row[k]).abs() <= bound,
                    "{} ({}): {name} at t = {}: fmi-rs {} vs reference {} ({relative:.1e} of its peak, bound {bound:.1e})",
                    id,
                    version.number(),
                    row[0],
                    sim[i],
                    row[k]
                );
                let used = (sim[i] - row[k]).abs() / bound;
                out[r].push(sim[i]);
                if relative > worst.0 {
                    worst = (relative, format!("{name} at t = {}", row[0]));
                }
                most_used = most_used.max(used);
            }
        }
        let checked = format!(
            "{}; Co-Simulation run of {id}_ref.opt with {id}_in.csv reproduces {id}_ref.csv: {} rows x {} outputs, largest difference {:.1e} of the column's peak ({}), at most {:.0} % of the bound (tests/fmi_rs.rs)",
            match version {
                FmiVersion::Fmi2 => "modelDescription.xml read by fmi-rs as it is",
                FmiVersion::Fmi3 =>
                    "modelDescription.xml read by fmi-rs once the standard attributes it lacks (Float64 unit, displayUnit; BaseUnit A) are taken out",
            },
            rows.len(),
            header.len() - 1,
            worst.0,
            worst.1,
            most_used * 100.0
        );
        eprintln!("{id} (FMI {}): {checked}", version.number());
        record(version, id, &header, &rows, &out, &checked);
    }
}

#[test]
fn fmi2_reference_experiments_in_fmi_rs() {
    check(FmiVersion::Fmi2);
}

#[test]
fn fmi3_reference_experiments_in_fmi_rs() {
    check(FmiVersion::Fmi3);
}
