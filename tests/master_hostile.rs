//! The master pointed at someone else's hostile `.ssp` / `.fmu` (issue 16, item 3). Each test
//! builds its archive here (zip crate, from the real VibrationMotor.fmu), runs the `microrobot`
//! binary on it with TMPDIR set to a fresh folder, and checks: the run fails with a message
//! naming the file and the cause, the temp folder is left empty (every temp folder removed),
//! no output folder is created and nothing else appears beside the archive.

#[path = "common/master.rs"]
mod common;
use common::*;
use std::io::Write;
use std::path::PathBuf;
use std::sync::OnceLock;
use zip::write::SimpleFileOptions;

/// The real FMU's entries (name, bytes).
fn motor_entries() -> Vec<(String, Vec<u8>)> {
    entries_of(&fmu_dir(&["VibrationMotor"]).join("VibrationMotor.fmu"))
}

fn entries_of(path: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
    (0..z.len())
        .map(|i| {
            let mut e = z.by_index(i).unwrap();
            let mut b = Vec::new();
            std::io::copy(&mut e, &mut b).unwrap();
            (e.name().to_string(), b)
        })
        .collect()
}

fn zip_bytes(entries: &[(String, Vec<u8>)]) -> Vec<u8> {
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (n, b) in entries {
        z.start_file(n.as_str(), SimpleFileOptions::default()).unwrap();
        z.write_all(b).unwrap();
    }
    z.finish().unwrap().into_inner()
}

/// The VibrationMotor FMU with `edit` applied to its entry list.
fn motor_fmu(edit: impl FnOnce(&mut Vec<(String, Vec<u8>)>)) -> Vec<u8> {
    edited_zip(motor_entries(), edit)
}

fn edited_zip(mut entries: Vec<(String, Vec<u8>)>, edit: impl FnOnce(&mut Vec<(String, Vec<u8>)>)) -> Vec<u8> {
    edit(&mut entries);
    zip_bytes(&entries)
}

/// Rewrites the modelDescription.xml entry with `edit`, after `check` has read the original.
fn edit_description(entries: &mut [(String, Vec<u8>)], check: impl FnOnce(&str), edit: impl FnOnce(String) -> String) {
    let md = entries.iter_mut().find(|(n, _)| n == "modelDescription.xml").unwrap();
    let text = String::from_utf8(md.1.clone()).unwrap();
    check(&text);
    md.1 = edit(text).into_bytes();
}

fn two_motor_ssd() -> String {
    two_motors("1", "1", 0.001)
}

/// An .ssp of the two-motor system holding `fmu` as resources/VibrationMotor.fmu, plus `extra`.
fn ssp(fmu: Vec<u8>, extra: Vec<(String, Vec<u8>)>) -> Vec<u8> {
    let mut e = vec![
        ("SystemStructure.ssd".to_string(), two_motor_ssd().into_bytes()),
        ("resources/VibrationMotor.fmu".to_string(), fmu),
    ];
    e.extend(extra);
    zip_bytes(&e)
}

struct Case {
    work: tempfile::TempDir,
}

