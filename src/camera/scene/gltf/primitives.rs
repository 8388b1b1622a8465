//! A glTF primitive's triangles: its accessors checked, then read; triangle lists, strips and fans.

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::mesh::Mode;
use glam::{Mat3, Mat4, Vec2, Vec3};

use crate::camera::geometry::Triangle;
use crate::camera::scene::gltf::data::{Expect, check_accessor};
use crate::camera::scene::gltf::{MAX_TRIANGLES, Walk};
use crate::camera::scene::types::Corners;

impl Walk<'_, '_> {
    /// Adds one primitive's triangles under `transform`.
    pub(super) fn primitive(
        &mut self,
        mesh: &::gltf::Mesh,
        p: &::gltf::Primitive,
        transform: Mat4,
    ) -> Result<(), String> {
        let mode = p.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            self.warnings.push(format!(
                "mesh {} primitive {}: mode {mode:?} is not triangles; ignored",
                mesh.index(),
                p.index()
            ));
            return Ok(());
        }
        let float = &[DataType::F32][..];
        let accessor = p
            .get(&::gltf::Semantic::Positions)
            .ok_or("no POSITION attribute")?;
        let expect = Expect {
            what: "POSITION",
            dimensions: Dimensions::Vec3,
            types: float,
        };
        let n = check_accessor(&accessor, &expect, self.buffers)?;
        if n == 0 {
            return Ok(());
        }
        let positions: Vec<Vec3> = self
            .reader(p)
            .read_positions()
            .ok_or("POSITION unreadable")?
            .map(Vec3::from)
            .collect();
        if let Some(k) = positions.iter().position(|v| !v.is_finite()) {
            return Err(format!("POSITION {k} is not finite"));
        }
        let indices = self.indices(p, n)?;
        let triangles = corners(mode, &indices);
        if self.scene.triangles.len() + triangles.len() > MAX_TRIANGLES {
            return Err(format!("over {MAX_TRIANGLES} triangles: allowed fewer"));
        }
        let (material, sets) =
            self.materials
                .get(&p.material(), self.scene, self.entry, self.warnings)?;
        let normals = self.normals(p, n, transform)?;
        let uvs = self.coordinates(p, n, sets)?;
        let placed: Vec<Vec3> = positions
            .iter()
            .map(|&v| transform.transform_point3(v))
            .collect();
        if let Some(k) = placed.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "POSITION {k} is not finite under its node's transform and the scene file's placement"
            ));
        }
        for [a, b, c] in triangles {
            let v = [a, b, c].map(|k| placed[k as usize]);
            self.scene.push_triangle(
                Triangle { v, material },
                Corners {
                    normals: pick(&normals, [a, b, c]),
                    uvs: pick(&uvs, [a, b, c]),
                },
            );
        }
        Ok(())
    }

    /// The primitive's indices (0..n without an index accessor), each checked below `n`.
    fn indices(&self, p: &::gltf::Primitive, n: usize) -> Result<Vec<u32>, String> {
        let Some(accessor) = p.indices() else {
            return Ok((0..n as u32).collect());
        };
        let types = &[DataType::U8, DataType::U16, DataType::U32][..];
        let expect = Expect {
            what: "indices",
            dimensions: Dimensions::Scalar,
            types,
        };
        if check_accessor(&accessor, &expect, self.buffers)? == 0 {
            return Ok(Vec::new());
        }
        let indices: Vec<u32> = self
            .reader(p)
            .read_indices()
            .ok_or("indices unreadable")?
            .into_u32()
            .collect();
        match indices.iter().find(|&&k| k as usize >= n) {
            Some(k) => Err(format!(
                "index {k} out of range: allowed 0..={} (POSITION has {n})",
                n - 1
            )),
            None => Ok(indices),
        }
    }

    /// Unit normals under `transform` (its inverse transpose), or None without a usable NORMAL.
    fn normals(
        &self,
        p: &::gltf::Primitive,
        n: usize,
        transform: Mat4,
    ) -> Result<Option<Vec<Vec3>>, String> {
        let Some(accessor) = p.get(&::gltf::Semantic::Normals) else {
            return Ok(None);
        };
        let expect = Expect {
            what: "NORMAL",
            dimensions: Dimensions::Vec3,
            types: &[DataType::F32],
        };
        if check_accessor(&accessor, &expect, self.buffers)? != n {
            return Err(format!(
                "NORMAL has {} elements, POSITION {n}",
                accessor.count()
            ));
        }
        let to_world = Mat3::from_mat4(transform).inverse().transpose();
        let normals: Vec<Vec3> = self
            .reader(p)
            .read_normals()
            .ok_or("NORMAL unreadable")?
            .map(|v| (to_world * Vec3::from(v)).normalize_or_zero())
            .collect();
        // A zero or non-finite normal makes its triangles flat.
        Ok(normals
            .iter()
            .all(|v| v.is_finite() && *v != Vec3::ZERO)
            .then_some(normals))
    }

    /// The texture coordinates of set `sets[0]` (the albedo texture's; the emission texture's where they
    /// differ is warned about), or None.
    fn coordinates(
        &mut self,
        p: &::gltf::Primitive,
        n: usize,
        sets: [u32; 2],
    ) -> Result<Option<Vec<Vec2>>, String> {
        if sets[0] != sets[1] {
            self.warnings.push(format!("primitive {}: albedo and emission textures read TEXCOORD_{} and TEXCOORD_{}; both read the first", p.index(), sets[0], sets[1]));
        }
        let Some(accessor) = p.get(&::gltf::Semantic::TexCoords(sets[0])) else {
            return Ok(None);
        };
        let types = &[DataType::F32, DataType::U8, DataType::U16][..];
        let expect = Expect {
            what: "TEXCOORD",
            dimensions: Dimensions::Vec2,
            types,
        };
        if check_accessor(&accessor, &expect, self.buffers)? != n {
            return Err(format!(
                "TEXCOORD_{} has {} elements, POSITION {n}",
                sets[0],
                accessor.count()
            ));
        }
        let uvs: Vec<Vec2> = self
            .reader(p)
            .read_tex_coords(sets[0])
            .ok_or("TEXCOORD unreadable")?
            .into_f32()
            .map(Vec2::from)
            .collect();
        Ok(uvs.iter().all(|t| t.is_finite()).then_some(uvs))
    }

    /// A reader of `p`'s attributes over the file's buffers.
    fn reader<'s>(
        &self,
        p: &'s ::gltf::Primitive<'s>,
    ) -> ::gltf::mesh::Reader<'s, 's, impl Clone + Fn(::gltf::Buffer<'s>) -> Option<&'s [u8]>>
    where
        Self: 's,
    {
        let buffers = self.buffers;
        p.reader(move |b| buffers.get(b.index()).map(Vec::as_slice))
    }
}

/// A triangle's three corners of a per-vertex attribute, where the primitive has it.
fn pick<T: Copy>(attribute: &Option<Vec<T>>, corners: [u32; 3]) -> Option<[T; 3]> {
    attribute.as_ref().map(|x| corners.map(|k| x[k as usize]))
}

/// The triangles (corner indices) of `indices` drawn as `mode`, with strips' every other triangle turned
/// back to the strip's winding (glTF 2.0 §3.7.2.1); degenerate triangles are kept (they are never hit).
fn corners(mode: Mode, indices: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
        Mode::TriangleStrip => (2..indices.len())
            .map(|k| {
                let (a, b, c) = (indices[k - 2], indices[k - 1], indices[k]);
                if k % 2 == 0 { [a, b, c] } else { [b, a, c] }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len())
            .map(|k| [indices[0], indices[k - 1], indices[k]])
            .collect(),
        _ => Vec::new(),
    }
}
