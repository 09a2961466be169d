//! `fmuResourceLocation`, the URI fmi2Instantiate is given, as a folder.

use std::path::PathBuf;

/// `fmuResourceLocation` as a folder: a `file:` URI (any form the `url` crate reads, with
/// percent-encoding) or, leniently, a plain absolute path.
pub fn resource_dir(location: &str) -> Result<PathBuf, String> {
    // A plain path first: on Windows `C:\...` would parse as a URI of scheme "c".
    if std::path::Path::new(location).is_absolute() {
        return Ok(PathBuf::from(location));
    }
    match url::Url::parse(location) {
        Ok(u) if u.scheme() == "file" => {
            u.to_file_path().map_err(|_| format!("fmuResourceLocation {location:?} is not a local file URI"))
        }
        Ok(u) => Err(format!("fmuResourceLocation {location:?} has scheme {:?}, expected file", u.scheme())),
        Err(e) => Err(format!("fmuResourceLocation {location:?} is not a URI: {e}")),
    }
}

#[cfg(test)]
mod tests {
    use super::resource_dir;
    use std::path::Path;

    #[test]
    fn resource_locations_in_every_common_form() {
        assert_eq!(resource_dir("file:///tmp/fmu/resources").unwrap(), Path::new("/tmp/fmu/resources"));
        assert_eq!(resource_dir("file:/tmp/fmu/resources").unwrap(), Path::new("/tmp/fmu/resources"));
        assert_eq!(resource_dir("file:///tmp/my%20fmu/resources").unwrap(), Path::new("/tmp/my fmu/resources"));
        assert_eq!(resource_dir("file:///tmp/my fmu/resources").unwrap(), Path::new("/tmp/my fmu/resources"));
        assert_eq!(resource_dir("file://localhost/tmp/r").unwrap(), Path::new("/tmp/r"));
        assert_eq!(resource_dir("/tmp/plain path").unwrap(), Path::new("/tmp/plain path"));
    }

    #[test]
    fn other_schemes_and_garbage_are_refused_with_a_reason() {
        assert!(resource_dir("http://example.org/r").unwrap_err().contains("scheme"));
        assert!(resource_dir("not a uri").unwrap_err().contains("not a URI"));
    }
}
