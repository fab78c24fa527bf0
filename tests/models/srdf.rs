//! Named postures from SRDF.

use crocus::multibody::srdf::{postures_from_str, read_postures};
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
    let bad = "<robot>\n<group_state name=\"s\">\n<joint name=\"FL_HAX\" value=\"0\"/>\n</group_state></robot>";
    let e = postures_from_str(&m, bad, "x.srdf").unwrap_err().to_string();
    assert!(e.starts_with("x.srdf:3:") && e.contains("joint `FL_HAX`"), "{e}");
    let bad = "<robot><group_state name=\"s\"><joint name=\"root_joint\" value=\"0 0 1\"/></group_state></robot>";
    let e = postures_from_str(&m, bad, "x.srdf").unwrap_err().to_string();
    assert!(e.contains("needs 7 finite value(s)"), "{e}");
    let e = postures_from_str(&m, "<robot", "x.srdf").unwrap_err().to_string();
    assert!(e.contains("not valid XML"), "{e}");
}
