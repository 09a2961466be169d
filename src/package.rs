//! Builds every FMU's shared library with cargo, for linux64 and (when the cross toolchains are
//! installed) win64 and aarch64-linux, and zips the libraries with the modelDescription.xml, documentation and
//! resources into `<ModelIdentifier>.fmu` (FMI 2.0) and `fmi3/<ModelIdentifier>.fmu` (FMI 3.0).
//! Each library exports both APIs, so the two files hold the same binaries under each
//! version's platform folder names.

use crate::registry::{FmuEntry, FMUS};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root (this crate's manifest folder).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Where cargo puts build output: `$CARGO_TARGET_DIR` or `<root>/target`.
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| workspace_root().join("target"))
}

/// The cargo profile the FMU libraries are built with by default (see the workspace Cargo.toml).
pub const PROFILE: &str = "fmu";

/// A binary platform (`binaries/<platform>/`): FMI 2.0's linux64 and win64 (section 2.3),
/// which FMI 3.0 calls x86_64-linux and x86_64-windows, and FMI 3.0's aarch64-linux (FMI 2.0
/// has no name for it, so only the FMI 3.0 files carry it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Platform {
    Linux64,
    Win64,
    Aarch64Linux,
    /// macOS on Intel: FMI 2.0's darwin64, FMI 3.0's x86_64-darwin.
    Darwin64,
    /// macOS on Apple silicon: FMI 3.0's aarch64-darwin (FMI 2.0 has no name for it).
    Aarch64Darwin,
}

/// The Rust target the win64 libraries are cross-built for (MinGW-w64, Debian's
/// gcc-mingw-w64-x86-64 links; see .cargo/config.toml and docs/windows.md).
pub const WINDOWS_TARGET: &str = "x86_64-pc-windows-gnu";
const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";

/// The Rust target the aarch64-linux libraries are cross-built for: rustup's target, linked
/// by Debian's gcc-aarch64-linux-gnu against its sysroot (docs/fmi3.md, "aarch64-linux").
pub const AARCH64_TARGET: &str = "aarch64-unknown-linux-gnu";
const AARCH64_GCC: &str = "aarch64-linux-gnu-gcc";
/// Debian's aarch64 sysroot (libc6-dev-arm64-cross): headers for bindgen, libraries for qemu.
pub const AARCH64_SYSROOT: &str = "/usr/aarch64-linux-gnu";

/// The Rust targets of the macOS libraries, cross-built with cargo-zigbuild, zig (PyPI's
/// ziglang) as the linker against its macOS libc stubs: built and checked
/// (tests/darwin_binaries.rs), not run here.
pub const DARWIN_TARGETS: [&str; 2] = ["x86_64-apple-darwin", "aarch64-apple-darwin"];
/// Where `bash scripts/setup.sh --cross` installs ziglang (a venv, relative to the workspace).
pub const ZIG_VENV: &str = ".tools/zig-venv";

/// The version of the standard an .fmu file is written for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    Fmi2,
    Fmi3,
}

impl FmiVersion {
    /// The version as the standard writes it: "2.0", "3.0".
    pub fn number(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "2.0",
            FmiVersion::Fmi3 => "3.0",
        }
    }

    /// Where `cargo fmus` puts this version's files, inside its output folder.
    pub fn out_dir(self, out: &Path) -> PathBuf {
        match self {
            FmiVersion::Fmi2 => out.to_path_buf(),
            FmiVersion::Fmi3 => out.join("fmi3"),
        }
    }
}

