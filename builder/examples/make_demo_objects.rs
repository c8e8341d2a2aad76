//! Writes the procedural demo objects to `data/objects/` (or the folder given as the first
//! argument): `cargo run -p graspdb-builder --example make_demo_objects`.

use std::path::PathBuf;

use graspdb_builder::mesh::demo_objects::demo_files;

fn main() -> std::io::Result<()> {
    let dir = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/objects"));
    std::fs::create_dir_all(&dir)?;
    for (name, bytes) in demo_files() {
        let path = dir.join(name);
        std::fs::write(&path, &bytes)?;
        println!("{} ({} bytes)", path.display(), bytes.len());
    }
    Ok(())
}