impl Case {
    fn new() -> Case {
        let work = tempfile::tempdir().unwrap();
        std::fs::create_dir(work.path().join("tmp")).unwrap();
        Case { work }
    }
    fn path(&self, p: &str) -> PathBuf {
        self.work.path().join(p)
    }
    /// Writes `bytes` as case.ssp, runs it, returns stderr after the checks common to all cases.
    fn run_ssp(&self, bytes: &[u8]) -> String {
        std::fs::write(self.path("case.ssp"), bytes).unwrap();
        self.run("case.ssp")
    }
    /// Writes `bytes` as case.ssp and runs it with `options`: it succeeds, writes results and
    /// leaves no temp folder behind.
    fn run_ssp_succeeds(&self, bytes: &[u8], options: &[&std::ffi::OsStr]) {
        std::fs::write(self.path("case.ssp"), bytes).unwrap();
        let out = self.microrobot_run("case.ssp", options);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(self.path("out/results.csv").is_file());
        assert_eq!(std::fs::read_dir(self.path("tmp")).unwrap().count(), 0, "temp folders left behind");
    }
    /// `microrobot run [options] <what> --out out` with TMPDIR set to the case's tmp folder.
    fn microrobot_run(&self, what: &str, options: &[&std::ffi::OsStr]) -> std::process::Output {
        std::process::Command::new(env!("CARGO_BIN_EXE_microrobot"))
            .arg("run")
            .args(options)
            .arg(self.path(what))
            .arg("--out")
            .arg(self.path("out"))
            .env("TMPDIR", self.path("tmp"))
            .output()
            .unwrap()
    }
    fn run(&self, what: &str) -> String {
        let no_fmus = self.path("no-fmus");
        let out = self.microrobot_run(what, &["--fmus".as_ref(), no_fmus.as_os_str()]);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(!out.status.success(), "the run succeeded: {err}");
        assert!(out.stdout.is_empty(), "stdout: {}", String::from_utf8_lossy(&out.stdout));
        assert!(err.contains("error: invalid system:"), "{err}");
        let left: Vec<_> = std::fs::read_dir(self.path("tmp")).unwrap().map(|e| e.unwrap().path()).collect();
        assert!(left.is_empty(), "temp folders left behind: {left:?}");
        assert!(!self.path("out").exists(), "an output folder was created");
        let mut beside: Vec<String> = std::fs::read_dir(self.work.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        beside.sort();
        let mut expected = vec!["tmp".to_string(), what.split('/').next().unwrap().to_string()];
        expected.sort();
        assert_eq!(beside, expected, "files written beside the archive");
        err
    }
}

/// An .ssp holding `fmu` is refused naming every one of `parts`.
fn fmu_is_refused(fmu: Vec<u8>, parts: &[&str]) {
    has(&Case::new().run_ssp(&ssp(fmu, vec![])), parts);
}

fn has(err: &str, parts: &[&str]) {
    eprintln!("message: {}", err.trim());
    for p in parts {
        assert!(err.contains(p), "expected {p:?} in: {err}");
    }
}

#[test]
fn the_untouched_archive_runs() {
    // The baseline the hostile cases differ from: the same .ssp built from the real FMU works.
    let c = Case::new();
    c.run_ssp_succeeds(&ssp(motor_fmu(|_| {}), vec![]), &[]);
}

#[test]
fn ssp_entry_with_dot_dot_is_refused() {
    let c = Case::new();
    let e = c.run_ssp(&ssp(motor_fmu(|_| {}), vec![("../../escaped.txt".into(), b"x".to_vec())]));
    has(&e, &["case.ssp", "\"../../escaped.txt\"", "'..' component"]);
}

#[test]
fn ssp_entry_with_absolute_path_is_refused() {
    let c = Case::new();
    let victim = c.path("absolute-victim.txt");
    let name = victim.to_string_lossy().into_owned();
    let e = c.run_ssp(&ssp(motor_fmu(|_| {}), vec![(name.clone(), b"x".to_vec())]));
    has(&e, &["case.ssp", &name, "absolute path"]);
    assert!(!victim.exists());
}

#[test]
fn ssp_symlink_entry_is_refused() {
    let c = Case::new();
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    z.start_file("SystemStructure.ssd", SimpleFileOptions::default()).unwrap();
    z.write_all(two_motor_ssd().as_bytes()).unwrap();
    // A link named like the FMU: extracting it and then reading through it would read
    // (or, for a later entry below it, write) outside the folder.
    z.add_symlink("resources", c.work.path().to_string_lossy(), SimpleFileOptions::default()).unwrap();
    let e = c.run_ssp(&z.finish().unwrap().into_inner());
    has(&e, &["case.ssp", "entry \"resources\" is a symbolic link"]);
}

#[test]
fn fmu_entry_escaping_from_inside_the_ssp_is_refused() {
    let fmu = motor_fmu(|e| e.push(("binaries/linux64/../../../../../escaped.so".into(), b"x".to_vec())));
    fmu_is_refused(fmu, &["FMU ", "VibrationMotor.fmu", "escaped.so", "'..' component"]);
}

#[test]
fn component_source_outside_the_archive_is_refused() {
    let c = Case::new();
    let ssd = two_motor_ssd().replace("resources/VibrationMotor.fmu", "../../VibrationMotor.fmu");
    let bytes = zip_bytes(&[("SystemStructure.ssd".into(), ssd.into_bytes())]);
    let e = c.run_ssp(&bytes);
    has(&e, &["SystemStructure.ssd", "component MotorD", "source \"../../VibrationMotor.fmu\"", "'..' component"]);
}

#[test]
fn too_many_entries_are_refused() {
    let c = Case::new();
    let extra = (0..10_001).map(|i| (format!("junk/{i}"), Vec::new())).collect();
    let e = c.run_ssp(&ssp(motor_fmu(|_| {}), extra));
    has(&e, &["case.ssp", "10003 entries; the limit is 10000"]);
}

/// A deflated entry of 300 MiB of zeros (about 300 KiB compressed), built once.
fn bomb_zip() -> &'static [u8] {
    static BOMB: OnceLock<Vec<u8>> = OnceLock::new();
    BOMB.get_or_init(|| {
        let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
        z.start_file("SystemStructure.ssd", SimpleFileOptions::default()).unwrap();
        z.write_all(two_motor_ssd().as_bytes()).unwrap();
        let o = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .compression_level(Some(9));
        z.start_file("resources/bomb.bin", o).unwrap();
        let zeros = vec![0u8; 1 << 20];
        for _ in 0..300 {
            z.write_all(&zeros).unwrap();
        }
        z.finish().unwrap().into_inner()
    })
}

