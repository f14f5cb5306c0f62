// The dimensions (μ_m μ_φ μ_p σ_t) the interpreter's simulation is instantiated for, with
// ν_p = 3: arms of 1–4 joints with σ_t = 2 or 3 on every base kind, and those of nmm's
// built-in models (tests/interpreter.rs runs every built-in model through the interpreter, so
// a new model of other dimensions fails there until they are added here). Each entry is one
// fixed-size instantiation of the simulator; they live in this crate, not in the one holding
// the generated models, so that editing a model file does not compile them again.
collect!((1 0 2 2) (1 0 2 3) (1 1 1 2) (1 1 1 3) (1 1 2 2) (1 1 2 3) (1 2 1 2) (1 2 1 3) (2 0 2 2) (2 0 2 3) (2 1 1 2) (2 1 1 3) (2 1 2 2) (2 1 2 3) (2 2 1 2) (2 2 1 3) (3 0 2 2) (3 0 2 3) (3 1 1 2) (3 1 1 3) (3 1 2 2) (3 1 2 3) (3 2 1 2) (3 2 1 3) (4 0 2 2) (4 0 2 3) (4 1 1 2) (4 1 1 3) (4 1 2 2) (4 1 2 3) (4 2 1 2) (4 2 1 3) (6 1 1 6) (6 2 1 6) (7 1 1 6) (7 2 1 3) (8 0 2 6) (12 1 1 2))
