//! Closed-form IK for the UR5: every solution reproduces the pose, and the sampled one is found.

use ferrobot_kin::{Chain, KinError, UrKinematics, check_closed_form, pose_error};

use crate::{data, ur5};

#[test]
fn dh_parameters_match_the_published_ur5_dimensions() {
    let model = UrKinematics::from_chain(&ur5()).unwrap();
    let dh = model.dh_parameters();
    // SOURCE.txt: d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823 m; our
    // x-axes point along the links, so a2 and a3 come out positive.
    let expected = [0.089159, 0.425, 0.39225, 0.10915, 0.09465, 0.0823];
    let got = [dh.d1, dh.a2, dh.a3, dh.d4, dh.d5, dh.d6];
    for (g, e) in got.iter().zip(expected) {
        assert!((g - e).abs() < 1e-9, "{got:?}");
    }
}

#[test]
fn closed_form_matches_fk_on_2000_random_configurations() {
    let chain = ur5();
    let model = UrKinematics::from_chain(&chain).unwrap();
    let report = check_closed_form(&chain, &model, 2000, 7).unwrap();
    assert!(report.max_position_error_m < 1e-9, "{report:?}");
    assert!(report.max_orientation_error_rad < 1e-9, "{report:?}");
    assert_eq!(report.recovered, 2000, "{report:?}");
    // Eight is the most, not the rule: many poses are out of reach for the other shoulder branch.
    assert!(report.min_solutions >= 1 && report.samples_with_8 > 1000, "{report:?}");
}

#[test]
fn eight_distinct_solutions_for_a_generic_pose() {
    let chain = ur5();
    let model = UrKinematics::from_chain(&chain).unwrap();
    let pose = chain.fk(&[0.4, -0.9, 1.3, -1.0, 0.7, -0.5]).unwrap();
    let solutions = model.solve(&pose);
    assert_eq!(solutions.len(), 8);
    for (i, a) in solutions.iter().enumerate() {
        for b in &solutions[i + 1..] {
            let apart = a.joints.iter().zip(&b.joints).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(apart > 1e-3, "{a:?} and {b:?} coincide");
        }
        let (p, r) = pose_error(&chain.fk(&a.joints).unwrap(), &pose);
        assert!(p < 1e-12 && r < 1e-12);
    }
    let mut branches: Vec<u8> = solutions.iter().map(|s| s.branch).collect();
    branches.sort_unstable();
    assert_eq!(branches, (0..8).collect::<Vec<u8>>());
}

#[test]
fn unreachable_pose_has_no_solution() {
    let chain = ur5();
    let model = UrKinematics::from_chain(&chain).unwrap();
    let far = nalgebra::Isometry3::translation(3.0, 0.0, 0.5);
    assert!(model.solve(&far).is_empty());
}

#[test]
fn closed_form_accepts_a_moved_base_and_tool() {
    // The same arm mounted on a tilted pedestal with a tool offset: the detector works from axis
    // lines, so fixed frames before and after the six joints become base/tool transforms.
    let text = std::fs::read_to_string(data("ur5_kinematic.urdf")).unwrap();
    let text = text
        .replace(
            r#"<link name="base_link"/>"#,
            r#"<link name="world"/><joint name="mount" type="fixed"><parent link="world"/><child link="base_link"/><origin xyz="0.3 -0.2 0.7" rpy="0.2 -0.1 0.5"/></joint><link name="base_link"/>"#,
        )
        .replace(
            r#"<link name="ee_link"/>"#,
            r#"<link name="ee_link"/><joint name="tool" type="fixed"><parent link="ee_link"/><child link="tool0"/><origin xyz="0.05 0.01 0.12" rpy="0.3 0.2 0.1"/></joint><link name="tool0"/>"#,
        );
    let chain = Chain::from_urdf_str(&text, "mounted.urdf", None).unwrap();
    assert_eq!(chain.base_link(), "world");
    assert_eq!(chain.tip_link(), "tool0");
    let model = UrKinematics::from_chain(&chain).unwrap();
    let report = check_closed_form(&chain, &model, 300, 3).unwrap();
    assert!(report.max_position_error_m < 1e-9 && report.max_orientation_error_rad < 1e-9);
    assert_eq!(report.recovered, 300);
}

#[test]
fn planar_arm_is_not_ur_style() {
    let chain = Chain::planar(&[1.0; 6]).unwrap();
    let error = UrKinematics::from_chain(&chain).unwrap_err();
    assert!(matches!(error, KinError::NotUrStyle { .. }));
    assert!(error.to_string().contains("not perpendicular"), "{error}");
    let three = Chain::planar(&[1.0, 1.0, 1.0]).unwrap();
    assert_eq!(
        UrKinematics::from_chain(&three).unwrap_err().to_string(),
        "chain base -> tip is not a UR-style 6-DOF arm: it has 3 movable joints, not 6"
    );
}

#[test]
fn flipped_axes_and_joint_offsets_are_absorbed() {
    // Elbow and wrist-1 axes written as −y, and the shoulder-lift frame without its quarter
    // turn about y (so q2 = 0 points the upper arm straight up): different joint signs and a
    // zero offset, the same family of arm geometry.
    let text = std::fs::read_to_string(data("ur5_kinematic.urdf")).unwrap();
    let lift = r#"<origin rpy="0 1.57079632679 0" xyz="0 0.13585 0"/>"#;
    assert!(text.contains(lift));
    let text = text.replace(lift, r#"<origin rpy="0 0 0" xyz="0 0.13585 0"/>"#);
    let elbow = r#"<origin rpy="0 0 0" xyz="0 -0.1197 0.425"/><axis xyz="0 1 0"/>"#;
    let wrist1 = r#"<origin rpy="0 1.57079632679 0" xyz="0 0 0.39225"/><axis xyz="0 1 0"/>"#;
    assert!(text.contains(elbow) && text.contains(wrist1));
    let text = text
        .replace(elbow, r#"<origin rpy="0 0 0" xyz="0 -0.1197 0.425"/><axis xyz="0 -1 0"/>"#)
        .replace(wrist1, r#"<origin rpy="0 1.57079632679 0" xyz="0 0 0.39225"/><axis xyz="0 -1 0"/>"#);
    let chain = Chain::from_urdf_str(&text, "flipped.urdf", None).unwrap();
    let up = chain.fk(&[0.0; 6]).unwrap();
    assert!(up.translation.vector.z > 0.9, "q = 0 now points up: {up}");
    let model = UrKinematics::from_chain(&chain).unwrap();
    let report = check_closed_form(&chain, &model, 300, 9).unwrap();
    assert!(report.max_position_error_m < 1e-9 && report.max_orientation_error_rad < 1e-9, "{report:?}");
    assert_eq!(report.recovered, 300);
}
