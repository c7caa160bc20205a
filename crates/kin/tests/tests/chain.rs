//! Chains from URDF and planar arms: FK against hand-computed poses, Jacobians against finite
//! differences, and the errors a user sees for bad input.

use std::f64::consts::FRAC_PI_2;

use ferrobot_kin::{Chain, JointKind, JointLimits, KinError, rotation_vector};
use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

use crate::{data, ur5};

/// Asserts a pose's position (m) and rotation matrix columns to 1e-9.
fn assert_pose(pose: &Isometry3<f64>, position: [f64; 3], columns: [[f64; 3]; 3]) {
    let t = pose.translation.vector;
    for k in 0..3 {
        assert!((t[k] - position[k]).abs() < 1e-9, "position {t:?}, expected {position:?}");
    }
    let r = pose.rotation.to_rotation_matrix().into_inner();
    let expected = Matrix3::from_columns(&columns.map(Vector3::from));
    assert!((r - expected).norm() < 1e-9, "rotation {r}, expected {expected}");
}

// Hand computation from the URDF's joint origins (base_link → ee_link), all at q = 0 unless said:
//   shoulder (0, 0, 0.089159); upper arm frame = Ry(π/2) there, after the (0, 0.13585, 0) offset;
//   Ry(π/2) maps (x, y, z) → (z, y, −x), so the elbow offset (0, −0.1197, 0.425) becomes
//   (0.425, −0.1197, 0) and the forearm's (0, 0, 0.39225) becomes (0.39225, 0, 0);
//   wrist 1 adds another Ry(π/2) (total Ry(π): (x, y, z) → (−x, y, −z)): wrist 2 +0.093 in y,
//   wrist 3 −0.09465 in z, ee +0.0823 in y; ee orientation Ry(π)·Rz(π/2), columns
//   x = (0, 1, 0), y = (1, 0, 0), z = (0, 0, −1).
//   Position: x = 0.425 + 0.39225 = 0.81725, y = 0.13585 − 0.1197 + 0.093 + 0.0823 = 0.19145,
//   z = 0.089159 − 0.09465 = −0.005491.
#[test]
fn ur5_zero_pose_by_hand() {
    let pose = ur5().fk(&[0.0; 6]).unwrap();
    assert_pose(&pose, [0.81725, 0.19145, -0.005491], [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]);
}

