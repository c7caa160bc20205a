//! The renderer's behaviour: exact depth, coverage against analytic areas, occlusion, watertight
//! edges, near-plane clipping, back-projection onto the surfaces, determinism, texture placement,
//! shading, PNG output and the error messages.

use ferrobot_render::{
    BenchConfig, Camera, CuboidFace, Intrinsics, Lighting, Material, Mesh, RenderError, Renderer, RgbdImage, Scene,
    Surface, Texture, run_bench, shelf_scene,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

const W: u32 = 320;
const H: u32 = 240;

/// A camera at the world origin looking along +z (the optical frame is the world frame).
fn camera_at_origin(k: Intrinsics) -> Camera {
    Camera::new(k, 0.05, 50.0, Isometry3::identity()).unwrap()
}

fn intrinsics() -> Intrinsics {
    Intrinsics::new(250.0, 250.0, 159.5, 119.5, W, H).unwrap()
}

/// A pose whose +Z axis points along −z of the world (towards a camera at the origin looking along +z).
fn facing_origin(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn render(scene: &Scene, camera: &Camera) -> (RgbdImage, ferrobot_render::RenderStats) {
    let mut r = Renderer::new();
    let image = r.render(scene, camera).unwrap();
    (image, r.stats())
}

fn flat_light(scene: &mut Scene) {
    scene.set_lighting(Lighting { towards_light: Vector3::z(), ambient: 1.0, diffuse: 0.0 }).unwrap();
}

#[test]
fn a_plane_facing_the_camera_reads_its_distance_at_every_covered_pixel() {
    for d in [0.3, 1.7, 9.5] {
        let mut scene = Scene::new();
        let quad = scene.add_mesh(Mesh::quad(0.2 * d, 0.15 * d).unwrap());
        scene.add_item(quad, facing_origin(0.01, -0.02, d), Material::colour([200, 200, 200]), 5).unwrap();
        let (image, _) = render(&scene, &camera_at_origin(intrinsics()));
        // 0.4d × 0.3d at distance d: 100 × 75 pixels of 250 px focal length.
        let hits = image.hit_count();
        assert!((hits as i64 - 7500).abs() <= 176, "d = {d}: {hits} pixels");
        for (i, &depth) in image.depth_m.iter().enumerate() {
            if image.object_id[i] == 5 {
                assert!(((f64::from(depth) - d) / d).abs() < 1e-5, "d = {d}: pixel {i} reads {depth}");
            } else {
                assert_eq!(depth, 0.0, "pixel {i} has no hit but a depth");
            }
        }
    }
}

/// Pixel centres inside a convex polygon given counter-clockwise or clockwise, and its area and perimeter.
fn hull(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let mut lower: Vec<(f64, f64)> = Vec::new();
    for &q in &p {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], q) <= 0.0 {
            lower.pop();
        }
        lower.push(q);
    }
    let mut upper: Vec<(f64, f64)> = Vec::new();
    for &q in p.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], q) <= 0.0 {
            upper.pop();
        }
        upper.push(q);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

fn area_and_perimeter(poly: &[(f64, f64)]) -> (f64, f64) {
    let mut area = 0.0;
    let mut perimeter = 0.0;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        area += a.0 * b.1 - b.0 * a.1;
        perimeter += ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    }
    (area.abs() / 2.0, perimeter)
}

#[test]
fn a_cubes_silhouette_matches_its_projected_area_within_the_edge_band() {
    let half = 0.25;
    let poses = [
        Isometry3::translation(0.0, 0.0, 2.0),
        Isometry3::from_parts(Translation3::new(0.1, -0.05, 1.6), UnitQuaternion::from_euler_angles(0.4, 0.7, 0.2)),
        Isometry3::from_parts(Translation3::new(-0.3, 0.2, 3.0), UnitQuaternion::from_euler_angles(-0.9, 0.3, 1.1)),
    ];
    for pose in poses {
        let mut scene = Scene::new();
        let cube = scene.add_mesh(Mesh::cuboid([half; 3]).unwrap());
        scene.add_item(cube, pose, Material::colour([10, 200, 10]), 1).unwrap();
        let camera = camera_at_origin(intrinsics());
        let (image, _) = render(&scene, &camera);
        let mut corners = Vec::new();
        for sx in [-half, half] {
            for sy in [-half, half] {
                for sz in [-half, half] {
                    corners.push(camera.project_world(&(pose * Point3::new(sx, sy, sz))).unwrap());
                }
            }
        }
        let (area, perimeter) = area_and_perimeter(&hull(&corners));
        let hits = image.hit_count() as f64;
        // Pixel centres inside a convex polygon: its area, give or take half a pixel along its outline.
        assert!(
            (hits - area).abs() <= perimeter / 2.0,
            "{hits} pixels, projected area {area:.1}, perimeter {perimeter:.1}"
        );
        assert!(area > 2500.0, "the test needs a large silhouette: {area}");
    }
}

