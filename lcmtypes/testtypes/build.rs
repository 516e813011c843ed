//! Generates the test types; selfother's own types come from the lcmtypes crate.

fn main() {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let generator = lcmgen::Generator::new().dir(here.join("..")).dir(here);
    for f in generator.files() {
        println!("cargo:rerun-if-changed={}", f.display());
    }
    let schema = generator.load().unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1);
    });
    let opts = lcmgen::RustOptions::default().extern_package("selfother", "::lcmtypes::selfother");
    let code = schema.emit_rust(&opts);
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::write(out.join("lcmtypes_test.rs"), code).expect("writing generated types");
}
