//! The arm world's cameras: a fixed overhead RGB-D camera over the table and shelf, and a wrist
//! camera on the flange looking along the tool, rendered on the CPU by `ferrobot-render` from
//! the physics' own shapes and poses. Books carry their colour on the covers and their title down
//! the spine (DejaVu Sans); every pixel knows which object it shows (object index + 1; fixtures
//! from 1000, the arm from 2000).

use ::nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use ferrobot_render::{
    Camera, CuboidFace, Intrinsics, ItemId, Material, Mesh, Renderer, RgbdImage, Scene, Surface, TextDirection,
    TextStyle, Texture,
};
use rapier3d::prelude::*;

use crate::convert::from_pose;
use crate::error::{Result, Sim3dError};
use crate::spec::ObjectKind;
use crate::view::shape_of;
use crate::world::{ArmWorld, Part};
use ferrobot_core::view3d::Shape3;

/// Object ids of fixtures start here.
pub const FIXTURE_ID: u32 = 1000;
/// Object ids of the arm's links, palm and pads start here.
pub const ARM_ID: u32 = 2000;

/// Texels of a spine's title per metre: fine enough that a camera held 25–40 cm from the spine
/// can read it (a 2 cm spine carries 40 texels across).
pub const SPINE_TEXELS_PER_M: f64 = 2000.0;

/// Which camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraName {
    /// Fixed, 1.6 m above the table, looking down over the table and the shelf.
    Overhead,
    /// On the flange beside the palm, looking along the tool axis.
    Wrist,
}

fn render_err(e: ferrobot_render::RenderError) -> Sim3dError {
    Sim3dError::Refused { what: "render".into(), reason: e.to_string() }
}

/// The two cameras and the scene they render, kept in step with a world.
pub struct Cameras {
    scene: Scene,
    /// (collider handle, item, the mesh's pose in the collider's frame).
    items: Vec<(ColliderHandle, ItemId, Isometry3<f64>)>,
    renderer: Renderer,
    intrinsics: Intrinsics,
    overhead: Camera,
    /// The wrist camera's pose in the flange frame.
    flange_from_wrist: Isometry3<f64>,
}

/// A part's colour as the cameras (and the dashboard's 3-D view) show it; a book's is its cover.
pub(crate) fn part_colour(part: &Part, world: &ArmWorld) -> [u8; 3] {
    match part {
        Part::Fixture(name) => match name.as_str() {
            "floor" => [110, 110, 115],
            "table" => [160, 120, 80],
            "pedestal" => [60, 60, 65],
            _ => [125, 90, 60],
        },
        Part::Link(_) => [185, 195, 205],
        Part::Palm => [50, 50, 55],
        Part::Pad(_) => [25, 25, 25],
        Part::Object(i) => world.objects().get(*i).map_or([200, 200, 200], |o| o.colour),
    }
}

fn material_for(part: &Part, world: &ArmWorld, scene: &mut Scene) -> Result<(Material, u32)> {
    let colour = part_colour(part, world);
    Ok(match part {
        Part::Fixture(_) => (Material::colour(colour), FIXTURE_ID),
        Part::Link(_) => (Material::colour(colour), ARM_ID),
        Part::Palm => (Material::colour(colour), ARM_ID + 10),
        Part::Pad(i) => (Material::colour(colour), ARM_ID + 11 + *i as u32),
        Part::Object(i) => {
            let o = &world.objects()[*i];
            let id = *i as u32 + 1;
            if o.spec.kind != ObjectKind::Book {
                return Ok((Material::colour(o.colour), id));
            }
            let cover = o.colour;
            let pages = [235, 228, 205];
            // The spine: the −y face standing on a shelf, the −x face lying on the table.
            let (spine_face, side_faces) = if o.half_extents[2] > o.half_extents[0] {
                (CuboidFace::NegY, [CuboidFace::PosX, CuboidFace::NegX])
            } else {
                (CuboidFace::NegX, [CuboidFace::PosZ, CuboidFace::NegZ])
            };
            let spine = match &o.spec.title {
                Some(title) => {
                    // Texels along the spine and across it. Standing, the title runs down the
                    // −y face (letters' tops towards +x); lying, along the −x face, whose
                    // texture runs along −y with +z up.
                    let along = ((o.spec.size_m[2] * SPINE_TEXELS_PER_M) as u32).max(8);
                    let across = ((o.spec.size_m[0] * SPINE_TEXELS_PER_M) as u32).max(8);
                    let light = u32::from(cover[0]) * 3 + u32::from(cover[1]) * 6 + u32::from(cover[2]) > 1280;
                    let ink = if light { [25, 25, 30] } else { [240, 232, 200] };
                    let style = TextStyle::new(across as f32 * 0.8, ink, cover);
                    let texture = if spine_face == CuboidFace::NegY {
                        Texture::text(title, &style.with_direction(TextDirection::TopToBottom), across, along)
                    } else {
                        Texture::text(title, &style, along, across)
                    };
                    Surface::Texture(scene.add_texture(texture.map_err(render_err)?))
                }
                None => Surface::Colour(cover),
            };
            let mut m = Material::colour(pages).with_face(spine_face.tag(), spine);
            for f in side_faces {
                m = m.with_face(f.tag(), Surface::Colour(cover));
            }
            (m, id)
        }
    })
}

