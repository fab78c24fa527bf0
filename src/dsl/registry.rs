//! Action models that problem files name (`model: {type: unicycle, …}`):
//! the built-in toy models, and the user's own Rust models registered
//! under a name.
//!
//! ```
//! use std::sync::Arc;
//! use crocus::action::toy::Unicycle;
//! use crocus::dsl::{ModelArgs, Registry};
//! use crocus::problem::KnotModel;
//!
//! let mut registry = Registry::with_builtins();
//! registry.register("my_unicycle", "a unicycle", |args: &ModelArgs| {
//!     args.fields(&[])?; // no parameters
//!     Ok(KnotModel::new(Arc::new(Unicycle::new())))
//! });
//! assert!(registry.names().contains(&"my_unicycle"));
//! ```

use std::sync::Arc;

use super::tree::{Fields, Node, Pos, Read};
use crate::action::integrator::Euler;
use crate::action::toy::{CartPole, CartPoleParams, Lqr, StateControlCost, Unicycle};
use crate::problem::KnotModel;

/// What a model builder receives: the parameters written under `model:`
/// (without `type`), and whether the knot is the terminal one.
pub struct ModelArgs<'a> {
    /// The parameters (a mapping).
    pub params: &'a Node,
    /// Whether the model is for the terminal knot.
    pub terminal: bool,
    /// The registered name (for messages).
    pub name: &'a str,
}

