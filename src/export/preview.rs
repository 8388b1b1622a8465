//! `preview.gif`: every sequence's frames as one animated GIF at the sequence's frame rate, so that a
//! user sees the glare move without other tools.
//!
//! Made at the end of a run from the frame PNGs in the output folder (the tone-mapped frames of `render`,
//! `apply` and `demo`; the PSFs' log previews of `psf`), so a resumed run's kept frames are in it too.
//! Frames wider than [`PREVIEW_MAX_WIDTH`] are box-filtered down by the smallest integer factor that fits.
//! GIF delays are whole centiseconds: each frame shows for round(100/fps) cs (4 cs at 24 fps, so the
//! preview plays at 25 fps), at least 2 cs (browsers slow shorter delays down). A sequence of more than
//! [`PREVIEW_MAX_FRAMES`] frames, or faster than 50 fps, is shown every k-th frame with k times the
//! delay, so the preview keeps the run's timing. Colours are quantised per frame by the gif crate's
//! NeuQuant (deterministic: the same frames give the same bytes), frames in parallel.

use std::path::{Path, PathBuf};

use image::RgbaImage;
use rayon::prelude::*;

use crate::error::Error;
use crate::export::contact::thumbnail;
use crate::export::files::FrameFiles;
use crate::io::atomic::write_atomic;

/// The widest preview frame, pixels.
pub const PREVIEW_MAX_WIDTH: usize = 640;

/// The colour quantiser's speed (1 best and slowest … 30 fastest): 10 encodes a 480 × 270 frame in
/// about 10 ms here.
const PREVIEW_SPEED: i32 = 10;

/// Frames quantised at a time (in parallel), bounding the memory of a long preview.
const PREVIEW_CHUNK: usize = 16;

/// The most frames a preview holds.
pub const PREVIEW_MAX_FRAMES: u64 = 240;

/// Every k-th frame and its delay in centiseconds for a run of `frames` frames at `fps`.
pub fn preview_step(frames: u64, fps: f64) -> (u64, u32) {
    let by_count = frames.div_ceil(PREVIEW_MAX_FRAMES).max(1);
    let by_rate = (fps / 50.0).ceil().max(1.0) as u64;
    let step = by_count.max(by_rate);
    let cs = (100.0 * step as f64 / fps).round().max(2.0) as u32;
    (step, cs)
}

/// Writes `preview.gif` in the files' folder from the PNGs of frames `start..end` that are present,
/// every k-th (see [`preview_step`]); returns its path, or None when no frame PNG is there.
pub fn write_preview(
    files: &FrameFiles,
    (start, end): (u64, u64),
    fps: f64,
) -> Result<Option<PathBuf>, Error> {
    let path = files.out().join("preview.gif");
    let (step, cs) = preview_step(end.saturating_sub(start), fps);
    let pngs: Vec<PathBuf> = (start..end)
        .step_by(step as usize)
        .map(|k| files.of(k).png)
        .filter(|p| p.is_file())
        .collect();
    if pngs.is_empty() {
        return Ok(None);
    }
    let fail = |message: String| Error::Encode {
        path: path.clone(),
        message,
    };
    let mut bytes = Vec::new();
    {
        // The gif crate's encoder as the image crate drives it (the same bytes), with each chunk's frames
        // quantised in parallel: a frame's palette depends on that frame alone.
        let mut sink = Some(&mut bytes);
        let mut encoder: Option<gif::Encoder<&mut Vec<u8>>> = None;
        for chunk in pngs.chunks(PREVIEW_CHUNK) {
            let quantised: Vec<Result<gif::Frame<'static>, String>> = chunk
                .par_iter()
                .map(|png| {
                    let frame = preview_frame(png)?;
                    let (w, h) = (frame.width() as u16, frame.height() as u16);
                    let mut g = quantise(w, h, frame.into_raw());
                    g.delay = cs.min(u32::from(u16::MAX)) as u16;
                    g.dispose = gif::DisposalMethod::Background;
                    Ok(g)
                })
                .collect();
            for frame in quantised {
                let frame = frame.map_err(&fail)?;
                if let Some(sink) = sink.take() {
                    let mut e = gif::Encoder::new(sink, frame.width, frame.height, &[])
                        .map_err(|e| fail(e.to_string()))?;
                    e.set_repeat(gif::Repeat::Infinite)
                        .map_err(|e| fail(e.to_string()))?;
                    encoder = Some(e);
                }
                if let Some(e) = encoder.as_mut() {
                    e.write_frame(&frame).map_err(|e| fail(e.to_string()))?;
                }
            }
        }
    }
    write_atomic(&path, &bytes)?;
    Ok(Some(path))
}

/// `gif::Frame::from_rgba_speed` for opaque frames, with the same bytes: up to 256 colours exactly, else
/// NeuQuant at [`PREVIEW_SPEED`], each distinct colour looked up in its network once (a PSF preview is
/// mostly black; the gif crate searches the network for every pixel).
fn quantise(w: u16, h: u16, mut rgba: Vec<u8>) -> gif::Frame<'static> {
    let mut colours = std::collections::HashSet::new();
    let many = rgba.chunks_exact(4).any(|p| {
        colours.insert([p[0], p[1], p[2]]);
        colours.len() > 256
    });
    if !many {
        return gif::Frame::from_rgba_speed(w, h, &mut rgba, PREVIEW_SPEED);
    }
    let network = color_quant::NeuQuant::new(PREVIEW_SPEED, 256, &rgba);
    let mut index = std::collections::HashMap::new();
    let buffer: Vec<u8> = rgba
        .chunks_exact(4)
        .map(|p| {
            *index
                .entry([p[0], p[1], p[2]])
                .or_insert_with(|| network.index_of(p) as u8)
        })
        .collect();
    gif::Frame {
        width: w,
        height: h,
        buffer: std::borrow::Cow::Owned(buffer),
        palette: Some(network.color_map_rgb()),
        ..gif::Frame::default()
    }
}

/// One frame PNG, downscaled to at most [`PREVIEW_MAX_WIDTH`] wide, as RGBA.
fn preview_frame(png: &Path) -> Result<RgbaImage, String> {
    let rgb = image::open(png)
        .map_err(|e| format!("{}: {e}", png.display()))?
        .into_rgb8();
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let f = w.div_ceil(PREVIEW_MAX_WIDTH).max(1);
    let small = if f > 1 {
        thumbnail(rgb.as_raw(), w, h, f)
    } else {
        rgb.into_raw()
    };
    let (tw, th) = ((w / f).max(1), (h / f).max(1));
    let rgba: Vec<u8> = small
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    RgbaImage::from_raw(tw as u32, th as u32, rgba).ok_or_else(|| "preview size".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_preview_keeps_the_runs_timing() {
        // 48 frames at 24 fps: every frame, 4 cs (25 fps).
        assert_eq!(preview_step(48, 24.0), (1, 4));
        // 1000 frames at 24 fps: every 5th, 21 cs.
        assert_eq!(preview_step(1000, 24.0), (5, 21));
        // 120 fps: every 3rd frame, 3 cs... at least 2 cs.
        assert_eq!(preview_step(100, 120.0), (3, 3));
        assert_eq!(preview_step(10, 1.0), (1, 100));
    }
}
