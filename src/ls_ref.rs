//! The FMU's reference result as the FMI-LS-REF layered standard draft lays it out
//! (`fmi-ls-version` 1.0.0-alpha.1, as the Reference-FMUs since v0.0.41): the folder
//! `extra/org.fmi-standard.fmi-ls-ref/` holds the manifest `fmi-ls-manifest.xml` (root
//! `fmiReferences`, one `Related` element per file with its MIME type, source and role), and
//! the files it names:
//!
//! - `experiments.xml`, role `experiment`: one MA-HS-Experiments `TransientExperiment` with the
//!   start, stop, step and tolerance of `<Id>_ref.opt`, its `Stimuli` (`<Id>_in.csv`, where the
//!   FMU has inputs) and its `References` (`<Id>_ref.csv`);
//! - `<Id>_ref.csv` and `<Id>_in.csv`, the Cross-Check files of `crosscheck/<Id>/` as they are
//!   (src/crosscheck.rs says what they hold); an FMU without inputs also names `<Id>_ref.csv`
//!   with role `result`, as the Reference-FMUs do: it is the start of its default experiment.

use std::path::Path;

/// The folder inside the `.fmu`.
pub const FOLDER: &str = "extra/org.fmi-standard.fmi-ls-ref/";
/// The layered standard's name and the draft version written.
pub const NAME: &str = "org.fmi-standard.fmi-ls-ref";
pub const VERSION: &str = "1.0.0-alpha.1";
/// Namespaces of the manifest attributes and of the experiments file.
pub const MANIFEST_NS: &str = "http://fmi-standard.org/fmi-ls-manifest";
pub const EXPERIMENTS_NS: &str = "http://modelica.org/HSExperiments1/HSExperiments";
/// The MIME type the draft gives an MA-HS-Experiments file.
pub const EXPERIMENTS_TYPE: &str = "application/x-ma-hs-experiments";

/// The reference experiment's settings, from `<Id>_ref.opt` (`Name, value` lines).
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    pub tolerance: f64,
}

impl Options {
    pub fn parse(text: &str) -> Result<Options, String> {
        let value = |name: &str| -> Result<f64, String> {
            let line = text
                .lines()
                .find_map(|l| l.split_once(',').filter(|(n, _)| n.trim() == name))
                .ok_or_else(|| format!("_ref.opt has no {name}"))?;
            line.1.trim().parse().map_err(|_| format!("_ref.opt: {name} = {:?} is not a number", line.1.trim()))
        };
        Ok(Options {
            start: value("StartTime")?,
            stop: value("StopTime")?,
            step: value("StepSize")?,
            tolerance: value("RelTol")?,
        })
    }
}

fn read(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// XML attribute text (the names here are plain, but a description may hold anything).
fn attr(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('"', "&quot;")
}

/// The files of FMU `id`'s FMI-LS-REF folder (archive paths and bytes) from its reference
/// folder `dir` (`crosscheck/<Id>/`); empty where it has no reference result.
pub fn files(id: &str, dir: &Path) -> Result<Vec<(String, Vec<u8>)>, String> {
    let (opt, reference, input) = (dir.join(format!("{id}_ref.opt")), format!("{id}_ref.csv"), format!("{id}_in.csv"));
    if !opt.is_file() || !dir.join(&reference).is_file() {
        return Ok(vec![]);
    }
    let options = Options::parse(&String::from_utf8_lossy(&read(&opt)?))?;
    let has_input = dir.join(&input).is_file();

    let stimuli =
        if has_input { format!("\n    <Stimuli type=\"text/csv\" source=\"{input}\"/>") } else { String::new() };
    let experiments = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<Experiments xmlns="{EXPERIMENTS_NS}" name="{id} reference" description="{}">
  <TransientExperiment name="reference" description="{}" startTime="{:e}" stopTime="{:e}" stepSize="{:e}" tolerance="{:e}">{stimuli}
    <References type="text/csv" source="{reference}"/>
  </TransientExperiment>
</Experiments>
"#,
        attr(&format!("The reference experiment of {id} (crosscheck/{id}/ in its repository)")),
        attr("FMU defaults; inputs (if any) from the stimuli file, linearly interpolated, a repeated time is a step; outputs every OutputIntervalLength of the _ref.opt"),
        options.start,
        options.stop,
        options.step,
        options.tolerance,
    );

    let mut related = vec![(
        EXPERIMENTS_TYPE,
        "experiments.xml".to_string(),
        "experiment",
        "The reference experiment: stimuli and reference result",
    )];
    if !has_input {
        related.push(("text/csv", reference.clone(), "result", "Output of the start of the default experiment"));
    }
    let mut manifest = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiReferences xmlns:fmi-ls="{MANIFEST_NS}" fmi-ls:fmi-ls-name="{NAME}" fmi-ls:fmi-ls-version="{VERSION}" fmi-ls:fmi-ls-description="Reference experiment and result of {id}">
"#
    );
    for (mime, source, role, description) in related {
        manifest += &format!(
            "  <Related type=\"{mime}\" source=\"{source}\" role=\"{role}\" description=\"{}\"/>\n",
            attr(description)
        );
    }
    manifest += "</fmiReferences>\n";

    let mut out = vec![
        (format!("{FOLDER}fmi-ls-manifest.xml"), manifest.into_bytes()),
        (format!("{FOLDER}experiments.xml"), experiments.into_bytes()),
        (format!("{FOLDER}{reference}"), read(&dir.join(&reference))?),
    ];
    if has_input {
        out.push((format!("{FOLDER}{input}"), read(&dir.join(&input))?));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_parse_the_ref_opt() {
        let o = Options::parse("StartTime, 0e0\nStopTime, 1e-1\nStepSize, 1e-5\nRelTol, 1e-4\n").unwrap();
        assert_eq!(o, Options { start: 0.0, stop: 0.1, step: 1e-5, tolerance: 1e-4 });
        assert!(Options::parse("StartTime, 0\n").unwrap_err().contains("StopTime"));
        assert!(Options::parse("StartTime, x\nStopTime, 1\nStepSize, 1\nRelTol, 1")
            .unwrap_err()
            .contains("not a number"));
    }
}
