//! Every file in tests/bad_models/ is refused with the exact message next to it
//! (`<name>.expected`), as the build would print it for a file `models/bad.json`.

#[test]
fn every_bad_model_gives_its_expected_message() {
    let mut checked = 0;
    for path in nmm_codegen::write::model_files(std::path::Path::new("tests/bad_models")).unwrap() {
        let text = std::fs::read_to_string(&path).unwrap();
        let expected = std::fs::read_to_string(path.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{} has no .expected file", path.display()));
        let err =
            nmm_codegen::generate("models/bad.json", &text).expect_err(&format!("{} was accepted", path.display()));
        assert_eq!(err.to_string(), expected.trim_end(), "{}", path.display());
        checked += 1;
    }
    assert!(checked >= 16, "only {checked} bad models found");
}

/// Every model in tests/bad_urdf/ names a URDF beside it that is refused with the exact
/// message in `<name>.expected`: the URDF file and line, the element and the problem.
#[test]
fn every_bad_urdf_gives_its_expected_message() {
    let mut checked = 0;
    for path in nmm_codegen::write::model_files(std::path::Path::new("tests/bad_urdf")).unwrap() {
        let text = std::fs::read_to_string(&path).unwrap();
        let expected = std::fs::read_to_string(path.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{} has no .expected file", path.display()));
        let file = path.display().to_string();
        let err = nmm_codegen::generate(&file, &text).expect_err(&format!("{file} was accepted"));
        assert_eq!(err.to_string(), expected.trim_end(), "{file}");
        checked += 1;
    }
    assert!(checked >= 15, "only {checked} bad URDF models found");
}
