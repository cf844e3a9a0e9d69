//! What a sample's random numbers cost: `cargo bench --bench sampler`.
//!
//! Per sample: the sampler's set-up and 8 calls (4 `get1`, 4 `get2`), as a path of two or
//! three interactions draws them, for each sampler kind; the best of 5 runs of 1M samples.
//! docs/steps.md has the figures.

use lobe::sampler::{Sampler, SamplerKind};
use std::hint::black_box;
use std::time::Instant;

const SAMPLES: u64 = 1_000_000;

fn main() {
    for (name, kind) in SamplerKind::ALL {
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let start = Instant::now();
            for k in 0..SAMPLES {
                let mut s = Sampler::new(kind, 1, k / 64, k % 64, 64);
                for _ in 0..4 {
                    black_box(s.get1());
                    black_box(s.get2());
                }
            }
            best = best.min(start.elapsed().as_secs_f64());
        }
        println!("{name:<12} {:6.1} ns a sample (set-up and 8 calls)", best / SAMPLES as f64 * 1e9);
    }
}
