//! The files of one frame, named once: the writer writes these paths and `--resume` keeps a frame when
//! every one of them is present, so the two cannot drift apart.

use std::path::{Path, PathBuf};

use crate::error::Error;

/// Which files a series writes per frame, under its output folder.
#[derive(Clone, Debug)]
pub enum FrameFiles {
    /// `eyeglare psf`: `psf_NNNN.exr`, `psf_NNNN.png`, with `wide` `psf_wide_NNNN.exr`, and with
    /// `aperture` `aperture_NNNN.png`.
    Psf {
        /// The output folder.
        out: PathBuf,
        /// Whether the aperture PNG is written.
        aperture: bool,
        /// Whether the wide PSF is written.
        wide: bool,
    },
    /// `render`, `apply`, `demo`: `frame_NNNN.exr`, `frame_NNNN.png` and, with `psf`, `psf/psf_NNNN.exr`
    /// and, with `glare_only`, `glare_NNNN.exr`.
    Glare {
        /// The output folder.
        out: PathBuf,
        /// Whether each frame's PSF is written (the frames carry glare and `glare.write_psf` is on).
        psf: bool,
        /// Whether the glare alone is written too (the frames carry glare and
        /// `glare.write_glare_only` is on).
        glare_only: bool,
    },
}

/// The paths of one frame's files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FramePaths {
    /// The frame's EXR: the PSF (psf series) or the image in cd/m² (glare series).
    pub exr: PathBuf,
    /// Its PNG: the PSF's log preview or the tone-mapped image.
    pub png: PathBuf,
    /// Glare series with glare: the PSF used, `psf/psf_NNNN.exr`.
    pub psf: Option<PathBuf>,
    /// Glare series with `glare.write_glare_only`: `glare_NNNN.exr`.
    pub glare_only: Option<PathBuf>,
    /// PSF series with `--save-aperture`: `aperture_NNNN.png`.
    pub aperture: Option<PathBuf>,
    /// PSF series with a wide part: `psf_wide_NNNN.exr`.
    pub wide: Option<PathBuf>,
}

impl FramePaths {
    /// Every path, in the order they are written.
    pub fn all(&self) -> impl Iterator<Item = &Path> {
        [
            Some(&self.exr),
            Some(&self.png),
            self.psf.as_ref(),
            self.glare_only.as_ref(),
            self.aperture.as_ref(),
            self.wide.as_ref(),
        ]
        .into_iter()
        .flatten()
        .map(PathBuf::as_path)
    }

    /// Whether every file of the frame is present (a resumed run keeps the frame).
    pub fn complete(&self) -> bool {
        self.all().all(Path::is_file)
    }
}

impl FrameFiles {
    /// The output folder.
    pub fn out(&self) -> &Path {
        match self {
            FrameFiles::Psf { out, .. } | FrameFiles::Glare { out, .. } => out,
        }
    }

    /// Creates the folders below the output folder that the files go in (`psf/` for the PSF files).
    pub fn create_folders(&self) -> Result<(), Error> {
        if let FrameFiles::Glare { out, psf: true, .. } = self {
            let dir = out.join("psf");
            std::fs::create_dir_all(&dir).map_err(|source| Error::Write { path: dir, source })?;
        }
        Ok(())
    }

    /// The paths of frame `frame`'s files.
    pub fn of(&self, frame: u64) -> FramePaths {
        match self {
            FrameFiles::Psf {
                out,
                aperture,
                wide,
            } => FramePaths {
                exr: out.join(format!("psf_{frame:04}.exr")),
                png: out.join(format!("psf_{frame:04}.png")),
                psf: None,
                glare_only: None,
                aperture: aperture.then(|| out.join(format!("aperture_{frame:04}.png"))),
                wide: wide.then(|| out.join(format!("psf_wide_{frame:04}.exr"))),
            },
            FrameFiles::Glare {
                out,
                psf,
                glare_only,
            } => FramePaths {
                exr: out.join(format!("frame_{frame:04}.exr")),
                png: out.join(format!("frame_{frame:04}.png")),
                psf: psf.then(|| out.join("psf").join(format!("psf_{frame:04}.exr"))),
                glare_only: glare_only.then(|| out.join(format!("glare_{frame:04}.exr"))),
                aperture: None,
                wide: None,
            },
        }
    }
}
