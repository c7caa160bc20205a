//! Triangle meshes and the shape constructors.
//!
//! Triangles wind counter-clockwise seen from outside (right-hand rule: the normal points out);
//! the rasterizer culls the faces that turn away from the camera. Every triangle carries a
//! **face tag** (a small integer) that a [`Material`](crate::Material) can give its own colour or
//! texture: a cuboid's six faces are tagged by [`CuboidFace`], so a book's spine and cover differ.

use nalgebra::Vector3;

use crate::RenderError;

/// The six faces of [`Mesh::cuboid`], named by their outward normal in the cuboid's frame; the
/// value is the face tag of its two triangles.
///
/// Texture orientation (`u` to the right, `v` down, both 0..1, texel row 0 at the top), for a
/// viewer outside the face looking at it: on the four side faces (±X, ±Y) the image's up is +Z;
/// on the top and bottom (±Z) the image's up is +Y. So on face +X, `u` runs along +Y; on −X
/// along −Y; on +Y along −X; on −Y along +X; on +Z along +X; on −Z along −X.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum CuboidFace {
    /// The face whose outward normal is +X.
    PosX = 0,
    /// −X.
    NegX = 1,
    /// +Y.
    PosY = 2,
    /// −Y.
    NegY = 3,
    /// +Z.
    PosZ = 4,
    /// −Z.
    NegZ = 5,
}

impl CuboidFace {
    /// All six, in tag order.
    pub const ALL: [CuboidFace; 6] = [Self::PosX, Self::NegX, Self::PosY, Self::NegY, Self::PosZ, Self::NegZ];

    /// The face tag of this face's triangles.
    pub fn tag(self) -> u8 {
        self as u8
    }

    /// Outward unit normal in the cuboid's frame.
    pub fn normal(self) -> Vector3<f32> {
        match self {
            Self::PosX => Vector3::x(),
            Self::NegX => -Vector3::x(),
            Self::PosY => Vector3::y(),
            Self::NegY => -Vector3::y(),
            Self::PosZ => Vector3::z(),
            Self::NegZ => -Vector3::z(),
        }
    }

    /// The direction that is "up" in this face's texture.
    pub fn texture_up(self) -> Vector3<f32> {
        match self {
            Self::PosZ | Self::NegZ => Vector3::y(),
            _ => Vector3::z(),
        }
    }
}

/// Face tags of [`Mesh::cylinder`].
pub mod cylinder_face {
    /// The curved side (`u` around the axis from +X towards +Y, `v` from the top down).
    pub const SIDE: u8 = 0;
    /// The +Z cap (texture as a cuboid's +Z face).
    pub const TOP: u8 = 1;
    /// The −Z cap.
    pub const BOTTOM: u8 = 2;
}

/// A triangle mesh in its own frame (metres), with per-vertex normals (smooth shading) or none
/// (flat shading from each triangle's plane), optional texture coordinates and per-triangle face tags.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    positions: Vec<[f32; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    uvs: Option<Vec<[f32; 2]>>,
    triangles: Vec<[u32; 3]>,
    face_tags: Vec<u8>,
    /// Each triangle's unit geometric normal (zero for a degenerate one).
    triangle_normals: Vec<[f32; 3]>,
    /// Centre and radius of a sphere holding every vertex (for culling whole items).
    bounds_centre: [f32; 3],
    bounds_radius: f32,
}

impl Mesh {
    /// A flat-shaded mesh from positions and counter-clockwise triangles; every triangle has face tag 0.
    pub fn new(positions: Vec<[f32; 3]>, triangles: Vec<[u32; 3]>) -> Result<Self, RenderError> {
        let n = triangles.len();
        Self::build(positions, None, None, triangles, vec![0; n])
    }

    /// A mesh with every part given: `normals` and `uvs` per vertex (or `None`), `face_tags` per triangle.
    pub fn with_attributes(
        positions: Vec<[f32; 3]>,
        normals: Option<Vec<[f32; 3]>>,
        uvs: Option<Vec<[f32; 2]>>,
        triangles: Vec<[u32; 3]>,
        face_tags: Vec<u8>,
    ) -> Result<Self, RenderError> {
        Self::build(positions, normals, uvs, triangles, face_tags)
    }