#[test]
fn the_nearer_surface_wins_whatever_the_drawing_order() {
    let build = |near_first: bool| {
        let mut scene = Scene::new();
        let quad = scene.add_mesh(Mesh::quad(0.5, 0.5).unwrap());
        let near = (facing_origin(-0.2, 0.0, 1.0), Material::colour([255, 0, 0]), 1);
        let far = (facing_origin(0.2, 0.0, 2.0), Material::colour([0, 0, 255]), 2);
        let order = if near_first { [near, far] } else { [far, near] };
        for (pose, material, id) in order {
            scene.add_item(quad, pose, material, id).unwrap();
        }
        render(&scene, &camera_at_origin(intrinsics())).0
    };
    let (a, b) = (build(true), build(false));
    assert_eq!(a.content_hash(), b.content_hash());
    assert_eq!(a.rgb, b.rgb);
    // The image centre sees both quads; the near one wins.
    assert_eq!(a.id(160, 120), Some(1));
    assert!((a.depth(160, 120).unwrap() - 1.0).abs() < 1e-6);
    // Far right only the far one.
    assert_eq!(a.id(240, 120), Some(2));
    assert!((a.depth(240, 120).unwrap() - 2.0).abs() < 1e-5);
    assert!(a.object_id.contains(&1) && a.object_id.contains(&2));

    // Inside one mesh (one item, so no sorting of items can help): two overlapping squares, the
    // near one tagged 0 (red), the far one tagged 1 (blue), their triangles in either order.
    let square = Mesh::quad(0.5, 0.5).unwrap();
    let placed = |pose: Isometry3<f64>| -> Vec<[f32; 3]> {
        square
            .positions()
            .iter()
            .map(|p| (pose * Point3::from(Vector3::from(*p).cast::<f64>())).cast::<f32>().coords.into())
            .collect()
    };
    let build = |near_first: bool| {
        let (near, far) = (placed(facing_origin(-0.2, 0.0, 1.0)), placed(facing_origin(0.2, 0.0, 2.0)));
        let positions = if near_first { [near, far].concat() } else { [far, near].concat() };
        let t = square.triangles();
        let triangles = [t.to_vec(), t.iter().map(|tri| tri.map(|i| i + 4)).collect()].concat();
        let tags = if near_first { vec![0, 0, 1, 1] } else { vec![1, 1, 0, 0] };
        let mut scene = Scene::new();
        flat_light(&mut scene);
        let mesh = scene.add_mesh(Mesh::with_attributes(positions, None, None, triangles, tags).unwrap());
        let material = Material::colour([255, 0, 0]).with_face(1, Surface::Colour([0, 0, 255]));
        scene.add_item(mesh, Isometry3::identity(), material, 1).unwrap();
        render(&scene, &camera_at_origin(intrinsics())).0
    };
    let (a, b) = (build(true), build(false));
    assert_eq!(a.content_hash(), b.content_hash());
    assert_eq!(a.colour(160, 120), Some([255, 0, 0]));
    assert_eq!(a.colour(240, 120), Some([0, 0, 255]));
}

/// A grid of `n × n` quads in the plane z = 0 of its frame (facing +z), two triangles each,
/// inner vertices moved by up to `jitter` of a cell.
fn grid(n: u32, half: f32, jitter: f32) -> Mesh {
    let mut positions = Vec::new();
    let mut seed = 7u32;
    let mut rand = || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (seed >> 8) as f32 / (1 << 24) as f32 - 0.5
    };
    let cell = 2.0 * half / n as f32;
    for j in 0..=n {
        for i in 0..=n {
            let inner = i > 0 && i < n && j > 0 && j < n;
            let (dx, dy) = if inner { (rand() * jitter * cell, rand() * jitter * cell) } else { (0.0, 0.0) };
            positions.push([-half + i as f32 * cell + dx, -half + j as f32 * cell + dy, 0.0]);
        }
    }
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i, (j + 1) * (n + 1) + i + 1);
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    Mesh::new(positions, triangles).unwrap()
}

