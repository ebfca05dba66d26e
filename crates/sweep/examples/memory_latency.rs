//! What the machine's memory gives one core: the time of a random cache line read from
//! buffers of several sizes, one at a time (a pointer chase: each read names the next) and
//! with several independent chases in flight. It bounds what the event loop can do beyond
//! the caches (docs/performance.md, "What memory allows at large N").
//!
//! ```sh
//! cargo run --release -p granular-sweep --example memory_latency -- 8 200
//! ```
//!
//! The arguments are buffer sizes in MB (default 8 and 200). The buffers come from the same
//! allocator as the `sweep` binary's, which asks for transparent huge pages on large blocks.

use std::time::Instant;

use anyhow::{Context, Result};

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Words in a cache line: each line holds the index of the next line's first word.
const LINE: usize = 8;

/// Reads taken per measurement, whatever the number of chains.
const READS: usize = 20_000_000;

fn main() -> Result<()> {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| {
            a.parse()
                .with_context(|| format!("invalid size in MB '{a}'"))
        })
        .collect::<Result<_>>()?;
    let sizes = if sizes.is_empty() {
        vec![8, 200]
    } else {
        sizes
    };
    for mb in sizes {
        let lines = (mb << 20) / (8 * LINE);
        let buffer = ring(lines);
        for chains in [1, 2, 4, 8, 16, 32] {
            let ns = chase(&buffer, lines, chains);
            println!(
                "{mb:>5} MB, {chains:>2} chains: {:>6.1} ns per line read, {:>6.1} ns per step of a chain",
                ns,
                ns * chains as f64
            );
        }
    }
    Ok(())
}

/// A buffer of `lines` cache lines whose first words form one cycle through all of them, in
/// random order (a Fisher–Yates shuffle by splitmix64 from a fixed seed: the same cycle every
/// run).
fn ring(lines: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..lines).collect();
    let mut state = 1u64;
    for i in (1..lines).rev() {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        order.swap(i, (z % (i as u64 + 1)) as usize);
    }
    let mut buffer = vec![0usize; lines * LINE];
    for (k, &line) in order.iter().enumerate() {
        buffer[line * LINE] = order[(k + 1) % lines] * LINE;
    }
    buffer
}

/// Nanoseconds per line read with `chains` chases in flight, started evenly around the cycle.
fn chase(buffer: &[usize], lines: usize, chains: usize) -> f64 {
    // Start each chase at a line of the cycle: walk there from line 0.
    let mut p = 0;
    let mut starts = Vec::with_capacity(chains);
    for step in 0..lines {
        if starts.len() < chains && step == starts.len() * (lines / chains) {
            starts.push(p);
        }
        p = buffer[p];
    }
    let mut at = starts;
    let steps = READS / chains;
    let t0 = Instant::now();
    for _ in 0..steps {
        for a in at.iter_mut() {
            *a = buffer[*a];
        }
    }
    let ns = t0.elapsed().as_secs_f64() * 1e9 / (steps * chains) as f64;
    // Keep the reads: their sum is printed nowhere, but the compiler cannot drop them.
    std::hint::black_box(at.iter().sum::<usize>());
    ns
}
