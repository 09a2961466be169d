//! Atomic file writes, for every file the tool writes (the `.fmu` packager, the results CSV,
//! the plot, the `.ssp`, the characterisation): the content goes to a temporary file in the
//! target's folder (`.<name>.<random>.part`), which is renamed onto the target when complete.
//! An interrupted or failed write never leaves a half-written target, and the temporary file
//! is removed if the write is abandoned.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A file being written; `commit` puts it in place, dropping it discards it.
pub struct AtomicFile {
    target: PathBuf,
    tmp: tempfile::NamedTempFile,
}

/// The folder a target is written in (the current one for a bare file name).
fn folder(target: &Path) -> &Path {
    target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

impl AtomicFile {
    /// Starts writing `target`: a temporary file beside it.
    pub fn create(target: &Path) -> io::Result<AtomicFile> {
        let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let tmp = tempfile::Builder::new().prefix(&format!(".{name}.")).suffix(".part").tempfile_in(folder(target))?;
        Ok(AtomicFile { target: target.to_path_buf(), tmp })
    }

    /// The target this file will become.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// A second handle on the temporary file (for writers that take ownership of a `File`).
    pub fn reopen(&self) -> io::Result<File> {
        self.tmp.reopen()
    }

    /// Flushes the content to disk, gives it the usual permissions (rw-r--r--; temporary files
    /// are created rw-------) and renames it onto the target. Only the rename can fail: a
    /// filesystem without fsync or permissions still gets the file.
    pub fn commit(self) -> io::Result<PathBuf> {
        let file = self.tmp.as_file();
        let _ = file.sync_all();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = file.set_permissions(std::fs::Permissions::from_mode(0o644));
        }
        self.tmp.persist(&self.target).map_err(|e| e.error)?;
        Ok(self.target)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.tmp.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.tmp.flush()
    }
}

/// Writes `bytes` to `target` atomically.
pub fn write(target: &Path, bytes: &[u8]) -> io::Result<PathBuf> {
    let mut file = AtomicFile::create(target)?;
    file.write_all(bytes)?;
    file.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn the_target_appears_only_when_committed_and_replaces_the_old_content() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.csv");
        std::fs::write(&target, "old").unwrap();
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"new content").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old", "visible before commit");
        assert_eq!(names(dir.path()).len(), 2, "the temporary file is in the target's folder");
        assert_eq!(f.commit().unwrap(), target);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new content");
        assert_eq!(names(dir.path()), ["a.csv"]);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(std::fs::metadata(&target).unwrap().permissions().mode() & 0o777, 0o644);
        }
    }

    #[test]
    fn an_abandoned_write_leaves_nothing_and_a_missing_folder_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("b.png");
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"half").unwrap();
        drop(f);
        assert!(names(dir.path()).is_empty());
        assert!(write(&dir.path().join("no/such/folder/c.txt"), b"x").is_err());
        write(&target, b"whole").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
    }
}
