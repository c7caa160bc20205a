//! A CPU z-buffer rasterizer for RGB-D camera images of a 3-D world: what a fixed overhead
//! camera and a wrist camera see of the arm world (issue 21), on one core, deterministic to the byte.
//!
//! - **Cameras** ([`Camera`], [`Intrinsics`]): pinhole, in the ROS optical convention — the
//!   camera frame has z forward, x right, y down; `world_from_camera` is its pose; integer image
//!   coordinates are pixel centres (OpenCV's convention). [`Camera::look_at`] aims one.
//! - **Geometry** ([`Mesh`]): triangle meshes, counter-clockwise outside, smooth or flat, with
//!   UVs and per-triangle face tags; [`Mesh::cuboid`] (faces tagged by [`CuboidFace`]),
//!   [`Mesh::cylinder`], [`Mesh::sphere`], [`Mesh::quad`].
//! - **Scenes** ([`Scene`]): meshes and [`Texture`]s held once, items placing them with a pose, a
//!   [`Material`] (a colour or texture, per face tag: a book's spine and covers) and an object id;
//!   Lambert + ambient light ([`Lighting`]).
//! - **Frames** ([`RgbdImage`]): RGB8, depth in metres along the optical axis (`f32`, 0 = no
//!   return, [`NO_RETURN`]), object ids (0 = background); PNGs (`rgb8`, `16UC1` millimetres),
//!   back-projection and point clouds.
//! - **Text** (feature `text`, on by default): `Texture::text` draws a title in a real font
//!   (DejaVu Sans, shipped in the crate) for a book's spine or cover.
//!
//! The rasterizer ([`Renderer`]) culls back faces, clips at the near plane in the camera frame
//! (a triangle through the camera plane is cut, not projected through infinity), interpolates
//! depth perspective-correctly, and walks each triangle's bounding box with exact integer edge
//! functions under the top-left fill rule, so triangles that share an edge neither crack nor
//! overlap. [`run_bench`] times issue 21's shelf scene ([`shelf_scene`]).
//!
//! ```
//! use ferrobot_render::{Camera, Intrinsics, Material, Mesh, Renderer, Scene};
//! use nalgebra::{Isometry3, Point3, Vector3};
//!
//! let mut scene = Scene::new();
//! let cube = scene.add_mesh(Mesh::cuboid([0.1, 0.1, 0.1])?);
//! scene.add_item(cube, Isometry3::translation(0.0, 0.0, 0.1), Material::colour([200, 30, 30]), 7)?;
//! // 1 m above the cube, looking straight down, the image's top towards +y.
//! let camera = Camera::look_at(
//!     Intrinsics::from_hfov(320, 240, 60.0)?,
//!     0.05,
//!     10.0,
//!     Point3::new(0.0, 0.0, 1.0),
//!     Point3::origin(),
//!     Vector3::y(),
//! )?;
//! let frame = Renderer::new().render(&scene, &camera)?;
//! // The image centre sees the cube's top, 0.8 m below the camera.
//! assert_eq!(frame.id(160, 120), Some(7));
//! assert!((frame.depth(160, 120).unwrap() - 0.8).abs() < 1e-5);
//! let point = frame.back_project(160, 120).unwrap();
//! assert!((camera.world_from_camera * point).z - 0.2 < 1e-5);
//! let _png = frame.depth_png_mm16()?;
//! # Ok::<(), ferrobot_render::RenderError>(())
//! ```
#![deny(missing_docs)]

mod bench;
mod camera;
mod error;
mod image;
mod mesh;
mod raster;
mod scene;
#[cfg(feature = "text")]
mod text;

pub use bench::{BenchConfig, BenchReport, BenchScene, ViewReport, run_bench, shelf_scene};
pub use camera::{Camera, Intrinsics, MAX_IMAGE_SIDE, look_at_pose};
pub use error::RenderError;
pub use image::{NO_RETURN, RgbdImage};
pub use mesh::{CuboidFace, Mesh, cylinder_face};
pub use raster::{RenderStats, Renderer};
pub use scene::{Item, ItemId, Lighting, Material, MeshId, Rgb, Scene, Surface, Texture, TextureId};
#[cfg(feature = "text")]
pub use text::{Font, TextDirection, TextStyle};
