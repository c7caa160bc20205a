//! Colour cameras: a first-person view (1-D strip or 2-D columns) built from exact ray casts,
//! and a top-down window. Objects appear in their scenario colours, unshaded, so perception can
//! segment them by colour exactly.

use crate::bvh::Owner;
use crate::geometry::Vec2;
use crate::robot::{CameraKind, CameraSpec};
use crate::world::World;
use ferrobot_core::Cell;
use ferrobot_core::hardware::ColorImage;

const SKY: [u8; 3] = [200, 220, 240];
const FLOOR: [u8; 3] = [230, 230, 225];
const WALL: [u8; 3] = [60, 60, 70];
const LINE: [u8; 3] = [240, 200, 0];

/// Height of things as a camera sees them (m): walls and obstacles stand 0.5 m, objects as tall
/// as they are wide, robots 0.19 m (a TurtleBot3 Burger).
fn height_of(world: &World, owner: Owner) -> f64 {
    match owner.kind() {
        Owner::OBJECT => world.objects.get(owner.index()).map_or(0.1, |o| o.shape.grasp_width().max(0.02)),
        Owner::ROBOT => 0.19,
        _ => 0.5,
    }
}

/// The colour of whatever `owner` is.
pub fn colour_of(world: &World, owner: Owner) -> [u8; 3] {
    match owner.kind() {
        Owner::OBSTACLE => world.obstacles.get(owner.index()).map_or(WALL, |o| o.colour),
        Owner::OBJECT => world.objects.get(owner.index()).map_or(WALL, |o| o.colour),
        Owner::ROBOT => world.robots.get(owner.index()).map_or(WALL, |r| r.spec.colour),
        _ => WALL,
    }
}

/// Renders robot `robot`'s camera. Returns `None` when the robot has no camera.
pub fn capture(world: &World, robot: usize) -> Option<ColorImage> {
    let r = world.robots.get(robot)?;
    let spec = r.spec.camera?;
    Some(match spec.kind {
        CameraKind::FirstPerson => first_person(world, robot, &spec),
        CameraKind::TopDown => top_down(world, robot, &spec),
    })
}

fn first_person(world: &World, robot: usize, spec: &CameraSpec) -> ColorImage {
    let r = &world.robots[robot];
    let (w, h) = (spec.width as usize, spec.height as usize);
    let mut rgb = vec![0u8; w * h * 3];
    let eye = Vec2::new(r.pose.x, r.pose.y) + Vec2::from_angle(r.pose.theta) * r.spec.radius_m;
    let camera_height = 0.15;
    // Focal length in pixels for the horizontal field of view; square pixels.
    let focal = (w as f64 / 2.0) / (spec.fov_rad / 2.0).tan();
    let me = Some(Owner::new(Owner::ROBOT, robot));
    for col in 0..w {
        // Pinhole columns: equal steps on the image plane, not in angle.
        let x_img = (w as f64 / 2.0 - (col as f64 + 0.5)) / focal;
        let angle = r.pose.theta + x_img.atan();
        let hit = world.cast_ray(eye, angle, spec.view_m.max(0.1) * 4.0, me);
        for row in 0..h {
            let colour = match hit {
                None => {
                    if h == 1 || row < h / 2 {
                        SKY
                    } else {
                        FLOOR
                    }
                }
                Some(hit) => {
                    if h == 1 {
                        colour_of(world, hit.owner)
                    } else {
                        // Perpendicular depth so straight walls stay straight.
                        let depth = hit.distance_m * x_img.atan().cos();
                        let y_img = (h as f64 / 2.0 - (row as f64 + 0.5)) / focal; // up is positive
                        let top = (height_of(world, hit.owner) - camera_height) / depth;
                        let bottom = -camera_height / depth;
                        if y_img <= top && y_img >= bottom {
                            colour_of(world, hit.owner)
                        } else if y_img > top {
                            SKY
                        } else {
                            FLOOR
                        }
                    }
                }
            };
            rgb[(row * w + col) * 3..(row * w + col) * 3 + 3].copy_from_slice(&colour);
        }
    }
    ColorImage { width: spec.width, height: spec.height, rgb, stamp_s: world.time_s() }
}

fn top_down(world: &World, robot: usize, spec: &CameraSpec) -> ColorImage {
    let r = &world.robots[robot];
    let (w, h) = (spec.width as usize, spec.height as usize);
    let mut rgb = vec![0u8; w * h * 3];
    let scale = spec.view_m / w.max(h) as f64; // metres per pixel
    let centre = Vec2::new(r.pose.x, r.pose.y);
    for row in 0..h {
        for col in 0..w {
            // Heading up: image x is the robot's right, image up its forward.
            let right = (col as f64 + 0.5 - w as f64 / 2.0) * scale;
            let forward = (h as f64 / 2.0 - (row as f64 + 0.5)) * scale;
            let p = centre + Vec2::new(forward, -right).rotated(r.pose.theta);
            let colour = colour_at(world, p);
            rgb[(row * w + col) * 3..(row * w + col) * 3 + 3].copy_from_slice(&colour);
        }
    }
    ColorImage { width: spec.width, height: spec.height, rgb, stamp_s: world.time_s() }
}

/// What colour the world is at point `p` seen from above.
pub fn colour_at(world: &World, p: Vec2) -> [u8; 3] {
    let b = world.bounds;
    if p.x < b.min.x || p.y < b.min.y || p.x > b.max.x || p.y > b.max.y {
        return WALL;
    }
    for (i, robot) in world.robots.iter().enumerate() {
        if p.distance(Vec2::new(robot.pose.x, robot.pose.y)) <= robot.spec.radius_m {
            return colour_of(world, Owner::new(Owner::ROBOT, i));
        }
    }
    for o in &world.objects {
        if o.shape.contains(&o.pose, p) {
            return o.colour;
        }
    }
    for o in &world.obstacles {
        if o.shape.contains(&o.pose, p) {
            return o.colour;
        }
    }
    if let Some(map) = &world.map
        && let Some((x, y)) = map.world_to_cell(p.x, p.y)
        && map.get(x, y) == Some(Cell::Lethal)
    {
        return WALL;
    }
    let g = &world.line_graph;
    if g.edges.iter().any(|&(a, c)| {
        crate::geometry::point_segment_distance(p, g.nodes[a].position, g.nodes[c].position) <= g.width_m / 2.0
    }) {
        return LINE;
    }
    for bin in &world.bins {
        if bin.shape.contains(&bin.pose, p) {
            return bin.colour;
        }
    }
    FLOOR
}
