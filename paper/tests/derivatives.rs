//! Every generated function of every model of this crate against central finite differences,
//! as nmm's own `tests/derivatives.rs` checks the others: the tests file the builder writes.

include!(concat!(env!("OUT_DIR"), "/nmm_tests.rs"));
