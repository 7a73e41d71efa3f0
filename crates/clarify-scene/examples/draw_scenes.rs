//! Writes the SVG drawing of each named scene into a folder.
//!
//! `cargo run --release -p clarify-scene --example draw_scenes -- OUT_DIR panda:3 school …`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().ok_or("usage: draw_scenes OUT_DIR SCENE…")?);
    std::fs::create_dir_all(&dir)?;
    for name in args {
        let scene = clarify_scene::load(&name)?;
        let path = dir.join(format!("{}.svg", name.replace([':', '/'], "_")));
        std::fs::write(&path, clarify_scene::draw::svg(&scene))?;
        println!("{}", path.display());
    }
    Ok(())
}
