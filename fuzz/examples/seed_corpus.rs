//! Writes the seed corpora to `corpus/<target>/` (run from `fuzz/`:
//! `cargo run --example seed_corpus`).

use std::path::Path;

fn main() -> std::io::Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus");
    for (target, inputs) in [
        ("decode_any", selfother_fuzz::seeds::decode_any()),
        ("decode_typed", selfother_fuzz::seeds::decode_typed()),
        ("eventlog_read", selfother_fuzz::seeds::eventlog_read()),
    ] {
        let dir = root.join(target);
        std::fs::create_dir_all(&dir)?;
        for (i, input) in inputs.iter().enumerate() {
            std::fs::write(dir.join(format!("seed-{i:04}")), input)?;
        }
        println!("{}: {} seeds", dir.display(), inputs.len());
    }
    Ok(())
}
