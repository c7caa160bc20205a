//! The first-person camera draws objects with shape-true profiles: real 3-D geometry per kind,
//! so the silhouette of a ball, a dumbbell, a book, a cube and a kettlebell differ.

use super::room_with_robot;
use ferrobot_core::Pose2;
use ferrobot_sim::{
    CAMERA_HEIGHT_M, CameraKind, CameraSpec, LidarSpec, Object, Owner, Shape, World, capture_camera,
    first_person_owners,
};

const W: u32 = 320;
const H: u32 = 240;
const FOV: f64 = 1.0856; // 62.2°, the pick-and-sort robot's camera

fn object(kind: &str, shape: Shape, pose: Pose2) -> Object {
    Object {
        name: kind.into(),
        kind: kind.into(),
        colour: [220, 40, 40],
        colour_name: None,
        shape,
        pose,
        mass_kg: 0.1,
        graspable: true,
        held_by: None,
    }
}

/// A robot at the origin facing +x (camera at x = 0.105) and the given objects.
fn world_with(objects: Vec<Object>) -> World {
    let mut s = room_with_robot(-2.0, -2.0, 2.0, 2.0, Pose2::new(0.0, 0.0, 0.0), LidarSpec::LDS01);
    s.robots[0].camera =
        Some(CameraSpec { kind: CameraKind::FirstPerson, width: W, height: H, fov_rad: FOV, view_m: 2.0 });
    s.objects = objects;
    World::new(s, 0).unwrap()
}

/// Per column: (object pixel count, top row, bottom row) of object 0.
fn columns(world: &World) -> Vec<(usize, usize, usize)> {
    let owners = first_person_owners(world, 0, None).unwrap();
    let me = Some(Owner::new(Owner::OBJECT, 0));
    (0..W as usize)
        .map(|c| {
            let rows: Vec<usize> = (0..H as usize).filter(|&r| owners[r * W as usize + c] == me).collect();
            (rows.len(), rows.first().copied().unwrap_or(0), rows.last().copied().unwrap_or(0))
        })
        .collect()
}

/// The focal length in pixels.
fn focal() -> f64 {
    f64::from(W) / 2.0 / (FOV / 2.0).tan()
}

#[test]
fn a_balls_height_follows_its_circular_chord() {
    let r = 0.05;
    let world = world_with(vec![object("ball", Shape::Circle { radius: r }, Pose2::new(0.605, 0.0, 0.0))]);
    let cols = columns(&world);
    let lit: Vec<usize> = (0..cols.len()).filter(|&c| cols[c].0 > 0).collect();
    let (c0, c1) = (lit[0], *lit.last().unwrap());
    let half = (c1 + 1 - c0) as f64 / 2.0;
    let centre = (c0 + c1 + 1) as f64 / 2.0;
    let peak = cols.iter().map(|c| c.0).max().unwrap() as f64;
    // Tall in the middle, tapering to the sides as a disc does: height ∝ √(1 − x²).
    for &c in &lit {
        let x = (c as f64 + 0.5 - centre) / half;
        let expected = peak * (1.0 - x * x).max(0.0).sqrt();
        assert!((cols[c].0 as f64 - expected).abs() <= 0.12 * peak + 1.5, "column {c}: {} vs {expected:.1}", cols[c].0);
    }
    // Its width is the sphere's angular diameter seen from 0.5 m (centre 0.5 m ahead of the lens).
    let expected_px = 2.0 * focal() * (r / (0.5f64 * 0.5 - r * r).sqrt());
    assert!(((c1 + 1 - c0) as f64 - expected_px).abs() <= 2.0, "{} px vs {expected_px:.1}", c1 + 1 - c0);
}

