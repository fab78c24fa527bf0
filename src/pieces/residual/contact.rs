//! Contact-force residuals: the force itself, its linearised friction cone,
//! and the linearised wrench cone of a 6D (surface) contact.

use nalgebra::Matrix3;

use super::{Collector, Dependence, Residual, ResidualData};
use crate::multibody::contact::ContactKind;

const ALL: Dependence = Dependence {
    q: true,
    v: true,
    u: true,
};

/// Copies rows `rows` of the contact derivatives, premultiplied by `a`
/// (nr × len) if given, into `d.Rx`, `d.Ru`.
fn write_force_derivatives<R: AsRef<[f64]>>(
    d: &mut ResidualData,
    c: &Collector<'_>,
    rows: (usize, usize),
    a: Option<&[R]>,
) {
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
                    Some(a) => (r0..r1).map(|k| a[row].as_ref()[k - r0] * src[(k, col)]).sum(),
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
            Some((r0, _)) if !c.terminal => write_force_derivatives::<Vec<f64>>(d, c, (r0, r0 + self.fref.len()), None),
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

/// `r = A w`: the rows of `A` (each `N` wide) applied to the first `N`
/// components of the force of the contact at `frame` (the 3D force, or the
/// 6D wrench `(f, τ)`), in the contact's axes; zero where the contact is not
/// active (or, for `N = 6`, not a 6D contact) and at terminal knots. One
/// mechanism for the friction and the wrench cones: `Rx = A ∂w/∂x`,
/// `Ru = A ∂w/∂u`.
#[derive(Clone, Debug)]
struct ConeRows<R> {
    frame: usize,
    a: Vec<R>,
}

impl<R: AsRef<[f64]>> ConeRows<R> {
    /// The first row of the contact's force, if it is active with at least
    /// `width` rows (exactly 6 for a wrench).
    fn rows(&self, c: &Collector<'_>, width: usize) -> Option<usize> {
        match c.contacts?.rows_of(self.frame)? {
            (r0, r1) if !c.terminal && (r1 - r0 == width || width == 3) => Some(r0),
            _ => None,
        }
    }

    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>, width: usize) {
        match (self.rows(c, width), c.contacts) {
            (Some(r0), Some(v)) => {
                let w = &v.force[r0..r0 + width];
                for (ri, row) in d.r.iter_mut().zip(&self.a) {
                    *ri = row.as_ref().iter().zip(w).map(|(a, w)| a * w).sum();
                }
            }
            _ => d.r.fill(0.0),
        }
    }

    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>, width: usize) {
        match self.rows(c, width) {
            Some(r0) => write_force_derivatives(d, c, (r0, r0 + width), Some(&self.a)),
            None => {
                d.Rx.fill(0.0);
                d.Ru.fill(0.0);
            }
        }
    }
}

/// `r = A λ_c`: the cone rows applied to the 3D force of the contact at
/// `frame` (Crocoddyl's `ResidualModelContactFrictionCone`); zero where the
/// contact is not active and at terminal knots.
#[derive(Clone, Debug)]
pub struct FrictionConeResidual(ConeRows<Vec<f64>>);

impl FrictionConeResidual {
    /// The cone `cone` on the force of the contact at `frame`.
    pub fn new(frame: usize, cone: &FrictionCone) -> Self {
        Self::from_rows(frame, cone.a.clone())
    }

    /// From the rows of `A` directly (e.g. as stored by Crocoddyl); each row
    /// has 3 entries.
    pub fn from_rows(frame: usize, a: Vec<Vec<f64>>) -> Self {
        assert!(
            a.iter().all(|r| r.len() == 3),
            "FrictionConeResidual: rows of A have 3 entries"
        );
        Self(ConeRows { frame, a })
    }
}

impl Residual for FrictionConeResidual {
    fn nr(&self) -> usize {
        self.0.a.len()
    }
    fn dependence(&self) -> Dependence {
        ALL
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        self.0.calc(d, c, 3);
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        self.0.calc_diff(d, c, 3);
    }
    fn reads_contact_forces(&self) -> bool {
        true
    }
    fn name(&self) -> &str {
        "ResidualModelContactFrictionCone"
    }
}

