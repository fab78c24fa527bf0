//! Bad URDFs are clear errors naming the file, line and column and the
//! offending link or joint; odd ones load with a warning that strict mode
//! refuses; nothing panics.

use crocus::multibody::{from_urdf_file, from_urdf_str, read_urdf_file, read_urdf_str_named, RootJoint, UrdfError};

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

/// A floating base whose root link has no mass loads (Pinocchio does), with
/// a warning naming the link; fixed, it has nothing to warn about.
#[test]
fn floating_base_without_root_inertial_is_a_warning() {
    let u = robot(&(r#"<link name="a"/>"#.to_string() + &link("b") + &joint("j", "revolute", "a", "b", LIMIT)));
    let fixed = read_urdf_str_named(&u, RootJoint::Fixed, "r.urdf").unwrap();
    assert!(fixed.warnings.is_empty(), "{:?}", fixed.warnings);
    let free = read_urdf_str_named(&u, RootJoint::FreeFlyer, "r.urdf").unwrap();
    assert_eq!(free.warnings.len(), 1);
    let w = free.warning_lines().next().unwrap();
    assert!(w.starts_with("r.urdf:1:") && w.contains("root link `a`"), "{w}");
    let e = free.strict().unwrap_err().to_string();
    assert!(e.contains("refused as errors") && e.contains("root link `a`"), "{e}");
}

/// What dynamics does not read cannot fail a load: visual and collision
/// geometry of any shape (a mesh without `filename`, an unknown geometry),
/// a material colour of four numbers, Gazebo and transmission tags, unknown
/// elements, a repeated `<axis>` (the first counts, as in urdfdom).
#[test]
fn what_dynamics_does_not_read_is_ignored() {
    let b = r#"<link name="b"><visual><geometry><mesh/></geometry><material name="m"><color rgba="1 0 0 1"/></material></visual><collision><geometry><blob size="x"/></geometry></collision>"#
        .to_string()
        + LINK
        + "<sensor/></link>";
    let j = r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/><dynamics damping="0.1"/><safety_controller k_velocity="1"/></joint>"#;
    let extra = r#"<gazebo reference="b"><mu1>0.5</mu1></gazebo><transmission name="t"><type>x</type></transmission><material name="red"><color rgba="1 0 0"/></material><anything/>"#;
    let u = robot(&(link("a") + &b + j + extra));
    let m = read_urdf_str_named(&u, RootJoint::Fixed, "r.urdf").unwrap();
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    match &m.model.joints[1].kind {
        crocus::multibody::JointKind::Revolute { axis } => assert_eq!(axis.z, 1.0),
        other => panic!("{other:?}"),
    }
}

/// Errors in what dynamics reads name the line and column of the element.
#[test]
fn errors_in_dynamics_elements_are_located() {
    let u = format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n{}\n  <link name=\"b\"><inertial><mass value=\"heavy\"/></inertial></link>\n</robot>",
        link("a")
    );
    let e = read_urdf_str_named(&u, RootJoint::Fixed, "r.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("r.urdf:4:"), "{e}");
    assert!(e.contains("link `b`") && e.contains("`heavy`, not a number"), "{e}");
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

/// The odd files of `tests/fixtures/odd_urdf` load (what Pinocchio loads)
/// with their expected warning, located, and strict mode refuses them.
#[test]
fn every_odd_urdf_file_loads_with_its_warning() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/odd_urdf");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let expect = text
            .split("<!-- warn: ")
            .nth(1)
            .and_then(|s| s.split(" -->").next())
            .unwrap_or_else(|| panic!("{}: no warn comment", path.display()));
        let u = read_urdf_file(&path, RootJoint::Fixed).unwrap_or_else(|e| panic!("{e}"));
        let lines: Vec<String> = u.warning_lines().collect();
        assert!(
            lines.iter().any(|w| w.contains(expect)),
            "{}: expected `{expect}` in {lines:?}",
            path.display()
        );
        let file = path.display().to_string();
        assert!(lines.iter().all(|w| w.starts_with(&format!("{file}:"))), "{lines:?}");
        assert!(matches!(u.strict(), Err(UrdfError::Strict { .. })));
        n += 1;
    }
    assert!(n >= 5, "only {n} odd files");
}