impl Platform {
    /// The platform's name on the command line: the FMI 2.0 folder name, else the FMI 3.0 one.
    pub fn folder(self) -> &'static str {
        self.folder_for(FmiVersion::Fmi2).or(self.folder_for(FmiVersion::Fmi3)).unwrap_or_default()
    }

    /// The folder name under `binaries/` in an .fmu of `version` (FMI 3.0 section 2.5.1.1
    /// names the platform by architecture and operating system); `None` where the version has
    /// no name for the platform.
    pub fn folder_for(self, version: FmiVersion) -> Option<&'static str> {
        match (version, self) {
            (FmiVersion::Fmi2, Platform::Linux64) => Some("linux64"),
            (FmiVersion::Fmi2, Platform::Win64) => Some("win64"),
            (FmiVersion::Fmi2, Platform::Aarch64Linux) => None,
            (FmiVersion::Fmi3, Platform::Linux64) => Some("x86_64-linux"),
            (FmiVersion::Fmi3, Platform::Win64) => Some("x86_64-windows"),
            (FmiVersion::Fmi3, Platform::Aarch64Linux) => Some("aarch64-linux"),
            (FmiVersion::Fmi2, Platform::Darwin64) => Some("darwin64"),
            (FmiVersion::Fmi3, Platform::Darwin64) => Some("x86_64-darwin"),
            (FmiVersion::Fmi2, Platform::Aarch64Darwin) => None,
            (FmiVersion::Fmi3, Platform::Aarch64Darwin) => Some("aarch64-darwin"),
        }
    }

    /// Every platform, in the order they are built.
    pub const ALL: [Platform; 5] =
        [Platform::Linux64, Platform::Win64, Platform::Aarch64Linux, Platform::Darwin64, Platform::Aarch64Darwin];

    pub fn parse(s: &str) -> Result<Platform, String> {
        match s {
            "linux64" => Ok(Platform::Linux64),
            "win64" => Ok(Platform::Win64),
            "aarch64-linux" => Ok(Platform::Aarch64Linux),
            "darwin64" | "x86_64-darwin" => Ok(Platform::Darwin64),
            "aarch64-darwin" => Ok(Platform::Aarch64Darwin),
            _ => Err(format!("unknown platform {s:?} (linux64, win64, aarch64-linux, darwin64 or aarch64-darwin)")),
        }
    }

    /// The library file name cargo writes for a cdylib named `library`.
    fn built_name(self, library: &str) -> String {
        match self {
            Platform::Linux64 | Platform::Aarch64Linux => format!("lib{library}.so"),
            Platform::Win64 => format!("{library}.dll"),
            Platform::Darwin64 | Platform::Aarch64Darwin => format!("lib{library}.dylib"),
        }
    }

    /// The file name inside the FMU (`<modelIdentifier>.<ext>`).
    fn packaged_name(self, id: &str) -> String {
        match self {
            Platform::Linux64 | Platform::Aarch64Linux => format!("{id}.so"),
            Platform::Win64 => format!("{id}.dll"),
            Platform::Darwin64 | Platform::Aarch64Darwin => format!("{id}.dylib"),
        }
    }

    /// The `--target` this platform is built with (None: the host).
    fn rust_target(self) -> Option<&'static str> {
        match self {
            Platform::Linux64 => None,
            Platform::Win64 => Some(WINDOWS_TARGET),
            Platform::Aarch64Linux => Some(AARCH64_TARGET),
            Platform::Darwin64 => Some(DARWIN_TARGETS[0]),
            Platform::Aarch64Darwin => Some(DARWIN_TARGETS[1]),
        }
    }

    /// The folder holding the built libraries of `profile` (`dev` builds go to `debug`).
    pub fn lib_dir(self, profile: &str) -> PathBuf {
        let profile_dir = match profile {
            "dev" | "test" => "debug",
            "release" | "bench" => "release",
            p => p,
        };
        match self.rust_target() {
            None => target_dir().join(profile_dir),
            Some(t) => target_dir().join(t).join(profile_dir),
        }
    }

    /// The built library of one FMU crate.
    pub fn built_library(self, library: &str, profile: &str) -> PathBuf {
        self.lib_dir(profile).join(self.built_name(library))
    }
}

