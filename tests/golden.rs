//! The generated module of car_2r is checked in, so a generator change shows in review as a
//! change to real code. Refresh it with:
//!
//!     cargo run -- codegen car_2r > tests/golden/car_2r.rs

#[test]
fn car_2r_module_matches_the_checked_in_golden_file() {
    let golden = include_str!("golden/car_2r.rs");
    let built = nmm::registry::find("car_2r")
        .expect("car_2r is generated")
        .generated
        .expect("the registry includes the source");
    assert!(
        built == golden,
        "tests/golden/car_2r.rs is stale; refresh it with `cargo run -- codegen car_2r > tests/golden/car_2r.rs`"
    );
}

#[test]
fn generation_is_deterministic() {
    let text = std::fs::read_to_string("models/car_2r.json").unwrap();
    let a = nmm_codegen::generate("models/car_2r.json", &text).unwrap();
    let b = nmm_codegen::generate("models/car_2r.json", &text).unwrap();
    assert_eq!(a.code, b.code);
    assert_eq!(a.code, include_str!("golden/car_2r.rs"));
}