impl<'a> ModelArgs<'a> {
    /// The parameters as a mapping with the `known` keys only (an unknown
    /// key is an error at the key, with a "did you mean").
    pub fn fields(&self, known: &[&'static str]) -> Read<Fields<'a>> {
        self.params.fields(&format!("model '{}'", self.name), known)
    }

    /// Where the parameters are written.
    pub fn pos(&self) -> Pos {
        self.params.pos
    }
}

/// Builds a model from its parameters; errors point at the parameter.
pub type ModelBuilder = Arc<dyn Fn(&ModelArgs<'_>) -> Read<KnotModel> + Send + Sync>;

/// Named model builders.
#[derive(Clone, Default)]
pub struct Registry {
    entries: Vec<(String, String, ModelBuilder)>,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// The built-in models: `unicycle`, `lqr`, `linear`, `cartpole`.
    pub fn with_builtins() -> Self {
        let mut r = Self::new();
        r.register(
            "unicycle",
            "Crocoddyl's unicycle (nx = 3, nu = 2, dt = 0.1); no parameters",
            unicycle,
        );
        r.register("lqr", "a random LQR with cross terms: `nx`, `nu`, `seed`", lqr);
        r.register(
            "linear",
            "explicit linear-quadratic knots `x' = A x + B u + f`, cost `½xᵀQx + xᵀNu + ½uᵀRu + qᵀx + rᵀu`: \
             `A`, `B`, `f`, `Q`, `R`, `N`, `q`, `r` (matrices as lists of rows; the terminal knot: `Q`, `q`)",
            linear,
        );
        r.register(
            "cartpole",
            "a cart-pole (Euler, `dt`), cost `½ Σ wᵢ (xᵢ − refᵢ)² + ½ u_weight u²`: `dt`, `x_ref`, `x_weights`, `u_weight`",
            cartpole,
        );
        r
    }

    /// Registers `builder` under `name` (replacing a model of that name).
    pub fn register(
        &mut self,
        name: &str,
        description: &str,
        builder: impl Fn(&ModelArgs<'_>) -> Read<KnotModel> + Send + Sync + 'static,
    ) {
        self.entries.retain(|(n, _, _)| n != name);
        self.entries
            .push((name.to_string(), description.to_string(), Arc::new(builder)));
    }

    /// The registered names.
    pub fn names(&self) -> Vec<&str> {
        self.entries.iter().map(|(n, _, _)| n.as_str()).collect()
    }

    /// `(name, description)` of every model.
    pub fn describe(&self) -> Vec<(&str, &str)> {
        self.entries.iter().map(|(n, d, _)| (n.as_str(), d.as_str())).collect()
    }

    /// The builder of `name`.
    pub fn get(&self, name: &str) -> Option<&ModelBuilder> {
        self.entries.iter().find(|(n, _, _)| n == name).map(|(_, _, b)| b)
    }
}

fn unicycle(args: &ModelArgs<'_>) -> Read<KnotModel> {
    args.fields(&[])?;
    Ok(KnotModel::new(Arc::new(Unicycle::new())))
}

/// The largest `nx` and `nu` of the built-in random LQR.
const MAX_LQR_DIM: usize = 1000;

fn lqr(args: &ModelArgs<'_>) -> Read<KnotModel> {
    let f = args.fields(&["nx", "nu", "seed"])?;
    let nx = f.with("nx", |n, w| n.positive_count(w))?;
    let nu = f.with("nu", |n, w| n.positive_count(w))?;
    // Dense random matrices: a guard against sizes that would exhaust the memory.
    for (key, n) in [("nx", &nx), ("nu", &nu)] {
        if n.value > MAX_LQR_DIM {
            return n.error(format!(
                "{}: {} is too large for a random LQR (at most {MAX_LQR_DIM})",
                f.name(key),
                n.value
            ));
        }
    }
    let seed = f.opt("seed", |n, w| n.count(w))?.map_or(0, |s| s.value);
    Ok(KnotModel::new(Arc::new(Lqr::random(nx.value, nu.value, seed as u64))))
}

/// A matrix written as a list of rows ([`Node::rows`]).
fn matrix(n: &Node, what: &str) -> Read<super::tree::At<crate::linalg::Mat<f64>>> {
    let rows = n.rows(what)?;
    let ncols = rows.value.first().map_or(0, Vec::len);
    let m = crate::linalg::Mat::from_fn(rows.value.len(), ncols, |i, j| rows.value[i][j]);
    Ok(super::tree::At::new(m, rows.pos))
}

/// `linear`: the knots of a linear-quadratic problem written out
/// (time-varying through phases). Running knots need `A` (`n × n`) and `B`
/// (`n × m`); `f` (`n`), `Q` (`n × n`), `R` (`m × m`), `N` (`n × m`), `q`,
/// `r` default to zero. A terminal knot takes `Q` and `q` only (its
/// dimension from them).
#[allow(non_snake_case)]
fn linear(args: &ModelArgs<'_>) -> Read<KnotModel> {
    use crate::linalg::Mat;
    let keys: &[&'static str] = if args.terminal {
        &["Q", "q"]
    } else {
        &["A", "B", "f", "Q", "R", "N", "q", "r"]
    };
    let f = args.fields(keys)?;
    let mat = |key: &str| f.opt(key, matrix);
    let shape = |key: &str, m: &super::tree::At<Mat<f64>>, rows: usize, cols: usize| -> Read<()> {
        if m.value.nrows() != rows || m.value.ncols() != cols {
            return m.error(format!(
                "{}: {}×{}, expected {rows}×{cols}",
                f.name(key),
                m.value.nrows(),
                m.value.ncols()
            ));
        }
        Ok(())
    };
    let vec_of = |key: &str, len: usize| -> Read<Vec<f64>> {
        match f.opt(key, |n, w| n.vector(w))? {
            Some(v) if v.value.len() != len => {
                v.error(format!("{}: {} numbers, expected {len}", f.name(key), v.value.len()))
            }
            Some(v) => Ok(v.value),
            None => Ok(vec![0.0; len]),
        }
    };
    let q_mat = mat("Q")?;
    let (A, B, nx, nu) = if args.terminal {
        let Some(q) = &q_mat else {
            return super::tree::error(args.pos(), "model 'linear': a terminal knot needs `Q`".to_string());
        };
        let nx = q.value.nrows();
        (Mat::identity(nx, nx), Mat::zeros(nx, 0), nx, 0)
    } else {
        let a = f.with("A", matrix)?;
        let nx = a.value.nrows();
        shape("A", &a, nx, nx)?;
        let b = f.with("B", matrix)?;
        if b.value.nrows() != nx {
            return b.error(format!(
                "{}: {} rows, expected {nx} (A's)",
                f.name("B"),
                b.value.nrows()
            ));
        }
        let nu = b.value.ncols();
        (a.value, b.value, nx, nu)
    };
    let Q = match q_mat {
        Some(q) => {
            shape("Q", &q, nx, nx)?;
            q.value
        }
        None => Mat::zeros(nx, nx),
    };
    let (R, N) = if args.terminal {
        (Mat::zeros(0, 0), Mat::zeros(nx, 0))
    } else {
        let r = match mat("R")? {
            Some(r) => {
                shape("R", &r, nu, nu)?;
                r.value
            }
            None => Mat::zeros(nu, nu),
        };
        let n = match mat("N")? {
            Some(n) => {
                shape("N", &n, nx, nu)?;
                n.value
            }
            None => Mat::zeros(nx, nu),
        };
        (r, n)
    };
    let drift = if args.terminal { vec![0.0; nx] } else { vec_of("f", nx)? };
    let (q, r) = (
        vec_of("q", nx)?,
        if args.terminal { Vec::new() } else { vec_of("r", nu)? },
    );
    let err = |e: crate::action::toy::ToyModelError| super::tree::TreeError {
        pos: args.pos(),
        message: format!("model 'linear': {e}"),
    };
    let cost = crate::action::toy::QuadraticCost::new(Q, R, N, q, r).map_err(err)?;
    Ok(KnotModel::new(Arc::new(Lqr::new(A, B, drift, cost).map_err(err)?)))
}

fn cartpole(args: &ModelArgs<'_>) -> Read<KnotModel> {
    let f = args.fields(&["dt", "x_ref", "x_weights", "u_weight"])?;
    let dt = f.with("dt", |n, w| n.positive(w))?;
    let x_ref = f.opt("x_ref", |n, w| n.vector(w))?;
    let x_weights = f.with("x_weights", |n, w| n.vector(w))?;
    for (name, v) in [("x_ref", x_ref.as_ref()), ("x_weights", Some(&x_weights))] {
        if let Some(v) = v {
            if v.value.len() != 4 {
                return v.error(format!(
                    "{}: expected 4 numbers (x, θ, ẋ, θ̇), found {}",
                    f.name(name),
                    v.value.len()
                ));
            }
        }
    }
    if x_weights.value.iter().any(|&w| w < 0.0) {
        return x_weights.error(format!("{}: weights must be ≥ 0", f.name("x_weights")));
    }
    let u_weight = f.opt("u_weight", |n, w| n.non_negative(w))?.map_or(0.0, |w| w.value);
    let cost = StateControlCost {
        x_ref: x_ref.map_or(vec![0.0; 4], |v| v.value),
        x_weights: x_weights.value,
        u_weight,
    };
    let model = CartPole::new(CartPoleParams::default(), cost).map_err(|e| super::tree::TreeError {
        pos: args.pos(),
        message: e.to_string(),
    })?;
    let model = Euler::new(model, dt.value).map_err(|e| super::tree::TreeError {
        pos: dt.pos,
        message: e.to_string(),
    })?;
    Ok(KnotModel::new(Arc::new(model)))
}