/// The platforms `cargo fmus` builds: linux64 always (the host), win64 and aarch64-linux when
/// their Rust target and cross toolchain are installed. Each skipped platform comes with the
/// reason.
pub fn available_platforms() -> (Vec<Platform>, Vec<(Platform, String)>) {
    let (mut built, mut skipped) = (vec![Platform::Linux64], vec![]);
    for p in Platform::ALL.into_iter().filter(|&p| p != Platform::Linux64) {
        match cross_env(p) {
            Ok(_) => built.push(p),
            Err(why) => skipped.push((p, why)),
        }
    }
    (built, skipped)
}

/// Checks that rustup's `target` is installed.
fn rust_target_installed(target: &str) -> Result<(), String> {
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let sysroot = Command::new(&rustc)
        .args(["--print", "sysroot"])
        .current_dir(workspace_root())
        .output()
        .map_err(|e| format!("cannot run rustc: {e}"))?;
    let sysroot = PathBuf::from(String::from_utf8_lossy(&sysroot.stdout).trim());
    if !sysroot.join("lib/rustlib").join(target).join("lib").is_dir() {
        return Err(format!("the Rust target is not installed (rustup target add {target})"));
    }
    Ok(())
}

/// Checks the aarch64-linux cross toolchain; returns what a cargo build for it needs: the
/// linker (Debian's cross gcc) and fmi-sys's bindgen pointed at the cross sysroot's headers.
pub fn aarch64_toolchain() -> Result<Vec<(String, String)>, String> {
    rust_target_installed(AARCH64_TARGET)?;
    Command::new(AARCH64_GCC)
        .arg("--version")
        .output()
        .map_err(|_| format!("{AARCH64_GCC} is not installed (apt-get install gcc-aarch64-linux-gnu)"))?;
    let header = Path::new(AARCH64_SYSROOT).join("include/stdint.h");
    if !header.is_file() {
        return Err(format!(
            "no cross sysroot: {} is missing (apt-get install libc6-dev-arm64-cross)",
            header.display()
        ));
    }
    let var = AARCH64_TARGET.replace('-', "_");
    Ok(vec![
        (format!("CARGO_TARGET_{}_LINKER", var.to_uppercase()), AARCH64_GCC.to_string()),
        (format!("BINDGEN_EXTRA_CLANG_ARGS_{var}"), format!("--sysroot={AARCH64_SYSROOT}")),
    ])
}

/// The environment of a cross build for `platform` (empty for the host), or why its toolchain
/// is missing.
fn cross_env(platform: Platform) -> Result<Vec<(String, String)>, String> {
    match platform {
        Platform::Linux64 => Ok(vec![]),
        Platform::Win64 => {
            let var = format!("BINDGEN_EXTRA_CLANG_ARGS_{}", WINDOWS_TARGET.replace('-', "_"));
            Ok(vec![(var, windows_toolchain()?)])
        }
        Platform::Aarch64Linux => aarch64_toolchain(),
        Platform::Darwin64 | Platform::Aarch64Darwin => darwin_toolchain(platform.rust_target().unwrap_or_default()),
    }
}

/// Checks the macOS cross toolchain: rustup's target, cargo-zigbuild, and zig from the ziglang
/// venv; returns what the build needs: zig's path for cargo-zigbuild, and bindgen pointed at
/// zig's macOS libc headers (fmi-sys's headers include <stdint.h> and <stddef.h>).
fn darwin_toolchain(target: &str) -> Result<Vec<(String, String)>, String> {
    rust_target_installed(target)?;
    let zigbuild = Command::new("cargo-zigbuild").arg("--version").output();
    if !zigbuild.is_ok_and(|o| o.status.success()) {
        return Err("cargo-zigbuild is not installed (cargo install --locked cargo-zigbuild)".into());
    }
    let site = workspace_root().join(ZIG_VENV).join("lib");
    let zig_dir = std::fs::read_dir(&site)
        .ok()
        .and_then(|d| d.flatten().map(|e| e.path().join("site-packages/ziglang")).find(|p| p.join("zig").is_file()))
        .ok_or_else(|| format!("no zig in {} (pip install ziglang there)", site.display()))?;
    // zig's copy of clang's own headers (stddef.h; libclang does not find its resource folder for
    // a darwin target on every machine), then zig's macOS libc headers.
    let builtins = zig_dir.join("lib/include");
    let headers = zig_dir.join("lib/libc/include/any-darwin-any");
    let args = format!("-isystem {} -isystem {}", builtins.display(), headers.display());
    // bindgen reads the target's own spelling first; cargo-zigbuild appends its zig cc options
    // to each spelling, so both carry ours.
    Ok(vec![
        ("CARGO_ZIGBUILD_ZIG_PATH".into(), zig_dir.join("zig").display().to_string()),
        (format!("BINDGEN_EXTRA_CLANG_ARGS_{target}"), args.clone()),
        (format!("BINDGEN_EXTRA_CLANG_ARGS_{}", target.replace('-', "_")), args),
    ])
}

