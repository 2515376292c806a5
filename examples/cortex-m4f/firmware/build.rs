//! Puts memory.x where cortex-m-rt's link.x finds it; with the `casadi` feature, links the
//! static library `GLIMIT_CASADI_LIB` names (bench/casadi/m4f.sh builds it).
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::write(out.join("memory.x"), include_bytes!("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    if env::var_os("CARGO_FEATURE_CASADI").is_some() {
        println!("cargo:rerun-if-env-changed=GLIMIT_CASADI_LIB");
        let lib = PathBuf::from(env::var_os("GLIMIT_CASADI_LIB").expect(
            "the casadi feature needs GLIMIT_CASADI_LIB: the path of a static library \
             lib<name>.a holding CasADi's w1 (bench/casadi/m4f.sh builds it)",
        ));
        println!("cargo:rerun-if-changed={}", lib.display());
        let name = lib.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        let stem = name
            .strip_prefix("lib")
            .and_then(|n| n.strip_suffix(".a"))
            .expect("GLIMIT_CASADI_LIB must name a file lib<name>.a");
        println!(
            "cargo:rustc-link-search=native={}",
            lib.parent().unwrap().display()
        );
        println!("cargo:rustc-link-lib=static={stem}");
    }
}