/// A linearised contact wrench cone `lb ≤ A w ≤ ub` for the wrench
/// `w = (f, τ)` of a rectangular surface contact (Crocoddyl's `WrenchCone`,
/// after Caron, Pham and Nakamura, *Stability of surface contacts for
/// humanoid robots*, ICRA 2015).
///
/// With `w̄ = (Rᵀf, Rᵀτ)` the wrench in the cone's axes (`R e_z` the surface
/// normal), the sole `(L, W)` (its full length along x and width along y,
/// centred on the contact frame), `X = L/2`, `Y = W/2`, and `μ' = μ cos(π/nf)`
/// for the inner approximation (else `μ' = μ`), the `nf + 13` rows of
/// `A w = Ā w̄` are, in this order:
///
/// - `nf` friction facets, rows `2j`, `2j+1` for `j < nf/2`:
///   `±(cos θ_j f̄_x + sin θ_j f̄_y) − μ' f̄_z ≤ 0`, `θ_j = 2πj/nf`;
/// - the normal force, `f_min ≤ f̄_z ≤ f_max`;
/// - 4 centre-of-pressure rows, `±τ̄_x − Y f̄_z ≤ 0` then `±τ̄_y − X f̄_z ≤ 0`
///   (the CoP `(−τ̄_y, τ̄_x)/f̄_z` inside the sole);
/// - 8 yaw-torque rows: for `(s_x, s_y)` = `(+,+)`, `(+,−)`, `(−,+)`, `(−,−)`,
///   `s_x Y f̄_x + s_y X f̄_y − μ'(X+Y) f̄_z − μ'(s_x τ̄_x + s_y τ̄_y) − τ̄_z ≤ 0`
///   (the lower yaw bound), then the same four with
///   `+ μ'(s_x τ̄_x + s_y τ̄_y) + τ̄_z` (the upper one).
///
/// `lb = −∞` and `ub = 0` on every row but the normal force's, `[f_min, f_max]`.
#[derive(Clone, Debug, PartialEq)]
pub struct WrenchCone {
    /// Rows of `A` (nf + 13, acting on `(f, τ)`).
    pub a: Vec<[f64; 6]>,
    /// Lower bounds.
    pub lb: Vec<f64>,
    /// Upper bounds.
    pub ub: Vec<f64>,
}