/// A render mesh for a collider's shape and the mesh's pose in the collider's frame: the 3-D
/// view's shape ([`crate::view::shape_of`]) as triangles. Capsules are drawn as cylinders whose
/// rounded ends are left flat (a few pixels at 320×240); balls are not drawn.
fn mesh_for(shape: &dyn rapier3d::parry::shape::Shape) -> Option<(Mesh, Isometry3<f64>)> {
    let (shape, local) = shape_of(shape)?;
    let mesh = match shape {
        Shape3::Box { half_extents } => Mesh::cuboid(half_extents),
        Shape3::Cylinder { radius, half_height } => Mesh::cylinder(radius, half_height, 24),
        Shape3::Capsule { radius, half_height } => Mesh::cylinder(radius, (half_height + radius * 0.5).max(0.005), 16),
        Shape3::Sphere { .. } => return None,
    };
    mesh.ok().map(|m| (m, local))
}

impl Cameras {
    /// The cameras of `world` at `width` × `height` pixels (the 320 × 240 by default).
    pub fn new(world: &ArmWorld, width: u32, height: u32) -> Result<Cameras> {
        let intrinsics = Intrinsics::from_hfov(width, height, 70.0).map_err(render_err)?;
        let t = &world.spec().table;
        let s = &world.spec().shelf;
        let look =
            Point3::new(0.5 * (t.center_xy[0] + s.center_xy[0]), 0.5 * (t.center_xy[1] + s.center_xy[1]), t.height_m);
        let eye = Point3::new(look.x, look.y - 0.3, t.height_m + 1.6);
        let overhead = Camera::look_at(intrinsics, 0.05, 6.0, eye, look, Vector3::x()).map_err(render_err)?;
        // Beside the palm (6 cm off the tool axis along the flange's z), looking along the tool:
        // optical z = flange x, optical x = flange −y, optical y = z × x.
        let z = Vector3::x();
        let x = -Vector3::y();
        let y = z.cross(&x);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
        let flange_from_wrist =
            Isometry3::from_parts(Translation3::new(0.02, 0.0, -0.06), UnitQuaternion::from_rotation_matrix(&r));
        let mut scene = Scene::new();
        let mut items = Vec::new();
        let handles: Vec<(ColliderHandle, Part)> = world.part_handles();
        for (h, part) in handles {
            let Some(collider) = world.phys.colliders.get(h) else { continue };
            if matches!(&part, Part::Fixture(n) if n == "floor") {
                continue;
            }
            let Some((mesh, local)) = mesh_for(collider.shape()) else { continue };
            let (material, id) = material_for(&part, world, &mut scene)?;
            let mesh = scene.add_mesh(mesh);
            let pose = from_pose(collider.position()) * local;
            let item = scene.add_item(mesh, pose, material, id).map_err(render_err)?;
            items.push((h, item, local));
        }
        Ok(Cameras { scene, items, renderer: Renderer::new(), intrinsics, overhead, flange_from_wrist })
    }

    /// The camera `name` as it is now (the wrist camera moves with the flange).
    pub fn camera(&self, world: &ArmWorld, name: CameraName) -> Result<Camera> {
        Ok(match name {
            CameraName::Overhead => self.overhead.clone(),
            CameraName::Wrist => Camera::new(self.intrinsics, 0.02, 4.0, world.flange_pose() * self.flange_from_wrist)
                .map_err(render_err)?,
        })
    }

    /// Renders camera `name` of `world` now.
    pub fn render(&mut self, world: &ArmWorld, name: CameraName) -> Result<RgbdImage> {
        let camera = self.camera(world, name)?;
        self.render_from(world, &camera)
    }

    /// Renders `world` now as `camera` sees it (a camera held anywhere: the wrist camera brought
    /// to a spine, say).
    pub fn render_from(&mut self, world: &ArmWorld, camera: &Camera) -> Result<RgbdImage> {
        for (h, item, local) in &self.items {
            if let Some(c) = world.phys.colliders.get(*h) {
                self.scene.set_pose(*item, from_pose(c.position()) * local).map_err(render_err)?;
            }
        }
        self.renderer.render(&self.scene, camera).map_err(render_err)
    }
}
