//! The event queue: one entry per sphere (its earliest predicted event), ordered by time.
//!
//! An indexed binary min-heap of `(time, sphere)` with the position of every sphere kept, so
//! that a sphere's key can be raised or lowered in `O(log N)`. Ties are broken by the sphere
//! index, so the order of events is a function of the state alone. [`ReferenceQueue`] is the
//! slow, exact version (a linear scan) that the tests hold the heap against.

/// Indexed binary heap keyed by sphere.
#[derive(Clone, Debug, Default)]
pub struct EventQueue {
    heap: Vec<(f64, u32)>,
    pos: Vec<u32>,
}

#[inline(always)]
fn less(a: (f64, u32), b: (f64, u32)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

impl EventQueue {
    /// Builds the heap from the key of every sphere `0..n`.
    pub fn build(&mut self, keys: impl Iterator<Item = f64>) {
        self.heap.clear();
        self.heap
            .extend(keys.enumerate().map(|(i, t)| (t, i as u32)));
        self.pos.clear();
        self.pos.extend(0..self.heap.len() as u32);
        for k in (0..self.heap.len() / 2).rev() {
            self.sift_down(k);
        }
    }

    /// The earliest `(time, sphere)`.
    #[inline(always)]
    pub fn peek(&self) -> (f64, u32) {
        self.heap[0]
    }

    /// Number of spheres queued.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.heap.capacity() * std::mem::size_of::<(f64, u32)>() + self.pos.capacity() * 4
    }

    /// Sets the key of sphere `i`.
    #[inline]
    pub fn update(&mut self, i: u32, t: f64) {
        let k = self.pos[i as usize] as usize;
        let old = self.heap[k].0;
        self.heap[k].0 = t;
        if t < old {
            self.sift_up(k);
        } else {
            self.sift_down(k);
        }
    }

    /// The key of sphere `i`.
    pub fn key(&self, i: u32) -> f64 {
        self.heap[self.pos[i as usize] as usize].0
    }

    #[inline]
    fn sift_up(&mut self, mut k: usize) {
        let item = self.heap[k];
        while k > 0 {
            let parent = (k - 1) / 2;
            let p = self.heap[parent];
            if !less(item, p) {
                break;
            }
            self.heap[k] = p;
            self.pos[p.1 as usize] = k as u32;
            k = parent;
        }
        self.heap[k] = item;
        self.pos[item.1 as usize] = k as u32;
    }

    #[inline]
    fn sift_down(&mut self, mut k: usize) {
        let n = self.heap.len();
        let item = self.heap[k];
        loop {
            let l = 2 * k + 1;
            if l >= n {
                break;
            }
            let r = l + 1;
            let c = if r < n && less(self.heap[r], self.heap[l]) {
                r
            } else {
                l
            };
            let child = self.heap[c];
            if !less(child, item) {
                break;
            }
            self.heap[k] = child;
            self.pos[child.1 as usize] = k as u32;
            k = c;
        }
        self.heap[k] = item;
        self.pos[item.1 as usize] = k as u32;
    }
}

/// Slow, exact queue: a plain array of keys, minimum found by a linear scan.
#[derive(Clone, Debug, Default)]
pub struct ReferenceQueue {
    keys: Vec<f64>,
}

impl ReferenceQueue {
    /// Builds from the key of every sphere.
    pub fn build(&mut self, keys: impl Iterator<Item = f64>) {
        self.keys = keys.collect();
    }

    /// The earliest `(time, sphere)`, ties to the lower index.
    pub fn peek(&self) -> (f64, u32) {
        let mut best = (f64::INFINITY, u32::MAX);
        for (i, &t) in self.keys.iter().enumerate() {
            if less((t, i as u32), best) {
                best = (t, i as u32);
            }
        }
        best
    }

    /// Sets a key.
    pub fn update(&mut self, i: u32, t: f64) {
        self.keys[i as usize] = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn heap_agrees_with_the_reference_queue() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let n = 257;
        let keys: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..10.0)).collect();
        let mut heap = EventQueue::default();
        let mut reference = ReferenceQueue::default();
        heap.build(keys.iter().copied());
        reference.build(keys.iter().copied());
        for step in 0..20_000 {
            assert_eq!(heap.peek(), reference.peek(), "step {step}");
            let (t, i) = heap.peek();
            // Mostly push the top later, sometimes move an arbitrary key, with ties.
            let (j, nt) = if step % 3 == 0 {
                (
                    rng.gen_range(0..n) as u32,
                    (t + rng.gen_range(0.0..5.0) * 4.0).floor() / 4.0,
                )
            } else {
                (i, t + rng.gen_range(0.0..5.0))
            };
            heap.update(j, nt);
            reference.update(j, nt);
            assert_eq!(heap.key(j), nt);
        }
    }
}
