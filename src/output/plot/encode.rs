//! Encoding and writing: the PNG palette and encoder, and [`write`], which draws a figure into
//! both files, each written to a temporary file and renamed into place.

use super::PlotError;
use super::draw::{draw_figure, register, size};
use super::model::Figure;
use plotters::prelude::*;
use std::path::Path;

/// The largest change of any channel of any pixel [`encode_png`] allows itself to fit an image
/// into 256 colours, tried in this order (0: exact).
pub const PNG_TOLERANCES: [u8; 4] = [0, 4, 8, 12];

/// A palette of at most 256 colours for an RGB image (8 bits per channel) such that every
/// pixel's colour lies within `tolerance` of its palette colour in each channel, and each pixel's
/// palette index; None if no such palette is found. The colours are taken by decreasing pixel
/// count, each one joining the palette unless a colour already in it lies within the tolerance:
/// the colours of lines, marks, fills and text are the most frequent and stay exact, and what
/// moves are the blends at anti-aliased edges and under translucent bands. Each colour maps to
/// the palette colour nearest in its largest channel difference, then in squared distance.
pub fn palette_within(rgb: &[u8], tolerance: u8) -> Option<(Vec<[u8; 3]>, Vec<u8>)> {
    let mut counts: std::collections::HashMap<[u8; 3], u64> = std::collections::HashMap::new();
    for c in rgb.chunks_exact(3) {
        *counts.entry([c[0], c[1], c[2]]).or_default() += 1;
    }
    let mut colours: Vec<([u8; 3], u64)> = counts.into_iter().collect();
    // by count, then by colour: the same image gives the same palette
    colours.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let near = |a: &[u8; 3], b: &[u8; 3]| (0..3).all(|k| a[k].abs_diff(b[k]) <= tolerance);
    let mut palette: Vec<[u8; 3]> = Vec::new();
    for (c, _) in &colours {
        if !palette.iter().any(|p| near(c, p)) {
            if palette.len() == 256 {
                return None;
            }
            palette.push(*c);
        }
    }
    // the largest channel difference first (so that it stays within the tolerance), then the
    // squared distance
    let distance = |a: &[u8; 3], b: &[u8; 3]| -> (u8, u32) {
        (
            (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap_or(0),
            (0..3).map(|k| (a[k].abs_diff(b[k]) as u32).pow(2)).sum(),
        )
    };
    let index: std::collections::HashMap<[u8; 3], u8> = colours
        .iter()
        .map(|(c, _)| {
            let i = (0..palette.len())
                .min_by_key(|&i| distance(c, &palette[i]))
                .unwrap_or(0);
            (*c, i as u8)
        })
        .collect();
    let indices = rgb
        .chunks_exact(3)
        .map(|c| index[&[c[0], c[1], c[2]]])
        .collect();
    Some((palette, indices))
}

/// Encode an RGB image (8 bits per channel, rows top to bottom) as PNG with best zlib
/// compression: indexed (8 bits per pixel) with the palette of [`palette_within`] at the first
/// of [`PNG_TOLERANCES`] that fits 256 colours (exact when the image has at most 256; at most
/// 12/255 off in a channel otherwise, on blended pixels only), else RGB with the filter
/// chosen per row. The bitmap backend's own encoder (RGB, fast compression) wrote the figures
/// of `validation/figures` 3 to 8 times larger.
pub fn encode_png<W: std::io::Write>(
    out: W,
    (width, height): (u32, u32),
    rgb: &[u8],
) -> Result<(), String> {
    let indexed = PNG_TOLERANCES.iter().find_map(|&t| palette_within(rgb, t));
    let mut encoder = png::Encoder::new(out, width, height);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Best);
    match &indexed {
        Some((palette, _)) => {
            encoder.set_color(png::ColorType::Indexed);
            encoder.set_palette(palette.concat());
            encoder.set_filter(png::FilterType::NoFilter);
        }
        None => {
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_filter(png::FilterType::Paeth);
            encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        }
    }
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer
        .write_image_data(indexed.as_ref().map_or(rgb, |(_, i)| i))
        .map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())
}