#[test]
fn zip_bomb_is_refused_on_its_declared_size() {
    let c = Case::new();
    let bytes = bomb_zip();
    assert!(bytes.len() < 2 << 20, "the bomb is {} bytes", bytes.len());
    let e = c.run_ssp(bytes);
    has(&e, &["case.ssp", "declares more than 268435456 bytes uncompressed", "resources/bomb.bin"]);
}

/// Rewrites the uncompressed size of `name` in its local header and central directory entry.
fn lie_about_size(zip: &[u8], name: &str, size: u32) -> Vec<u8> {
    let mut b = zip.to_vec();
    let mut patched = 0;
    for i in 0..b.len().saturating_sub(46) {
        let sig = u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
        let (size_at, name_len_at, name_at) = match sig {
            0x04034b50 => (22, 26, 30),
            0x02014b50 => (24, 28, 46),
            _ => continue,
        };
        let n = u16::from_le_bytes([b[i + name_len_at], b[i + name_len_at + 1]]) as usize;
        if b.get(i + name_at..i + name_at + n) == Some(name.as_bytes()) {
            b[i + size_at..i + size_at + 4].copy_from_slice(&size.to_le_bytes());
            patched += 1;
        }
    }
    assert_eq!(patched, 2, "headers of {name} not found");
    b
}

#[test]
fn zip_bomb_with_a_lying_header_is_refused_on_the_bytes_read() {
    let c = Case::new();
    let bytes = lie_about_size(bomb_zip(), "resources/bomb.bin", 1000);
    let e = c.run_ssp(&bytes);
    has(&e, &["case.ssp", "\"resources/bomb.bin\" expands beyond its declared size of 1000 bytes", "zip bomb"]);
}

#[test]
fn deeply_nested_ssd_is_refused() {
    let c = Case::new();
    let deep = format!("{}{}", "<x>".repeat(100_000), "</x>".repeat(100_000));
    let ssd = two_motor_ssd().replace("  </ssd:System>", &format!("{deep}\n  </ssd:System>"));
    let e = c.run_ssp(&zip_bytes(&[("SystemStructure.ssd".into(), ssd.into_bytes())]));
    has(&e, &["SystemStructure.ssd", "nested deeper than 64 levels"]);
}

#[test]
fn enormous_ssd_is_refused() {
    let c = Case::new();
    let pad = format!("<!-- {} -->\n", "x".repeat(17 << 20));
    let ssd = two_motor_ssd().replace("  </ssd:System>", &format!("{pad}  </ssd:System>"));
    let e = c.run_ssp(&zip_bytes(&[("SystemStructure.ssd".into(), ssd.into_bytes())]));
    has(&e, &["SystemStructure.ssd", "bytes of XML; the limit is 16777216"]);
}

/// The FMU with its modelDescription.xml rewritten by `edit`.
fn motor_with_md(edit: impl FnOnce(String) -> String) -> Vec<u8> {
    motor_fmu(|e| edit_description(e, |_| {}, edit))
}

