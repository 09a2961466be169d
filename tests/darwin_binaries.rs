//! Issue 26: the macOS libraries of every FMU (FMI 2.0 `binaries/darwin64`, FMI 3.0
//! `binaries/x86_64-darwin` and `binaries/aarch64-darwin`), cross-built with cargo-zigbuild
//! (`cargo fmus --platform darwin64,aarch64-darwin`). No macOS loader exists here, so this is
//! what can be proven without one: each is a Mach-O dynamic library (MH_DYLIB) of its
//! architecture; it exports every fmi2/fmi3 function the same FMU's linux64 library exports
//! (those are called in the C-ABI suites); it loads only system libraries (/usr/lib/...,
//! /System/Library/...); and every symbol it imports is bound to one of those. Built and
//! checked, not run. An FMU file without its macOS folders fails.

mod common;

use goblin::mach::{constants::cputype, header::MH_DYLIB, Mach, MachO};
use microrobot::package::FmiVersion;
use std::collections::BTreeSet;
use std::io::Read;

/// The folders of each version, with the Mach-O CPU type each must hold.
const FOLDERS: &[(FmiVersion, &str, u32)] = &[
    (FmiVersion::Fmi2, "darwin64", cputype::CPU_TYPE_X86_64),
    (FmiVersion::Fmi3, "x86_64-darwin", cputype::CPU_TYPE_X86_64),
    (FmiVersion::Fmi3, "aarch64-darwin", cputype::CPU_TYPE_ARM64),
];

/// Where a macOS library may load from: the system's own libraries.
fn is_system_library(path: &str) -> bool {
    path.starts_with("/usr/lib/") || path.starts_with("/System/Library/")
}

fn read_member(fmu: &std::path::Path, name: &str) -> Option<Vec<u8>> {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut file = archive.by_name(name).ok()?;
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes).unwrap();
    Some(bytes)
}

/// The fmi2*/fmi3* functions the linux64 library of the same file exports.
fn linux_exports(elf: &[u8]) -> BTreeSet<String> {
    let elf = goblin::elf::Elf::parse(elf).unwrap();
    elf.dynsyms
        .iter()
        .filter(|s| s.st_shndx != 0 && s.is_function())
        .filter_map(|s| elf.dynstrtab.get_at(s.st_name))
        .filter(|n| n.starts_with("fmi2") || n.starts_with("fmi3"))
        .map(str::to_string)
        .collect()
}

fn check_dylib(what: &str, bytes: &[u8], cpu: u32, wanted: &BTreeSet<String>) {
    let macho: MachO = match Mach::parse(bytes).unwrap_or_else(|e| panic!("{what}: not Mach-O: {e}")) {
        Mach::Binary(m) => m,
        Mach::Fat(_) => panic!("{what}: a universal binary, expected one architecture"),
    };
    assert_eq!(macho.header.filetype, MH_DYLIB, "{what}: not MH_DYLIB");
    assert_eq!(macho.header.cputype, cpu, "{what}: CPU type");
    let exports: BTreeSet<String> =
        macho.exports().unwrap().into_iter().filter_map(|e| e.name.strip_prefix('_').map(str::to_string)).collect();
    let missing: Vec<_> = wanted.difference(&exports).collect();
    assert!(missing.is_empty(), "{what}: exports none of {missing:?}");
    for lib in &macho.libs[1..] {
        // libs[0] is the library itself ("self")
        assert!(is_system_library(lib), "{what}: loads {lib}, not a system library");
    }
    let imports = macho.imports().unwrap();
    assert!(!imports.is_empty(), "{what}: imports nothing (not even libSystem)?");
    for import in &imports {
        assert!(is_system_library(import.dylib), "{what}: {} comes from {:?}", import.name, import.dylib);
    }
    let undefined: Vec<String> = macho
        .symbols()
        .flatten()
        .filter(|(_, nlist)| nlist.is_undefined())
        .map(|(name, _)| name.to_string())
        .filter(|name| !imports.iter().any(|i| i.name == name))
        .collect();
    assert!(undefined.is_empty(), "{what}: undefined and bound to no library: {undefined:?}");
    eprintln!("{what}: {} fmi exports, loads {:?}, {} imported symbols", wanted.len(), &macho.libs[1..], imports.len());
}

#[test]
fn macos_libraries_are_dylibs_exporting_the_api_and_loading_only_system_libraries() {
    for id in common::model_ids() {
        let linux = common::fmu_dir().join(format!("{id}.fmu"));
        let elf = read_member(&linux, &format!("binaries/linux64/{id}.so")).expect("no linux64 library");
        let wanted = linux_exports(&elf);
        assert!(wanted.len() > 100, "{id}: only {} fmi2/fmi3 exports on linux64", wanted.len());
        for &(version, folder, cpu) in FOLDERS {
            let fmu = version.out_dir(&common::fmu_dir()).join(format!("{id}.fmu"));
            let member = format!("binaries/{folder}/{id}.dylib");
            let bytes = read_member(&fmu, &member)
                .unwrap_or_else(|| panic!("{}: no {member} (cargo fmus --platform all builds it)", fmu.display()));
            check_dylib(&format!("{} {member}", fmu.display()), &bytes, cpu, &wanted);
        }
    }
}