#[test]
fn a_dumbbell_shows_two_bells_and_a_thin_bar() {
    // Broadside: the bar along the image rows.
    let shape = Shape::Box { width: 0.04, height: 0.15 };
    let world = world_with(vec![object("dumbbell", shape, Pose2::new(0.6, 0.0, 0.0))]);
    let cols = columns(&world);
    let lit: Vec<usize> = (0..cols.len()).filter(|&c| cols[c].0 > 0).collect();
    let (c0, c1) = (lit[0], *lit.last().unwrap());
    let at = |f: f64| cols[c0 + ((c1 - c0) as f64 * f) as usize].0;
    let bell = at(0.1).min(at(0.9));
    assert!(at(0.5) * 2 <= bell, "bar {} px against bells {bell} px", at(0.5));
    assert!(lit.len() == c1 + 1 - c0, "the bar joins the bells");
}

#[test]
fn a_book_is_low_and_wide_and_a_cube_flat_topped() {
    let book = world_with(vec![object("book", Shape::Box { width: 0.08, height: 0.14 }, Pose2::new(0.6, 0.0, 0.0))]);
    let cube = world_with(vec![object("cube", Shape::Box { width: 0.08, height: 0.08 }, Pose2::new(0.6, 0.0, 0.0))]);
    let extent = |cols: &[(usize, usize, usize)]| {
        let lit: Vec<&(usize, usize, usize)> = cols.iter().filter(|c| c.0 > 0).collect();
        let top = lit.iter().map(|c| c.1).min().unwrap();
        let bottom = lit.iter().map(|c| c.2).max().unwrap();
        (lit.len() as f64, (bottom + 1 - top) as f64, lit.iter().map(|c| c.1).collect::<Vec<_>>())
    };
    let (bw, bh, _) = extent(&columns(&book));
    assert!(bw >= 2.5 * bh, "book {bw} × {bh} px");
    let (cw, ch, tops) = extent(&columns(&cube));
    assert!(cw <= 1.2 * ch, "cube {cw} × {ch} px");
    // Facing the camera, its far top edge is one row across the middle; the outer columns leave
    // through the side faces, nearer, so they drop (perspective).
    let n = tops.len();
    assert!(tops[n / 10..n - n / 10].iter().all(|&t| t == tops[n / 2]), "{tops:?}");
    assert!(tops[0] > tops[n / 2] && tops[n - 1] > tops[n / 2], "{tops:?}");
    // Its bottom row is the ground contact 0.56 m ahead of the lens, below the horizon by h/d.
    let bottom = columns(&cube).iter().filter(|c| c.0 > 0).map(|c| c.2).max().unwrap() as f64 + 1.0;
    let expected = f64::from(H) / 2.0 + focal() * CAMERA_HEIGHT_M / (0.6 - 0.04 - 0.105);
    assert!((bottom - expected).abs() <= 1.0, "{bottom} vs {expected:.1}");
}

#[test]
fn a_kettlebell_has_a_window_under_its_handle() {
    // Handle plane facing the camera, tall enough to reach eye level.
    let k = object("kettlebell", Shape::Circle { radius: 0.075 }, Pose2::new(0.6, 0.0, std::f64::consts::FRAC_PI_2));
    let ball = object("ball", Shape::Circle { radius: 0.075 }, Pose2::new(0.6, 0.0, 0.0));
    let gaps = |world: &World| {
        let owners = first_person_owners(world, 0, None).unwrap();
        let c = W as usize / 2;
        let me = Some(Owner::new(Owner::OBJECT, 0));
        let rows: Vec<bool> = (0..H as usize).map(|r| owners[r * W as usize + c] == me).collect();
        rows.windows(2).filter(|w| w[0] && !w[1]).count()
    };
    assert_eq!(gaps(&world_with(vec![ball])), 1, "a ball is one run of rows");
    assert_eq!(gaps(&world_with(vec![k])), 2, "grip, window, bell");
}

