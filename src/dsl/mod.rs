//! The problem language (layer 9 of the design): problem files in YAML,
//! checked against the robot model with errors at the offending line, and
//! the `problem!` macro, which accepts the same language as Rust tokens.
//!
//! - [`source`]: YAML text to a [`tree::Node`] tree with positions, and
//!   error rendering (`file:line:column`, snippet, caret);
//! - [`tree`]: the tree and the typed readers of its nodes;
//! - [`spec`]: the schema, read from a tree ([`Spec::from_tree`]);
//! - [`robot`], [`build`](mod@build): the robot section and the builder from a spec to
//!   a [`crate::problem::ShootingProblem`];
//! - [`noise`]: the risk-sensitive solver's `solver.noise` section, built
//!   against the problem;
//! - [`registry`]: action models that files name (`model: {type: …}`).
//!
//! ```no_run
//! let p = crocus::dsl::load("problems/solo12/trot.yaml")?;
//! println!("{}: {} knots", p.name, p.problem.horizon());
//! # Ok::<(), crocus::dsl::SpecError>(())
//! ```

pub mod build;
pub mod noise;
pub mod phases;
pub mod plan_file;
pub mod reference;
pub mod registry;
pub mod robot;
pub mod source;
/// The typed problem specification (the crate `crocus-spec`, shared with the `problem!` macro).
pub use crocus_spec::spec;
/// The position-carrying document tree (the crate `crocus-spec`, shared with the `problem!` macro).
pub use crocus_spec::tree;

use std::path::Path;

pub use build::{build, plain_choice, Guess, Problem, RobotSource};
pub use noise::{risk_recursion, NoiseTarget, ProblemNoise, RiskStart};
pub use phases::PhaseSummary;
pub use registry::{ModelArgs, ModelBuilder, Registry};
pub use source::{Source, SpecError};
pub use spec::Spec;
pub use tree::{At, Node, Pos, TreeError, Value};

/// A problem description: its specification and where it came from (a
/// YAML file, or a `problem!` in a Rust file).
#[derive(Clone, Debug)]
pub struct Document {
    /// The specification.
    pub spec: Spec,
    /// Its origin: paths in the spec are relative to it, messages name it.
    pub source: Source,
}

impl Document {
    /// Reads the YAML problem file at `path`.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, SpecError> {
        let source = Source::read(path)?;
        Ok(Self {
            spec: parse(&source)?,
            source,
        })
    }

    /// Reads YAML `text`, named `path` (relative paths start from its directory).
    pub fn from_text(path: impl Into<std::path::PathBuf>, text: impl Into<String>) -> Result<Self, SpecError> {
        let source = Source::from_text(path, text);
        Ok(Self {
            spec: parse(&source)?,
            source,
        })
    }

    /// The document of a `problem!` written in `file` of the crate at
    /// `manifest_dir` (relative paths start from the crate's root). The
    /// macro has already read `tree` at compile time, so this cannot fail;
    /// it is public for the macro's expansion only.
    #[doc(hidden)]
    pub fn from_macro(tree: Node, manifest_dir: &str, file: &str) -> Self {
        let source = Source::for_macro(manifest_dir, file);
        match Spec::from_tree(&tree) {
            Ok(spec) => Self { spec, source },
            Err(e) => unreachable!("problem! accepted this specification at compile time, but: {e}"),
        }
    }

    /// Builds the problem with the built-in models.
    pub fn build(&self) -> Result<Problem, SpecError> {
        build(&self.spec, &self.source, &Registry::with_builtins())
    }

    /// Builds the problem with the models of `registry`.
    pub fn build_with(&self, registry: &Registry) -> Result<Problem, SpecError> {
        build(&self.spec, &self.source, registry)
    }

    /// The specification with its file paths (URDF, SRDF, output directory)
    /// made absolute: two documents written in different places describe
    /// the same problem when their resolved specifications are equal.
    pub fn resolved_spec(&self) -> Spec {
        let mut spec = self.spec.clone();
        let resolve = |s: &mut At<String>| {
            let p = self.source.resolve(&s.value);
            s.value = std::fs::canonicalize(&p).unwrap_or(p).display().to_string();
        };
        if let Some(r) = &mut spec.robot {
            resolve(&mut r.urdf);
            if let Some(s) = &mut r.srdf {
                resolve(s);
            }
        }
        if let Some(d) = &mut spec.output.dir {
            resolve(d);
        }
        spec
    }
}

/// Reads the specification in `src`.
pub fn parse(src: &Source) -> Result<Spec, SpecError> {
    let tree = src.tree()?;
    Spec::from_tree(&tree).map_err(|e| src.tree_error(e))
}

/// Reads and builds the problem file at `path` with the built-in models.
pub fn load(path: impl AsRef<Path>) -> Result<Problem, SpecError> {
    load_with(path, &Registry::with_builtins())
}

/// Reads and builds the problem file at `path` with the models of `registry`.
pub fn load_with(path: impl AsRef<Path>, registry: &Registry) -> Result<Problem, SpecError> {
    Document::read(path)?.build_with(registry)
}
