//! Named postures from SRDF.

use crocus::multibody::srdf::{
    armature_from_str, postures_from_str, postures_with_warnings, read_armature, read_postures,
};
use crocus::multibody::{from_urdf_file, RootJoint};

fn solo() -> crocus::multibody::Model {
    from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        RootJoint::FreeFlyer,
    )
    .unwrap()
}

#[test]
fn solo12_standing_posture_is_available_by_name() {
    let m = solo();
    let p = read_postures(&m, concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.srdf")).unwrap();
    let standing = &p.iter().find(|(n, _)| n == "standing").unwrap().1;
    // In Pinocchio's joint order (the SRDF lists FL, HL, FR, HR).
    let expected = [
        0.0, 0.0, 0.235, 0.0, 0.0, 0.0, 1.0, 0.1, 0.8, -1.6, -0.1, 0.8, -1.6, 0.1, -0.8, 1.6, -0.1, -0.8, 1.6,
    ];
    assert_eq!(standing.as_slice(), &expected);
    assert!(p.iter().any(|(n, _)| n == "straight_standing"));
}

#[test]
fn bad_postures_name_the_line_and_joint() {
    let m = solo();
    let bad = "<robot>\n<group_state name=\"s\">\n<joint name=\"FL_HAX\" value=\"0\"/>\n<joint name=\"x\" value=\"0\"/>\n<joint name=\"root_joint\" value=\"0 0 1 0 0 0 1\"/>\n</group_state></robot>";
    // Joints the model lacks are skipped, as Pinocchio does, with one located warning.
    let (p, w) = postures_with_warnings(&m, bad, "x.srdf").unwrap();
    assert_eq!(p[0].1[2], 1.0);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("x.srdf:2: posture `s` names 2 joints the model does not have (FL_HAX, x)"),
        "{w:?}"
    );
    let bad = "<robot><group_state name=\"s\"><joint name=\"FL_HAA\" value=\"zero\"/></group_state></robot>";
    let e = postures_from_str(&m, bad, "x.srdf").unwrap_err().to_string();
    assert!(e.starts_with("x.srdf:1:") && e.contains("joint `FL_HAA`"), "{e}");
    let bad = "<robot><group_state name=\"s\"><joint name=\"root_joint\" value=\"0 0 1\"/></group_state></robot>";
    let e = postures_from_str(&m, bad, "x.srdf").unwrap_err().to_string();
    assert!(e.contains("needs 7 finite value(s)"), "{e}");
    let e = postures_from_str(&m, "<robot", "x.srdf").unwrap_err().to_string();
    assert!(e.contains("not valid XML"), "{e}");
}

/// A continuous joint's posture is one angle θ, stored as (cos θ, sin θ) as
/// Pinocchio reads it (Kinova's `arm_up`; Pinocchio 4.0's q in the comment),
/// or its two numbers; anything else is a located error.
#[test]
#[allow(clippy::approx_constant)] // 1.5707 is the SRDF's number, not π/2
fn continuous_joints_take_an_angle() {
    let m = from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/kinova.urdf"),
        RootJoint::Fixed,
    )
    .unwrap();
    let p = read_postures(&m, concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/kinova.srdf")).unwrap();
    let arm_up = &p.iter().find(|(n, _)| n == "arm_up").unwrap().1;
    // example_robot_data.load("kinova").model.referenceConfigurations["arm_up"]
    let pinocchio = [
        9.63267947e-05,
        9.99999995e-01,
        2.618,
        -1.5707,
        -9.99999996e-01,
        9.26535897e-05,
        2.618,
        1.0,
        0.0,
    ];
    assert_eq!(arm_up.len(), 9);
    for (a, b) in arm_up.iter().zip(pinocchio) {
        assert!((a - b).abs() < 1e-9, "{arm_up:?}");
    }
    assert_eq!(arm_up[0], 1.5707f64.cos());
    assert_eq!(arm_up[1], 1.5707f64.sin());
    let two =
        "<robot><group_state name=\"s\"><joint name=\"j2s6s200_joint_1\" value=\"0.6 0.8\"/></group_state></robot>";
    let q = &postures_from_str(&m, two, "x.srdf").unwrap()[0].1;
    assert_eq!(&q[..2], &[0.6, 0.8]);
    let three =
        "<robot>\n<group_state name=\"s\"><joint name=\"j2s6s200_joint_1\" value=\"0 1 2\"/></group_state></robot>";
    let e = postures_from_str(&m, three, "x.srdf").unwrap_err().to_string();
    assert!(
        e.starts_with("x.srdf:2:") && e.contains("1 finite value (the angle) or 2"),
        "{e}"
    );
}

