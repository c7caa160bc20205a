//! What is drawn: meshes and textures held once, items that place them with a pose, a material
//! and an object id, and the light.

use nalgebra::{Isometry3, Vector3};

use crate::camera::check_pose;
use crate::{Mesh, RenderError};

/// An 8-bit sRGB colour, `[r, g, b]`.
pub type Rgb = [u8; 3];

/// An RGB texture, row 0 at the top; sampled nearest-texel with `u` across and `v` down, clamped to the edge.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Texture {
    /// A texture from `3 · width · height` bytes, row by row from the top.
    pub fn new(width: u32, height: u32, rgb: Vec<u8>) -> Result<Self, RenderError> {
        let expected = 3 * width as usize * height as usize;
        if width == 0 || height == 0 || rgb.len() != expected {
            return Err(RenderError::BadTexture { width, height, expected, got: rgb.len() });
        }
        Ok(Self { width, height, rgb })
    }

    /// A single-colour texture.
    pub fn solid(width: u32, height: u32, colour: Rgb) -> Result<Self, RenderError> {
        Self::new(width, height, colour.repeat(width as usize * height as usize))
    }

    /// A checkerboard of `cells_x × cells_y` squares of `cell` texels, `a` in the top-left one.
    pub fn checker(cells_x: u32, cells_y: u32, cell: u32, a: Rgb, b: Rgb) -> Result<Self, RenderError> {
        let (w, h) = (cells_x.saturating_mul(cell), cells_y.saturating_mul(cell));
        let mut rgb = Vec::with_capacity(3 * w as usize * h as usize);
        for y in 0..h {
            for x in 0..w {
                rgb.extend(if (x / cell + y / cell) % 2 == 0 { a } else { b });
            }
        }
        Self::new(w, h, rgb)
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, `3 · width · height` bytes.
    pub fn rgb(&self) -> &[u8] {
        &self.rgb
    }

    /// The texel under texture coordinates `(u, v)` (nearest, clamped).
    pub fn sample(&self, u: f32, v: f32) -> Rgb {
        // `as` saturates (and maps NaN to 0), so no coordinate indexes out of the buffer.
        let x = ((u * self.width as f32) as u32).min(self.width - 1) as usize;
        let y = ((v * self.height as f32) as u32).min(self.height - 1) as usize;
        let i = 3 * (y * self.width as usize + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

/// A handle to a mesh held by a [`Scene`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MeshId(pub(crate) usize);

/// A handle to a texture held by a [`Scene`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TextureId(pub(crate) usize);

/// A handle to an item of a [`Scene`] (for moving it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ItemId(pub(crate) usize);

/// How a surface looks before lighting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// One colour.
    Colour(Rgb),
    /// A texture over the mesh's UVs (a mesh without UVs samples texel (0, 0)).
    Texture(TextureId),
}

/// A mesh's look: a surface for every face tag, with per-tag exceptions (a book's cover and spine).
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// The surface of every face tag not named in `faces`.
    pub base: Surface,
    /// Exceptions, by face tag (e.g. [`CuboidFace::tag`](crate::CuboidFace::tag)); the last entry for a tag wins.
    pub faces: Vec<(u8, Surface)>,
}

impl Material {
    /// One colour all over.
    pub fn colour(rgb: Rgb) -> Self {
        Self { base: Surface::Colour(rgb), faces: Vec::new() }
    }

    /// One texture all over.
    pub fn texture(texture: TextureId) -> Self {
        Self { base: Surface::Texture(texture), faces: Vec::new() }
    }

    /// This material with face `tag` given its own surface.
    pub fn with_face(mut self, tag: u8, surface: Surface) -> Self {
        self.faces.push((tag, surface));
        self
    }

    /// The surface of face `tag`.
    pub fn surface(&self, tag: u8) -> Surface {
        self.faces.iter().rev().find(|(t, _)| *t == tag).map_or(self.base, |(_, s)| *s)
    }
}

/// A directional light plus ambient: a surface with unit normal `n` gets
/// `ambient + diffuse · max(0, n · towards_light)` times its colour (clamped to 255).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    /// Unit-or-not direction from the scene towards the light, in the world frame.
    pub towards_light: Vector3<f64>,
    /// Light on every surface, whatever its normal (≥ 0).
    pub ambient: f64,
    /// Strength of the directional light (≥ 0).
    pub diffuse: f64,
}

impl Default for Lighting {
    /// Light from above and a little to the side (world z up): no face of an axis-aligned box is
    /// unlit, and its top, sides and front differ.
    fn default() -> Self {
        Self { towards_light: Vector3::new(0.3, 0.5, 1.0), ambient: 0.35, diffuse: 0.65 }
    }
}

/// One drawn thing: a mesh at a pose with a material and an object id.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// The mesh drawn.
    pub mesh: MeshId,
    /// The mesh's frame in the world.
    pub world_from_item: Isometry3<f64>,
    /// Its look.
    pub material: Material,
    /// Its value in the object-id image (≥ 1; 0 is the background).
    pub object_id: u32,
    /// Drawn at all (a hidden item costs nothing).
    pub visible: bool,
}