// q1 = π/2 turns the whole zero pose about the base z axis: (x, y) → (−y, x), and each column
// likewise: x = (−1, 0, 0), y = (0, 1, 0), z = (0, 0, −1).
#[test]
fn ur5_shoulder_pan_quarter_turn_by_hand() {
    let pose = ur5().fk(&[FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    assert_pose(&pose, [-0.19145, 0.81725, -0.005491], [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]);
}

// q2 = −π/2 cancels the upper arm's Ry(π/2): the arm points straight up. Elbow at
// (0, 0.13585 − 0.1197, 0.089159 + 0.425); wrist 1 +0.39225 in z → z = 0.906409; wrist 1's
// Ry(π/2) sends wrist 3's (0, 0, 0.09465) to +x; y collects 0.093 + 0.0823. ee orientation
// Ry(π/2)·Rz(π/2): x = (0, 1, 0), y = (0, 0, 1), z = (1, 0, 0).
#[test]
fn ur5_arm_straight_up_by_hand() {
    let pose = ur5().fk(&[0.0, -FRAC_PI_2, 0.0, 0.0, 0.0, 0.0]).unwrap();
    assert_pose(&pose, [0.09465, 0.19145, 0.906409], [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]);
}

// q3 = π/2 bends the forearm down: forearm frame Ry(π) so the forearm runs −z from the elbow at
// (0.425, 0.01615, 0.089159) to wrist 1 at z = −0.303091; wrist frames are Ry(−π/2):
// (x, y, z) → (−z, y, x), so wrist 3's offset goes to −x: x = 0.425 − 0.09465 = 0.33035.
// ee orientation Ry(−π/2)·Rz(π/2): x = (0, 1, 0), y = (0, 0, −1), z = (−1, 0, 0).
#[test]
fn ur5_elbow_bent_down_by_hand() {
    let pose = ur5().fk(&[0.0, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0]).unwrap();
    assert_pose(&pose, [0.33035, 0.19145, -0.303091], [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]]);
}

#[test]
fn ur5_links_and_joints() {
    let chain = ur5();
    assert_eq!(chain.dof(), 6);
    assert_eq!(chain.base_link(), "base_link");
    assert_eq!(
        chain.joint_names(),
        ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    );
    assert_eq!(chain.link_names().len(), 8);
    assert_eq!(chain.joints().last().unwrap().kind, JointKind::Fixed);
    let limits = chain.limits();
    assert!((limits[2].upper - std::f64::consts::PI).abs() < 1e-9);
    // Every link's pose; the wrist-2 link by hand (see the zero-pose derivation above).
    let poses = chain.fk_links(&[0.0; 6]).unwrap();
    assert_eq!(poses.len(), 8);
    let wrist2 = chain.link_pose(&[0.0; 6], "wrist_2_link").unwrap();
    assert!((wrist2.translation.vector - Vector3::new(0.81725, 0.10915, 0.089159)).norm() < 1e-9);
    assert_eq!(poses[5], wrist2);
    // The tip defaults to the only leaf.
    let default_tip = Chain::from_urdf_file(data("ur5_kinematic.urdf"), None).unwrap();
    assert_eq!(default_tip.tip_link(), "ee_link");
}

#[test]
fn planar_arm_fk() {
    let chain = Chain::planar(&[1.0, 0.5, 0.25]).unwrap();
    assert_eq!(chain.dof(), 3);
    assert_eq!(chain.link_names(), ["base", "link1", "link2", "link3", "tip"]);
    let pose = chain.fk(&[FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2]).unwrap();
    let t = pose.translation.vector;
    assert!((t - Vector3::new(0.5, 1.25, 0.0)).norm() < 1e-12, "{t}");
    assert!((pose.rotation.angle() - FRAC_PI_2).abs() < 1e-12);
    let elbow = chain.link_pose(&[FRAC_PI_2, 0.0, 0.0], "link2").unwrap();
    assert!((elbow.translation.vector - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
}

#[test]
fn prismatic_and_continuous_joints() {
    let urdf = r#"<robot name="gantry">
      <link name="rail"/><link name="carriage"/><link name="arm"/><link name="hand"/>
      <joint name="slide" type="prismatic"><parent link="rail"/><child link="carriage"/>
        <axis xyz="2 0 0"/><limit lower="-0.5" upper="1.5" effort="1" velocity="1"/></joint>
      <joint name="spin" type="continuous"><parent link="carriage"/><child link="arm"/>
        <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/></joint>
      <joint name="wrist" type="fixed"><parent link="arm"/><child link="hand"/>
        <origin xyz="0.2 0 0"/></joint>
    </robot>"#;
    let chain = Chain::from_urdf_str(urdf, "gantry.urdf", None).unwrap();
    assert_eq!(chain.dof(), 2);
    assert_eq!(chain.limits()[0], JointLimits { lower: -0.5, upper: 1.5 });
    assert_eq!(chain.limits()[1], JointLimits::UNLIMITED);
    let pose = chain.fk(&[0.7, FRAC_PI_2]).unwrap();
    // The axis is normalized: 0.7 m along x, then 0.2 m along the turned arm (+y).
    assert!((pose.translation.vector - Vector3::new(0.7, 0.2, 0.3)).norm() < 1e-12);
    let jacobian = chain.jacobian(&[0.7, FRAC_PI_2]).unwrap();
    assert_eq!(jacobian.column(0).as_slice(), [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
}

fn finite_difference_check(chain: &Chain, q: &[f64]) {
    let jacobian = chain.jacobian(q).unwrap();
    let pose = chain.fk(q).unwrap();
    let h = 1e-6;
    for i in 0..q.len() {
        let (mut plus, mut minus) = (q.to_vec(), q.to_vec());
        plus[i] += h;
        minus[i] -= h;
        let (a, b) = (chain.fk(&plus).unwrap(), chain.fk(&minus).unwrap());
        let linear = (a.translation.vector - b.translation.vector) / (2.0 * h);
        // ω from the central difference of orientation: log(R₊ R₋ᵀ) / 2h (world frame).
        let angular = rotation_vector(&(a.rotation * b.rotation.inverse())) / (2.0 * h);
        let column = jacobian.column(i);
        for k in 0..3 {
            assert!((column[k] - linear[k]).abs() < 1e-6, "joint {i} row {k}: {} vs {}", column[k], linear[k]);
            assert!(
                (column[k + 3] - angular[k]).abs() < 1e-6,
                "joint {i} row {}: {} vs {}",
                k + 3,
                column[k + 3],
                angular[k]
            );
        }
    }
    let _ = pose;
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn ur5_jacobian_matches_finite_differences(q in proptest::array::uniform6(-3.1f64..3.1)) {
        finite_difference_check(&ur5(), &q);
    }

    #[test]
    fn planar_jacobian_matches_finite_differences(
        lengths in proptest::collection::vec(0.1f64..2.0, 1..6),
        seed in proptest::collection::vec(-3.1f64..3.1, 6),
    ) {
        let chain = Chain::planar(&lengths).unwrap();
        finite_difference_check(&chain, &seed[..lengths.len()]);
    }

    #[test]
    fn fk_of_every_link_composes_joint_by_joint(q in proptest::array::uniform6(-6.2f64..6.2)) {
        // Each link pose is its parent's pose times the joint transform: check through the
        // rotation about each world axis at the joint's point, independently of fk_links' loop.
        let chain = ur5();
        let poses = chain.fk_links(&q).unwrap();
        let axes = chain.joint_axes(&q).unwrap();
        for (k, axis) in axes.iter().enumerate() {
            // Joint k's child link (index k + 1 in link order, as there are no fixed joints
            // before the wrist) lies at parent · origin · R(axis, q).
            let joint = &chain.joints()[k];
            let expected = poses[k] * joint.origin * UnitQuaternion::from_axis_angle(&joint.axis, q[k]);
            prop_assert!((expected.translation.vector - poses[k + 1].translation.vector).norm() < 1e-12);
            prop_assert!((expected.translation.vector - axis.point.coords).norm() < 1e-12);
        }
        prop_assert_eq!(poses.last().copied().unwrap(), chain.fk(&q).unwrap());
    }
}

#[test]
fn wrong_joint_count_names_the_joints() {
    let error = ur5().fk(&[0.0; 5]).unwrap_err();
    assert_eq!(
        error.to_string(),
        "joint vector has 5 values but the chain base_link -> ee_link has 6 movable joints \
         (shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint)"
    );
}

#[test]
fn non_finite_joint_is_named() {
    let error = ur5().jacobian(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]).unwrap_err();
    assert_eq!(error.to_string(), "joint 2 (`elbow_joint`) is NaN, not a finite number");
}

#[test]
fn missing_tip_link_lists_the_links() {
    let error = Chain::from_urdf_file(data("ur5_kinematic.urdf"), Some("tool0")).unwrap_err();
    let message = error.to_string();
    assert!(matches!(error, KinError::UnknownLink { .. }));
    assert!(message.ends_with("ur5_kinematic.urdf: no link named `tool0` (links: base_link, shoulder_link, upper_arm_link, forearm_link, wrist_1_link, wrist_2_link, wrist_3_link, ee_link)"), "{message}");
    let error = ur5().link_pose(&[0.0; 6], "hand").unwrap_err();
    assert!(error.to_string().contains("no link named `hand`"));
}

#[test]
fn broken_urdf_says_which_file() {
    let error = Chain::from_urdf_str("<robot name=\"x\"><link name=\"a\"></robot>", "broken.urdf", None).unwrap_err();
    assert!(matches!(error, KinError::UrdfParse { .. }));
    assert!(error.to_string().starts_with("broken.urdf: URDF does not parse: "), "{error}");
    // The XML syntax error says where: line 1, at the mismatched close tag.
    assert!(error.to_string().ends_with(" at 1:32"), "{error}");
    let error = Chain::from_urdf_file(data("no_such.urdf"), None).unwrap_err();
    assert!(matches!(error, KinError::Io { .. }));
    assert!(error.to_string().contains("no_such.urdf: cannot read file"), "{error}");
}

#[test]
fn joint_to_undefined_link_and_branching_trees() {
    let dangling = r#"<robot name="r"><link name="a"/>
      <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;
    let error = Chain::from_urdf_str(dangling, "r.urdf", None).unwrap_err();
    assert_eq!(error.to_string(), "r.urdf: joint `j` names child link `b`, which is not defined (links: a)");

    let forked = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="ac" type="fixed"><parent link="a"/><child link="c"/></joint></robot>"#;
    let error = Chain::from_urdf_str(forked, "r.urdf", None).unwrap_err();
    assert_eq!(error.to_string(), "r.urdf: the tree has several end links (b, c); name the tip link");
    assert_eq!(Chain::from_urdf_str(forked, "r.urdf", Some("c")).unwrap().tip_link(), "c");

    let floating = r#"<robot name="r"><link name="a"/><link name="b"/>
      <joint name="free" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#;
    let error = Chain::from_urdf_str(floating, "r.urdf", None).unwrap_err();
    assert_eq!(
        error.to_string(),
        "r.urdf: joint `free` has type `floating`; only fixed, revolute, continuous and prismatic joints are supported"
    );
}

#[test]
fn bad_limits_and_axes_are_rejected() {
    let inverted = r#"<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="1" upper="-1" effort="1" velocity="1"/></joint></robot>"#;
    let error = Chain::from_urdf_str(inverted, "r.urdf", None).unwrap_err();
    assert_eq!(error.to_string(), "r.urdf: joint `j` has limits lower=1 > upper=-1");
    let zero_axis = r#"<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/></joint></robot>"#;
    let error = Chain::from_urdf_str(zero_axis, "r.urdf", None).unwrap_err();
    assert_eq!(error.to_string(), "r.urdf: joint `j` has axis [0.0, 0.0, 0.0], which has no direction");
    let no_limit = r#"<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>"#;
    let error = Chain::from_urdf_str(no_limit, "r.urdf", None).unwrap_err();
    assert_eq!(
        error.to_string(),
        "r.urdf: joint `j` is revolute but has no <limit lower upper effort velocity>; use type=\"continuous\" for an unlimited revolute joint"
    );
    let error = Chain::planar(&[1.0, -2.0]).unwrap_err();
    assert_eq!(error.to_string(), "link 2 length (m) = -2: must be a finite number > 0");
}

#[test]
fn rotation_helpers_agree() {
    let a = Rotation3::from_euler_angles(0.1, 0.2, 0.3);
    let b = Rotation3::from_euler_angles(0.1, 0.2, 0.3 + 1e-10);
    let angle = ferrobot_kin::rotation_matrix_error_rad(&a, &b);
    assert!((angle - 1e-10).abs() < 1e-14, "{angle}");
    let qa = UnitQuaternion::from_rotation_matrix(&a);
    let qb = UnitQuaternion::from_rotation_matrix(&b);
    assert!((ferrobot_kin::rotation_error_rad(&qa, &qb) - 1e-10).abs() < 1e-14);
}