#[test]
fn triangles_sharing_edges_cover_every_pixel_exactly_once() {
    // A quad as two triangles, filling the whole image: each pixel is covered once, by one of them.
    let mut scene = Scene::new();
    let quad = scene.add_mesh(Mesh::quad(5.0, 5.0).unwrap());
    scene.add_item(quad, facing_origin(0.0, 0.0, 1.0), Material::colour([1, 2, 3]), 1).unwrap();
    let (image, stats) = render(&scene, &camera_at_origin(intrinsics()));
    assert_eq!(stats.fragments_covered, u64::from(W * H));
    assert_eq!(image.hit_count(), (W * H) as usize);

    // An edge exactly through a column (row) of pixel centres gives them to the triangle on its
    // left (below a top edge): a 10 × 10 px square from centre 160 to centre 170 holds columns
    // 160…169 and rows 120…129.
    let on_centres = Intrinsics::new(100.0, 100.0, 160.0, 120.0, W, H).unwrap();
    let mut scene = Scene::new();
    let square = scene.add_mesh(Mesh::quad(0.05, 0.05).unwrap());
    scene.add_item(square, facing_origin(0.05, 0.05, 1.0), Material::colour([1, 2, 3]), 1).unwrap();
    let (image, stats) = render(&scene, &camera_at_origin(on_centres));
    assert_eq!((image.hit_count(), stats.fragments_covered), (100, 100));
    for (u, v, hit) in
        [(160, 120, true), (169, 129, true), (170, 120, false), (160, 130, false), (159, 125, false), (165, 119, false)]
    {
        assert_eq!(image.id(u, v) == Some(1), hit, "({u}, {v})");
    }

    // Grids whose edges run exactly through pixel centres (cells of 10 px with the principal point on
    // a pixel centre; the diagonals too), and jittered grids, straight-on and tilted: no pixel is
    // missed, none is covered twice.
    let tilted = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 1.5),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI + 0.5, 0.3, 0.2),
    );
    for (k, mesh, pose) in [
        (on_centres, grid(40, 2.0, 0.0), facing_origin(0.0, 0.0, 1.0)),
        (on_centres, grid(40, 2.0, 0.5), facing_origin(0.0, 0.0, 1.0)),
        (intrinsics(), grid(80, 6.0, 0.5), tilted),
    ] {
        let mut scene = Scene::new();
        let m = scene.add_mesh(mesh);
        scene.add_item(m, pose, Material::colour([9, 9, 9]), 1).unwrap();
        let (image, stats) = render(&scene, &camera_at_origin(k));
        assert_eq!(image.hit_count(), (W * H) as usize, "a crack");
        assert_eq!(stats.fragments_covered, u64::from(W * H), "a pixel covered twice");
        // The jitter folds no triangle over (which would cover pixels twice by rights).
        assert_eq!(stats.triangles_backfacing, 0, "{stats:?}");
        assert!(stats.triangles_rasterized > 300, "{stats:?}");
    }
}

#[test]
fn a_floor_through_the_camera_plane_is_clipped_not_exploded() {
    // A camera 1 m above a 40 m floor, looking level: the floor passes under and behind it.
    let mut scene = Scene::new();
    let floor = scene.add_mesh(Mesh::quad(20.0, 20.0).unwrap());
    scene.add_item(floor, Isometry3::identity(), Material::colour([100, 100, 100]), 1).unwrap();
    let camera = Camera::look_at(
        intrinsics(),
        0.05,
        100.0,
        Point3::new(0.0, 0.0, 1.0),
        Point3::new(5.0, 0.0, 1.0),
        Vector3::z(),
    )
    .unwrap();
    let (image, stats) = render(&scene, &camera);
    assert!(stats.triangles_clipped >= 1, "{stats:?}");
    let k = camera.intrinsics;
    for v in 0..H {
        for u in 0..W {
            let d = image.depth(u, v).unwrap();
            assert!(d.is_finite());
            if f64::from(v) < k.cy + 1.0 {
                // At and above the horizon the floor is 20 m or more away, or not there.
                assert!(d == 0.0 || d > 15.0, "({u}, {v}) reads {d}");
            } else {
                // Below it: depth = fy · height / (v − cy), the ray's hit on the floor (which ends at 20 m).
                let expected = k.fy * 1.0 / (f64::from(v) - k.cy);
                let on_floor = ((f64::from(d) - expected) / expected).abs() < 1e-4;
                assert!(on_floor || (d == 0.0 && expected > 19.5), "({u}, {v}) reads {d}, expected {expected}");
            }
        }
    }
    // A quad wholly nearer than the near plane, and one behind the camera: nothing.
    let mut scene = Scene::new();
    let quad = scene.add_mesh(Mesh::quad(1.0, 1.0).unwrap());
    scene.add_item(quad, facing_origin(0.0, 0.0, 0.03), Material::colour([1, 1, 1]), 1).unwrap();
    scene.add_item(quad, Isometry3::translation(0.0, 0.0, -1.0), Material::colour([1, 1, 1]), 2).unwrap();
    assert_eq!(render(&scene, &camera_at_origin(intrinsics())).0.hit_count(), 0);
    // A quad tilted through the near plane: what is drawn is no nearer than it.
    let mut scene = Scene::new();
    let quad = scene.add_mesh(Mesh::quad(0.2, 0.2).unwrap());
    let pose = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.05),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI - 1.2, 0.0, 0.0),
    );
    scene.add_item(quad, pose, Material::colour([1, 1, 1]), 1).unwrap();
    let (image, stats) = render(&scene, &camera_at_origin(intrinsics()));
    assert!(stats.triangles_clipped >= 1 && image.hit_count() > 1000, "{stats:?}, {} hits", image.hit_count());
    assert!(image.depth_m.iter().all(|&d| d == 0.0 || d >= 0.05 * (1.0 - 1e-4)));
}

