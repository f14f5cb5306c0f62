// Included by nmm's build.rs and by nmm-robots' build.rs: which model files of `models/` each
// crate generates, and the trigonometry of both.

/// The model files of `models/` (by file stem) that nmm-robots generates and compiles: the
/// real robots' arms, whose generated functions are the largest (two thirds of nmm's release
/// build). nmm's build script generates every other file of `models/`, a new one included, so
/// that editing those recompiles nmm alone.
const ROBOT_MODELS: &[&str] = &["car_ur_pose", "justin_7dof", "panda_car", "tiago_diffdrive", "ur5_justin"];

/// The trigonometry of the built-in models: NMM_TRIG=inline|std|libm (a user's crate picks
/// with `Builder::trig`; the firmware example compares them). `None` after printing the
/// build error for any other value.
fn trig_from_env() -> Option<nmm_codegen::Trig> {
    println!("cargo::rerun-if-env-changed=NMM_TRIG");
    match std::env::var("NMM_TRIG").as_deref() {
        Err(_) | Ok("inline") => Some(nmm_codegen::Trig::Inline),
        Ok("std") => Some(nmm_codegen::Trig::Std),
        Ok("libm") => Some(nmm_codegen::Trig::Libm),
        Ok(other) => {
            println!("cargo::error=NMM_TRIG={other}: expected inline, std or libm");
            None
        }
    }
}
