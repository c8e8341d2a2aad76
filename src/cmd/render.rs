//! `graspdb render`: a headless software-rendered PNG of the same selection as `export` —
//! one picture, or with `--top N` a grid of the best N grasps (or placements) with rank, Ds
//! and ε under each tile, like the paper's Fig. 6.

use crate::selection::Selection;
use anyhow::{bail, Context};
use graspdb_builder::scene::font::{draw_text, text_height};
use graspdb_builder::scene::grid::{render_grid, GridOptions, Tile};
use graspdb_builder::scene::raster::{render, Camera, RenderOptions, View};
use graspdb_builder::scene::SceneError;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub selection: Selection,
    /// Picture size in pixels, WxH (default 800x800; with --top, 320 wide per column).
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Viewing direction for a z-up object frame: iso, front, side or top.
    #[arg(long, default_value = "iso", value_parser = parse_view)]
    pub view: View,
    /// Parallel projection instead of a 30° perspective camera.
    #[arg(long)]
    pub orthographic: bool,
    /// Supersampling factor per axis for anti-aliasing (1 = off).
    // At least 1: 0 was taken as 1 without a word.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..))]
    pub supersample: u32,
    /// Output PNG file.
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_view(s: &str) -> Result<View, String> {
    s.parse::<View>().map_err(|e: SceneError| e.to_string())
}

/// Parses `WxH` (also `W×H` or `W,H`).
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X', '×', ','])
        .ok_or_else(|| format!("{s:?}: expected WxH, e.g. 800x600"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("{s:?}: {v:?} is not a positive whole number of pixels"))
    };
    Ok((parse(w)?, parse(h)?))
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let is_png = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        bail!("--out {}: render writes a .png file", args.out.display());
    }
    let selected = args.selection.select()?;
    let scenes = selected.scenes();
    let perspective = !args.orthographic;
    let image = if args.selection.top.is_some() {
        let (cols, rows) = graspdb_builder::scene::grid::layout(scenes.len(), None);
        let (width, height) = args.size.unwrap_or((320 * cols, 340 * rows));
        let tiles: Vec<Tile> = scenes
            .into_iter()
            .map(|(scene, caption)| Tile { scene, caption })
            .collect();
        render_grid(
            &tiles,
            &GridOptions {
                render: RenderOptions {
                    width,
                    height,
                    supersample: args.supersample,
                    ..RenderOptions::default()
                },
                view: args.view,
                perspective,
                columns: None,
            },
        )?
    } else {
        let (width, height) = args.size.unwrap_or((800, 800));
        let (scene, caption) = scenes.into_iter().next().context("nothing to render")?;
        let bounds = scene.bounds().ok_or(SceneError::Empty)?;
        let camera = Camera::fit(
            bounds,
            args.view,
            perspective,
            f64::from(width) / f64::from(height),
        );
        let mut image = render(
            &scene,
            &camera,
            &RenderOptions {
                width,
                height,
                supersample: args.supersample,
                ..RenderOptions::default()
            },
        )?;
        let scale = (height / 300).clamp(1, 3);
        for (l, line) in caption.iter().enumerate() {
            let y = 4 * i64::from(scale) + l as i64 * i64::from(text_height(scale) + 3 * scale);
            draw_text(
                &mut image,
                4 * i64::from(scale),
                y,
                line,
                scale,
                [30, 30, 30, 255],
            );
        }
        image
    };
    let png = image.encode_png()?;
    crate::out::write_file(&args.out, |w| w.write_all(&png))
        .with_context(|| format!("could not write {}", args.out.display()))?;
    eprintln!(
        "wrote {} ({}x{}): {}{}",
        args.out.display(),
        image.width,
        image.height,
        selected.object_name,
        match (selected.shown.len(), selected.shown.first()) {
            (0, _) => String::new(),
            (n, Some(s)) if s.epsilon.is_none() => format!(", {n} placements shown"),
            (n, _) => format!(", {n} grasps shown"),
        }
    );
    Ok(ExitCode::SUCCESS)
}
