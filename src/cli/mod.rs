//! Subcommands of the `crocus` binary.

pub mod evaluate;
pub mod inspect;
pub mod plan;
pub mod problem_file;
pub mod simulate;
pub mod solve;
pub mod view;

/// `crocus experiment FILE …` or `crocus experiment merge SHARD… --out DIR`.
pub fn experiment(
    files: &[std::path::PathBuf],
    out: &std::path::Path,
    samples: Option<usize>,
    seed: Option<u64>,
    shard: Option<crocus::sim::monte_carlo::Shard>,
    quiet: bool,
    logs: bool,
) -> Result<crocus::experiment::Outcome, crocus::experiment::ExperimentError> {
    use crocus::experiment::{run_file_with, trot_monte_carlo, ExperimentError, RunOptions};
    if files[0].as_os_str() == "merge" {
        if samples.is_some() || seed.is_some() || shard.is_some() {
            return Err(ExperimentError::Usage(
                "merge takes shard files and --out only (the study is recorded in the shards)".into(),
            ));
        }
        return trot_monte_carlo::merge(&files[1..], out);
    }
    if files.len() > 1 {
        return Err(ExperimentError::Usage(format!(
            "one experiment file at a time (got {}); to combine shards: crocus experiment merge SHARD.json... --out DIR",
            files.len()
        )));
    }
    let options = RunOptions {
        samples,
        seed,
        shard: shard.unwrap_or(crocus::sim::monte_carlo::Shard::ALL),
        progress: !quiet,
        logs,
    };
    run_file_with(&files[0], out, &options)
}
