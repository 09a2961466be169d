//! The lists of FMUs outside the registry come from it: the README's table, and the JSON that
//! tests/python/conftest.py reads.

use microrobot::registry;

#[test]
fn readme_lists_every_fmu() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let table = registry::markdown_table();
    assert!(
        readme.contains(&table),
        "README.md's table of FMUs is not `cargo microrobot list-fmus --markdown`; replace it with:\n{table}"
    );
    assert_eq!(table.lines().count(), 2 + registry::FMUS.len());
}

#[test]
fn json_names_every_fmu_in_order() {
    let list: Vec<serde_json::Value> = serde_json::from_str(&registry::json()).unwrap();
    let ids: Vec<&str> = list.iter().map(|f| f["model_identifier"].as_str().unwrap()).collect();
    let expected: Vec<&str> = registry::FMUS.iter().map(|e| (e.model_identifier)()).collect();
    assert_eq!(ids, expected);
    assert!(ids.contains(&"Platform") && ids.len() >= 6, "{ids:?}");
    for f in &list {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(f["crate_dir"].as_str().unwrap());
        assert!(dir.join("Cargo.toml").is_file(), "{dir:?}");
    }
}
