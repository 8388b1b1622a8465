//! Files in and out: atomic writes and output folders ([`atomic`]); EXR, PNG and input-image encoding and
//! decoding ([`image`]). Nothing here knows the eye or the pipeline.

pub mod atomic;
pub mod image;
