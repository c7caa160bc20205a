//! The renderer's benchmark: a representative shelf scene (issue 21's arm world) from an
//! overhead and a wrist-like camera, timed per 320×240 RGB-D frame.

use std::time::Instant;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::image::Fnv;
use crate::{
    Camera, CuboidFace, Intrinsics, Material, Mesh, RenderError, RenderStats, Renderer, Rgb, RgbdImage, Scene, Surface,
};

/// A scene with the cameras that look at it.
#[derive(Debug, Clone)]
pub struct BenchScene {
    /// What is drawn.
    pub scene: Scene,
    /// Named viewpoints.
    pub cameras: Vec<(String, Camera)>,
}

/// Settings of [`run_bench`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchConfig {
    /// Frames timed per camera (after one untimed frame that sizes the buffers).
    pub frames: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl Default for BenchConfig {
    fn default() -> Self {
        Self { frames: 200, width: 320, height: 240 }
    }
}

/// One camera's figures.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ViewReport {
    /// The camera's name.
    pub name: String,
    /// Median wall time per frame, milliseconds (machine-dependent).
    pub median_ms: f64,
    /// 95th percentile, milliseconds (machine-dependent).
    pub p95_ms: f64,
    /// Mean, milliseconds (machine-dependent).
    pub mean_ms: f64,
    /// The frame's counts (machine-independent).
    pub stats: RenderStats,
    /// Pixels with something in them (machine-independent).
    pub hit_pixels: usize,
    /// [`RgbdImage::content_hash`] of the frame, hex (machine-independent: same scene, same bytes).
    pub frame_hash: String,
}

/// What [`run_bench`] measured; the timings depend on the machine, every other field does not.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BenchReport {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Frames timed per camera.
    pub frames_per_view: usize,
    /// Items in the scene.
    pub items: usize,
    /// Triangles in the scene (before culling).
    pub triangles: usize,
    /// Per camera.
    pub views: Vec<ViewReport>,
    /// Median over every timed frame of every camera, milliseconds.
    pub median_ms: f64,
    /// 95th percentile over every timed frame, milliseconds.
    pub p95_ms: f64,
    /// The budget (issue 21: 320×240 RGB-D in ≤ 5 ms on one core), milliseconds.
    pub budget_ms: f64,
    /// FNV-1a over every view's frame hash: one number that changes when any pixel does.
    pub scene_hash: String,
}

/// Times the shelf scene: `frames` frames from each camera, one thread, buffers reused.
pub fn run_bench(config: &BenchConfig) -> Result<BenchReport, RenderError> {
    let bench = shelf_scene(config.width, config.height)?;
    let mut renderer = Renderer::new();
    let mut views = Vec::new();
    let mut all = Vec::new();
    let mut scene_hash = Fnv::new();
    for (name, camera) in &bench.cameras {
        let mut image = RgbdImage::blank(camera.clone())?;
        renderer.render_into(&bench.scene, camera, &mut image)?;
        let mut times = Vec::with_capacity(config.frames);
        for _ in 0..config.frames {
            let start = Instant::now();
            renderer.render_into(&bench.scene, camera, &mut image)?;
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
        all.extend_from_slice(&times);
        let hash = image.content_hash();
        scene_hash.write(&hash.to_le_bytes());
        views.push(ViewReport {
            name: name.clone(),
            median_ms: quantile(&mut times, 0.5),
            p95_ms: quantile(&mut times, 0.95),
            mean_ms: if times.is_empty() { 0.0 } else { times.iter().sum::<f64>() / times.len() as f64 },
            stats: renderer.stats(),
            hit_pixels: image.hit_count(),
            frame_hash: format!("{hash:016x}"),
        });
    }
    Ok(BenchReport {
        width: config.width,
        height: config.height,
        frames_per_view: config.frames,
        items: bench.scene.items().len(),
        triangles: bench.scene.triangle_count(),
        views,
        median_ms: quantile(&mut all, 0.5),
        p95_ms: quantile(&mut all, 0.95),
        budget_ms: 5.0,
        scene_hash: format!("{:016x}", scene_hash.0),
    })
}

/// Nearest-rank quantile (0 for no samples).
fn quantile(samples: &mut [f64], q: f64) -> f64 {
    if samples.is_empty() {
        return 0.0;
    }
    samples.sort_by(f64::total_cmp);
    let rank = ((q * samples.len() as f64).ceil() as usize).clamp(1, samples.len());
    samples[rank - 1]
}

/// A deterministic generator for the books' sizes and colours (splitmix64).
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The shelf's titles (public-domain books), one per spine with the `text` feature.
#[cfg(feature = "text")]
const TITLES: [&str; 40] = [
    "Moby-Dick",
    "Emma",
    "Dracula",
    "Ulysses",
    "Walden",
    "Middlemarch",
    "Persuasion",
    "Frankenstein",
    "Beowulf",
    "The Odyssey",
    "Candide",
    "Ivanhoe",
    "Jane Eyre",
    "Bleak House",
    "Little Women",
    "Kidnapped",
    "The Time Machine",
    "Treasure Island",
    "Great Expectations",
    "Wuthering Heights",
    "Don Quixote",
    "The Iliad",
    "Heart of Darkness",
    "Anna Karenina",
    "War and Peace",
    "Robinson Crusoe",
    "Hamlet",
    "Macbeth",
    "Paradise Lost",
    "The Republic",
    "Leviathan",
    "Origin of Species",
    "Gulliver's Travels",
    "Vanity Fair",
    "North and South",
    "The Jungle",
    "Silas Marner",
    "Cranford",
    "Kim",
    "Dubliners",
];

fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::translation(x, y, z)
}