#[test]
fn back_projected_pixels_lie_on_the_rendered_surfaces() {
    let mut scene = Scene::new();
    let half = [0.15, 0.1, 0.2];
    let cube = scene.add_mesh(Mesh::cuboid(half).unwrap());
    let cube_pose =
        Isometry3::from_parts(Translation3::new(0.2, 0.1, 0.3), UnitQuaternion::from_euler_angles(0.3, -0.2, 0.8));
    scene.add_item(cube, cube_pose, Material::colour([200, 0, 0]), 1).unwrap();
    let plane = scene.add_mesh(Mesh::quad(1.5, 1.5).unwrap());
    let plane_pose =
        Isometry3::from_parts(Translation3::new(0.0, 0.0, -0.1), UnitQuaternion::from_euler_angles(0.1, 0.05, 0.0));
    scene.add_item(plane, plane_pose, Material::colour([0, 200, 0]), 2).unwrap();
    let camera = Camera::look_at(
        intrinsics(),
        0.05,
        20.0,
        Point3::new(1.2, -0.9, 1.4),
        Point3::new(0.1, 0.1, 0.1),
        Vector3::z(),
    )
    .unwrap();
    let (image, _) = render(&scene, &camera);
    let points = image.point_cloud_world();
    assert_eq!(points.len(), image.hit_count());
    assert_eq!(image.point_cloud().len(), points.len());
    let mut seen = [0usize; 3];
    for (p, id) in points {
        let error = match id {
            1 => {
                let q = cube_pose.inverse_transform_point(&p);
                let inside = (0..3).map(|k| half[k] - q[k].abs()).fold(f64::INFINITY, f64::min);
                let outside = (0..3).map(|k| (q[k].abs() - half[k]).max(0.0).powi(2)).sum::<f64>().sqrt();
                if inside > 0.0 { inside } else { outside }
            }
            2 => plane_pose.inverse_transform_point(&p).z.abs(),
            other => panic!("id {other}"),
        };
        assert!(error < 1e-3, "object {id}: {p} is {error} m off its surface");
        seen[id as usize] += 1;
    }
    assert!(seen[1] > 1000 && seen[2] > 10_000, "{seen:?}");
}

#[test]
fn the_same_scene_gives_the_same_bytes_and_a_moved_item_does_not() {
    let bench = shelf_scene(W, H).unwrap();
    for (name, camera) in &bench.cameras {
        let a = Renderer::new().render(&bench.scene, camera).unwrap();
        let mut renderer = Renderer::new();
        let mut b = RgbdImage::blank(camera.clone()).unwrap();
        // Twice into the same buffers: the second frame starts from the first's leftovers.
        renderer.render_into(&bench.scene, camera, &mut b).unwrap();
        renderer.render_into(&bench.scene, camera, &mut b).unwrap();
        assert_eq!(a.content_hash(), b.content_hash(), "{name}");
        assert_eq!(a.rgb_png().unwrap(), b.rgb_png().unwrap(), "{name}");
        assert_eq!(a.depth_png_mm16().unwrap(), b.depth_png_mm16().unwrap(), "{name}");
        assert!(a.hit_count() > (W * H / 2) as usize, "{name}: {}", a.hit_count());
    }
    // Pull out (5 cm towards the arm) the book the wrist camera sees most of.
    let (name, camera) = &bench.cameras[1];
    let a = Renderer::new().render(&bench.scene, camera).unwrap();
    let mut counts = std::collections::BTreeMap::new();
    for &id in a.object_id.iter().filter(|id| (100..140).contains(*id)) {
        *counts.entry(id).or_insert(0usize) += 1;
    }
    let (&most, _) = counts.iter().max_by_key(|(_, n)| **n).unwrap();
    let index = bench.scene.items().iter().position(|i| i.object_id == most).unwrap();
    let mut moved = bench.scene.clone();
    let book = moved.item_id(index).unwrap();
    let pose = moved.item(book).unwrap().world_from_item;
    moved.set_pose(book, Translation3::new(0.0, -0.05, 0.0) * pose).unwrap();
    let b = Renderer::new().render(&moved, camera).unwrap();
    assert_ne!(a.content_hash(), b.content_hash(), "{name}: moving a book changed nothing");
}

/// A 2 × 2 texture: red top-left, green top-right, blue bottom-left, white bottom-right.
fn quadrants() -> Texture {
    let (r, g, b, w) = ([255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]);
    Texture::new(2, 2, [r, g, b, w].concat()).unwrap()
}

