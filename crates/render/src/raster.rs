//! The rasterizer: per item, vertices into the camera frame and lit; per triangle, back-face
//! culling, clipping in the camera frame (the near plane and a guard band around the image), then
//! a walk of the bounding box's rows with incremental integer edge functions, each row's covered
//! span solved from them exactly (no test of the pixels outside it). Items are drawn nearest first,
//! so hidden surfaces mostly fail the depth test before they are shaded.
//!
//! Why integers: vertices are snapped to 1/256 px and edge functions are evaluated exactly in
//! `i64`, so two triangles that share an edge compute the same value there with opposite signs,
//! and the top-left rule then gives every pixel centre on the edge to exactly one of them — no
//! cracks, no double cover. Clipping interpolates a cut edge always from its inside vertex, so
//! both triangles that share a cut edge get the bit-identical new vertex.
//!
//! Depth is perspective-correct: `1/z` is linear in the image, so it is interpolated, z-tested
//! (larger is nearer) and inverted into metres at the end; UVs and shading are interpolated as
//! `attribute/z` and divided by the interpolated `1/z`.

use nalgebra::{Matrix3, Point3, Vector3};

use crate::camera::MAX_IMAGE_SIDE;
use crate::image::RgbdImage;
use crate::scene::{Rgb, Surface, Texture};
use crate::{Camera, RenderError, Scene};

/// Subpixel bits of the snapped vertex coordinates.
const SUB_BITS: i64 = 8;
const SUB: f32 = (1 << SUB_BITS) as f32;
/// Pixels outside the image within which triangles are not cut at the sides (only rasterized
/// and clamped): cutting is rare, and the fixed-point range stays far inside `i64`.
const GUARD_PX: f32 = 2048.0;

/// Counts from the last frame, for tests and benchmarks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct RenderStats {
    /// Visible items drawn (not culled whole by their bounding sphere).
    pub items_drawn: u64,
    /// Visible items culled whole (outside the view or the clip range).
    pub items_culled: u64,
    /// Triangles of the drawn items.
    pub triangles_in: u64,
    /// Triangles facing away from the camera (or edge-on).
    pub triangles_backfacing: u64,
    /// Triangles cut by the near plane or the guard band.
    pub triangles_clipped: u64,
    /// Triangles (after cutting) whose pixels were walked.
    pub triangles_rasterized: u64,
    /// Pixel centres found inside a triangle (before the depth test).
    pub fragments_covered: u64,
    /// Pixels written (passed the depth test).
    pub fragments_written: u64,
}

/// A reusable renderer: holds scratch buffers so a frame allocates nothing after the first.
#[derive(Debug, Default)]
pub struct Renderer {
    cam_verts: Vec<[f32; 3]>,
    vert_light: Vec<f32>,
    /// Drawing order of the items that survive culling: (depth of the bounding sphere's centre, index).
    order: Vec<(f64, usize)>,
    stats: RenderStats,
}

#[derive(Debug, Clone, Copy, Default)]
struct ClipVertex {
    p: [f32; 3],
    light: f32,
    uv: [f32; 2],
}

impl ClipVertex {
    fn lerp(a: &ClipVertex, b: &ClipVertex, t: f32) -> ClipVertex {
        let l = |x: f32, y: f32| x + t * (y - x);
        ClipVertex {
            p: [l(a.p[0], b.p[0]), l(a.p[1], b.p[1]), l(a.p[2], b.p[2])],
            light: l(a.light, b.light),
            uv: [l(a.uv[0], b.uv[0]), l(a.uv[1], b.uv[1])],
        }
    }
}

/// A plane in the camera frame, `n · p + d ≥ 0` inside.
#[derive(Debug, Clone, Copy)]
struct Plane {
    n: [f32; 3],
    d: f32,
}

impl Plane {
    fn dist(&self, p: &[f32; 3]) -> f32 {
        self.n[0] * p[0] + self.n[1] * p[1] + self.n[2] * p[2] + self.d
    }
}

