//! Loading and saving files by extension and content.

use super::*;

fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("searoom-scenario-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn files_load_and_save_by_extension_and_content() {
    let dir = scratch_dir("files");
    let s = rich();
    for name in ["a.json", "b.toml", "c.TOML", "d.JSON"] {
        let path = dir.join(name);
        save_scenario_file(&path, &s).unwrap();
        assert_eq!(load_scenario_file(&path).unwrap(), s, "{name}");
        assert_eq!(Scenario::from_path(&path).unwrap(), s);
    }
    assert!(
        std::fs::read_to_string(dir.join("b.toml"))
            .unwrap()
            .contains("time_limit = ")
    );
    // Without a known extension the text decides.
    std::fs::write(dir.join("e"), s.to_json_string()).unwrap();
    std::fs::write(dir.join("f.scenario"), s.to_toml_string().unwrap()).unwrap();
    std::fs::write(
        dir.join("g.txt"),
        format!("\u{feff}\n  {}", s.to_json_string()),
    )
    .unwrap();
    for name in ["e", "f.scenario", "g.txt"] {
        assert_eq!(load_scenario_file(dir.join(name)).unwrap(), s, "{name}");
    }
    assert_eq!(
        detect_format(Path::new("x"), " {"),
        FileFormat::ScenarioJson
    );
    assert_eq!(
        detect_format(Path::new("x"), "name = 1"),
        FileFormat::ScenarioToml
    );
    assert_eq!(
        detect_format(Path::new("x.toml"), "{"),
        FileFormat::ScenarioToml
    );
    // A TOML file named .json is read as JSON, and says so.
    std::fs::write(dir.join("h.json"), s.to_toml_string().unwrap()).unwrap();
    assert!(
        load_scenario_file(dir.join("h.json"))
            .unwrap_err()
            .reason
            .starts_with("JSON:")
    );

    let missing = load_scenario_file(dir.join("missing.json")).unwrap_err();
    assert!(missing.reason.starts_with("cannot read"), "{missing}");
    std::fs::write(dir.join("bin.json"), [0x7b, 0xff, 0xfe, 0x7d]).unwrap();
    assert!(
        load_scenario_file(dir.join("bin.json"))
            .unwrap_err()
            .reason
            .contains("not UTF-8")
    );
    let big = vec![b' '; MAX_FILE_BYTES as usize + 1];
    std::fs::write(dir.join("big.json"), big).unwrap();
    assert!(
        load_scenario_file(dir.join("big.json"))
            .unwrap_err()
            .reason
            .contains("larger than")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