#[test]
fn texels_land_where_the_face_orientation_says() {
    let expected =
        [((80, 60), [255, 0, 0]), ((240, 60), [0, 255, 0]), ((80, 180), [0, 0, 255]), ((240, 180), [255, 255, 255])];
    // Every cuboid face, seen from outside with the image's up along the face's texture up.
    for face in CuboidFace::ALL {
        let mut scene = Scene::new();
        flat_light(&mut scene);
        let tex = scene.add_texture(quadrants());
        let cube = scene.add_mesh(Mesh::cuboid([0.5; 3]).unwrap());
        let material = Material::colour([50, 50, 50]).with_face(face.tag(), Surface::Texture(tex));
        scene.add_item(cube, Isometry3::identity(), material, 1).unwrap();
        let n = face.normal().cast::<f64>();
        let camera = Camera::look_at(
            intrinsics(),
            0.05,
            20.0,
            Point3::from(n * 1.5),
            Point3::origin(),
            face.texture_up().cast(),
        )
        .unwrap();
        let (image, _) = render(&scene, &camera);
        for ((u, v), rgb) in expected {
            assert_eq!(image.colour(u, v), Some(rgb), "{face:?} at ({u}, {v})");
        }
    }
    // A quad's texture, under a perspective that foreshortens it: the texel boundary stays on the quad's midline.
    let mut scene = Scene::new();
    flat_light(&mut scene);
    let tex = scene.add_texture(quadrants());
    let quad = scene.add_mesh(Mesh::quad(0.5, 0.5).unwrap());
    scene.add_item(quad, Isometry3::identity(), Material::texture(tex), 1).unwrap();
    let camera =
        Camera::look_at(intrinsics(), 0.05, 20.0, Point3::new(-1.2, 0.0, 0.8), Point3::origin(), Vector3::y()).unwrap();
    let (image, _) = render(&scene, &camera);
    let (mid_u, _) = camera.project_world(&Point3::new(0.0, 0.25, 0.0)).unwrap();
    let (u, v) = (mid_u.round() as u32, camera.project_world(&Point3::new(0.0, 0.25, 0.0)).unwrap().1.round() as u32);
    // Left of the midline's image red, right of it green (a linear, not perspective-correct, UV would shift it).
    assert_eq!(image.colour(u - 2, v), Some([255, 0, 0]));
    assert_eq!(image.colour(u + 2, v), Some([0, 255, 0]));
}

#[test]
fn lambert_and_ambient_light_the_faces() {
    let mut scene = Scene::new();
    scene.set_lighting(Lighting { towards_light: Vector3::new(0.0, 0.0, 1.0), ambient: 0.2, diffuse: 0.6 }).unwrap();
    let cube = scene.add_mesh(Mesh::cuboid([0.5; 3]).unwrap());
    scene.add_item(cube, Isometry3::identity(), Material::colour([200, 100, 50]), 1).unwrap();
    // From above and from the side: the top faces the light (0.8), the side is edge-on to it (0.2).
    let above =
        Camera::look_at(intrinsics(), 0.05, 20.0, Point3::new(0.0, 0.0, 3.0), Point3::origin(), Vector3::y()).unwrap();
    let side =
        Camera::look_at(intrinsics(), 0.05, 20.0, Point3::new(3.0, 0.0, 0.0), Point3::origin(), Vector3::z()).unwrap();
    assert_eq!(render(&scene, &above).0.colour(160, 120), Some([160, 80, 40]));
    assert_eq!(render(&scene, &side).0.colour(160, 120), Some([40, 20, 10]));
}

#[test]
fn pngs_hold_the_frame_and_depth_in_millimetres() {
    let mut scene = Scene::new();
    let quad = scene.add_mesh(Mesh::quad(0.3, 0.3).unwrap());
    scene.add_item(quad, facing_origin(0.0, 0.0, 1.2345), Material::colour([10, 20, 30]), 300).unwrap();
    let (image, _) = render(&scene, &camera_at_origin(intrinsics()));
    let decode = |bytes: Vec<u8>| {
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (info.width, info.height, info.color_type, info.bit_depth, buf)
    };
    let (w, h, colour, depth, rgb) = decode(image.rgb_png().unwrap());
    assert_eq!((w, h, colour, depth), (W, H, png::ColorType::Rgb, png::BitDepth::Eight));
    assert_eq!(rgb, image.rgb);
    let (w, h, colour, depth, mm) = decode(image.depth_png_mm16().unwrap());
    assert_eq!((w, h, colour, depth), (W, H, png::ColorType::Grayscale, png::BitDepth::Sixteen));
    let mm: Vec<u16> = mm.chunks(2).map(|b| u16::from_be_bytes([b[0], b[1]])).collect();
    assert_eq!(mm, image.depth_mm16());
    assert_eq!(mm[(120 * W + 160) as usize], 1235);
    assert_eq!(mm[0], 0);
    let (_, _, _, _, ids) = decode(image.id_png16().unwrap());
    assert_eq!(u16::from_be_bytes([ids[2 * (120 * W + 160) as usize], ids[2 * (120 * W + 160) as usize + 1]]), 300);
    // Back-projection uses the intrinsics: the centre pixel's point is on the optical axis.
    let p = image.back_project(160, 120).unwrap();
    assert!((p.x - 0.5 / 250.0 * 1.2345).abs() < 1e-6 && (p.z - 1.2345).abs() < 1e-5, "{p}");
    assert_eq!(image.back_project(0, 0), None);
    assert_eq!(image.back_project(W, 0), None);
}