/// Per-frame constants and the output buffers.
struct Target<'a> {
    width: i64,
    height: i64,
    fx: f32,
    fy: f32,
    /// Principal point plus half a pixel: pixel `i`'s centre sits at `i + 0.5` in the snapped frame.
    cx: f32,
    cy: f32,
    w_far: f32,
    /// Near plane first, then the four guard-band sides.
    clip: [Plane; 5],
    rgb: &'a mut [u8],
    winv: &'a mut [f32],
    ids: &'a mut [u32],
    stats: &'a mut RenderStats,
}

/// What a triangle's pixels are painted with.
#[derive(Clone, Copy)]
enum Paint<'a> {
    /// Constant colour (untextured and evenly lit): no per-pixel interpolation but depth.
    Flat(Rgb),
    /// Colour times interpolated light.
    Lit(Rgb),
    /// Texel times interpolated light.
    Textured(&'a Texture),
}

impl Renderer {
    /// A renderer with empty scratch buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts from the last frame.
    pub fn stats(&self) -> RenderStats {
        self.stats
    }

    /// Renders the scene as the camera sees it.
    pub fn render(&mut self, scene: &Scene, camera: &Camera) -> Result<RgbdImage, RenderError> {
        let mut image = RgbdImage::blank(camera.clone())?;
        self.render_into(scene, camera, &mut image)?;
        Ok(image)
    }

