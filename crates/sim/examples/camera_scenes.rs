//! Writes what the first-person camera sees of one object of every kind (ball, dumbbell, book,
//! cube, kettlebell) as a PNG, to look at the shape-true silhouettes:
//! `cargo run -p ferrobot-sim --example camera_scenes -- OUT.png`.
//! (The same scene is checked pixel by pixel in tests/tests/camera.rs.)
use ferrobot_core::Pose2;
use ferrobot_sim::{
    CameraKind, CameraSpec, Controller, LidarSpec, Object, RobotSpec, Scenario, Shape, Vec2, World, capture_camera,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(out) = std::env::args().nth(1) else {
        return Err("usage: camera_scenes OUT.png".into());
    };
    let mut scenario = Scenario::empty(Vec2::new(-2.0, -2.0), Vec2::new(2.0, 2.0));
    let mut robot = RobotSpec::turtlebot3_burger("r", Pose2::new(0.0, 0.0, 0.0));
    robot.lidar = Some(LidarSpec::LDS01);
    robot.controller = Controller::Idle;
    // 62.2°: the pick-and-sort robot's camera.
    robot.camera =
        Some(CameraSpec { kind: CameraKind::FirstPerson, width: 320, height: 240, fov_rad: 1.0856, view_m: 2.0 });
    scenario.robots.push(robot);
    let theta = 0.6;
    let kinds = [
        ("ball", Shape::Circle { radius: 0.05 }, Pose2::new(0.6, 0.25, 0.0), [220, 40, 40]),
        ("dumbbell", Shape::Box { width: 0.15, height: 0.045 }, Pose2::new(0.7, 0.05, theta), [40, 160, 40]),
        ("book", Shape::Box { width: 0.15, height: 0.09 }, Pose2::new(0.55, -0.15, theta), [40, 40, 220]),
        ("cube", Shape::Box { width: 0.09, height: 0.09 }, Pose2::new(0.9, -0.3, theta), [200, 40, 200]),
        ("kettlebell", Shape::Circle { radius: 0.06 }, Pose2::new(1.0, 0.3, 1.2), [230, 130, 30]),
    ];
    for (kind, shape, pose, colour) in kinds {
        scenario.objects.push(Object {
            name: kind.into(),
            kind: kind.into(),
            colour,
            colour_name: None,
            shape,
            pose,
            mass_kg: 0.1,
            graspable: true,
            held_by: None,
        });
    }
    let world = World::new(scenario, 0)?;
    let image = capture_camera(&world, 0).ok_or("the robot has no camera")?;
    let rgba: Vec<u8> = image.rgb.chunks(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
    let size = tiny_skia::IntSize::from_wh(image.width, image.height).ok_or("empty image")?;
    tiny_skia::Pixmap::from_vec(rgba, size).ok_or("image size")?.save_png(&out)?;
    eprintln!("wrote {out}");
    Ok(())
}
