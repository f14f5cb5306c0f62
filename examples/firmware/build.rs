//! Puts the memory map where the linker (cortex-m-rt's link.x) finds it: the STM32F4's, or
//! QEMU's mps2 boards' with feature `qemu`. Neither is called memory.x in this folder:
//! the linker runs here and would take that one first.

fn main() {
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    let map = if std::env::var_os("CARGO_FEATURE_QEMU").is_some() { "memory-qemu.x" } else { "memory-stm32f4.x" };
    if let Err(e) = std::fs::copy(map, out.join("memory.x")) {
        println!("cargo::error=cannot copy {map}: {e}");
    }
    println!("cargo::rustc-link-search={}", out.display());
    println!("cargo::rerun-if-changed=memory-stm32f4.x");
    println!("cargo::rerun-if-changed=memory-qemu.x");
}