    /// Renders into an existing image, reusing its buffers (resized to the camera's image).
    pub fn render_into(&mut self, scene: &Scene, camera: &Camera, out: &mut RgbdImage) -> Result<(), RenderError> {
        camera.validate()?;
        let k = camera.intrinsics;
        out.reset(camera.clone(), scene.background);
        self.stats = RenderStats::default();
        let (w, h) = (k.width as f32, k.height as f32);
        let (fx, fy, cx, cy) = (k.fx as f32, k.fy as f32, k.cx as f32 + 0.5, k.cy as f32 + 0.5);
        let near = camera.near_m as f32;
        let clip = [
            Plane { n: [0.0, 0.0, 1.0], d: -near },
            // sx ≥ −G  ⇔  fx·x + (cx + G)·z ≥ 0 for z > 0; the other three alike.
            Plane { n: [fx, 0.0, cx + GUARD_PX], d: 0.0 },
            Plane { n: [-fx, 0.0, w + GUARD_PX - cx], d: 0.0 },
            Plane { n: [0.0, fy, cy + GUARD_PX], d: 0.0 },
            Plane { n: [0.0, -fy, h + GUARD_PX - cy], d: 0.0 },
        ];
        // The image's own side planes (unit normals) for culling whole items by their bounding sphere.
        let side = |n: Vector3<f64>| n.normalize();
        let (kx0, kx1) = ((-0.5 - k.cx) / k.fx, (f64::from(k.width) - 0.5 - k.cx) / k.fx);
        let (ky0, ky1) = ((-0.5 - k.cy) / k.fy, (f64::from(k.height) - 0.5 - k.cy) / k.fy);
        let sides = [
            side(Vector3::new(1.0, 0.0, -kx0)),
            side(Vector3::new(-1.0, 0.0, kx1)),
            side(Vector3::new(0.0, 1.0, -ky0)),
            side(Vector3::new(0.0, -1.0, ky1)),
        ];
        let mut target = Target {
            width: i64::from(k.width),
            height: i64::from(k.height),
            fx,
            fy,
            cx,
            cy,
            w_far: (1.0 / camera.far_m) as f32,
            clip,
            rgb: &mut out.rgb,
            winv: &mut out.depth_m,
            ids: &mut out.object_id,
            stats: &mut self.stats,
        };
        let camera_from_world = camera.world_from_camera.inverse();
        let light_world = scene.lighting().towards_light.normalize();
        let (ambient, diffuse) = (scene.lighting().ambient as f32, scene.lighting().diffuse as f32);
        // Cull whole items by their bounding spheres, then draw the rest nearest centre first (a
        // large board behind small books has its near side close but its centre far): hidden
        // surfaces then fail the depth test instead of being shaded and overwritten. Ties in
        // distance keep the scene's order, so the order (and every byte) is deterministic.
        self.order.clear();
        for (index, item) in scene.items.iter().enumerate().filter(|(_, i)| i.visible) {
            let mesh = &scene.meshes[item.mesh.0];
            let (centre, radius) = mesh.bounds();
            let c = camera_from_world * item.world_from_item * Point3::from(Vector3::from(centre).cast::<f64>());
            let r = f64::from(radius);
            let outside =
                c.z + r < camera.near_m || c.z - r > camera.far_m || sides.iter().any(|n| n.dot(&c.coords) < -r);
            if outside || mesh.triangles().is_empty() {
                target.stats.items_culled += 1;
            } else {
                self.order.push((c.z, index));
            }
        }
        self.order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, index) in &self.order {
            let item = &scene.items[index];
            let mesh = &scene.meshes[item.mesh.0];
            let camera_from_item = camera_from_world * item.world_from_item;
            target.stats.items_drawn += 1;
            target.stats.triangles_in += mesh.triangles().len() as u64;
            let rot: Matrix3<f32> = camera_from_item.rotation.to_rotation_matrix().into_inner().cast();
            let tr: Vector3<f32> = camera_from_item.translation.vector.cast();
            self.cam_verts.clear();
            self.cam_verts
                .extend(mesh.positions().iter().map(|p| -> [f32; 3] { (rot * Vector3::from(*p) + tr).into() }));
            // The light in the item's frame, so shading is a dot with the mesh's own normals.
            let light: Vector3<f32> = (item.world_from_item.rotation.inverse() * light_world).cast();
            let shade = |n: &[f32; 3]| ambient + diffuse * (n[0] * light.x + n[1] * light.y + n[2] * light.z).max(0.0);
            self.vert_light.clear();
            if let Some(normals) = mesh.normals() {
                self.vert_light.extend(normals.iter().map(shade));
            }
            let uvs = mesh.uvs();
            for (t, tri) in mesh.triangles().iter().enumerate() {
                let [i0, i1, i2] = tri.map(|i| i as usize);
                let (p0, p1, p2) = (self.cam_verts[i0], self.cam_verts[i1], self.cam_verts[i2]);
                // Facing the camera (at the origin) ⇔ the normal points back towards it.
                let e1 = [p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]];
                let e2 = [p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]];
                let n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
                if n[0] * p0[0] + n[1] * p0[1] + n[2] * p0[2] >= 0.0 {
                    target.stats.triangles_backfacing += 1;
                    continue;
                }
                let lights = if self.vert_light.is_empty() {
                    let l = shade(&mesh.triangle_normals()[t]);
                    [l; 3]
                } else {
                    [self.vert_light[i0], self.vert_light[i1], self.vert_light[i2]]
                };
                let uv = |i: usize| uvs.map_or([0.0; 2], |u| u[i]);
                let paint = match item.material.surface(mesh.face_tags()[t]) {
                    Surface::Colour(rgb) if lights[0] == lights[1] && lights[1] == lights[2] => {
                        Paint::Flat(shade_rgb(rgb, lights[0]))
                    }
                    Surface::Colour(rgb) => Paint::Lit(rgb),
                    Surface::Texture(id) => Paint::Textured(&scene.textures[id.0]),
                };
                let verts = [
                    ClipVertex { p: p0, light: lights[0], uv: uv(i0) },
                    ClipVertex { p: p1, light: lights[1], uv: uv(i1) },
                    ClipVertex { p: p2, light: lights[2], uv: uv(i2) },
                ];
                target.draw_triangle(&verts, paint, item.object_id);
            }
        }
        // 1/z → metres along the optical axis; 0 where nothing was hit.
        for d in out.depth_m.iter_mut() {
            *d = if *d > 0.0 { 1.0 / *d } else { 0.0 };
        }
        Ok(())
    }
}