#[test]
fn nothing_beyond_the_far_clip_returns() {
    let mut scene = Scene::new();
    let quad = scene.add_mesh(Mesh::quad(5.0, 5.0).unwrap());
    scene.add_item(quad, facing_origin(0.0, 0.0, 6.0), Material::colour([1, 1, 1]), 1).unwrap();
    let k = intrinsics();
    let near_enough = Camera::new(k, 0.1, 7.0, Isometry3::identity()).unwrap();
    let too_far = Camera::new(k, 0.1, 5.0, Isometry3::identity()).unwrap();
    assert_eq!(render(&scene, &near_enough).0.hit_count(), (W * H) as usize);
    assert_eq!(render(&scene, &too_far).0.hit_count(), 0);
}

#[test]
fn the_bench_renders_the_shelf_scene_from_both_cameras() {
    let report = run_bench(&BenchConfig { frames: 2, width: 160, height: 120 }).unwrap();
    assert_eq!(report.views.len(), 2);
    assert!(report.triangles > 1500, "{}", report.triangles);
    for view in &report.views {
        assert!(view.hit_pixels > 160 * 120 / 2, "{view:?}");
        assert!(view.stats.triangles_rasterized > 50, "{view:?}");
        assert!(view.median_ms > 0.0 && view.p95_ms >= view.median_ms);
    }
    // Machine-independent fields repeat.
    let again = run_bench(&BenchConfig { frames: 1, width: 160, height: 120 }).unwrap();
    assert_eq!(again.scene_hash, report.scene_hash);
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["views"][0]["name"], "overhead");
    // 40 books (ids 100…139) and 8 arm links (200…207).
    let scene = shelf_scene(160, 120).unwrap().scene;
    assert_eq!(scene.items().iter().filter(|i| (100..140).contains(&i.object_id)).count(), 40);
    assert_eq!(scene.items().iter().filter(|i| (200..208).contains(&i.object_id)).count(), 8);
    // Both cameras see books.
    for (name, camera) in &shelf_scene(160, 120).unwrap().cameras {
        let image = Renderer::new().render(&scene, camera).unwrap();
        let books: std::collections::BTreeSet<u32> =
            image.object_id.iter().copied().filter(|id| (100..140).contains(id)).collect();
        assert!(books.len() >= 10, "{name} sees {} books", books.len());
    }
}

#[test]
fn bad_input_is_refused_with_a_message_that_names_it() {
    let msg = |e: RenderError| e.to_string();
    assert_eq!(
        msg(Intrinsics::new(0.0, 1.0, 0.0, 0.0, 10, 10).unwrap_err()),
        "intrinsics: fx must be finite and positive, got 0"
    );
    assert_eq!(
        msg(Intrinsics::new(1.0, -2.0, 0.0, 0.0, 10, 10).unwrap_err()),
        "intrinsics: fy must be finite and positive, got -2"
    );
    assert_eq!(
        msg(Intrinsics::new(1.0, 1.0, f64::NAN, 0.0, 10, 10).unwrap_err()),
        "intrinsics: cx must be finite, got NaN"
    );
    assert_eq!(
        msg(Intrinsics::new(1.0, 1.0, 0.0, 0.0, 0, 10).unwrap_err()),
        "intrinsics: image size 0×10 must be between 1×1 and 8192×8192"
    );
    assert_eq!(
        msg(Camera::new(intrinsics(), 1.0, 0.5, Isometry3::identity()).unwrap_err()),
        "camera: clip distances must satisfy 0 < near < far (finite), got near 1 m, far 0.5 m"
    );
    assert_eq!(
        msg(Camera::new(intrinsics(), 0.1, 5.0, Isometry3::translation(f64::NAN, 0.0, 0.0)).unwrap_err()),
        "camera: pose is not finite (translation [NaN, 0.0, 0.0])"
    );
    assert_eq!(
        msg(Camera::look_at(intrinsics(), 0.1, 5.0, Point3::origin(), Point3::new(0.0, 0.0, -1.0), Vector3::z())
            .unwrap_err()),
        "look_at: up is zero or along the view direction"
    );
    assert_eq!(
        msg(Camera::look_at(intrinsics(), 0.1, 5.0, Point3::origin(), Point3::origin(), Vector3::z()).unwrap_err()),
        "look_at: eye and target are the same point"
    );
    assert_eq!(
        msg(Mesh::new(vec![[0.0; 3]; 3], vec![[0, 1, 3]]).unwrap_err()),
        "mesh: triangle 0 refers to vertex 3, but the mesh has 3 vertices"
    );
    assert_eq!(
        msg(Mesh::new(vec![[0.0; 3], [f32::INFINITY, 0.0, 1.0], [0.0; 3]], vec![[0, 1, 2]]).unwrap_err()),
        "mesh: position 1 is not finite: [inf, 0.0, 1.0]"
    );
    assert_eq!(
        msg(Mesh::with_attributes(vec![[0.0; 3]; 3], Some(vec![[0.0; 3]; 2]), None, vec![[0, 1, 2]], vec![0])
            .unwrap_err()),
        "mesh: normals has 2 entries, the mesh has 3 vertices"
    );
    assert_eq!(
        msg(Mesh::with_attributes(vec![[0.0; 3]; 3], None, None, vec![[0, 1, 2]], vec![]).unwrap_err()),
        "mesh: face tags has 0 entries, the mesh has 1 triangles"
    );
    assert_eq!(
        msg(Mesh::cuboid([0.1, 0.0, 0.1]).unwrap_err()),
        "cuboid: half_extents[1] must be finite and positive, got 0"
    );
    assert_eq!(msg(Mesh::cylinder(0.1, 0.2, 2).unwrap_err()), "cylinder: segments must be between 3 and 4096, got 2");
    assert_eq!(msg(Mesh::sphere(f64::NAN, 8).unwrap_err()), "sphere: radius must be finite and positive, got NaN");
    assert_eq!(
        msg(Texture::new(2, 2, vec![0; 11]).unwrap_err()),
        "texture: 2×2 RGB needs 12 bytes and non-zero sides, got 11 bytes"
    );

    let mut scene = Scene::new();
    let cube = scene.add_mesh(Mesh::cuboid([0.1; 3]).unwrap());
    assert_eq!(
        msg(scene.add_item(cube, Isometry3::identity(), Material::colour([0; 3]), 0).unwrap_err()),
        "scene: object id 0 is reserved for the background; give item ids from 1"
    );
    let foreign = Scene::new().add_texture(quadrants());
    assert_eq!(
        msg(scene
            .add_item(cube, Isometry3::identity(), Material::colour([0; 3]).with_face(2, Surface::Texture(foreign)), 1)
            .unwrap_err()),
        "scene: texture 0 does not exist (the scene has 0)"
    );
    let item = scene.add_item(cube, Isometry3::identity(), Material::colour([0; 3]), 1).unwrap();
    assert_eq!(
        msg(scene.set_pose(item, Isometry3::translation(0.0, f64::INFINITY, 0.0)).unwrap_err()),
        "item 0: pose is not finite (translation [0.0, inf, 0.0])"
    );
    assert_eq!(
        msg(scene.set_lighting(Lighting { towards_light: Vector3::zeros(), ambient: 0.3, diffuse: 0.7 }).unwrap_err()),
        "lighting: towards_light must be finite and non-zero, got 0"
    );
    assert_eq!(
        msg(scene.set_lighting(Lighting { towards_light: Vector3::z(), ambient: -0.1, diffuse: 0.7 }).unwrap_err()),
        "lighting: ambient must be finite and ≥ 0, got -0.1"
    );
    // A camera built as a struct literal is checked when it renders.
    let mut bad = camera_at_origin(intrinsics());
    bad.intrinsics.width = 0;
    assert_eq!(
        msg(Renderer::new().render(&scene, &bad).unwrap_err()),
        "intrinsics: image size 0×240 must be between 1×1 and 8192×8192"
    );
}

