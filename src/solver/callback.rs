//! Per-iteration callbacks: the verbose table, and user hooks.

use std::fmt;
use std::io::Write;

use super::report::{IterationRecord, SolveReport};

/// Called by a solver at the start, after every iteration and at the end of a solve.
///
/// `on_iteration` runs inside the solver loop: to keep iterations free of heap
/// allocations, implementations should not allocate there either.
pub trait Callback: Send {
    /// A solve starts.
    fn on_start(&mut self, _solver: &str) {}
    /// An iteration finished.
    fn on_iteration(&mut self, record: &IterationRecord);
    /// The solve ended without error.
    fn on_finish(&mut self, _report: &SolveReport) {}
}

/// Prints Crocoddyl's iteration table to standard output (or any writer),
/// with the header repeated every 10 iterations:
/// `iter  cost  stop  grad  preg  step  ||ffeas||  dV-exp  dV`.
pub struct Verbose<W: Write + Send = std::io::Stdout> {
    out: W,
    precision: usize,
}

impl Verbose<std::io::Stdout> {
    /// Prints to standard output with 5 significant decimals.
    pub fn new() -> Self {
        Self {
            out: std::io::stdout(),
            precision: 5,
        }
    }
}

impl Default for Verbose<std::io::Stdout> {
    fn default() -> Self {
        Self::new()
    }
}

impl<W: Write + Send> Verbose<W> {
    /// Prints to `out` with `precision` decimals in the mantissa.
    pub fn to_writer(out: W, precision: usize) -> Self {
        Self { out, precision }
    }
    /// The writer (e.g. to read back a `Vec<u8>`).
    pub fn into_inner(self) -> W {
        self.out
    }

    fn header(&mut self) {
        let w = self.precision + 7;
        let _ = writeln!(
            self.out,
            "iter  {:>w$}  {:>w$}  {:>w$}  {:>w$}  {:>6}  {:>w$}  {:>w$}  {:>w$}",
            "cost", "stop", "grad", "preg", "step", "||ffeas||", "dV-exp", "dV"
        );
    }
}

impl<W: Write + Send> Callback for Verbose<W> {
    fn on_start(&mut self, solver: &str) {
        let _ = writeln!(self.out, "{solver}");
    }

    fn on_iteration(&mut self, r: &IterationRecord) {
        if r.iter.is_multiple_of(10) {
            self.header();
        }
        let p = self.precision;
        let _ = writeln!(
            self.out,
            "{:>4}  {}  {}  {}  {}  {:>6.4}  {}  {}  {}",
            r.iter,
            Sci(r.cost, p),
            Sci(r.stop, p),
            Sci(r.grad, p),
            Sci(r.preg, p),
            r.step,
            Sci(r.ffeas, p),
            Sci(r.dv_exp, p),
            Sci(r.dv, p),
        );
    }

    fn on_finish(&mut self, report: &SolveReport) {
        let _ = writeln!(
            self.out,
            "{} after {} iterations: cost {}, stop {}",
            if report.converged() {
                "converged"
            } else {
                "stopped (max_iter)"
            },
            report.history.len(),
            Sci(report.cost, self.precision),
            Sci(report.stop, self.precision),
        );
        let _ = self.out.flush();
    }
}

/// C-style scientific notation (`-1.23450e+02`) of fixed width, without allocating.
pub struct Sci(pub f64, pub usize);

impl fmt::Display for Sci {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (v, p) = (self.0, self.1);
        if !v.is_finite() {
            return write!(f, "{:>w$}", v, w = p + 7);
        }
        let mut exp = if v == 0.0 { 0 } else { v.abs().log10().floor() as i32 };
        let mut mant = v / 10f64.powi(exp);
        // Rounding can carry the mantissa to 10.
        let scale = 10f64.powi(p as i32);
        if (mant.abs() * scale).round() / scale >= 10.0 {
            mant /= 10.0;
            exp += 1;
        }
        let sign = if mant < 0.0 { '-' } else { ' ' };
        let esign = if exp < 0 { '-' } else { '+' };
        write!(f, "{sign}{:.p$}e{esign}{:02}", mant.abs(), exp.abs())
    }
}

/// Records every iteration (a Rust counterpart of Crocoddyl's `CallbackLogger`).
#[derive(Default, Debug, Clone)]
pub struct Logger {
    /// The records, in order.
    pub records: Vec<IterationRecord>,
}

impl Callback for Logger {
    fn on_start(&mut self, _solver: &str) {
        self.records.clear();
    }
    fn on_iteration(&mut self, record: &IterationRecord) {
        self.records.push(*record);
    }
}

#[cfg(test)]
mod tests {
    use super::Sci;

    #[test]
    fn scientific_format_matches_c() {
        assert_eq!(Sci(333.35511778825463, 5).to_string(), " 3.33355e+02");
        assert_eq!(Sci(-1.5e-9, 3).to_string(), "-1.500e-09");
        assert_eq!(Sci(0.0, 2).to_string(), " 0.00e+00");
        assert_eq!(Sci(9.9999999, 3).to_string(), " 1.000e+01");
    }
}