impl WrenchCone {
    /// The cone of friction coefficient `mu` around the normal `R e_z` for a
    /// sole of `sole = [length, width]` (full dimensions along the cone's x
    /// and y, as Crocoddyl's `box`), with `nf` friction facets (even, ≥ 2),
    /// the inner or outer friction approximation and normal-force bounds
    /// `0 ≤ min_nforce ≤ max_nforce` (`max_nforce` may be infinite).
    pub fn new(
        r: &Matrix3<f64>,
        mu: f64,
        sole: [f64; 2],
        nf: usize,
        inner: bool,
        min_nforce: f64,
        max_nforce: f64,
    ) -> Result<Self, String> {
        if nf < 2 || !nf.is_multiple_of(2) {
            return Err(format!("wrench cone: nf = {nf} facets; it must be even and at least 2"));
        }
        if !(mu > 0.0 && mu.is_finite()) {
            return Err(format!("wrench cone: mu = {mu} must be positive"));
        }
        if !sole.iter().all(|s| *s > 0.0 && s.is_finite()) {
            return Err(format!(
                "wrench cone: the sole [length, width] = {sole:?} must be positive and finite"
            ));
        }
        if min_nforce.is_nan() || max_nforce.is_nan() || min_nforce < 0.0 || min_nforce > max_nforce {
            return Err(format!(
                "wrench cone: normal-force bounds [{min_nforce}, {max_nforce}] must satisfy 0 ≤ min ≤ max"
            ));
        }
        let off = (r.transpose() * r - Matrix3::identity()).amax();
        if !(off <= 1e-6 && r.determinant() > 0.0) {
            return Err(format!(
                "wrench cone: R is not a rotation (‖RᵀR − I‖∞ = {off:e}, det R = {})",
                r.determinant()
            ));
        }
        let mu = if inner {
            mu * (std::f64::consts::PI / nf as f64).cos()
        } else {
            mu
        };
        let (x, y) = (sole[0] / 2.0, sole[1] / 2.0);
        // A row of Ā (on w̄) as a row of A (on w): each half times Rᵀ.
        let row = |b: [f64; 6]| -> [f64; 6] {
            let f = r * nalgebra::Vector3::new(b[0], b[1], b[2]);
            let t = r * nalgebra::Vector3::new(b[3], b[4], b[5]);
            [f[0], f[1], f[2], t[0], t[1], t[2]]
        };
        let mut a = Vec::with_capacity(nf + 13);
        for j in 0..nf / 2 {
            let theta = 2.0 * std::f64::consts::PI * j as f64 / nf as f64;
            let (s, c) = theta.sin_cos();
            a.push(row([c, s, -mu, 0.0, 0.0, 0.0]));
            a.push(row([-c, -s, -mu, 0.0, 0.0, 0.0]));
        }
        a.push(row([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]));
        a.push(row([0.0, 0.0, -y, 1.0, 0.0, 0.0]));
        a.push(row([0.0, 0.0, -y, -1.0, 0.0, 0.0]));
        a.push(row([0.0, 0.0, -x, 0.0, 1.0, 0.0]));
        a.push(row([0.0, 0.0, -x, 0.0, -1.0, 0.0]));
        let signs = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)];
        for upper in [-1.0, 1.0] {
            for (sx, sy) in signs {
                a.push(row([
                    sx * y,
                    sy * x,
                    -mu * (x + y),
                    upper * mu * sx,
                    upper * mu * sy,
                    upper,
                ]));
            }
        }
        let n = a.len();
        let mut lb = vec![f64::NEG_INFINITY; n];
        let mut ub = vec![0.0; n];
        (lb[nf], ub[nf]) = (min_nforce, max_nforce);
        Ok(Self { a, lb, ub })
    }
}

/// `r = A w_c`: the wrench-cone rows applied to the wrench `w_c = (f, τ)` of
/// the 6D contact at `frame`, in the contact's force frame as the contact
/// model reports it (Crocoddyl's `ResidualModelContactWrenchCone`, forward
/// dynamics): `Rx = A ∂w_c/∂x`, `Ru = A ∂w_c/∂u`. Zero where the contact is
/// not active and at terminal knots; a model with a point (3D) contact at
/// `frame` refuses it ([`Residual::contact_kind`]).
#[derive(Clone, Debug)]
pub struct WrenchConeResidual(ConeRows<[f64; 6]>);

impl WrenchConeResidual {
    /// The cone `cone` on the wrench of the contact at `frame`.
    pub fn new(frame: usize, cone: &WrenchCone) -> Self {
        Self::from_rows(frame, cone.a.clone())
    }

    /// From the rows of `A` directly (e.g. as stored by Crocoddyl).
    pub fn from_rows(frame: usize, a: Vec<[f64; 6]>) -> Self {
        Self(ConeRows { frame, a })
    }
}

impl Residual for WrenchConeResidual {
    fn nr(&self) -> usize {
        self.0.a.len()
    }
    fn dependence(&self) -> Dependence {
        ALL
    }
    fn calc(&self, d: &mut ResidualData, c: &Collector<'_>) {
        self.0.calc(d, c, 6);
    }
    fn calc_diff(&self, d: &mut ResidualData, c: &Collector<'_>) {
        self.0.calc_diff(d, c, 6);
    }
    fn reads_contact_forces(&self) -> bool {
        true
    }
    fn contact_kind(&self) -> Option<(usize, ContactKind)> {
        Some((self.0.frame, ContactKind::Frame6D))
    }
    fn name(&self) -> &str {
        "ResidualModelContactWrenchCone"
    }
}