/// Sutherland–Hodgman: the triangle cut by each plane whose bit is set in `planes_hit`; the
/// polygon (up to 3 + 5 vertices, one more per plane) and its vertex count (< 3: nothing left).
fn clip_polygon(verts: &[ClipVertex; 3], planes_hit: u8, clip: &[Plane; 5]) -> ([ClipVertex; 9], usize) {
    let mut poly = [ClipVertex::default(); 9];
    let mut next = [ClipVertex::default(); 9];
    poly[..3].copy_from_slice(verts);
    let mut n = 3;
    for (k, plane) in clip.iter().enumerate() {
        if planes_hit & (1 << k) == 0 {
            continue;
        }
        let mut m = 0;
        for i in 0..n {
            let (a, b) = (&poly[i], &poly[(i + 1) % n]);
            let (da, db) = (plane.dist(&a.p), plane.dist(&b.p));
            if da >= 0.0 {
                next[m] = *a;
                m += 1;
            }
            if (da >= 0.0) != (db >= 0.0) {
                // From the inside vertex, so a neighbour sharing this edge cuts it at the same point.
                let (inside, outside, di, dout) = if da >= 0.0 { (a, b, da, db) } else { (b, a, db, da) };
                next[m] = ClipVertex::lerp(inside, outside, di / (di - dout));
                m += 1;
            }
        }
        std::mem::swap(&mut poly, &mut next);
        n = m;
        if n < 3 {
            return (poly, 0);
        }
    }
    (poly, n)
}

fn shade_rgb(rgb: Rgb, light: f32) -> Rgb {
    // `as u8` saturates, so over-bright light clamps at 255.
    rgb.map(|c| (f32::from(c) * light + 0.5) as u8)
}

