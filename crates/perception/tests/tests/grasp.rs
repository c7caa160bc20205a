//! Grasp quality: the antipodal labels on known geometry, the depth patches, the dataset's
//! determinism and a tiny end-to-end training run.

use ferrobot_core::Pose2;
use ferrobot_perception::*;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

const G: Gripper = Gripper::OPEN_MANIPULATOR;

fn object(kind: &str, footprint: Footprint) -> GraspObject {
    GraspObject::new(kind, footprint, Pose2::new(0.0, 0.0, 0.0)).unwrap()
}

fn at(x: f64, y: f64, angle: f64) -> GraspCandidate {
    GraspCandidate { x, y, angle }
}

#[test]
fn gripper_and_footprints_are_the_simulators() {
    assert_eq!(G.max_opening_m, ferrobot_sim::ArmSpec::OPEN_MANIPULATOR.gripper_max_width_m);
    let circle = ferrobot_sim::Shape::Circle { radius: 0.03 };
    assert_eq!(Footprint::Circle { radius: 0.03 }.grasp_width(), circle.grasp_width());
    let bx = ferrobot_sim::Shape::Box { width: 0.1, height: 0.04 };
    assert_eq!(Footprint::Box { width: 0.1, height: 0.04 }.grasp_width(), bx.grasp_width());
    assert!(GraspObject::new("ball", Footprint::Box { width: 0.1, height: 0.1 }, Pose2::new(0.0, 0.0, 0.0)).is_err());
    assert!(GraspObject::new("teapot", Footprint::Circle { radius: 0.1 }, Pose2::new(0.0, 0.0, 0.0)).is_err());
    assert!(GraspObject::new("cube", Footprint::Box { width: 0.0, height: 0.1 }, Pose2::new(0.0, 0.0, 0.0)).is_err());
}

#[test]
fn cube_grasps_follow_the_friction_cone_opening_and_fingers() {
    let cube = object("cube", Footprint::Box { width: 0.05, height: 0.05 });
    assert_eq!(evaluate_grasp(&cube, &at(0.0, 0.0, 0.0), &G), GraspOutcome::Success);
    assert_eq!(evaluate_grasp(&cube, &at(0.0, 0.0, FRAC_PI_2), &G), GraspOutcome::Success);
    // The friction cone's half-angle is atan(0.5) = 0.4636 rad.
    assert_eq!(evaluate_grasp(&cube, &at(0.0, 0.0, 0.45), &G), GraspOutcome::Success);
    assert_eq!(evaluate_grasp(&cube, &at(0.0, 0.0, 0.48), &G), GraspOutcome::Slips);
    // Along the diagonal the cube is 70.7 mm: wider than the 70 mm opening.
    assert_eq!(evaluate_grasp(&cube, &at(0.0, 0.0, FRAC_PI_4), &G), GraspOutcome::TooWide);
    // Off-centre along the axis: a finger (35 mm out) lands on the face 25 + 11 mm away.
    assert_eq!(evaluate_grasp(&cube, &at(0.009, 0.0, 0.0), &G), GraspOutcome::Success);
    assert_eq!(evaluate_grasp(&cube, &at(0.011, 0.0, 0.0), &G), GraspOutcome::Collision);
    // The 20 mm pads still touch the cube with the axis 5 mm beside it, not 11 mm.
    assert_eq!(evaluate_grasp(&cube, &at(0.0, 0.03, 0.0), &G), GraspOutcome::Success);
    assert_eq!(evaluate_grasp(&cube, &at(0.0, 0.036, 0.0), &G), GraspOutcome::Miss);
    // The pose matters: the same grasp on the cube turned by 0.5 rad slips.
    let turned = GraspObject { pose: Pose2::new(0.1, -0.2, 0.5), ..cube };
    assert_eq!(evaluate_grasp(&turned, &at(0.1, -0.2, 0.0), &G), GraspOutcome::Slips);
    assert_eq!(evaluate_grasp(&turned, &at(0.1, -0.2, 0.5 + FRAC_PI_2), &G), GraspOutcome::Success);
}

#[test]
fn ball_grasps_hold_within_the_cone_offset() {
    // A pad touches the sphere's equator on its line nearest the centre; at offset s from the
    // centre the normal there is asin(s / r) off the axis, inside the cone while
    // s / r ≤ sin(atan 0.5) = 0.447. The pad's lines are 5 mm apart across its 20 mm.
    let ball = object("ball", Footprint::Circle { radius: 0.03 });
    assert_eq!(evaluate_grasp(&ball, &at(0.0, 0.0, 0.0), &G), GraspOutcome::Success);
    // Axis 20 mm off: the pad's inner edge runs 10 mm from the centre, asin(1/3) = 0.34 rad.
    assert_eq!(evaluate_grasp(&ball, &at(0.0, 0.02, 0.0), &G), GraspOutcome::Success);
    // 25 mm off: the nearest line is 15 mm off, asin(0.5) = 0.52 rad, outside the cone.
    assert_eq!(evaluate_grasp(&ball, &at(0.0, 0.025, 0.0), &G), GraspOutcome::Slips);
    assert_eq!(evaluate_grasp(&ball, &at(0.0, 0.041, 0.0), &G), GraspOutcome::Miss);
    let big = object("ball", Footprint::Circle { radius: 0.036 });
    assert_eq!(evaluate_grasp(&big, &at(0.0, 0.0, 1.0), &G), GraspOutcome::TooWide);
}