/// Write `figure` as `DIR/NAME.png` and `DIR/NAME.svg`, each to a temporary file in `dir` renamed
/// into place when complete (a failure leaves neither a partial file nor the temporary one).
pub fn write(figure: &Figure, dir: &Path) -> Result<(), PlotError> {
    register();
    if figure.panels.is_empty() {
        return Err(PlotError::Data {
            name: figure.name.clone(),
            message: "no panels".into(),
        });
    }
    let size = size(figure);
    for ext in ["png", "svg"] {
        let target = dir.join(format!("{}.{ext}", figure.name));
        // the temporary name keeps the extension (hidden, and never taken for a figure)
        let tmp = dir.join(format!(
            ".{}.erasure-tmp-{}.{ext}",
            figure.name,
            std::process::id()
        ));
        let drawn = if ext == "png" {
            let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
            draw_figure(
                BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
                figure,
            )
            .and_then(|()| {
                let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
                encode_png(std::io::BufWriter::new(file), size, &rgb)
            })
        } else {
            draw_figure(SVGBackend::new(&tmp, size).into_drawing_area(), figure)
        };
        if let Err(message) = drawn {
            let _ = std::fs::remove_file(&tmp);
            return Err(PlotError::Draw {
                path: target.display().to_string(),
                message,
            });
        }
        std::fs::rename(&tmp, &target).map_err(|source| {
            let _ = std::fs::remove_file(&tmp);
            PlotError::Io {
                path: target.display().to_string(),
                source,
            }
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{PNG_TOLERANCES, encode_png, palette_within};

    /// An image of `n` colours: 240 frequent ones 20 apart in red and blue (1000 pixels each),
    /// and the rest rare (one pixel each), each 3 above a frequent one in green.
    fn image(n: usize) -> Vec<u8> {
        let frequent = |i: usize| [(i % 12 * 20) as u8, 100, (i / 12 * 12) as u8];
        let mut rgb = Vec::new();
        for i in 0..n.min(240) {
            for _ in 0..1000 {
                rgb.extend(frequent(i));
            }
        }
        for i in 240..n {
            let [r, g, b] = frequent(i - 240);
            rgb.extend([r, g + 3, b]);
        }
        rgb
    }

    fn decode(png_bytes: &[u8]) -> (png::ColorType, Vec<u8>) {
        let mut decoder = png::Decoder::new(png_bytes);
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().unwrap();
        let indexed = reader.info().color_type;
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (indexed, buf)
    }

    /// At most 256 colours: an exact indexed PNG. More: the frequent colours exact, every pixel
    /// within the tolerance used; an image no tolerance fits (4096 colours, 16 apart in each
    /// channel) is written as RGB, exactly.
    #[test]
    fn png_is_indexed_exact_or_within_the_tolerance() {
        let small = image(250);
        let (palette, indices) = palette_within(&small, 0).unwrap();
        assert_eq!(palette.len(), 250);
        let back: Vec<u8> = indices.iter().flat_map(|&i| palette[i as usize]).collect();
        assert_eq!(back, small);
        let mut out = Vec::new();
        encode_png(&mut out, (small.len() as u32 / 3, 1), &small).unwrap();
        assert_eq!(decode(&out), (png::ColorType::Indexed, small));

        let many = image(300);
        assert!(palette_within(&many, 0).is_none());
        let (palette, _) = palette_within(&many, PNG_TOLERANCES[1]).unwrap();
        assert_eq!(palette.len(), 240);
        let mut out = Vec::new();
        encode_png(&mut out, (many.len() as u32 / 3, 1), &many).unwrap();
        let (kind, back) = decode(&out);
        assert_eq!(kind, png::ColorType::Indexed);
        assert_eq!(back[..240_000 * 3], many[..240_000 * 3]);
        let worst = back.iter().zip(&many).map(|(a, b)| a.abs_diff(*b)).max();
        assert_eq!(worst, Some(3));

        let cube: Vec<u8> = (0..4096u32)
            .flat_map(|i| {
                [
                    (i % 16 * 16) as u8,
                    (i / 16 % 16 * 16) as u8,
                    (i / 256 * 16) as u8,
                ]
            })
            .collect();
        assert!(
            PNG_TOLERANCES
                .iter()
                .all(|&t| palette_within(&cube, t).is_none())
        );
        let mut out = Vec::new();
        encode_png(&mut out, (64, 64), &cube).unwrap();
        assert_eq!(decode(&out), (png::ColorType::Rgb, cube));
    }
}
