//! The AVX copies of the laws' steps and of the trigonometric kernels, and the fused f32
//! kernel (`nmm_runtime::isa`), against the baseline code: every scenario in `scenarios/`, run
//! with AVX and FMA, without both, and in f32 also with AVX but not FMA, writes the same log,
//! bit for bit. (Its own test binary: it switches AVX and FMA off for the whole process.)

use nmm::registry::Scalar;
use nmm::runtime::isa;

/// Every row of every scenario's log (the first `SECONDS` of it), or its error.
fn logs(scalar: Scalar) -> Vec<(String, Result<Vec<u64>, String>)> {
    const SECONDS: f64 = 3.0;
    let mut files: Vec<_> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    assert!(files.len() >= 40, "only {} scenarios", files.len());
    files
        .iter()
        .map(|file| {
            let mut run = nmm::load::scenario_file(file).unwrap();
            run.scenario.duration = run.scenario.duration.min(SECONDS);
            let log = nmm::sim::run(run.model.get(), &run.scenario, scalar)
                .map(|log| log.rows.iter().flatten().map(|x| x.to_bits()).collect());
            (file.display().to_string(), log)
        })
        .collect()
}

#[test]
fn the_avx_copies_give_the_bits_of_the_baseline_code() {
    if !isa::avx() {
        eprintln!("this processor has no AVX: there is only the baseline code to run");
        return;
    }
    let with_fma = isa::fma();
    for scalar in [Scalar::F64, Scalar::F32] {
        isa::set_avx(true);
        let with = logs(scalar);
        isa::set_avx(false);
        assert!(!isa::avx());
        let without = logs(scalar);
        for ((file, a), (_, b)) in with.iter().zip(&without) {
            assert!(a.as_ref().is_ok_and(|rows| rows.len() > 100), "{file} ({scalar:?}): {a:?}");
            assert!(a == b, "{file} ({scalar:?}): the AVX copies and the baseline code differ");
        }
        if scalar == Scalar::F32 && with_fma {
            isa::set_avx(true);
            isa::set_fma(false);
            assert!(isa::avx() && !isa::fma());
            for ((file, a), (_, b)) in logs(scalar).iter().zip(&with) {
                assert!(a == b, "{file} (f32): the fused kernel and the unfused one differ");
            }
            isa::set_fma(true);
        }
    }
    isa::set_avx(true);
}