#[test]
fn dumbbells_are_held_across_the_bar_or_a_bell_not_end_to_end() {
    // The pick-and-sort room's 0.1 × 0.04 m dumbbell.
    let bell = object("dumbbell", Footprint::Box { width: 0.1, height: 0.04 });
    assert_eq!(evaluate_grasp(&bell, &at(0.0, 0.0, FRAC_PI_2), &G), GraspOutcome::Success);
    assert_eq!(evaluate_grasp(&bell, &at(0.037, 0.0, FRAC_PI_2), &G), GraspOutcome::Success);
    assert_eq!(evaluate_grasp(&bell, &at(0.0, 0.0, 0.0), &G), GraspOutcome::TooWide);
    // Along the dumbbell but off its axis by 15 mm: the pads close on the bells' round ends.
    assert_eq!(evaluate_grasp(&bell, &at(0.0, 0.015, 0.0), &G), GraspOutcome::TooWide);
    // Across the bar, tilted 0.6 rad: the flat bar faces are outside the cone.
    assert_eq!(evaluate_grasp(&bell, &at(0.0, 0.0, FRAC_PI_2 + 0.6), &G), GraspOutcome::Slips);
    // Standing the other way round (long side along y) changes nothing but the angle.
    let upright = object("dumbbell", Footprint::Box { width: 0.04, height: 0.1 });
    assert_eq!(evaluate_grasp(&upright, &at(0.0, 0.0, 0.0), &G), GraspOutcome::Success);
    assert_eq!(evaluate_grasp(&upright, &at(0.0, 0.0, FRAC_PI_2), &G), GraspOutcome::TooWide);
}

#[test]
fn objects_wider_than_the_gripper_have_no_good_grasp() {
    let mut rng = ferrobot_core::seeded_rng(3);
    for kind in GraspKind::ALL {
        for _ in 0..20 {
            let o = GraspObject::random(kind, &mut rng);
            // A centred grasp across the narrow side, where the width fits.
            let narrow = match o.footprint {
                Footprint::Box { width, height } if width > height => o.pose.theta + FRAC_PI_2,
                _ => o.pose.theta,
            };
            let centred = evaluate_grasp(&o, &at(0.0, 0.0, narrow), &G);
            if o.footprint.grasp_width() <= G.max_opening_m {
                assert_eq!(centred, GraspOutcome::Success, "{o:?}");
            } else {
                let any = (0..200).any(|k| {
                    let a = f64::from(k) * 0.0157;
                    evaluate_grasp(&o, &at(0.0, 0.0, a), &G) == GraspOutcome::Success
                });
                assert!(!any, "{o:?} is wider than the gripper");
            }
        }
    }
}

#[test]
fn depth_patches_show_the_solids() {
    let camera = DepthCamera { noise_std_m: 0.0, ..DepthCamera::default() };
    let mut rng = ferrobot_core::seeded_rng(0);
    let cube = object("cube", Footprint::Box { width: 0.05, height: 0.05 });
    let depth = camera.depth_patch(&[cube], &at(0.0, 0.0, 0.3), &mut rng);
    assert_eq!(depth.len(), 32 * 32);
    assert!((depth[16 * 32 + 16] - 0.45).abs() < 1e-6, "cube top 5 cm up");
    assert!((depth[0] - 0.5).abs() < 1e-6, "the table in the corner");
    let input = camera.to_input(&depth);
    assert!((input[16 * 32 + 16] - 1.0).abs() < 1e-5);
    // A sphere peaks at its diameter; a kettlebell's handle rises above its bell (2.5 r).
    let ball = object("ball", Footprint::Circle { radius: 0.03 });
    assert!((ball.height_at(0.0, 0.0) - 0.06).abs() < 1e-12);
    assert!((ball.height_at(0.024, 0.0) - 0.048).abs() < 1e-9);
    let kettle = object("kettlebell", Footprint::Circle { radius: 0.03 });
    assert!((kettle.height_at(0.0, 0.0) - 0.075).abs() < 1e-12);
    // A dumbbell's bar is lower than its bells; a book is a third as thick as it is deep.
    let bell = object("dumbbell", Footprint::Box { width: 0.1, height: 0.04 });
    assert!((bell.height_at(0.045, 0.0) - 0.04).abs() < 1e-12);
    assert!((bell.height_at(0.0, 0.0) - (0.02 + 0.02 / 3.0)).abs() < 1e-12);
    let book = object("book", Footprint::Box { width: 0.1, height: 0.06 });
    assert!((book.height_at(0.01, 0.01) - 0.021).abs() < 1e-12);
    // The patch turns with the closing axis: the x axis of the patch is the axis.
    let along = camera.depth_patch(&[bell], &at(0.0, 0.0, 0.0), &mut rng);
    let across = camera.depth_patch(&[bell], &at(0.0, 0.0, FRAC_PI_2), &mut rng);
    let row_len = |p: &[f32], row: usize| p[row * 32..(row + 1) * 32].iter().filter(|&&z| z < 0.499).count();
    assert!(row_len(&along, 16) > row_len(&across, 16), "the long side runs along x at angle 0");
    // Noise is seeded.
    let noisy = DepthCamera::default();
    let a = noisy.depth_patch(&[cube], &at(0.0, 0.0, 0.0), &mut ferrobot_core::seeded_rng(5));
    let b = noisy.depth_patch(&[cube], &at(0.0, 0.0, 0.0), &mut ferrobot_core::seeded_rng(5));
    assert_eq!(a, b);
    assert!(a.iter().zip(&depth).any(|(x, y)| x != y));
}