/// Checks the Windows cross toolchain; returns the clang arguments fmi-sys's bindgen needs for
/// that target: MinGW gcc's own include folder (it holds mm_malloc.h, which the MinGW headers
/// include and clang does not ship for this target).
pub fn windows_toolchain() -> Result<String, String> {
    rust_target_installed(WINDOWS_TARGET)?;
    let include = Command::new(MINGW_GCC)
        .arg("-print-file-name=include")
        .output()
        .map_err(|_| format!("{MINGW_GCC} is not installed (apt-get install gcc-mingw-w64-x86-64)"))?;
    let include = PathBuf::from(String::from_utf8_lossy(&include.stdout).trim());
    if !include.join("mm_malloc.h").is_file() {
        return Err(format!("{MINGW_GCC} reports no include folder with mm_malloc.h ({})", include.display()));
    }
    Ok(format!("-I{}", include.display()))
}

/// The environment a cargo build for `platform` needs: for win64 the bindgen include folder
/// (BINDGEN_EXTRA_CLANG_ARGS_<target>), for aarch64-linux that and the linker; each unless the
/// caller set it.
pub fn build_env(platform: Platform) -> Result<Vec<(String, String)>, String> {
    Ok(cross_env(platform)?.into_iter().filter(|(var, _)| std::env::var_os(var).is_none()).collect())
}

/// Runs `cargo build --profile <profile>` of every FMU crate for one platform.
pub fn build_libraries(platform: Platform, profile: &str) -> Result<(), String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    // cargo-zigbuild links the macOS libraries with zig (a drop-in for cargo build)
    let build = if matches!(platform, Platform::Darwin64 | Platform::Aarch64Darwin) { "zigbuild" } else { "build" };
    cmd.current_dir(workspace_root()).args([build, "--profile", profile, "--quiet"]);
    if let Some(t) = platform.rust_target() {
        cmd.args(["--target", t]);
    }
    cmd.envs(build_env(platform)?);
    for e in FMUS {
        cmd.args(["-p", e.package]);
    }
    let status = cmd.status().map_err(|e| format!("running cargo: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("cargo build of the {} FMU libraries failed ({status})", platform.folder()))
    }
}

fn zip_error(e: impl std::fmt::Display) -> String {
    format!("writing the FMU archive: {e}")
}

/// Zips one FMI 2.0 FMU from already built libraries (one per platform) into `out_dir`.
pub fn package(entry: &FmuEntry, libraries: &[(Platform, PathBuf)], out_dir: &Path) -> Result<PathBuf, String> {
    package_version(entry, FmiVersion::Fmi2, libraries, out_dir)
}