#[test]
fn thousands_of_variables_are_refused() {
    let fmu = motor_with_md(|md| {
        let vars: String = (0..60_000)
            .map(|i| format!("<ScalarVariable name=\"junk{i}\" valueReference=\"{}\" causality=\"local\"><Real/></ScalarVariable>\n", 1_000_000 + i))
            .collect();
        md.replacen("<ModelVariables>", &format!("<ModelVariables>\n{vars}"), 1)
    });
    fmu_is_refused(fmu, &["VibrationMotor.fmu", "declares 60", "variables; the limit is 50000"]);
}

#[test]
fn duplicate_value_references_are_refused() {
    let fmu = motor_with_md(|md| {
        // A second Real variable with the value reference of the first Real.
        let vr = md.split("valueReference=\"").nth(1).unwrap().split('"').next().unwrap().to_string();
        let var = format!(
            "<ScalarVariable name=\"impostor\" valueReference=\"{vr}\" causality=\"output\"><Real/></ScalarVariable>\n"
        );
        let first_real_var = md.find("<ScalarVariable").unwrap();
        assert!(
            md[first_real_var..].split("</ScalarVariable>").next().unwrap().contains("<Real"),
            "first variable is not a Real"
        );
        md.replacen("</ModelVariables>", &format!("{var}</ModelVariables>"), 1)
    });
    fmu_is_refused(fmu, &["VibrationMotor.fmu", "\"impostor\" share the Real valueReference"]);
}

fn replace_binary(bytes: impl FnOnce(&[u8]) -> Vec<u8>) -> Vec<u8> {
    motor_fmu(|e| {
        let so = e.iter_mut().find(|(n, _)| n == "binaries/linux64/VibrationMotor.so").expect("a linux64 binary");
        so.1 = bytes(&so.1);
    })
}

#[test]
fn missing_binary_is_refused_naming_the_platforms_present() {
    let fmu = motor_fmu(|e| {
        e.retain(|(n, _)| !n.starts_with("binaries/"));
        e.push(("binaries/win64/VibrationMotor.dll".into(), b"MZ".to_vec()));
    });
    fmu_is_refused(fmu, &["VibrationMotor.fmu", "binaries/linux64/VibrationMotor.so is missing", "[\"win64\"]"]);
}

#[test]
fn binary_that_is_not_a_shared_library_is_refused() {
    let c = Case::new();
    let e = c.run_ssp(&ssp(replace_binary(|_| b"#!/bin/sh\necho pwned\n".to_vec()), vec![]));
    has(&e, &["VibrationMotor.fmu", "VibrationMotor.so is not a shared library (no ELF header)"]);
    // An ELF executable, not a shared object (e_type 2).
    let c = Case::new();
    let e = c.run_ssp(&ssp(replace_binary(|b| [&b[..16], &2u16.to_le_bytes(), &b[18..]].concat()), vec![]));
    has(&e, &["VibrationMotor.so is not a shared library (ELF type 2"]);
}

#[test]
fn binary_for_another_platform_is_refused() {
    let c = Case::new();
    // The real library with its machine field set to AArch64 (183) and to 32-bit class.
    let e = c.run_ssp(&ssp(replace_binary(|b| [&b[..18], &183u16.to_le_bytes(), &b[20..]].concat()), vec![]));
    has(&e, &["VibrationMotor.fmu", "VibrationMotor.so is for another platform (ELF class 2, machine 183"]);
    let c = Case::new();
    let e = c.run_ssp(&ssp(replace_binary(|b| [&b[..4], &[1u8], &b[5..]].concat()), vec![]));
    has(&e, &["VibrationMotor.so is for another platform (ELF class 1"]);
}

#[test]
fn not_a_zip_is_refused() {
    let c = Case::new();
    let e = c.run_ssp(b"PK\x03\x04 this is not really a zip");
    has(&e, &["case.ssp", "not a zip archive"]);
}

// ---------------------------------------------------------------- FMI 3.0 files

/// The FMI 3.0 VibrationMotor FMU (out/fmus/fmi3) with `edit` applied to its entry list.
fn motor3_fmu(edit: impl FnOnce(&mut Vec<(String, Vec<u8>)>)) -> Vec<u8> {
    let path = root().join("out/fmus/fmi3/VibrationMotor.fmu");
    assert!(path.is_file(), "{} is missing: run `cargo fmus` first", path.display());
    edited_zip(entries_of(&path), edit)
}