/// The arm world of issue 21 (world z up, metres): a table (top at 0.75 m), a bookcase with three
/// shelves beside it, 40 books standing spine-out (per-face colours: spine, covers, page edges;
/// with the `text` feature each spine carries its title, a texture in DejaVu Sans),
/// two books, two boxes, two cylinders and a ball on the table, and an arm of 8 cylinder links;
/// seen by an overhead camera (above the table's front edge, looking down at the table and
/// the shelves' front) and a wrist-like camera at the arm's last link, close to the shelf. Object ids: table 1,
/// bookcase 2, books 100…, arm links 200…, table objects 300….
pub fn shelf_scene(width: u32, height: u32) -> Result<BenchScene, RenderError> {
    let mut scene = Scene::new();
    let wood: Rgb = [140, 100, 60];
    let dark_wood: Rgb = [100, 70, 45];
    let boxed = |scene: &mut Scene,
                 half: [f64; 3],
                 pose: Isometry3<f64>,
                 material: Material,
                 id: u32|
     -> Result<(), RenderError> {
        let mesh = scene.add_mesh(Mesh::cuboid(half)?);
        scene.add_item(mesh, pose, material, id).map(|_| ())
    };
    // The floor, far below everything else.
    boxed(&mut scene, [2.0, 2.0, 0.01], at(0.5, 0.3, -0.01), Material::colour([90, 90, 95]), 3)?;
    // Table: top and four legs.
    boxed(&mut scene, [0.6, 0.4, 0.02], at(0.6, 0.0, 0.73), Material::colour(wood), 1)?;
    for (x, y) in [(0.05, -0.35), (1.15, -0.35), (0.05, 0.35), (1.15, 0.35)] {
        boxed(&mut scene, [0.025, 0.025, 0.355], at(x, y, 0.355), Material::colour(dark_wood), 1)?;
    }
    // Bookcase at y ≈ 0.75, open towards −y: two sides, a back, a bottom, two shelves, a top.
    let (bx, by, bw, bd, bh) = (0.6, 0.75, 0.9, 0.3, 1.2);
    boxed(&mut scene, [0.01, bd / 2.0, bh / 2.0], at(bx - bw / 2.0 - 0.01, by, bh / 2.0), Material::colour(wood), 2)?;
    boxed(&mut scene, [0.01, bd / 2.0, bh / 2.0], at(bx + bw / 2.0 + 0.01, by, bh / 2.0), Material::colour(wood), 2)?;
    boxed(
        &mut scene,
        [bw / 2.0, 0.005, bh / 2.0],
        at(bx, by + bd / 2.0 + 0.005, bh / 2.0),
        Material::colour(dark_wood),
        2,
    )?;
    let shelf_tops = [0.06, 0.46, 0.86];
    for z in shelf_tops.iter().chain(&[bh + 0.01]) {
        boxed(&mut scene, [bw / 2.0, bd / 2.0, 0.01], at(bx, by, z - 0.01), Material::colour(wood), 2)?;
    }
    // 40 books: 14 + 13 + 13, standing on the shelves, spines (the −Y face) out.
    let mut mix = Mix(21);
    let mut id = 100;
    #[cfg(feature = "text")]
    let font = crate::Font::dejavu_sans()?;
    for (shelf, count) in shelf_tops.iter().zip([14, 13, 13]) {
        let mut x = bx - bw / 2.0 + 0.01;
        for _ in 0..count {
            let (t, h, d) = (mix.range(0.01, 0.07), mix.range(0.15, 0.30), mix.range(0.14, 0.24));
            let spine: Rgb = [mix.range(30.0, 230.0) as u8, mix.range(30.0, 230.0) as u8, mix.range(30.0, 230.0) as u8];
            let cover = spine.map(|c| (f64::from(c) * 0.8) as u8);
            let pages: Rgb = [235, 228, 205];
            #[cfg(feature = "text")]
            let spine_surface = {
                // The title down the spine, about 600 texels per metre, in ink that stands out from the spine.
                let (tw, th) = (((t * 600.0) as u32).max(8), (h * 600.0) as u32);
                let light = u32::from(spine[0]) * 3 + u32::from(spine[1]) * 6 + u32::from(spine[2]) > 1280;
                let ink = if light { [25, 25, 30] } else { [240, 232, 200] };
                let style = crate::TextStyle::new(tw as f32 * 0.8, ink, spine)
                    .with_direction(crate::TextDirection::TopToBottom);
                let title = TITLES[(id - 100) as usize % TITLES.len()];
                Surface::Texture(scene.add_texture(crate::Texture::text_with_font(&font, title, &style, tw, th)?))
            };
            #[cfg(not(feature = "text"))]
            let spine_surface = Surface::Colour(spine);
            let material = Material::colour(pages)
                .with_face(CuboidFace::NegY.tag(), spine_surface)
                .with_face(CuboidFace::PosX.tag(), Surface::Colour(cover))
                .with_face(CuboidFace::NegX.tag(), Surface::Colour(cover));
            boxed(
                &mut scene,
                [t / 2.0, d / 2.0, h / 2.0],
                at(x + t / 2.0, by - bd / 2.0 + d / 2.0 + 0.01, shelf + h / 2.0),
                material,
                id,
            )?;
            x += t + 0.002;
            id += 1;
        }
    }
    // The arm: 8 cylinder links between joint points, from a base on the table towards the shelf.
    let joints = [
        Point3::new(0.30, -0.10, 0.75),
        Point3::new(0.30, -0.10, 0.84),
        Point3::new(0.30, -0.02, 0.84),
        Point3::new(0.45, 0.10, 1.15),
        Point3::new(0.52, 0.18, 0.95),
        Point3::new(0.56, 0.24, 0.95),
        Point3::new(0.56, 0.28, 0.92),
        Point3::new(0.56, 0.32, 0.92),
        Point3::new(0.56, 0.36, 0.92),
    ];
    let radii = [0.06, 0.055, 0.05, 0.045, 0.04, 0.04, 0.035, 0.03];
    for (k, (pair, r)) in joints.windows(2).zip(radii).enumerate() {
        let d = pair[1] - pair[0];
        let mid = pair[0] + d / 2.0;
        let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(UnitQuaternion::identity);
        let mesh = scene.add_mesh(Mesh::cylinder(r, d.norm() / 2.0, 24)?);
        let colour = if k % 2 == 0 { [170, 180, 190] } else { [40, 90, 160] };
        scene.add_item(
            mesh,
            Isometry3::from_parts(Translation3::from(mid.coords), rotation),
            Material::colour(colour),
            200 + k as u32,
        )?;
    }
    // On the table: two books lying flat, two boxes, two cylinders, a ball.
    let lying = Material::colour([235, 228, 205]).with_face(CuboidFace::PosZ.tag(), Surface::Colour([180, 40, 40]));
    boxed(&mut scene, [0.1, 0.07, 0.015], at(0.75, -0.15, 0.765), lying.clone(), 300)?;
    boxed(
        &mut scene,
        [0.09, 0.12, 0.02],
        at(0.95, 0.1, 0.77),
        lying.with_face(CuboidFace::PosZ.tag(), Surface::Colour([40, 120, 60])),
        301,
    )?;
    boxed(&mut scene, [0.05, 0.05, 0.05], at(0.85, -0.25, 0.80), Material::colour([200, 160, 40]), 302)?;
    boxed(&mut scene, [0.08, 0.04, 0.03], at(1.0, -0.2, 0.78), Material::colour([120, 60, 150]), 303)?;
    for (k, (x, y, r, hh)) in [(0.65, 0.15, 0.035, 0.06), (1.05, 0.25, 0.05, 0.04)].into_iter().enumerate() {
        let mesh = scene.add_mesh(Mesh::cylinder(r, hh, 24)?);
        scene.add_item(mesh, at(x, y, 0.75 + hh), Material::colour([60, 160, 170]), 304 + k as u32)?;
    }
    let ball = scene.add_mesh(Mesh::sphere(0.04, 16)?);
    scene.add_item(ball, at(0.45, -0.3, 0.79), Material::colour([220, 90, 30]), 306)?;

    let overhead = Camera::look_at(
        Intrinsics::from_hfov(width, height, 75.0)?,
        0.05,
        10.0,
        Point3::new(0.6, -0.55, 2.1),
        Point3::new(0.6, 0.3, 0.6),
        Vector3::y(),
    )?;
    let wrist = Camera::look_at(
        Intrinsics::from_hfov(width, height, 80.0)?,
        0.02,
        5.0,
        Point3::new(0.56, 0.38, 0.92),
        Point3::new(0.55, 0.75, 0.70),
        Vector3::z(),
    )?;
    Ok(BenchScene { scene, cameras: vec![("overhead".into(), overhead), ("wrist".into(), wrist)] })
}