    fn build(
        positions: Vec<[f32; 3]>,
        mut normals: Option<Vec<[f32; 3]>>,
        uvs: Option<Vec<[f32; 2]>>,
        triangles: Vec<[u32; 3]>,
        face_tags: Vec<u8>,
    ) -> Result<Self, RenderError> {
        let nv = positions.len();
        for (index, p) in positions.iter().enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(RenderError::NonFiniteVertex { what: "position", index, value: p.to_vec() });
            }
        }
        if let Some(normals) = &mut normals {
            if normals.len() != nv {
                return Err(RenderError::LengthMismatch {
                    what: "normals",
                    got: normals.len(),
                    expected: nv,
                    per: "vertices",
                });
            }
            for (index, n) in normals.iter_mut().enumerate() {
                if !n.iter().all(|c| c.is_finite()) {
                    return Err(RenderError::NonFiniteVertex { what: "normal", index, value: n.to_vec() });
                }
                // Normalized once here, so shading is a dot product; a zero normal stays zero (unlit but ambient).
                let v = Vector3::from(*n);
                *n = v.try_normalize(1e-12).unwrap_or_else(Vector3::zeros).into();
            }
        }
        if let Some(uvs) = &uvs {
            if uvs.len() != nv {
                return Err(RenderError::LengthMismatch { what: "uvs", got: uvs.len(), expected: nv, per: "vertices" });
            }
            for (index, uv) in uvs.iter().enumerate() {
                if !uv.iter().all(|c| c.is_finite()) {
                    return Err(RenderError::NonFiniteVertex { what: "uv", index, value: uv.to_vec() });
                }
            }
        }
        if face_tags.len() != triangles.len() {
            return Err(RenderError::LengthMismatch {
                what: "face tags",
                got: face_tags.len(),
                expected: triangles.len(),
                per: "triangles",
            });
        }
        for (triangle, t) in triangles.iter().enumerate() {
            for &index in t {
                if index as usize >= nv {
                    return Err(RenderError::IndexOutOfRange { triangle, index, vertices: nv });
                }
            }
        }
        let triangle_normals = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| Vector3::from(positions[i as usize]));
                (b - a).cross(&(c - a)).try_normalize(1e-20).unwrap_or_else(Vector3::zeros).into()
            })
            .collect();
        let (bounds_centre, bounds_radius) = bounding_sphere(&positions);
        Ok(Self { positions, normals, uvs, triangles, face_tags, triangle_normals, bounds_centre, bounds_radius })
    }

    /// A box centred on its frame with the given half extents (metres), flat faces, each face
    /// tagged by [`CuboidFace`] and mapped to the whole texture (see [`CuboidFace`] for its orientation).
    pub fn cuboid(half_extents: [f64; 3]) -> Result<Self, RenderError> {
        for (field, value) in ["half_extents[0]", "half_extents[1]", "half_extents[2]"].into_iter().zip(half_extents) {
            positive("cuboid", field, value)?;
        }
        let h = Vector3::from(half_extents.map(|v| v as f32));
        let mut positions = Vec::with_capacity(24);
        let mut normals = Vec::with_capacity(24);
        let mut uvs = Vec::with_capacity(24);
        let mut triangles = Vec::with_capacity(12);
        let mut tags = Vec::with_capacity(12);
        for face in CuboidFace::ALL {
            let n = face.normal();
            let up = face.texture_up();
            let right = up.cross(&n);
            // Half extents along each of the face's axes (the axes are ± unit axes, so abs picks the extent).
            let along = |d: Vector3<f32>| d.abs().dot(&h);
            let (hn, hr, hu) = (along(n), along(right), along(up));
            let centre = n * hn;
            let base = positions.len() as u32;
            // Top-left, top-right, bottom-right, bottom-left seen from outside.
            for (sr, su, uv) in
                [(-1.0, 1.0, [0.0, 0.0]), (1.0, 1.0, [1.0, 0.0]), (1.0, -1.0, [1.0, 1.0]), (-1.0, -1.0, [0.0, 1.0])]
            {
                positions.push((centre + right * (sr * hr) + up * (su * hu)).into());
                normals.push(n.into());
                uvs.push(uv);
            }
            let [tl, tr, br, bl] = [base, base + 1, base + 2, base + 3];
            triangles.push([bl, br, tr]);
            triangles.push([bl, tr, tl]);
            tags.extend([face.tag(); 2]);
        }
        Self::build(positions, Some(normals), Some(uvs), triangles, tags)
    }

    /// A closed cylinder around its frame's Z axis, from `−half_height` to `+half_height`, with
    /// `segments` (≥ 3) facets around: a smooth side and flat caps, tagged by [`cylinder_face`].
    pub fn cylinder(radius: f64, half_height: f64, segments: u32) -> Result<Self, RenderError> {
        positive("cylinder", "radius", radius)?;
        positive("cylinder", "half_height", half_height)?;
        if !(3..=4096).contains(&segments) {
            return Err(RenderError::BadShape {
                shape: "cylinder",
                field: "segments",
                requirement: "between 3 and 4096",
                value: f64::from(segments),
            });
        }
        let (r, hh) = (radius as f32, half_height as f32);
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut uvs = Vec::new();
        let mut triangles = Vec::new();
        let mut tags = Vec::new();
        let angle = |i: u32| std::f32::consts::TAU * i as f32 / segments as f32;
        // Side: a ring of (top, bottom) pairs; the seam vertex is repeated for its u = 1.
        for i in 0..=segments {
            let (s, c) = angle(i % segments).sin_cos();
            let u = i as f32 / segments as f32;
            positions.push([r * c, r * s, hh]);
            positions.push([r * c, r * s, -hh]);
            normals.extend([[c, s, 0.0]; 2]);
            uvs.extend([[u, 0.0], [u, 1.0]]);
        }
        for i in 0..segments {
            let (t0, b0, t1, b1) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
            triangles.push([b0, b1, t1]);
            triangles.push([b0, t1, t0]);
            tags.extend([cylinder_face::SIDE; 2]);
        }
        // Caps: a centre and a ring each, facing ±Z.
        for (z, nz, tag) in [(hh, 1.0f32, cylinder_face::TOP), (-hh, -1.0, cylinder_face::BOTTOM)] {
            let centre = positions.len() as u32;
            positions.push([0.0, 0.0, z]);
            normals.push([0.0, 0.0, nz]);
            uvs.push([0.5, 0.5]);
            for i in 0..segments {
                let (s, c) = angle(i).sin_cos();
                positions.push([r * c, r * s, z]);
                normals.push([0.0, 0.0, nz]);
                // As a cuboid's ±Z face: up is +Y; on −Z, right is −X.
                uvs.push([0.5 + 0.5 * c * nz, 0.5 - 0.5 * s]);
            }
            for i in 0..segments {
                let (a, b) = (centre + 1 + i, centre + 1 + (i + 1) % segments);
                triangles.push(if nz > 0.0 { [centre, a, b] } else { [centre, b, a] });
                tags.push(tag);
            }
        }
        Self::build(positions, Some(normals), Some(uvs), triangles, tags)
    }

    /// A smooth UV sphere centred on its frame: `segments` (≥ 3) meridians, `segments / 2` (≥ 2) bands.
    pub fn sphere(radius: f64, segments: u32) -> Result<Self, RenderError> {
        positive("sphere", "radius", radius)?;
        if !(3..=4096).contains(&segments) {
            return Err(RenderError::BadShape {
                shape: "sphere",
                field: "segments",
                requirement: "between 3 and 4096",
                value: f64::from(segments),
            });
        }
        let r = radius as f32;
        let bands = (segments / 2).max(2);
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut uvs = Vec::new();
        for j in 0..=bands {
            let theta = std::f32::consts::PI * j as f32 / bands as f32;
            let (st, ct) = theta.sin_cos();
            for i in 0..=segments {
                let phi = std::f32::consts::TAU * (i % segments) as f32 / segments as f32;
                let (sp, cp) = phi.sin_cos();
                let n = [st * cp, st * sp, ct];
                positions.push([r * n[0], r * n[1], r * n[2]]);
                normals.push(n);
                uvs.push([i as f32 / segments as f32, j as f32 / bands as f32]);
            }
        }
        let row = segments + 1;
        let mut triangles = Vec::new();
        for j in 0..bands {
            for i in 0..segments {
                let (a, b, c, d) = (j * row + i, j * row + i + 1, (j + 1) * row + i, (j + 1) * row + i + 1);
                // The pole rows have zero-area halves: leave them out.
                if j != 0 {
                    triangles.push([a, c, b]);
                }
                if j != bands - 1 {
                    triangles.push([b, c, d]);
                }
            }
        }
        let n = triangles.len();
        Self::build(positions, Some(normals), Some(uvs), triangles, vec![0; n])
    }

    /// A rectangle in its frame's XY plane facing +Z (one-sided), textured as a cuboid's +Z face.
    pub fn quad(half_x: f64, half_y: f64) -> Result<Self, RenderError> {
        positive("quad", "half_x", half_x)?;
        positive("quad", "half_y", half_y)?;
        let (x, y) = (half_x as f32, half_y as f32);
        let positions = vec![[-x, y, 0.0], [x, y, 0.0], [x, -y, 0.0], [-x, -y, 0.0]];
        let uvs = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        Self::build(positions, None, Some(uvs), vec![[3, 2, 1], [3, 1, 0]], vec![0, 0])
    }

    /// Vertex positions, metres in the mesh's frame.
    pub fn positions(&self) -> &[[f32; 3]] {
        &self.positions
    }

    /// Unit per-vertex normals, `None` for a flat-shaded mesh.
    pub fn normals(&self) -> Option<&[[f32; 3]]> {
        self.normals.as_deref()
    }

    /// Per-vertex texture coordinates, if any.
    pub fn uvs(&self) -> Option<&[[f32; 2]]> {
        self.uvs.as_deref()
    }

    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Each triangle's face tag.
    pub fn face_tags(&self) -> &[u8] {
        &self.face_tags
    }

    pub(crate) fn triangle_normals(&self) -> &[[f32; 3]] {
        &self.triangle_normals
    }

    pub(crate) fn bounds(&self) -> ([f32; 3], f32) {
        (self.bounds_centre, self.bounds_radius)
    }
}

fn positive(shape: &'static str, field: &'static str, value: f64) -> Result<(), RenderError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(RenderError::BadShape { shape, field, requirement: "finite and positive", value })
    }
}

/// The box's centre and the farthest vertex from it: not the smallest sphere, but a safe one.
fn bounding_sphere(positions: &[[f32; 3]]) -> ([f32; 3], f32) {
    if positions.is_empty() {
        return ([0.0; 3], 0.0);
    }
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let c = Vector3::new((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0);
    let r = positions.iter().map(|p| (Vector3::from(*p) - c).norm()).fold(0.0f32, f32::max);
    // A hair larger, so rounding never culls a vertex on the sphere.
    (c.into(), r * (1.0 + 1e-5) + 1e-6)
}
