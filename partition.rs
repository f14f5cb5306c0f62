// Included by the build scripts of nmm and of the crates that compile models apart
// (nmm-paper, nmm-catalog, nmm-robots): which model files of `models/` each crate generates,
// the trigonometry of all of them, and the build script the crates apart share.
//
// A model edit recompiles the crate that holds the model's generated code and every crate
// above it, nmm's lib included, and the registry instantiates every function of every model
// it compiles in f64 and f32, with the simulator and its laws: an edit costs about as much as
// the models of its crate. So the built-in models are compiled apart, a few per crate, below
// nmm's lib, which generates only the files no list names (a new one, until it is listed).

/// The model files of `models/` (by file stem) that nmm-paper generates and compiles: the
/// paper's case study and its variants.
#[allow(dead_code)] // Each crate apart reads its own list.
const PAPER_MODELS: &[&str] = &["car_2r", "car_2r_custom", "car_2r_pose", "car_2r_rear"];

/// The model files that nmm-catalog generates and compiles: the other bases (CyCab, the
/// differential drive, the Justin-like base, the wheel lists: swerve, castors, mecanum) and
/// the longer and spatial arms on the car.
#[allow(dead_code)]
const CATALOG_MODELS: &[&str] = &[
    "ackermann_2r",
    "car_12r",
    "car_3r_spatial",
    "cycab_3r",
    "diffdrive_2r",
    "diffdrive_castors_2r",
    "justin_steer1_2r",
    "mecanum_2r",
    "swerve_2r",
];

/// The model files that nmm-robots generates and compiles: the real robots' arms, whose
/// generated functions are the largest.
#[allow(dead_code)]
const ROBOT_MODELS: &[&str] = &["ackermann_ur5", "car_ur_pose", "justin_7dof", "panda_car", "tiago_diffdrive", "ur5_justin"];

/// Every list above: nmm's build script generates the files none of them names.
#[allow(dead_code)]
const APART: &[&[&str]] = &[PAPER_MODELS, CATALOG_MODELS, ROBOT_MODELS];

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

/// The build script of a crate that compiles `models` apart: their modules, registry entries
/// and one derivative-check test per model and check into OUT_DIR.
#[allow(dead_code)] // nmm's own build script reads the lists only.
fn generate_apart(models: &[&str]) {
    let Some(trig) = trig_from_env() else { return };
    let package = env!("CARGO_PKG_NAME");
    println!("cargo::rerun-if-changed=../partition.rs");
    // The files are named from the workspace root, as nmm names its own: an entry's `file` is
    // where nmm's command line and tests open the model file.
    let Some(root) = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent() else {
        println!("cargo::error={package} must be inside nmm's workspace, next to models/");
        return;
    };
    if let Err(e) = std::env::set_current_dir(root) {
        println!("cargo::error=cannot enter {}: {e}", root.display());
        return;
    }
    let mut builder = nmm_codegen::Builder::new()
        .registry("crate::models")
        .nmm_path("::nmm_tools")
        .derivative_tests_from_registry(&format!("{}::models::REGISTRY", package.replace('-', "_")))
        .trig(trig);
    for name in models {
        builder = builder.model(format!("models/{name}.json"));
    }
    match builder.generate() {
        Ok(out) => {
            // Printed from the package's folder, where cargo reads them.
            for path in &out.watched {
                println!("cargo::rerun-if-changed={}", root.join(path).display());
            }
            for w in &out.warnings {
                println!("cargo::warning={w}");
            }
            for (g, file) in &out.models {
                if !file.ends_with(&format!("/{}.json", g.name)) {
                    println!(
                        "cargo::error={file}: name: `{}` must be the file's name, as nmm's registry lists it",
                        g.name
                    );
                }
            }
        }
        Err(e) => println!("cargo::error={e}"),
    }
}
