//! Pictures: PNG and GIF are well-formed, and cameras see object colours.

use super::{room_with_robot, shipped};
use ferrobot_core::Pose2;
use ferrobot_sim::{
    CameraKind, CameraSpec, EpisodeRecorder, LidarSpec, Object, RenderOptions, Shape, World, capture_camera,
    load_world, render_png,
};

#[test]
fn png_of_a_scenario_has_the_expected_size() {
    let world = load_world(shipped("pick_and_sort.yaml"), 0).unwrap();
    let png = render_png(&world, &RenderOptions::default()).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
    // 4.2 m × 80 px/m = 336 px + 2 × 16 px margin + 170 px legend; 3.2 m → 256 + 16 + 34.
    assert_eq!((width, height), (538, 306));
}

#[test]
fn gif_of_an_episode_has_every_frame_and_is_deterministic() {
    let make = || {
        let mut world = load_world(shipped("warehouse.yaml"), 0).unwrap();
        world.record_trails = true;
        let mut rec = EpisodeRecorder::new(&world, RenderOptions { pixels_per_m: 30.0, ..Default::default() }).unwrap();
        for _ in 0..5 {
            world.run(20);
            rec.capture(&world);
        }
        rec.gif_bytes().unwrap()
    };
    let gif = make();
    assert_eq!(&gif[..6], b"GIF89a");
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(gif.as_slice()).unwrap();
    let (w, h) = (decoder.width(), decoder.height());
    assert_eq!((w, h), (8 * 30 + 32 + 170, 260), "8 m × 5 m at 30 px/m, legend panel at least 260 px tall");
    let mut frames = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!((frame.width, frame.height, frame.buffer.len()), (w, h, usize::from(w) * usize::from(h)));
        frames += 1;
    }
    assert_eq!(frames, 5);
    assert_eq!(gif, make(), "same episode, same bytes");
}

#[test]
fn cameras_see_a_red_ball_in_red() {
    let mut s = room_with_robot(-2.0, -2.0, 2.0, 2.0, Pose2::new(0.0, 0.0, 0.0), LidarSpec::LDS01);
    s.objects.push(Object {
        name: "ball".into(),
        kind: "ball".into(),
        colour: [220, 40, 40],
        colour_name: None,
        shape: Shape::Circle { radius: 0.1 },
        pose: Pose2::new(0.6, 0.0, 0.0),
        mass_kg: 0.1,
        graspable: true,
        held_by: None,
    });
    s.robots[0].camera =
        Some(CameraSpec { kind: CameraKind::FirstPerson, width: 33, height: 1, fov_rad: 1.0, view_m: 2.0 });
    let mut top = s.clone();
    let world = World::new(s, 0).unwrap();
    let strip = capture_camera(&world, 0).unwrap();
    assert_eq!((strip.width, strip.height, strip.rgb.len()), (33, 1, 99));
    assert_eq!(&strip.rgb[16 * 3..17 * 3], &[220, 40, 40], "centre column sees the ball");
    assert_eq!(&strip.rgb[0..3], &[60, 60, 70], "edge column sees the wall");
    top.robots[0].camera =
        Some(CameraSpec { kind: CameraKind::TopDown, width: 40, height: 40, fov_rad: 1.0, view_m: 2.0 });
    let world = World::new(top, 0).unwrap();
    let image = capture_camera(&world, 0).unwrap();
    // 5 cm per pixel, heading up: the ball 0.6 m ahead is 12 px above the centre.
    let (row, col) = (20 - 12, 20);
    let i = (row * 40 + col) * 3;
    assert_eq!(&image.rgb[i..i + 3], &[220, 40, 40]);
}
