//! A grid of rendered tiles with a caption under each, like the paper's Fig. 6 (the top
//! placements of a hand on an object): `graspdb render --top N`.
//!
//! The picture is split into `columns × rows` equal tiles (columns = ⌈√N⌉ unless given);
//! each tile renders its own scene with a camera fitted to that scene's bounds from the same
//! view, and writes its caption lines (e.g. `#1  Ds 0.0123`, `ε 0.041`) centred in a strip
//! under the picture, shrinking the text scale until the longest line fits.

use super::font::{draw_text, text_height, text_width};
use super::raster::{check_size, render, Camera, Image, RenderOptions, View};
use super::{Scene, SceneError};

/// One tile: a scene and the lines written under it.
#[derive(Debug, Clone)]
pub struct Tile {
    pub scene: Scene,
    pub caption: Vec<String>,
}

/// Layout of a grid picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridOptions {
    /// Whole picture size, background, lighting and supersampling.
    pub render: RenderOptions,
    pub view: View,
    pub perspective: bool,
    /// Columns, or `None` for ⌈√N⌉.
    pub columns: Option<u32>,
}

/// Number of columns and rows for `n` tiles.
pub fn layout(n: usize, columns: Option<u32>) -> (u32, u32) {
    let n = n.max(1) as u32;
    let cols = columns
        .filter(|&c| c > 0)
        .unwrap_or_else(|| (f64::from(n).sqrt().ceil()) as u32)
        .min(n);
    (cols, n.div_ceil(cols))
}

/// Renders `tiles` into one picture of `options.render.width × height`.
pub fn render_grid(tiles: &[Tile], options: &GridOptions) -> Result<Image, SceneError> {
    if tiles.is_empty() {
        return Err(SceneError::Empty);
    }
    let (w, h) = (options.render.width, options.render.height);
    check_size(w, h, options.render.supersample)?;
    let (cols, rows) = layout(tiles.len(), options.columns);
    let (tw, th) = (w / cols, h / rows);
    let max_lines = tiles.iter().map(|t| t.caption.len()).max().unwrap_or(0) as u32;
    // Caption strip: a fifth of the tile at most, text scale 1–3.
    let scale = (th / 5 / (max_lines.max(1) * 10)).clamp(1, 3);
    let line = text_height(scale) + 3 * scale;
    let strip = if max_lines == 0 {
        0
    } else {
        max_lines * line + 2 * scale
    };
    if tw < 8 || th <= strip + 8 {
        return Err(SceneError::InvalidImageSize {
            width: w,
            height: h,
            reason: format!("too small for {} tiles in {cols}×{rows}", tiles.len()),
        });
    }
    let mut image = Image::filled(w, h, options.render.background);
    let ink = [30, 30, 30, 255];
    for (k, tile) in tiles.iter().enumerate() {
        let (col, row) = (k as u32 % cols, k as u32 / cols);
        let (x0, y0) = (i64::from(col * tw), i64::from(row * th));
        let pic_h = th - strip;
        let bounds = tile.scene.bounds().ok_or(SceneError::Empty)?;
        let camera = Camera::fit(
            bounds,
            options.view,
            options.perspective,
            f64::from(tw) / f64::from(pic_h),
        );
        let sub = RenderOptions {
            width: tw,
            height: pic_h,
            ..options.render
        };
        let picture = render(&tile.scene, &camera, &sub)?;
        image.blit(&picture, x0, y0);
        // One text size per tile: the largest (up to `scale`) at which every line fits, so
        // the lines of a caption do not come out in different sizes.
        let mut s = scale;
        while s > 1 && tile.caption.iter().any(|t| text_width(t, s) > tw) {
            s -= 1;
        }
        for (l, text) in tile.caption.iter().enumerate() {
            let tx = x0 + (i64::from(tw) - i64::from(text_width(text, s))) / 2;
            let ty = y0 + i64::from(pic_h + scale + l as u32 * line);
            draw_text(&mut image, tx.max(x0), ty, text, s, ink);
        }
        // A thin frame separates the tiles.
        let frame = [200, 200, 200, 255];
        for i in 0..i64::from(tw) {
            image.set(x0 + i, y0, frame);
            image.set(x0 + i, y0 + i64::from(th) - 1, frame);
        }
        for j in 0..i64::from(th) {
            image.set(x0, y0 + j, frame);
            image.set(x0 + i64::from(tw) - 1, y0 + j, frame);
        }
    }
    Ok(image)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_is_near_square_and_holds_every_tile() {
        assert_eq!(layout(1, None), (1, 1));
        assert_eq!(layout(10, None), (4, 3));
        assert_eq!(layout(9, None), (3, 3));
        assert_eq!(layout(5, Some(5)), (5, 1));
        assert_eq!(layout(3, Some(10)), (3, 1));
        for n in 1..40 {
            let (c, r) = layout(n, None);
            assert!((c * r) as usize >= n && ((c * (r - 1)) as usize) < n);
        }
    }
}
