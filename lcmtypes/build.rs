//! Generates the Rust message types from `lcmtypes/*.lcm`.

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let generator = lcmgen::Generator::new().dir(dir);
    println!("cargo:rerun-if-changed={}", dir.display());
    for f in generator.files() {
        println!("cargo:rerun-if-changed={}", f.display());
    }
    let schema = generator.load().unwrap_or_else(|e| {
        // The file:line form lets editors jump to the schema error.
        eprintln!("error: {e}");
        std::process::exit(1);
    });
    let code = schema.emit_rust(&lcmgen::RustOptions::default());
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::write(out.join("lcmtypes.rs"), code).expect("writing generated types");
}
