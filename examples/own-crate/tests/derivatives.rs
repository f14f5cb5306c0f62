//! Every generated function of every model in models/ against finite differences: one test
//! per model and check, written by the builder. A model file added later is covered too.

include!(concat!(env!("OUT_DIR"), "/nmm_tests.rs"));