impl Target<'_> {
    fn draw_triangle(&mut self, verts: &[ClipVertex; 3], paint: Paint<'_>, id: u32) {
        let codes = verts.map(|v| {
            let mut code = 0u8;
            for (k, plane) in self.clip.iter().enumerate() {
                if plane.dist(&v.p) < 0.0 {
                    code |= 1 << k;
                }
            }
            // Beyond the far plane: only for rejecting whole triangles; pixels are tested one by one.
            if v.p[2] * self.w_far > 1.0 {
                code |= 1 << 5;
            }
            code
        });
        if codes[0] & codes[1] & codes[2] != 0 {
            return;
        }
        if (codes[0] | codes[1] | codes[2]) & 0x1f == 0 {
            self.raster(&verts[0], &verts[1], &verts[2], paint, id);
            return;
        }
        self.stats.triangles_clipped += 1;
        let (poly, n) = clip_polygon(verts, codes[0] | codes[1] | codes[2], &self.clip);
        for i in 1..n.saturating_sub(1) {
            self.raster(&poly[0], &poly[i], &poly[i + 1], paint, id);
        }
    }

    fn raster(&mut self, a: &ClipVertex, b: &ClipVertex, c: &ClipVertex, paint: Paint<'_>, id: u32) {
        let snap = |v: &ClipVertex| {
            let w = 1.0 / v.p[2];
            let sx = self.fx * v.p[0] * w + self.cx;
            let sy = self.fy * v.p[1] * w + self.cy;
            ((sx * SUB).round() as i64, (sy * SUB).round() as i64, w)
        };
        let (ax, ay, aw) = snap(a);
        let (bx, by, _) = snap(b);
        let (cx, cy, _) = snap(c);
        // After clipping every vertex is inside the guard band; one that is not came from
        // coordinates too large for f32 (an item 1e30 m away): drawn as nothing, never overflowing.
        let limit = ((i64::from(MAX_IMAGE_SIDE) + 2 * GUARD_PX as i64) << SUB_BITS) * 2;
        if [ax, ay, bx, by, cx, cy].iter().any(|v| v.abs() > limit) || !(aw.is_finite() && aw > 0.0) {
            return;
        }
        let area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
        // Front faces wind negatively in the y-down image (see the culling above): swapping b and
        // c makes the area positive; a zero or positive one is edge-on or turned away after snapping.
        if area >= 0 {
            return;
        }
        let area = -area;
        let (vb, vc) = (c, b);
        let ((bx, by, bw), (cx, cy, cw)) = (snap(vb), snap(vc));
        // Pixel i's centre is at i·SUB + SUB/2: the pixels whose centres lie in the box.
        let half = 1i64 << (SUB_BITS - 1);
        let first = |lo: i64| (lo - half + (1 << SUB_BITS) - 1).div_euclid(1 << SUB_BITS);
        let last = |hi: i64| (hi - half).div_euclid(1 << SUB_BITS);
        let x0 = first(ax.min(bx).min(cx)).max(0);
        let x1 = last(ax.max(bx).max(cx)).min(self.width - 1);
        let y0 = first(ay.min(by).min(cy)).max(0);
        let y1 = last(ay.max(by).max(cy)).min(self.height - 1);
        if x0 > x1 || y0 > y1 {
            return;
        }
        self.stats.triangles_rasterized += 1;
        // Edge (p → q), weight of the opposite vertex: E(P) = (qx − px)(Py − py) − (qy − py)(Px − px).
        // Top edge: horizontal, going +x; left edge: going −y (for this winding in a y-down image).
        // A pixel centre exactly on an edge belongs to the triangle only for a top or left edge.
        let edge = |px: i64, py: i64, qx: i64, qy: i64| {
            let (dx, dy) = (qx - px, qy - py);
            let top_left = (dy == 0 && dx > 0) || dy < 0;
            let sx = x0 * (1 << SUB_BITS) + half;
            let sy = y0 * (1 << SUB_BITS) + half;
            let start = dx * (sy - py) - dy * (sx - px);
            (start, -dy << SUB_BITS, dx << SUB_BITS, i64::from(!top_left))
        };
        let (e0_row, e0_dx, e0_dy, t0) = edge(bx, by, cx, cy);
        let (e1_row, e1_dx, e1_dy, t1) = edge(cx, cy, ax, ay);
        let (e2_row, e2_dx, e2_dy, t2) = edge(ax, ay, bx, by);
        let inv_area = (1.0 / area as f64) as f32;
        let (mut r0, mut r1, mut r2) = (e0_row, e1_row, e2_row);
        let w_far = self.w_far;
        let width = self.width as usize;
        // Attributes over z, for perspective-correct interpolation.
        let (la, lb, lc) = (a.light * aw, vb.light * bw, vc.light * cw);
        let (ua, ub, uc) = (a.uv[0] * aw, vb.uv[0] * bw, vc.uv[0] * cw);
        let (va, vbv, vcv) = (a.uv[1] * aw, vb.uv[1] * bw, vc.uv[1] * cw);
        let (mut covered, mut written) = (0u64, 0u64);
        let edges = [(e0_dx, t0), (e1_dx, t1), (e2_dx, t2)];
        for y in y0..=y1 {
            // The row's covered span, solved exactly from the three edge functions (each linear in
            // x): the same pixels a test of every pixel would find, without walking the others.
            let (mut xs, mut xe) = (x0, x1);
            for (&(step, t), e) in edges.iter().zip([r0, r1, r2]) {
                if step > 0 {
                    // e + step·k ≥ t  ⇔  k ≥ ⌈(t − e) / step⌉.
                    xs = xs.max(x0 - (e - t).div_euclid(step));
                } else if step < 0 {
                    // e + step·k ≥ t  ⇔  k ≤ ⌊(e − t) / −step⌋.
                    xe = xe.min(x0 + (e - t).div_euclid(-step));
                } else if e < t {
                    xe = xs - 1;
                }
            }
            if xs <= xe {
                let k = xs - x0;
                let (mut e0, mut e1) = (r0 + e0_dx * k, r1 + e1_dx * k);
                let (first, last) = (y as usize * width + xs as usize, y as usize * width + xe as usize);
                covered += (last - first + 1) as u64;
                let depth = &mut self.winv[first..=last];
                let ids = &mut self.ids[first..=last];
                let rgb = &mut self.rgb[3 * first..3 * last + 3];
                for ((d, id_out), rgb_out) in depth.iter_mut().zip(ids.iter_mut()).zip(rgb.chunks_exact_mut(3)) {
                    let (l0, l1) = (e0 as f32 * inv_area, e1 as f32 * inv_area);
                    e0 += e0_dx;
                    e1 += e1_dx;
                    let l2 = 1.0 - l0 - l1;
                    let w = l0 * aw + l1 * bw + l2 * cw;
                    if w > *d && w >= w_far {
                        written += 1;
                        *d = w;
                        *id_out = id;
                        let colour = match paint {
                            Paint::Flat(rgb) => rgb,
                            Paint::Lit(rgb) => shade_rgb(rgb, (l0 * la + l1 * lb + l2 * lc) / w),
                            Paint::Textured(tex) => {
                                let z = 1.0 / w;
                                let u = (l0 * ua + l1 * ub + l2 * uc) * z;
                                let v = (l0 * va + l1 * vbv + l2 * vcv) * z;
                                shade_rgb(tex.sample(u, v), (l0 * la + l1 * lb + l2 * lc) * z)
                            }
                        };
                        rgb_out.copy_from_slice(&colour);
                    }
                }
            }
            r0 += e0_dy;
            r1 += e1_dy;
            r2 += e2_dy;
        }
        self.stats.fragments_covered += covered;
        self.stats.fragments_written += written;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vertex(p: [f32; 3]) -> ClipVertex {
        ClipVertex { p, light: 1.0, uv: [p[0], p[1]] }
    }

    /// Two triangles sharing an edge that crosses the near plane, the edge walked in opposite
    /// directions (as neighbours in a mesh do): the vertex that cutting makes on it is the same
    /// to the bit in both, so their rasterized edges meet without a crack.
    #[test]
    fn neighbours_cut_a_shared_edge_at_the_same_point() {
        let near = [
            Plane { n: [0.0, 0.0, 1.0], d: -0.1 },
            Plane { n: [0.0; 3], d: 1.0 },
            Plane { n: [0.0; 3], d: 1.0 },
            Plane { n: [0.0; 3], d: 1.0 },
            Plane { n: [0.0; 3], d: 1.0 },
        ];
        for k in 0..200 {
            let f = k as f32 * 0.0137;
            // The shared edge: p (in front, z > near) to q (behind the near plane).
            let p = [0.3 + f, -0.2 + 0.5 * f, 1.7 + 0.31 * f];
            let q = [-0.4 - 0.2 * f, 0.6 - f, -0.9 - 0.05 * f];
            let (left, right) = ([-1.0, 0.3 * f, 2.0], [1.5, -0.7, 1.3 + f]);
            let first = clip_polygon(&[vertex(p), vertex(q), vertex(left)], 1, &near);
            let second = clip_polygon(&[vertex(q), vertex(p), vertex(right)], 1, &near);
            // The vertices the cut made (on the near plane), as bits.
            let made = |(poly, n): ([ClipVertex; 9], usize)| -> Vec<[u32; 3]> {
                poly[..n].iter().filter(|v| (v.p[2] - 0.1).abs() < 1e-6).map(|v| v.p.map(f32::to_bits)).collect()
            };
            let (a, b) = (made(first), made(second));
            // Each polygon has two vertices on the near plane; exactly one is on the shared edge, and both polygons have it.
            assert!(a.iter().any(|v| b.contains(v)), "case {k}: {a:?} vs {b:?}");
        }
    }
}
