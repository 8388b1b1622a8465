//! The frame that the stages pass on: a scene-linear RGB image in cd/m².

use glam::Vec3;

use crate::util::colour::luminance;

/// A scene-linear RGB image, row-major, row 0 at the top, in cd/m².
#[derive(Clone, Debug, PartialEq)]
pub struct HdrImage {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Pixels.
    pub rgb: Vec<[f32; 3]>,
}

impl HdrImage {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            rgb: vec![[0.0; 3]; width * height],
        }
    }

    /// Log-average luminance exp(mean ln(10⁻⁴ + Y)), cd/m² (the adaptation luminance of the field).
    pub fn log_average_luminance(&self) -> f64 {
        let sum: f64 = self
            .rgb
            .iter()
            .map(|p| (1e-4 + f64::from(luminance(Vec3::from(*p)))).ln())
            .sum();
        (sum / self.rgb.len().max(1) as f64).exp()
    }
}
