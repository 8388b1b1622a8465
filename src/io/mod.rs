//! Files in and out: atomic writes and output folders ([`atomic`]); EXR output ([`exr`]), PNG output ([`png`])
//! and reading input images ([`read`]). Nothing here knows the eye or the pipeline.

pub mod atomic;
pub mod exr;
pub mod png;
pub mod read;