/// Zips one FMU of `version` from already built libraries (one per platform) into `out_dir`.
/// Written to a temporary file and renamed, so an interrupted run never leaves a half-written
/// `.fmu`.
pub fn package_version(
    entry: &FmuEntry,
    version: FmiVersion,
    libraries: &[(Platform, PathBuf)],
    out_dir: &Path,
) -> Result<PathBuf, String> {
    (entry.check)().map_err(|e| format!("{}: {e}", entry.package))?;
    let id = (entry.model_identifier)();
    let xml = match version {
        FmiVersion::Fmi2 => (entry.description)().to_xml()?,
        FmiVersion::Fmi3 => (entry.description_3)().to_xml()?,
    };
    let mut binaries = Vec::new();
    for (platform, library) in libraries {
        // A platform the version has no name for (aarch64-linux in FMI 2.0) is left out.
        let Some(folder) = platform.folder_for(version) else { continue };
        let bytes = std::fs::read(library).map_err(|e| format!("{}: {e} (build it first)", library.display()))?;
        binaries.push((format!("binaries/{folder}/{}", platform.packaged_name(id)), bytes));
    }
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let target = out_dir.join(format!("{id}.fmu"));
    let tmp = crate::atomic::AtomicFile::create(&target).map_err(zip_error)?;
    let mut zip = zip::ZipWriter::new(tmp.reopen().map_err(zip_error)?);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8]| -> Result<(), String> {
        zip.start_file(name, options).map_err(zip_error)?;
        zip.write_all(bytes).map_err(zip_error)
    };
    add("modelDescription.xml", xml.as_bytes())?;
    for (name, bytes) in &binaries {
        add(name, bytes)?;
    }
    // The documentation names the binaries/ folders this file holds.
    let folders: Vec<&str> = libraries.iter().filter_map(|(p, _)| p.folder_for(version)).collect();
    for (name, bytes) in documentation_files(entry, version.number(), &folders)? {
        add(&format!("documentation/{name}"), &bytes)?;
    }
    // The reference result once more, where FMI-LS-REF tools look for it (src/ls_ref.rs).
    for (name, bytes) in crate::ls_ref::files(id, &reference_dir(id))? {
        add(&name, &bytes)?;
    }
    let resources = workspace_root().join(entry.crate_dir).join("resources");
    if resources.is_dir() {
        let mut files: Vec<_> = std::fs::read_dir(&resources).map_err(zip_error)?.flatten().map(|e| e.path()).collect();
        files.sort();
        for file in files.iter().filter(|p| p.is_file()) {
            let name = file.file_name().unwrap().to_string_lossy();
            let bytes = std::fs::read(file).map_err(|e| format!("{}: {e}", file.display()))?;
            add(&format!("resources/{name}"), &bytes)?;
        }
    }
    zip.finish().map_err(zip_error)?;
    tmp.commit().map_err(zip_error)?;
    Ok(target)
}

/// The shared closed-loop section of every page (replaces `<!-- closed loop -->` in its text).
const CLOSED_LOOP_HTML: &str = include_str!("../fmu/adapters/doc/closed-loop.html");

/// The folder of the reference result of FMU `id`: its FMI Cross-Check files and their plot
/// (`cargo microrobot crosscheck`, checked in and checked against a fresh run in CI).
pub fn reference_dir(id: &str) -> PathBuf {
    workspace_root().join("crosscheck").join(id)
}

/// The files of an FMU's `documentation/` folder: `index.html`, completed with what the archive
/// holds (FMI version, the `binaries/` folders), and the reference result where it exists.
pub fn documentation_files(
    entry: &FmuEntry,
    fmi_version: &str,
    platforms: &[&str],
) -> Result<Vec<(String, Vec<u8>)>, String> {
    let id = (entry.model_identifier)();
    let mut files = Vec::new();
    for suffix in ["_ref.png", "_ref.csv", "_in.csv", "_ref.opt"] {
        let path = reference_dir(id).join(format!("{id}{suffix}"));
        if path.is_file() {
            let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            files.push((format!("{id}{suffix}"), bytes));
        }
    }
    let names: Vec<String> = files.iter().map(|f| f.0.clone()).collect();
    let packaging = fmi_export::Packaging { fmi_version, platforms, reference_files: &names };
    let page = (entry.documentation)().replace("<!-- closed loop -->", CLOSED_LOOP_HTML);
    files.insert(0, ("index.html".into(), fmi_export::finish_page(&page, id, &packaging).into_bytes()));
    Ok(files)
}

