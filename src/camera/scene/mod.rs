//! Scenes: a TOML file naming OBJ meshes (with MTL materials), point and spot lights, a sky and the camera;
//! or the built-in `demo` night street.
//!
//! Units: metres, radiance and luminance in cd/m², luminous intensity in candela. Colours are linear
//! Rec. 709 RGB. MTL `Kd` is the diffuse albedo, `Ke` the emitted radiance (cd/m² per channel, scaled by the
//! mesh's `emission_scale`). Paths in a scene file are relative to the file. Errors name the file and,
//! for text formats, the line.

pub mod demo;
pub mod gltf;
pub mod lenient;
pub mod load;
pub mod mtl_maps;
pub mod obj;
pub mod texture;
pub mod types;

pub use types::*;