#[test]
fn nearer_objects_hide_farther_ones_and_the_image_matches_its_owners() {
    let near = object("cube", Shape::Box { width: 0.06, height: 0.06 }, Pose2::new(0.5, 0.0, 0.0));
    let mut far = object("cube", Shape::Box { width: 0.1, height: 0.1 }, Pose2::new(0.7, 0.0, 0.0));
    far.colour = [40, 40, 220];
    let world = world_with(vec![near, far]);
    let owners = first_person_owners(&world, 0, None).unwrap();
    let alone = first_person_owners(&world, 0, Some(1)).unwrap();
    let count = |o: &[Option<Owner>], k: usize| o.iter().filter(|&&x| x == Some(Owner::new(Owner::OBJECT, k))).count();
    // The far cube is taller, so it shows above and beside the near one but loses its middle.
    assert!(count(&owners, 1) > 0 && count(&owners, 1) < count(&alone, 1));
    assert_eq!(count(&alone, 0), 0);
    let image = capture_camera(&world, 0).unwrap();
    for (i, o) in owners.iter().enumerate() {
        let px = &image.rgb[i * 3..i * 3 + 3];
        match o.map(|o| (o.kind(), o.index())) {
            Some((k, 0)) if k == Owner::OBJECT => assert_eq!(px, [220, 40, 40]),
            Some((k, 1)) if k == Owner::OBJECT => assert_eq!(px, [40, 40, 220]),
            _ => assert!(px != [220, 40, 40] && px != [40, 40, 220]),
        }
    }
    assert_eq!(capture_camera(&world, 0), capture_camera(&world, 0), "same world, same bytes");
}

/// One object of every kind in view at once (the scene `examples/camera_scenes.rs` writes as a
/// PNG): each shows, in its own colour exactly where the owner map puts it, and the ones that
/// are wider than they are tall on screen (dumbbell, book) are, while ball and kettlebell are not.
#[test]
fn every_kind_shows_in_its_own_colour_where_it_owns_pixels() {
    let theta = 0.6;
    let objects = vec![
        object("ball", Shape::Circle { radius: 0.05 }, Pose2::new(0.6, 0.25, 0.0)),
        object("dumbbell", Shape::Box { width: 0.15, height: 0.045 }, Pose2::new(0.7, 0.05, theta)),
        object("book", Shape::Box { width: 0.15, height: 0.09 }, Pose2::new(0.55, -0.15, theta)),
        object("cube", Shape::Box { width: 0.09, height: 0.09 }, Pose2::new(0.9, -0.3, theta)),
        object("kettlebell", Shape::Circle { radius: 0.06 }, Pose2::new(1.0, 0.3, 1.2)),
    ];
    let colours = [[220, 40, 40], [40, 160, 40], [40, 40, 220], [200, 40, 200], [230, 130, 30]];
    let objects = objects
        .into_iter()
        .zip(colours)
        .map(|(mut o, c)| {
            o.colour = c;
            o
        })
        .collect();
    let world = world_with(objects);
    let image = capture_camera(&world, 0).unwrap();
    let owners = first_person_owners(&world, 0, None).unwrap();
    for (i, colour) in colours.iter().enumerate() {
        let (mut count, mut x, mut y) = (0, (W as usize, 0), (H as usize, 0));
        for (k, o) in owners.iter().enumerate() {
            let px = &image.rgb[k * 3..k * 3 + 3];
            let mine = *o == Some(Owner::new(Owner::OBJECT, i));
            assert_eq!(mine, px == colour, "object {i} at pixel {k}: owner {o:?}, colour {px:?}");
            if mine {
                count += 1;
                let (c, r) = (k % W as usize, k / W as usize);
                x = (x.0.min(c), x.1.max(c));
                y = (y.0.min(r), y.1.max(r));
            }
        }
        assert!(count > 100, "object {i} shows only {count} pixels");
        let (w, h) = (x.1 - x.0 + 1, y.1 - y.0 + 1);
        match i {
            1 | 2 => assert!(w > h, "object {i} is {w} × {h} px"),
            0 | 4 => assert!(h * 2 > w, "object {i} is {w} × {h} px"),
            _ => {}
        }
    }
}
