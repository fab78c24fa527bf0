//! `crocus inspect`: the dynamics of a robot model at one state, for debugging.

use std::fmt::Write as _;

use crocus::dsl::tree::nearest;
use crocus::linalg::Cholesky;
use crocus::linalg::{zeros, Mat};
use crocus::multibody::algorithms::{aba, center_of_mass, crba, nonlinear_effects, rnea, update_frame_placements};
use crocus::multibody::derivatives::{aba_derivatives, rnea_derivatives, DerivativeData};
use crocus::multibody::jacobians::{compute_joint_jacobians, frame_jacobian, ReferenceFrame};
use crocus::multibody::{read_urdf_file, Data, JointKind, Model, RootJoint};
use serde_json::{json, Value};

/// The arguments of `crocus inspect`.
pub struct Args {
    pub urdf: String,
    pub free_flyer: bool,
    pub q: Option<String>,
    pub v: Option<String>,
    pub a: Option<String>,
    pub tau: Option<String>,
    pub frames: Option<String>,
    pub json: bool,
    /// Refuse a URDF with warnings.
    pub strict: bool,
}

/// A usage error: printed, exit code 2.
pub struct UsageError(pub String);

fn parse_vector(what: &str, text: &str, n: usize) -> Result<Vec<f64>, UsageError> {
    let items: Vec<&str> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .collect();
    let mut out = Vec::with_capacity(items.len());
    for (i, s) in items.iter().enumerate() {
        let x: f64 = s
            .parse()
            .map_err(|_| UsageError(format!("--{what}: entry {i} (`{s}`) is not a number")))?;
        if !x.is_finite() {
            return Err(UsageError(format!("--{what}: entry {i} is not finite ({s})")));
        }
        out.push(x);
    }
    if out.len() != n {
        return Err(UsageError(format!(
            "--{what} has {} entries, but the model needs {n}",
            out.len()
        )));
    }
    Ok(out)
}

fn check_quaternions(model: &Model, q: &[f64]) -> Result<(), UsageError> {
    for j in &model.joints[1..] {
        if j.kind == JointKind::FreeFlyer {
            let quat = &q[j.idx_q + 3..j.idx_q + 7];
            let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
            if (n - 1.0).abs() > 1e-6 {
                return Err(UsageError(format!(
                    "--q: the quaternion of joint `{}` (q[{}..{}] = {:?}) has norm {n}, not 1 (within 1e-6)",
                    j.name,
                    j.idx_q + 3,
                    j.idx_q + 7,
                    quat
                )));
            }
        }
        let angle = match j.kind {
            JointKind::RevoluteUnbounded { .. } => Some(j.idx_q),
            JointKind::Planar => Some(j.idx_q + 2),
            _ => None,
        };
        if let Some(i) = angle {
            let cs = &q[i..i + 2];
            let n = (cs[0] * cs[0] + cs[1] * cs[1]).sqrt();
            if (n - 1.0).abs() > 1e-6 {
                return Err(UsageError(format!(
                    "--q: the (cos, sin) pair of joint `{}` has norm {n}, not 1",
                    j.name
                )));
            }
        }
    }
    Ok(())
}

/// The joints whose subtree carries no inertia at all (no mass, no
/// rotational inertia): their rows of `M` vanish.
fn singular_hint(model: &Model) -> String {
    let n = model.joints.len();
    let mut carried = vec![false; n];
    for j in (1..n).rev() {
        let i = &model.inertias[j];
        if i.mass > 0.0 || i.inertia.iter().any(|&x| x != 0.0) {
            carried[j] = true;
        }
        if carried[j] {
            carried[model.joints[j].parent] = true;
        }
    }
    let empty: Vec<&str> = (1..n)
        .filter(|&j| !carried[j])
        .map(|j| model.joints[j].name.as_str())
        .collect();
    if empty.is_empty() {
        "every joint moves some inertia, so M is singular through a degenerate chain".into()
    } else {
        format!("joint(s) moving no inertia: {}", empty.join(", "))
    }
}

fn rows(m: &Mat<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| json!(m[(i, j)])).collect()))
            .collect(),
    )
}

fn text_matrix(out: &mut String, name: &str, m: &Mat<f64>) {
    let _ = writeln!(out, "{name} ({}×{}):", m.nrows(), m.ncols());
    for i in 0..m.nrows() {
        let row: Vec<String> = (0..m.ncols()).map(|j| format!("{:>10.4}", m[(i, j)])).collect();
        let _ = writeln!(out, "  {}", row.join(" "));
    }
}

fn text_vector(out: &mut String, name: &str, v: &[f64]) {
    let row: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
    let _ = writeln!(out, "{name}: [{}]", row.join(", "));
}