#[test]
fn extreme_but_finite_input_renders_without_panicking() {
    // Vertices near f32's limit, an item 1e30 m away and a sliver triangle: nothing overflows.
    let mut scene = Scene::new();
    let huge = scene.add_mesh(
        Mesh::new(vec![[-3e38, -3e38, 1.0], [3e38, -3e38, 1.0], [0.0, 3e38, 1.0]], vec![[0, 2, 1], [0, 1, 2]]).unwrap(),
    );
    scene.add_item(huge, facing_origin(0.0, 0.0, 2.0), Material::colour([1, 1, 1]), 1).unwrap();
    // Turned, its vertices overflow f32 in the camera frame (to ±inf, and NaN after).
    let turned =
        Isometry3::from_parts(Translation3::new(0.0, 0.0, 2.0), UnitQuaternion::from_euler_angles(2.5, 0.7, 0.6));
    scene.add_item(huge, turned, Material::colour([1, 1, 1]), 1).unwrap();
    let cube = scene.add_mesh(Mesh::cuboid([1.0; 3]).unwrap());
    scene.add_item(cube, Isometry3::translation(1e30, 0.0, 1e30), Material::colour([1, 1, 1]), 2).unwrap();
    let sliver = scene.add_mesh(
        Mesh::new(vec![[0.0, 0.0, 0.0], [1.0, 1e-7, 0.0], [2.0, 0.0, 0.0]], vec![[0, 1, 2], [0, 2, 1]]).unwrap(),
    );
    scene.add_item(sliver, facing_origin(0.0, 0.0, 1.0), Material::colour([1, 1, 1]), 3).unwrap();
    let (image, _) = render(&scene, &camera_at_origin(intrinsics()));
    assert!(image.depth_m.iter().all(|d| d.is_finite() && *d >= 0.0));
    assert!(!image.object_id.contains(&2));
}

/// Text textures: a real font's letters, where the style puts them.
#[cfg(feature = "text")]
mod text {
    use super::*;
    use ferrobot_render::{Font, TextDirection, TextStyle};

    const INK: [u8; 3] = [0, 0, 0];
    const PAPER: [u8; 3] = [255, 255, 255];

