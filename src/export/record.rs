//! `run.json`: what a run was, as one typed record.
//!
//! Every command that writes a folder writes one [`RunRecord`]: the eyeglare version, the command, seed,
//! frame count, frame rate, the resolved config, the options and input files that shape the bytes
//! (together the run's identity, [`crate::export::identity`]), plus what the PSF or glare series adds. The record is
//! written through a `serde_json::Value`, whose maps keep their keys sorted, so the file's key order does
//! not depend on the order of fields in these structs or in [`Config`].

use serde::Serialize;

use crate::camera::scene::CameraConfig;
use crate::config::Config;
use crate::export::identity::InputHash;

/// The record of one run, as `run.json` holds it.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord<'a> {
    /// The crate version that wrote the folder.
    pub eyeglare_version: &'static str,
    /// The command: `simulate`, `psf`, `render`, `apply` or `demo`.
    pub command: &'a str,
    /// The run's seed (also in the config).
    pub seed: u64,
    /// Frames of the whole run (a shard writes a part of them).
    pub frames: u64,
    /// Frames per second.
    pub fps: f64,
    /// The resolved config.
    pub config: &'a Config,
    /// The command's options that shape the bytes (see [`crate::export::identity`]).
    pub options: serde_json::Value,
    /// Every input file with the hash of its bytes.
    pub inputs: Vec<InputHash>,
    /// What a PSF series adds.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub psf: Option<PsfRecord>,
    /// What a glare series adds.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub glare: Option<GlareRecord>,
}

/// The fields a PSF series adds to `run.json`.
#[derive(Clone, Debug, Serialize)]
pub struct PsfRecord {
    /// The PSF's angular sample spacing, degrees.
    pub degrees_per_pixel: f64,
    /// Whether only the monochromatic PSF was written.
    pub mono: bool,
}

/// The fields a glare series (`render`, `apply`, `demo`) adds to `run.json`.
#[derive(Clone, Debug, Serialize)]
pub struct GlareRecord {
    /// Frame width, pixels.
    pub width: usize,
    /// Frame height, pixels.
    pub height: usize,
    /// Vertical field of view, degrees.
    pub vfov_deg: f64,
    /// Whether the frames carry glare.
    pub glare: bool,
    /// With glare: the rendered margin, pixels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin_px: Option<usize>,
    /// With glare: PSF samples per image pixel.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psf_pixels_per_image_pixel: Option<f64>,
    /// With glare: the kernel's side, pixels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kernel_side_px: Option<usize>,
    /// Ray-cast runs: the camera.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraConfig>,
    /// Ray-cast runs: the scene's triangle count.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub triangles: Option<usize>,
    /// Ray-cast runs: how many frames were ray cast (a still camera renders once).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames_ray_cast: Option<u64>,
}

impl<'a> RunRecord<'a> {
    /// The record of a run of `command` over `frames` frames with `config`, with nothing added.
    pub fn new(command: &'a str, config: &'a Config, frames: u64) -> Self {
        Self {
            eyeglare_version: env!("CARGO_PKG_VERSION"),
            command,
            seed: config.run.seed,
            frames,
            fps: config.run.fps,
            config,
            options: serde_json::Value::Null,
            inputs: Vec::new(),
            psf: None,
            glare: None,
        }
    }

    /// The file's text: pretty JSON with sorted keys and a final newline.
    pub fn to_json(&self) -> String {
        let value = serde_json::to_value(self).expect("the run record serialises to JSON");
        serde_json::to_string_pretty(&value).expect("a JSON value prints") + "\n"
    }
}