/// Runs the subcommand; returns what to print on success.
pub fn run(args: &Args) -> Result<String, UsageError> {
    let root = if args.free_flyer {
        RootJoint::FreeFlyer
    } else {
        RootJoint::Fixed
    };
    let urdf = read_urdf_file(&args.urdf, root).map_err(|e| UsageError(e.to_string()))?;
    for w in urdf.warning_lines() {
        eprintln!("warning: {w}");
    }
    let model = if args.strict {
        urdf.strict().map_err(|e| UsageError(e.to_string()))?
    } else {
        urdf.model
    };
    let (nq, nv) = (model.nq, model.nv);
    let q = match &args.q {
        Some(s) => parse_vector("q", s, nq)?,
        None => model.neutral(),
    };
    check_quaternions(&model, &q)?;
    let vec_or_zero = |what: &str, s: &Option<String>| match s {
        Some(s) => parse_vector(what, s, nv),
        None => Ok(vec![0.0; nv]),
    };
    let v = vec_or_zero("v", &args.v)?;
    let a = vec_or_zero("a", &args.a)?;
    let tau = vec_or_zero("tau", &args.tau)?;
    let mut frames = Vec::new();
    if let Some(list) = &args.frames {
        for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match model.frame_id(name) {
                Some(id) => frames.push((name.to_string(), id)),
                None => {
                    let hint = nearest(name, model.frames.iter().map(|f| f.name.as_str()), 3)
                        .map(|n| format!(" (did you mean `{n}`?)"))
                        .unwrap_or_default();
                    return Err(UsageError(format!("--frames: the model has no frame `{name}`{hint}")));
                }
            }
        }
    }

    let mut d = Data::new(&model);
    let mut dd = DerivativeData::new(&model);
    let m = crba(&model, &mut d, &q).clone();
    let nle = nonlinear_effects(&model, &mut d, &q, &v).to_vec();
    let tau_rnea = rnea(&model, &mut d, &q, &v, &a).to_vec();
    rnea_derivatives(&model, &mut d, &mut dd, &q, &v, &a);
    let (drnea_dq, drnea_dv) = (dd.dtau_dq.clone(), dd.dtau_dv.clone());
    // ABA and its derivatives need M ≻ 0: without it (a massless subtree)
    // they are reported as not available, the rest is printed.
    let mut chol = Cholesky::new(nv);
    let forward = match chol.factor(m.as_ref()) {
        Ok(()) => {
            let ddq = aba(&model, &mut d, &q, &v, &tau).to_vec();
            aba_derivatives(&model, &mut d, &mut dd, &q, &v, &tau)
                .map(|_| (ddq, dd.ddq_dq.clone(), dd.ddq_dv.clone()))
                .map_err(|_| ())
        }
        Err(_) => Err(()),
    };
    let forward = forward.map_err(|_| {
        format!(
            "the joint-space inertia M is singular at this q (a body without mass at the end of a chain: see the \
             warnings), and ABA needs M ≻ 0; {}",
            singular_hint(&model)
        )
    });
    let com = center_of_mass(&model, &mut d, &q);
    compute_joint_jacobians(&model, &mut d, &q);
    update_frame_placements(&model, &mut d);
    let mut jac = zeros(6, nv);
    let mut frame_values = Vec::new();
    for (name, id) in &frames {
        frame_jacobian(&model, &mut d, *id, ReferenceFrame::LocalWorldAligned, jac.as_mut());
        let o = d.oMf[*id];
        let placement = Mat::from_fn(4, 4, |i, j| match (i, j) {
            (3, 3) => 1.0,
            (3, _) => 0.0,
            (_, 3) => o.translation[i],
            _ => o.rotation[(i, j)],
        });
        frame_values.push((name.clone(), placement, jac.clone()));
    }

    if args.json {
        let mut fr = serde_json::Map::new();
        for (name, p, j) in &frame_values {
            fr.insert(name.clone(), json!({ "placement": rows(p), "jacobian": rows(j) }));
        }
        let out = json!({
            "nq": nq,
            "nv": nv,
            "joints": model.joints[1..].iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
            "frame_names": model.frames.iter().map(|f| f.name.clone()).collect::<Vec<_>>(),
            "M": rows(&m),
            "nle": nle,
            "rnea": tau_rnea,
            "aba": forward.as_ref().ok().map(|f| json!(f.0)).unwrap_or(Value::Null),
            "drnea_dq": rows(&drnea_dq),
            "drnea_dv": rows(&drnea_dv),
            "daba_dq": forward.as_ref().ok().map(|f| rows(&f.1)).unwrap_or(Value::Null),
            "daba_dv": forward.as_ref().ok().map(|f| rows(&f.2)).unwrap_or(Value::Null),
            "aba_error": forward.as_ref().err().map(|e| json!(e)).unwrap_or(Value::Null),
            "com": com.as_slice(),
            "frames": fr,
        });
        return Ok(serde_json::to_string_pretty(&out).unwrap_or_default());
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "model `{}` from {}: nq = {nq}, nv = {nv}, mass = {:.6} kg",
        model.name,
        args.urdf,
        model.mass()
    );
    let _ = writeln!(
        out,
        "joints: {}",
        model.joints[1..]
            .iter()
            .map(|j| j.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        out,
        "frames: {}",
        model
            .frames
            .iter()
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    text_vector(&mut out, "q", &q);
    text_matrix(&mut out, "M", &m);
    text_vector(&mut out, "nle", &nle);
    text_vector(&mut out, "rnea", &tau_rnea);
    match &forward {
        Ok((ddq, _, _)) => text_vector(&mut out, "aba", ddq),
        Err(e) => {
            let _ = writeln!(out, "aba: not available: {e}");
        }
    }
    text_matrix(&mut out, "drnea_dq", &drnea_dq);
    text_matrix(&mut out, "drnea_dv", &drnea_dv);
    if let Ok((_, dq, dv)) = &forward {
        text_matrix(&mut out, "daba_dq", dq);
        text_matrix(&mut out, "daba_dv", dv);
    }
    text_vector(&mut out, "com", com.as_slice());
    for (name, p, j) in &frame_values {
        text_matrix(&mut out, &format!("frame {name}: placement"), p);
        text_matrix(&mut out, &format!("frame {name}: LOCAL_WORLD_ALIGNED Jacobian"), j);
    }
    Ok(out)
}