/// What `build` made: the `.fmu` paths (FMI 2.0, then FMI 3.0), the platforms built, and each
/// skipped one with why.
pub struct Built {
    pub fmus: Vec<PathBuf>,
    pub platforms: Vec<Platform>,
    pub skipped: Vec<(Platform, String)>,
}

/// Builds the libraries of `platforms` (None: every available one, see
/// `available_platforms`) with cargo profile `profile` and packages every FMU into `out_dir`.
/// An explicitly asked platform whose toolchain is missing is an error, not a skip.
pub fn build(out_dir: &Path, platforms: Option<&[Platform]>, profile: &str) -> Result<Built, String> {
    let (platforms, skipped) = match platforms {
        None => available_platforms(),
        Some(p) => {
            let missing: Vec<_> = p.iter().filter(|&&p| cross_env(p).is_err()).collect();
            if !missing.is_empty() {
                install_cross_toolchains()?;
            }
            for &cross in missing {
                cross_env(cross).map_err(|e| format!("{}: {e}", cross.folder()))?;
            }
            (p.to_vec(), vec![])
        }
    };
    if platforms.is_empty() {
        return Err("no platform to build".into());
    }
    for &p in &platforms {
        build_libraries(p, profile)?;
    }
    let mut fmus = Vec::new();
    for version in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        for e in FMUS {
            let libs: Vec<_> = platforms.iter().map(|&p| (p, p.built_library(e.library, profile))).collect();
            fmus.push(package_version(e, version, &libs, &version.out_dir(out_dir))?);
        }
    }
    Ok(Built { fmus, platforms, skipped })
}

/// The command that installs every platform's cross toolchain (Debian packages, rustup targets).
pub const CROSS_SETUP: &str = "bash scripts/setup.sh --cross";

/// Runs [`CROSS_SETUP`]: an explicitly asked platform brings its toolchain along.
fn install_cross_toolchains() -> Result<(), String> {
    eprintln!("installing the cross toolchains: {CROSS_SETUP}");
    let status = Command::new("bash")
        .args(["scripts/setup.sh", "--cross"])
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("running {CROSS_SETUP}: {e}"))?;
    status.success().then_some(()).ok_or_else(|| format!("{CROSS_SETUP} failed ({status})"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platform_folders_and_library_names() {
        assert_eq!(Platform::parse("linux64").unwrap().folder(), "linux64");
        assert_eq!(Platform::parse("win64").unwrap().folder(), "win64");
        assert!(Platform::parse("win32").unwrap_err().contains("unknown platform"));
        assert_eq!(Platform::Linux64.packaged_name("Platform"), "Platform.so");
        assert_eq!(Platform::Linux64.folder_for(FmiVersion::Fmi3), Some("x86_64-linux"));
        assert_eq!(Platform::Win64.folder_for(FmiVersion::Fmi3), Some("x86_64-windows"));
        let arm = Platform::parse("aarch64-linux").unwrap();
        assert_eq!((arm.folder(), arm.folder_for(FmiVersion::Fmi2)), ("aarch64-linux", None));
        assert_eq!(arm.folder_for(FmiVersion::Fmi3), Some("aarch64-linux"));
        assert_eq!(arm.packaged_name("Platform"), "Platform.so");
        assert_eq!(
            arm.built_library("one_dof", "fmu"),
            target_dir().join("aarch64-unknown-linux-gnu/fmu/libone_dof.so")
        );
        assert_eq!(FmiVersion::Fmi3.out_dir(Path::new("out/fmus")), Path::new("out/fmus/fmi3"));
        assert_eq!(Platform::Win64.packaged_name("Platform"), "Platform.dll");
        let t = target_dir();
        assert_eq!(Platform::Linux64.built_library("one_dof", "fmu"), t.join("fmu/libone_dof.so"));
        assert_eq!(Platform::Linux64.built_library("one_dof", "dev"), t.join("debug/libone_dof.so"));
        assert_eq!(
            Platform::Win64.built_library("one_dof", "release"),
            t.join("x86_64-pc-windows-gnu/release/one_dof.dll")
        );
    }
}