    /// Texels more ink than paper, as (u, v).
    fn ink(t: &Texture) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for v in 0..t.height() {
            for u in 0..t.width() {
                if t.rgb()[3 * (v * t.width() + u) as usize] < 128 {
                    out.push((u, v));
                }
            }
        }
        out
    }

    fn extent(points: &[(u32, u32)]) -> ((u32, u32), (u32, u32)) {
        let us = points.iter().map(|p| p.0);
        let vs = points.iter().map(|p| p.1);
        ((us.clone().min().unwrap(), us.max().unwrap()), (vs.clone().min().unwrap(), vs.max().unwrap()))
    }

    #[test]
    fn a_title_is_drawn_centred_in_ink_and_two_titles_differ() {
        let style = TextStyle::new(24.0, INK, PAPER);
        let dune = Texture::text("Dune", &style, 200, 40).unwrap();
        let emma = Texture::text("Emma", &style, 200, 40).unwrap();
        let marks = ink(&dune);
        // Four 24-px letters: a few hundred texels of ink, and far more paper.
        assert!(marks.len() > 200 && marks.len() < 2000, "{} ink texels", marks.len());
        let ((u0, u1), (v0, v1)) = extent(&marks);
        // Centred: the ink's box is within a few texels of symmetric; letters about 17 px tall (cap height).
        assert!((i64::from(u0) - (199 - i64::from(u1))).abs() <= 4, "columns {u0}…{u1}");
        assert!((12..=22).contains(&(v1 - v0)), "rows {v0}…{v1}");
        assert_ne!(dune.rgb(), emma.rgb());
        assert_eq!(Texture::text("Dune", &style, 200, 40).unwrap(), dune, "not deterministic");
        // Anti-aliased: some texels are between ink and paper.
        assert!(dune.rgb().iter().any(|&c| c > 40 && c < 215));
        // No title, no ink.
        assert!(ink(&Texture::text("", &style, 200, 40).unwrap()).is_empty());
    }

    #[test]
    fn a_long_title_shrinks_to_fit_and_a_spine_title_runs_down() {
        let style = TextStyle::new(30.0, INK, PAPER);
        let long = Texture::text("The Origin of Species by Means of Natural Selection", &style, 160, 40).unwrap();
        let ((u0, u1), _) = extent(&ink(&long));
        assert!(u0 >= 2 && u1 <= 157, "ink in the margin: columns {u0}…{u1}");
        assert!(u1 - u0 > 140, "not the whole line: {u0}…{u1}");
        // Down a spine: the line runs along v, the letters' tops towards u = 1.
        let spine = Texture::text("Dune", &style.with_direction(TextDirection::TopToBottom), 40, 200).unwrap();
        let ((u0, u1), (v0, v1)) = extent(&ink(&spine));
        assert!(v1 - v0 > 3 * (u1 - u0), "columns {u0}…{u1}, rows {v0}…{v1}");
        // It is the horizontal texture turned clockwise, texel for texel.
        let flat = Texture::text("Dune", &style, 200, 40).unwrap();
        for (u, v) in ink(&flat) {
            let turned = 3 * (u * 40 + (39 - v)) as usize;
            assert!(spine.rgb()[turned] < 128, "({u}, {v})");
        }
    }

    #[test]
    fn a_titled_spine_shows_in_the_rendered_image() {
        let mut scene = Scene::new();
        flat_light(&mut scene);
        let style = TextStyle::new(20.0, [250, 250, 250], [120, 20, 20]).with_direction(TextDirection::TopToBottom);
        let title = scene.add_texture(Texture::text("Kidnapped", &style, 24, 150).unwrap());
        // A book 4 cm thick, 25 cm tall, standing, its spine (−Y) towards a camera 40 cm away.
        let book = scene.add_mesh(Mesh::cuboid([0.02, 0.1, 0.125]).unwrap());
        let material = Material::colour([200, 200, 180]).with_face(CuboidFace::NegY.tag(), Surface::Texture(title));
        scene.add_item(book, Isometry3::identity(), material, 1).unwrap();
        let camera =
            Camera::look_at(intrinsics(), 0.05, 5.0, Point3::new(0.0, -0.5, 0.0), Point3::origin(), Vector3::z())
                .unwrap();
        let (image, _) = render(&scene, &camera);
        let letters = image.rgb.chunks(3).filter(|c| c[0] > 200 && c[1] > 200 && c[2] > 200).count();
        let spine = image.rgb.chunks(3).filter(|c| *c == [120, 20, 20]).count();
        assert!(letters > 150 && spine > 1000, "{letters} letter pixels, {spine} spine pixels");
    }

    #[test]
    fn bad_text_input_is_refused() {
        let msg = |e: RenderError| e.to_string();
        assert_eq!(
            msg(Texture::text("x", &TextStyle::new(0.0, INK, PAPER), 10, 10).unwrap_err()),
            "text: font_px must be finite and positive, got 0"
        );
        assert_eq!(
            msg(Texture::text("x", &TextStyle::new(10.0, INK, PAPER), 0, 10).unwrap_err()),
            "texture: 0×10 RGB needs 0 bytes and non-zero sides, got 0 bytes"
        );
        assert!(msg(Font::from_ttf(b"not a font".to_vec()).unwrap_err()).starts_with("font: "));
    }
}
