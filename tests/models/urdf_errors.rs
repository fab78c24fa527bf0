//! Bad URDFs are clear errors naming the file and the offending link or joint; never panics.

use crocus::multibody::{from_urdf_file, from_urdf_str, RootJoint, UrdfError};

const LINK: &str =
    r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

fn robot(body: &str) -> String {
    format!(r#"<?xml version="1.0"?><robot name="r">{body}</robot>"#)
}

fn link(name: &str) -> String {
    format!(r#"<link name="{name}">{LINK}</link>"#)
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/>{extra}</joint>"#
    )
}

const LIMIT: &str = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;

fn err(urdf: &str) -> String {
    match from_urdf_str(urdf, RootJoint::Fixed) {
        Ok(_) => panic!("accepted: {urdf}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_valid_minimal_robot_loads() {
    let u = robot(&(link("a") + &link("b") + &joint("j", "revolute", "a", "b", LIMIT)));
    let m = from_urdf_str(&u, RootJoint::Fixed).unwrap();
    assert_eq!((m.nq, m.nv), (1, 1));
    let m = from_urdf_str(&u, RootJoint::FreeFlyer).unwrap();
    assert_eq!((m.nq, m.nv), (8, 7));
}

#[test]
fn floating_base_without_root_inertial_is_rejected() {
    let u = robot(&(r#"<link name="a"/>"#.to_string() + &link("b") + &joint("j", "revolute", "a", "b", LIMIT)));
    assert!(from_urdf_str(&u, RootJoint::Fixed).is_ok());
    let e = from_urdf_str(&u, RootJoint::FreeFlyer).unwrap_err().to_string();
    assert!(e.contains("root link `a`"), "{e}");
}

#[test]
fn missing_file_and_non_xml_are_reported_with_the_file_name() {
    match from_urdf_file("/nonexistent/robot.urdf", RootJoint::Fixed) {
        Err(UrdfError::Io { file, .. }) => assert_eq!(file, "/nonexistent/robot.urdf"),
        other => panic!("{other:?}"),
    }
    let e = err("this is not xml");
    assert!(e.contains("not a valid URDF"), "{e}");
}

#[test]
fn truncated_urdfs_never_panic() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf")).unwrap();
    let mut cut = 0;
    while cut < text.len() {
        if text.is_char_boundary(cut) {
            let _ = std::panic::catch_unwind(|| from_urdf_str(&text[..cut], RootJoint::FreeFlyer))
                .unwrap_or_else(|_| panic!("panicked on a URDF truncated at byte {cut}"));
        }
        cut += 97;
    }
}

#[test]
fn every_malformed_urdf_file_gives_its_expected_message() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/bad_urdf");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let expect = text
            .split("<!-- expect: ")
            .nth(1)
            .and_then(|s| s.split(" -->").next())
            .unwrap_or_else(|| panic!("{}: no expect comment", path.display()));
        let e = match from_urdf_file(&path, RootJoint::Fixed) {
            Ok(_) => panic!("{} was accepted", path.display()),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(expect), "{}: expected `{expect}` in `{e}`", path.display());
        assert!(
            e.starts_with(&path.display().to_string()),
            "the message names the file: {e}"
        );
        n += 1;
    }
    assert!(n >= 12, "only {n} malformed files");
}
