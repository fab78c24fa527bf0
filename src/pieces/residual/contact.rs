//! Contact-force residuals: the force itself, and its linearised friction cone.

use nalgebra::Matrix3;

use super::{Collector, Dependence, Residual, ResidualData};

const ALL: Dependence = Dependence {
    q: true,
    v: true,
    u: true,
};

/// Copies rows `rows` of the contact derivatives, premultiplied by `a`
/// (nr × len) if given, into `d.Rx`, `d.Ru`.
fn write_force_derivatives(d: &mut ResidualData, c: &Collector<'_>, rows: (usize, usize), a: Option<&[Vec<f64>]>) {
    let Some(view) = c.contacts else {
        d.Rx.fill(0.0);
        d.Ru.fill(0.0);
        return;
    };
    let (r0, r1) = rows;
    let nr = d.r.len();
    for (src, dst) in [(view.dforce_dx, &mut d.Rx), (view.dforce_du, &mut d.Ru)] {
        for col in 0..dst.ncols() {
            for row in 0..nr {
                dst[(row, col)] = match a {
                    Some(a) => (r0..r1).map(|k| a[row][k - r0] * src[(k, col)]).sum(),
                    None => src[(r0 + row, col)],
                };
            }
        }
    }
}

/// `r = λ_c − λ_ref`: the force of the contact at `frame` (in the contact's
/// axes) minus a reference (Crocoddyl's `ResidualModelContactForce`). Zero
/// where the contact is not active and at terminal knots.
#[derive(Clone, Debug)]
pub struct ContactForce {
    frame: usize,
    fref: Vec<f64>,
}

impl ContactForce {
    /// The force of the contact at `frame` (3 or 6 entries in `fref`).
    pub fn new(frame: usize, fref: Vec<f64>) -> Self {
        Self { frame, fref }
    }
}

impl Residual for ContactForce {
    fn nr(&self) -> usize {
        self.fref.len()
    }
    fn dependence(&self) -> Dependence {
        ALL
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        match c.contacts.and_then(|v| v.rows_of(self.frame).map(|rows| (v, rows))) {
            Some((v, (r0, _))) if !c.terminal => {
                for k in 0..self.fref.len() {
                    d.r[k] = v.force[r0 + k] - self.fref[k];
                }
            }
            _ => d.r.fill(0.0),
        }
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        match c.contacts.and_then(|v| v.rows_of(self.frame)) {
            Some((r0, _)) if !c.terminal => write_force_derivatives(d, c, (r0, r0 + self.fref.len()), None),
            _ => {
                d.Rx.fill(0.0);
                d.Ru.fill(0.0);
            }
        }
    }
    fn reads_contact_forces(&self) -> bool {
        true
    }
    fn name(&self) -> &str {
        "ResidualModelContactForce"
    }
}

/// A linearised Coulomb cone `lb ≤ A f ≤ ub` for a 3D force `f` (Crocoddyl's
/// `FrictionCone`): rows `2j`, `2j+1` are `(±cos θ_j, ±sin θ_j, −μ) Rᵀ` for
/// `θ_j = 2πj / nf`, `j < nf/2`, and the last row `(0, 0, 1) Rᵀ` bounds the
/// normal force; `lb = (−∞…, f_min)`, `ub = (0…, f_max)`. The inner
/// approximation replaces `μ` by `μ cos(π / nf)`.
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionCone {
    /// Rows of `A` (nf + 1, each of length 3).
    pub a: Vec<Vec<f64>>,
    /// Lower bounds.
    pub lb: Vec<f64>,
    /// Upper bounds.
    pub ub: Vec<f64>,
}

impl FrictionCone {
    /// The cone of friction coefficient `mu` around the normal `R e_z`, with
    /// `nf` facets (even, ≥ 2) and normal-force bounds.
    pub fn new(
        r: &Matrix3<f64>,
        mu: f64,
        nf: usize,
        inner: bool,
        min_nforce: f64,
        max_nforce: f64,
    ) -> Result<Self, String> {
        if nf < 2 || !nf.is_multiple_of(2) {
            return Err(format!(
                "friction cone: nf = {nf} facets; it must be even and at least 2"
            ));
        }
        if !(mu > 0.0 && mu.is_finite()) {
            return Err(format!("friction cone: mu = {mu} must be positive"));
        }
        if min_nforce.is_nan() || max_nforce.is_nan() || min_nforce < 0.0 || min_nforce > max_nforce {
            return Err(format!(
                "friction cone: normal-force bounds [{min_nforce}, {max_nforce}] must satisfy 0 ≤ min ≤ max"
            ));
        }
        let mu = if inner {
            mu * (std::f64::consts::PI / nf as f64).cos()
        } else {
            mu
        };
        let rt = r.transpose();
        let row = |x: f64, y: f64, z: f64| -> Vec<f64> {
            let v = nalgebra::RowVector3::new(x, y, z) * rt;
            vec![v[0], v[1], v[2]]
        };
        let mut a = Vec::with_capacity(nf + 1);
        for j in 0..nf / 2 {
            let theta = 2.0 * std::f64::consts::PI * j as f64 / nf as f64;
            let (s, c) = theta.sin_cos();
            a.push(row(c, s, -mu));
            a.push(row(-c, -s, -mu));
        }
        a.push(row(0.0, 0.0, 1.0));
        let mut lb = vec![f64::NEG_INFINITY; nf];
        lb.push(min_nforce);
        let mut ub = vec![0.0; nf];
        ub.push(max_nforce);
        Ok(Self { a, lb, ub })
    }
}

/// `r = A λ_c`: the cone rows applied to the 3D force of the contact at
/// `frame` (Crocoddyl's `ResidualModelContactFrictionCone`); zero where the
/// contact is not active and at terminal knots.
#[derive(Clone, Debug)]
pub struct FrictionConeResidual {
    frame: usize,
    a: Vec<Vec<f64>>,
}

impl FrictionConeResidual {
    /// The cone `cone` on the force of the contact at `frame`.
    pub fn new(frame: usize, cone: &FrictionCone) -> Self {
        Self {
            frame,
            a: cone.a.clone(),
        }
    }

    /// From the rows of `A` directly (e.g. as stored by Crocoddyl).
    pub fn from_rows(frame: usize, a: Vec<Vec<f64>>) -> Self {
        Self { frame, a }
    }
}

impl Residual for FrictionConeResidual {
    fn nr(&self) -> usize {
        self.a.len()
    }
    fn dependence(&self) -> Dependence {
        ALL
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        match c.contacts.and_then(|v| v.rows_of(self.frame).map(|rows| (v, rows))) {
            Some((v, (r0, _))) if !c.terminal => {
                for (i, row) in self.a.iter().enumerate() {
                    d.r[i] = row[0] * v.force[r0] + row[1] * v.force[r0 + 1] + row[2] * v.force[r0 + 2];
                }
            }
            _ => d.r.fill(0.0),
        }
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        match c.contacts.and_then(|v| v.rows_of(self.frame)) {
            Some((r0, _)) if !c.terminal => write_force_derivatives(d, c, (r0, r0 + 3), Some(&self.a)),
            _ => {
                d.Rx.fill(0.0);
                d.Ru.fill(0.0);
            }
        }
    }
    fn reads_contact_forces(&self) -> bool {
        true
    }
    fn name(&self) -> &str {
        "ResidualModelContactFrictionCone"
    }
}