/// Meshes and textures held once, the items that place them, the light and the background.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub(crate) meshes: Vec<Mesh>,
    pub(crate) textures: Vec<Texture>,
    pub(crate) items: Vec<Item>,
    lighting: Lighting,
    /// The colour of pixels where nothing is drawn.
    pub background: Rgb,
}

impl Default for Scene {
    fn default() -> Self {
        Self::new()
    }
}

impl Scene {
    /// An empty scene, default light, a dark grey background.
    pub fn new() -> Self {
        Self {
            meshes: Vec::new(),
            textures: Vec::new(),
            items: Vec::new(),
            lighting: Lighting::default(),
            background: [40, 40, 48],
        }
    }

    /// Holds a mesh (drawn by as many items as name it).
    pub fn add_mesh(&mut self, mesh: Mesh) -> MeshId {
        self.meshes.push(mesh);
        MeshId(self.meshes.len() - 1)
    }

    /// Holds a texture.
    pub fn add_texture(&mut self, texture: Texture) -> TextureId {
        self.textures.push(texture);
        TextureId(self.textures.len() - 1)
    }

    /// Places a mesh. Fails on an unknown mesh or texture, a non-finite pose, or object id 0.
    pub fn add_item(
        &mut self,
        mesh: MeshId,
        world_from_item: Isometry3<f64>,
        material: Material,
        object_id: u32,
    ) -> Result<ItemId, RenderError> {
        let item = Item { mesh, world_from_item, material, object_id, visible: true };
        self.check_item(self.items.len(), &item)?;
        self.items.push(item);
        Ok(ItemId(self.items.len() - 1))
    }

    fn check_item(&self, index: usize, item: &Item) -> Result<(), RenderError> {
        if item.mesh.0 >= self.meshes.len() {
            return Err(RenderError::UnknownHandle { what: "mesh", index: item.mesh.0, count: self.meshes.len() });
        }
        for surface in std::iter::once(&item.material.base).chain(item.material.faces.iter().map(|(_, s)| s)) {
            if let Surface::Texture(t) = surface {
                if t.0 >= self.textures.len() {
                    return Err(RenderError::UnknownHandle { what: "texture", index: t.0, count: self.textures.len() });
                }
            }
        }
        if item.object_id == 0 {
            return Err(RenderError::ReservedObjectId);
        }
        check_pose(&format!("item {index}"), &item.world_from_item)
    }

    /// Moves an item (each physics step, say).
    pub fn set_pose(&mut self, item: ItemId, world_from_item: Isometry3<f64>) -> Result<(), RenderError> {
        check_pose(&format!("item {}", item.0), &world_from_item)?;
        self.item_mut(item)?.world_from_item = world_from_item;
        Ok(())
    }

    /// Shows or hides an item.
    pub fn set_visible(&mut self, item: ItemId, visible: bool) -> Result<(), RenderError> {
        self.item_mut(item)?.visible = visible;
        Ok(())
    }

    /// Gives an item another material (checked as in [`Scene::add_item`]).
    pub fn set_material(&mut self, item: ItemId, material: Material) -> Result<(), RenderError> {
        let mut changed = self.item(item)?.clone();
        changed.material = material;
        self.check_item(item.0, &changed)?;
        self.items[item.0] = changed;
        Ok(())
    }

    fn item_mut(&mut self, item: ItemId) -> Result<&mut Item, RenderError> {
        let count = self.items.len();
        self.items.get_mut(item.0).ok_or(RenderError::UnknownHandle { what: "item", index: item.0, count })
    }

    /// An item.
    pub fn item(&self, item: ItemId) -> Result<&Item, RenderError> {
        self.items.get(item.0).ok_or(RenderError::UnknownHandle {
            what: "item",
            index: item.0,
            count: self.items.len(),
        })
    }

    /// The handle of the item added `index`-th (from 0), if there is one.
    pub fn item_id(&self, index: usize) -> Option<ItemId> {
        (index < self.items.len()).then_some(ItemId(index))
    }

    /// Every item, in drawing order.
    pub fn items(&self) -> &[Item] {
        &self.items
    }

    /// A held mesh.
    pub fn mesh(&self, mesh: MeshId) -> Result<&Mesh, RenderError> {
        self.meshes.get(mesh.0).ok_or(RenderError::UnknownHandle {
            what: "mesh",
            index: mesh.0,
            count: self.meshes.len(),
        })
    }

    /// Triangles the visible items hold (before culling).
    pub fn triangle_count(&self) -> usize {
        self.items.iter().filter(|i| i.visible).map(|i| self.meshes[i.mesh.0].triangles().len()).sum()
    }

    /// The light.
    pub fn lighting(&self) -> Lighting {
        self.lighting
    }

    /// Sets the light: a finite, non-zero direction, `ambient` and `diffuse` finite and ≥ 0.
    pub fn set_lighting(&mut self, lighting: Lighting) -> Result<(), RenderError> {
        let n = lighting.towards_light.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(RenderError::BadLighting {
                field: "towards_light",
                requirement: "finite and non-zero",
                value: n,
            });
        }
        for (field, value) in [("ambient", lighting.ambient), ("diffuse", lighting.diffuse)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(RenderError::BadLighting { field, requirement: "finite and ≥ 0", value });
            }
        }
        self.lighting = lighting;
        Ok(())
    }
}