/// The armature from `<rotor_params>`: rotor inertia × gear ratio², joints
/// the model lacks skipped (Talos's SRDF on its arm: example-robot-data's
/// `talos_arm` has armature 0.1 on the first six joints, 0 on the gripper);
/// malformed entries are located errors.
#[test]
fn armature_from_rotor_parameters() {
    let m = from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/talos_left_arm.urdf"),
        RootJoint::Fixed,
    )
    .unwrap();
    let a = read_armature(&m, concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/talos.srdf")).unwrap();
    let expected = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.0];
    assert_eq!(a.len(), 7);
    for (x, y) in a.iter().zip(expected) {
        assert!((x - y).abs() < 1e-15, "{a:?}");
    }
    let e = armature_from_str(&m, "<robot/>", "x.srdf").unwrap_err().to_string();
    assert!(e.contains("no <rotor_params>"), "{e}");
    let bad = "<robot>\n<rotor_params>\n<joint name=\"arm_left_2_joint\" mass=\"-1\" gear_ratio=\"2\"/></rotor_params></robot>";
    let e = armature_from_str(&m, bad, "x.srdf").unwrap_err().to_string();
    assert!(
        e.starts_with("x.srdf:3:") && e.contains("`mass` must be a finite number ≥ 0"),
        "{e}"
    );
    let bad = "<robot><rotor_params><joint name=\"arm_left_2_joint\" mass=\"1\"/></rotor_params></robot>";
    let e = armature_from_str(&m, bad, "x.srdf").unwrap_err().to_string();
    assert!(e.contains("no `gear_ratio`"), "{e}");
}

/// `Model::without_subtrees`: Talos without the subtree of `torso_1_joint`
/// is its legs (example-robot-data's `talos_legs`: nq 19, nv 18, the 13
/// joints before the torso, with their masses), frames on the removed bodies
/// go, and an unknown joint or the universe is refused.
#[test]
fn removing_a_subtree_leaves_the_rest_as_it_was() {
    let root = env!("CARGO_MANIFEST_DIR");
    let full = from_urdf_file(
        format!("{root}/problems/robots/talos_reduced.urdf"),
        RootJoint::FreeFlyer,
    )
    .unwrap();
    let legs = full.without_subtrees(&["torso_1_joint"]).unwrap();
    assert_eq!((legs.nq, legs.nv, legs.njoints()), (19, 18, 14));
    for i in 0..14 {
        assert_eq!(legs.joints[i].name, full.joints[i].name);
        assert_eq!(legs.joints[i].parent, full.joints[i].parent);
        assert_eq!(legs.inertias[i], full.inertias[i]);
        assert_eq!(legs.joints[i].lower, full.joints[i].lower);
    }
    // 48.68746 kg: the pelvis and the legs (example-robot-data's talos_legs
    // reports 48.70746, its two 10 g sole links counted twice).
    assert!((legs.mass() - 48.68746).abs() < 1e-9, "{}", legs.mass());
    assert!(legs.frame_id("right_sole_link").is_some());
    assert!(legs.frame_id("torso_1_link").is_none() && legs.frame_id("arm_left_1_joint").is_none());
    let kept: Vec<&str> = full
        .frames
        .iter()
        .filter(|f| f.parent_joint < 14)
        .map(|f| f.name.as_str())
        .collect();
    let names: Vec<&str> = legs.frames.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, kept);
    // Two subtrees at once, one inside the other.
    let m = full.without_subtrees(&["torso_1_joint", "arm_left_1_joint"]).unwrap();
    assert_eq!(m.nv, 18);
    assert!(full
        .without_subtrees(&["no_joint"])
        .unwrap_err()
        .contains("no joint `no_joint`"));
    assert!(full.without_subtrees(&["universe"]).is_err());
}
