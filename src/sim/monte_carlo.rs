//! Seeded Monte Carlo studies over simulations: samples run in parallel
//! (rayon), each with its own random stream, so that a study gives the same
//! results whatever the thread count, and split into shards that separate
//! processes (an array job) run and a merge puts back in order.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use rayon::prelude::*;

use super::terrain::Block;

/// The share `index` of `count` of a study's samples (`0 ≤ index < count`):
/// the contiguous range `[index·n/count, (index + 1)·n/count)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// All the samples.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// `I/N` (0-based `I`, as an array job's task index with `0-(N−1)`).
    pub fn parse(s: &str) -> Result<Self, String> {
        let bad = || format!("a shard is `I/N` with 0 ≤ I < N (got `{s}`)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// The samples of this shard among `samples`.
    pub fn range(&self, samples: usize) -> Range<usize> {
        self.index * samples / self.count..(self.index + 1) * samples / self.count
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The random stream of sample `i` of a study seeded with `seed`: ChaCha8
/// keyed by the seed, on stream `i` (independent streams; no dependence on
/// which thread or shard runs the sample).
pub fn sample_rng(seed: u64, i: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(i as u64);
    rng
}

/// A uniform number in `[0, 1)` (53 random bits).
pub fn uniform(rng: &mut impl RngCore) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// A uniform integer in `range` (`range.start < range.end`), without bias.
pub fn uniform_index(rng: &mut impl RngCore, range: Range<usize>) -> usize {
    let span = (range.end - range.start) as u64;
    assert!(span > 0, "uniform_index: an empty range");
    let zone = u64::MAX - u64::MAX % span;
    loop {
        let r = rng.next_u64();
        if r < zone {
            return range.start + (r % span) as usize;
        }
    }
}

/// Runs `run(i, rng)` for every sample `i` of `shard` (among `samples`) in
/// parallel, each with [`sample_rng`]`(seed, i)`, and returns `(i, result)`
/// in sample order. `progress(done)` is called after each sample (from the
/// worker threads).
pub fn run_samples<T, F>(
    samples: usize,
    seed: u64,
    shard: Shard,
    run: F,
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<(usize, T)>
where
    T: Send,
    F: Fn(usize, &mut ChaCha8Rng) -> T + Sync,
{
    let done = AtomicUsize::new(0);
    shard
        .range(samples)
        .into_par_iter()
        .map(|i| {
            let out = run(i, &mut sample_rng(seed, i));
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            (i, out)
        })
        .collect()
}

/// Puts shards' results back in sample order, checking that together they
/// are the samples `0..samples`, each once.
pub fn merge<T>(parts: Vec<Vec<(usize, T)>>, samples: usize) -> Result<Vec<T>, String> {
    let mut all: Vec<(usize, T)> = parts.into_iter().flatten().collect();
    all.sort_by_key(|(i, _)| *i);
    for (k, (i, _)) in all.iter().enumerate() {
        if *i != k {
            return Err(if *i < k {
                format!("sample {i} appears twice")
            } else {
                format!("sample {k} is missing")
            });
        }
    }
    if all.len() != samples {
        return Err(format!("{} samples of {samples}", all.len()));
    }
    Ok(all.into_iter().map(|(_, t)| t).collect())
}

/// How a sample of the trot study picks the footholds it disturbs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BlockDraw {
    /// `count` distinct footholds, uniformly among all of them.
    #[default]
    Distinct,
    /// As the original code (research note §3.3): `count` footholds drawn
    /// with repetition (overlapping boxes), never the first one.
    Original,
}

impl BlockDraw {
    /// Whether this is the default draw (for the records, which omit it).
    pub fn is_distinct(&self) -> bool {
        *self == BlockDraw::Distinct
    }
}

/// The unexpected blocks of one sample of the trot study: `count` footholds
/// drawn among `footholds` as `draw` says, each under a block of
/// `size × size` and of a height uniform in `heights`, standing on the floor.
pub fn blocks_at_footholds(
    rng: &mut impl RngCore,
    footholds: &[Vector3<f64>],
    count: usize,
    heights: (f64, f64),
    size: f64,
    floor: f64,
    draw: BlockDraw,
) -> Vec<Block> {
    fn block(rng: &mut impl RngCore, f: Vector3<f64>, heights: (f64, f64), size: f64, floor: f64) -> Block {
        let h = heights.0 + (heights.1 - heights.0) * uniform(rng);
        Block::on_floor(f.x, f.y, size, size, h, floor)
    }
    match draw {
        BlockDraw::Distinct => {
            let mut pool: Vec<usize> = (0..footholds.len()).collect();
            let mut blocks = Vec::with_capacity(count.min(pool.len()));
            for _ in 0..count.min(footholds.len()) {
                let k = uniform_index(rng, 0..pool.len());
                let f = footholds[pool.swap_remove(k)];
                blocks.push(block(rng, f, heights, size, floor));
            }
            blocks
        }
        BlockDraw::Original if footholds.len() < 2 => Vec::new(),
        BlockDraw::Original => (0..count)
            .map(|_| {
                let f = footholds[uniform_index(rng, 1..footholds.len())];
                block(rng, f, heights, size, floor)
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The original draw never disturbs the first foothold and repeats
    /// footholds; the distinct one never repeats.
    #[test]
    fn the_block_draws() {
        let footholds: Vec<Vector3<f64>> = (0..14).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        let (mut first, mut repeated) = (false, false);
        for i in 0..400 {
            let mut rng = sample_rng(3, i);
            let b = blocks_at_footholds(&mut rng, &footholds, 13, (0.005, 0.035), 0.1, 0.0, BlockDraw::Original);
            assert_eq!(b.len(), 13);
            let xs: Vec<i64> = b.iter().map(|b| b.center.x.round() as i64).collect();
            assert!(!xs.contains(&0), "foothold 0 disturbed");
            repeated |= (1..xs.len()).any(|k| xs[..k].contains(&xs[k]));
            let mut rng = sample_rng(3, i);
            let d = blocks_at_footholds(&mut rng, &footholds, 13, (0.005, 0.035), 0.1, 0.0, BlockDraw::Distinct);
            let ds: Vec<i64> = d.iter().map(|b| b.center.x.round() as i64).collect();
            assert!(
                (1..ds.len()).all(|k| !ds[..k].contains(&ds[k])),
                "a distinct draw repeated"
            );
            first |= ds.contains(&0);
        }
        assert!(repeated && first);
    }

    #[test]
    fn shards_partition_the_samples() {
        for n in [0, 1, 7, 500] {
            for count in 1..6 {
                let mut seen = Vec::new();
                for index in 0..count {
                    seen.extend(Shard { index, count }.range(n));
                }
                assert_eq!(seen, (0..n).collect::<Vec<_>>());
            }
        }
        assert_eq!(Shard::parse("2/4"), Ok(Shard { index: 2, count: 4 }));
        for bad in ["4/4", "1/0", "x/2", "3", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn studies_do_not_depend_on_threads_or_shards() {
        let run = |i: usize, rng: &mut ChaCha8Rng| (i, uniform(rng), uniform_index(rng, 3..17));
        let whole = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| run_samples(40, 9, Shard::ALL, run, &|_| {}))
        };
        let (one, two) = (whole(1), whole(2));
        assert_eq!(
            one.iter().map(|x| x.1).collect::<Vec<_>>(),
            two.iter().map(|x| x.1).collect::<Vec<_>>()
        );
        let parts: Vec<_> = (0..3)
            .map(|index| run_samples(40, 9, Shard { index, count: 3 }, run, &|_| {}))
            .collect();
        let merged = merge(parts, 40).unwrap();
        assert_eq!(merged, one.into_iter().map(|x| x.1).collect::<Vec<_>>());
        // Different samples and seeds draw differently.
        assert_ne!(uniform(&mut sample_rng(9, 0)), uniform(&mut sample_rng(9, 1)));
        assert_ne!(uniform(&mut sample_rng(9, 0)), uniform(&mut sample_rng(10, 0)));
        // A merge notices gaps and repeats.
        let dup = vec![vec![(0, ()), (1, ())], vec![(1, ())]];
        assert!(merge(dup, 2).unwrap_err().contains("twice"));
        assert!(merge(vec![vec![(0, ()), (2, ())]], 3).unwrap_err().contains("missing"));
    }

    #[test]
    fn blocks_stand_at_distinct_footholds() {
        let footholds: Vec<_> = (0..14).map(|k| Vector3::new(0.1 * k as f64, 0.0, 0.0)).collect();
        let mut rng = sample_rng(1, 0);
        for count in [1, 5, 13, 20] {
            let blocks = blocks_at_footholds(
                &mut rng,
                &footholds,
                count,
                (0.005, 0.045),
                0.1,
                0.02,
                BlockDraw::Distinct,
            );
            assert_eq!(blocks.len(), count.min(14));
            let mut xs: Vec<i64> = blocks.iter().map(|b| (b.center.x * 10.0).round() as i64).collect();
            xs.sort();
            xs.dedup();
            assert_eq!(xs.len(), blocks.len(), "a foothold was drawn twice");
            for b in &blocks {
                let h = 2.0 * b.half.z;
                assert!((0.005..0.045).contains(&h) && (b.center.z - b.half.z - 0.02).abs() < 1e-15);
                assert!((b.half.x - 0.05).abs() < 1e-15 && (b.half.y - 0.05).abs() < 1e-15);
            }
        }
    }
}