#[test]
fn datasets_are_seeded_and_mixed() {
    let (camera, g) = (DepthCamera::default(), Gripper::OPEN_MANIPULATOR);
    let a = grasp_dataset(40, 8, &camera, &g, 7).unwrap();
    assert_eq!(a, grasp_dataset(40, 8, &camera, &g, 7).unwrap());
    assert_ne!(a.inputs, grasp_dataset(40, 8, &camera, &g, 8).unwrap().inputs);
    assert_eq!((a.len(), a.inputs.len()), (320, 320 * 32 * 32));
    let rate = a.positive_rate();
    assert!((0.05..0.6).contains(&rate), "positive rate {rate}");
    // Every outcome's label agrees with a fresh evaluation.
    for (k, (i, c)) in a.candidates.iter().enumerate() {
        assert_eq!(evaluate_grasp(&a.objects[*i], c, &g), a.outcomes[k]);
    }
    assert!(grasp_dataset(0, 8, &camera, &g, 7).is_err());
}

#[test]
fn ranking_counts_top1_random_and_oracle() {
    let (camera, g) = (DepthCamera::default(), Gripper::OPEN_MANIPULATOR);
    let data = grasp_dataset(10, 4, &camera, &g, 1).unwrap();
    let labels = data.labels();
    // Scoring by the labels themselves is the oracle.
    let perfect = rank_candidates(&data, &labels).unwrap();
    assert_eq!(perfect.top1_success, perfect.oracle_success);
    let worst = rank_candidates(&data, &labels.iter().map(|l| -l).collect::<Vec<_>>()).unwrap();
    assert!(rank_candidates(&data, &labels[1..]).is_err());
    assert!(worst.top1_success <= perfect.random_success && perfect.random_success <= perfect.oracle_success);
    assert_eq!(perfect.per_kind.iter().map(|k| k.objects).sum::<usize>(), 10);
}

#[test]
fn a_tiny_cnn_learns_to_rank_grasps() {
    let training = GraspTraining { epochs: 4, batch_size: 32, learning_rate: 2e-3, seed: 3 };
    let (e, _) = grasp_experiment(640, &training).unwrap();
    assert_eq!((e.train, e.test_objects, e.test), (640, 20, 320));
    assert!(e.auc > 0.75, "{e:#?}");
    assert!(e.ranking.top1_success > e.ranking.random_success, "{e:#?}");
    assert!(e.training.epoch_loss.last() < e.training.epoch_loss.first(), "{e:#?}");
}

#[test]
fn training_is_deterministic_and_checkpoints_round_trip() {
    let (camera, g) = (DepthCamera::default(), Gripper::OPEN_MANIPULATOR);
    let data = grasp_dataset(12, 8, &camera, &g, 4).unwrap();
    let training = GraspTraining { epochs: 2, batch_size: 16, learning_rate: 1e-3, seed: 9 };
    let (mut net, log) = train_grasp_model(&data, &training).unwrap();
    assert_eq!(log.steps, 12);
    let (again, _) = train_grasp_model(&data, &training).unwrap();
    assert_eq!(again.to_safetensors(), net.to_safetensors());
    let (other, _) = train_grasp_model(&data, &GraspTraining { seed: 10, ..training }).unwrap();
    assert_ne!(other.to_safetensors(), net.to_safetensors());
    let path = std::env::temp_dir().join(format!("ferrobot-grasp-{}.safetensors", std::process::id()));
    net.save(&path).unwrap();
    let mut loaded = ferrobot_nn::Cnn::load(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(score_candidates(&mut loaded, &data).unwrap(), score_candidates(&mut net, &data).unwrap());
}
