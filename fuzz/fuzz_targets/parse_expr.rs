//! Any byte string as an expression: the parser returns a node or a located error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nmm_codegen::expr::parse::parse;
use nmm_codegen::expr::{Graph, SymKind};

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else { return };
    let mut g = Graph::new();
    let x = g.declare("x", SymKind::Config(0));
    let resolve = |n: &str| (n == "x").then_some(x);
    if let Err(e) = parse(src, &mut g, &resolve) {
        assert!(e.column >= 1 && e.column <= src.chars().count() + 1);
    }
});