/// The FMI 3.0 FMU with its modelDescription.xml rewritten by `edit`.
fn motor3_with_md(edit: impl FnOnce(String) -> String) -> Vec<u8> {
    motor3_fmu(|e| {
        let check = |text: &str| assert!(text.contains("fmiVersion=\"3.0\""), "not an FMI 3.0 description");
        edit_description(e, check, edit)
    })
}

#[test]
fn the_untouched_fmi3_archive_runs() {
    let c = Case::new();
    c.run_ssp_succeeds(&ssp(motor3_fmu(|_| {}), vec![]), &["--stop".as_ref(), "0.001".as_ref()]);
}

#[test]
fn fmi3_variable_of_a_type_the_master_cannot_use_is_refused_naming_it() {
    let fmu = motor3_with_md(|md| {
        md.replacen("<ModelVariables>", "<ModelVariables><Float32 name=\"junk\" valueReference=\"999999\"/>", 1)
    });
    fmu_is_refused(fmu, &["VibrationMotor.fmu", "variable \"junk\": type Float32 is not supported"]);
}

#[test]
fn fmi3_model_structure_naming_no_variable_is_refused() {
    let fmu = motor3_with_md(|md| {
        let at = md.find("<Output valueReference=\"").expect("an Output") + "<Output valueReference=\"".len();
        let end = at + md[at..].find('"').unwrap();
        format!("{}424242{}", &md[..at], &md[end..])
    });
    fmu_is_refused(fmu, &["VibrationMotor.fmu", "ModelStructure Output names valueReference 424242"]);
}

#[test]
fn fmi3_duplicate_value_references_are_refused() {
    let fmu = motor3_with_md(|md| {
        let vr = md.split("<Float64 ").nth(1).unwrap().split("valueReference=\"").nth(1).unwrap();
        let vr = vr.split('"').next().unwrap().to_string();
        let var = format!("<Float64 name=\"impostor\" valueReference=\"{vr}\" causality=\"output\"/>");
        md.replacen("</ModelVariables>", &format!("{var}</ModelVariables>"), 1)
    });
    fmu_is_refused(fmu, &["VibrationMotor.fmu", "\"impostor\" share the Real valueReference"]);
}

#[test]
fn fmi3_fmu_with_only_fmi2_platform_folders_is_refused_naming_the_folder_it_needs() {
    let fmu = motor3_fmu(|e| {
        for (n, _) in e.iter_mut() {
            *n = n.replace("binaries/x86_64-linux/", "binaries/linux64/");
        }
        e.retain(|(n, _)| !n.starts_with("binaries/") || n.starts_with("binaries/linux64/"));
    });
    fmu_is_refused(fmu, &["VibrationMotor.fmu", "binaries/x86_64-linux/VibrationMotor.so is missing", "[\"linux64\"]"]);
}

#[test]
fn fmi3_description_over_a_library_without_fmi3_functions_is_refused_naming_them() {
    let c = Case::new();
    let libm = ["/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6", "/lib64/libm.so.6"]
        .into_iter()
        .find(|p| std::path::Path::new(p).is_file())
        .expect("libm.so.6 for a library without fmi3 symbols");
    let fmu = motor3_fmu(|e| {
        let so =
            e.iter_mut().find(|(n, _)| n == "binaries/x86_64-linux/VibrationMotor.so").expect("an x86_64-linux binary");
        so.1 = std::fs::read(libm).unwrap();
    });
    let e = c.run_ssp(&ssp(fmu, vec![]));
    has(&e, &["VibrationMotor.fmu", "does not export the required function(s) fmi3GetVersion", "fmi3DoStep"]);
}

#[test]
fn an_unknown_fmi_version_is_refused() {
    let fmu = motor3_with_md(|md| md.replacen("fmiVersion=\"3.0\"", "fmiVersion=\"4.0\"", 1));
    fmu_is_refused(fmu, &["VibrationMotor.fmu", "fmiVersion \"4.0\"; only FMI 2.0 and 3.0 are supported"]);
}
