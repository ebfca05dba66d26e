//! The event queue: one entry per sphere (its earliest predicted event), ordered by
//! `(time, sphere)`, so that the order of events is a function of the state alone.
//!
//! [`EventQueue`] is an event calendar in the manner of Paul (J. Comput. Phys. 221, 615,
//! 2007): time is cut into buckets of width `Δ` from `t0`; a key falls in bucket
//! `b = ⌊(t − t0)/Δ⌋`, and bucket `b` is list `b mod nb` (doubly linked, O(1) to move a
//! sphere). Below [`SLIDE_BELOW`] spheres the lists hold the `nb` buckets from the current one
//! `c` on, and a key at or beyond `c + nb` waits in an overflow list; from there on they hold
//! the buckets up to the next multiple of `nb` (a round), and a key beyond waits. The overflow
//! list is laid out again each time `c` reaches a multiple of `nb` (its keys all lie beyond
//! that point, since they lay beyond the end when placed), so a list holds the keys of one
//! bucket only. `Δ` is chosen so that a bucket holds about two events, so the earliest event
//! of the current bucket is found by a linear scan of its list, and remembered until it, or a
//! key placed before it, changes; the scan remembers the second earliest too, which becomes
//! the earliest when that leaves (the popped sphere takes a new key at every event), so about
//! every other event finds the earliest without a scan. Keys at or before the current bucket
//! join it. Every placement uses the same `b(t)`, which is monotone in `t`, so the calendar
//! pops exactly the order a global heap would. [`HeapQueue`] is such a global indexed binary
//! heap, and [`ReferenceQueue`] the slow, exact version (a linear scan) that both are tested
//! against.

const NONE: u32 = u32::MAX;

/// A sphere's node in the calendar's lists: its key with its links, in one 16-byte record, so
/// that they share a cache line.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct Node {
    key: f64,
    next: u32,
    prev: u32,
}

/// A node not linked, with no key.
const LOOSE: Node = Node {
    key: 0.0,
    next: NONE,
    prev: NONE,
};

#[inline(always)]
fn less(a: (f64, u32), b: (f64, u32)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

/// Event calendar keyed by sphere.
///
/// The lists are doubly linked through the nodes of the spheres `0..n`, and a sentinel node
/// `n` takes the writes meant for "no node". A list's first sphere is in `first` (a header
/// per bucket, `b`, one for the overflow list, `nb`, and a spare, `nb + 1`, that takes the
/// writes meant for no header); the `prev` of a list's first sphere names its header as
/// `n + 1 + b`. So linking and unlinking never branch on whether a neighbour exists, and the
/// headers take 4 bytes each (their lines hold 16 buckets: a key lands anywhere in a round,
/// and beyond the first-level cache the headers' lines are what placements touch).
#[derive(Clone, Debug, Default)]
pub struct EventQueue {
    /// The spheres' nodes, and the sentinel.
    node: Vec<Node>,
    /// The first sphere of each list (or `NONE`): the buckets', the overflow list's, a spare.
    first: Vec<u32>,
    /// Spheres `n` and buckets `nb`.
    n: usize,
    nb: usize,
    width: f64,
    /// `1/width`: a bucket is found by a multiplication (monotone in `t` like the quotient).
    inv_width: f64,
    t0: f64,
    /// `nb − 1` (`nb` is a power of two): bucket `b` is list `b & mask`.
    mask: usize,
    /// The current bucket (counted from `t0`, not wrapped).
    cur: usize,
    /// Whether the lists hold the `nb` buckets after the current one ([`SLIDE_BELOW`]).
    slide: bool,
    /// Buckets advanced in a row without an event: past `nb`, every key lies beyond them, and
    /// the calendar starts again from the earliest ([`EventQueue::restart_at_earliest`]).
    empty_run: usize,
    /// The earliest `(key, sphere)` of the current bucket, when known.
    min: Option<(f64, u32)>,
    /// The earliest of the current bucket after `min`, when known (only while `min` is): it
    /// becomes `min` when that leaves, so that the next event needs no scan of the bucket.
    second: Option<(f64, u32)>,
    /// True until the current bucket has been scanned once (its events are then counted).
    fresh: bool,
    /// Buckets advanced and events they brought since the last check of the width.
    advanced: u32,
    moved: u32,
    /// Times the width was changed since the last build.
    resized: u32,
    /// The look-ahead of [`EventQueue::ahead`]: a bucket after the current one, and a node
    /// of its list (`NONE` before its first).
    ahead_bucket: usize,
    ahead_node: u32,
}

/// Buckets after the current one that [`EventQueue::ahead`] looks into.
const AHEAD: usize = 2;

/// Spheres below which the calendar's lists hold the `nb` buckets after the current one (few
/// keys wait in the overflow list: +1–5% at N ≤ 8000), and from which they hold the buckets
/// of the current round only: a key placed far ahead then goes to the overflow list, whose
/// header stays in the cache, instead of a bucket's header that beyond the caches is a miss
/// in the middle of an event (docs/performance.md).
pub const SLIDE_BELOW: usize = 32_000;

/// The bucket of keys too far to count (2^52 buckets on): beyond every bucket the calendar
/// reaches, so in the overflow list.
const FAR: usize = 1 << 52;

/// The widest bucket: far below the overflow of `t0 + b Δ`.
const MAX_WIDTH: f64 = 1e300;

/// Buckets advanced between checks of the bucket width.
const WIDTH_CHECK: u32 = 4096;

impl EventQueue {
    /// Builds the calendar from the key of every sphere `0..n`, at time `now` (keys are times:
    /// `+0.0` or later, see [`EventQueue::update`]).
    pub fn build(&mut self, keys: impl Iterator<Item = f64>, now: f64) {
        self.node.clear();
        self.node.extend(keys.map(|key| Node { key, ..LOOSE }));
        debug_assert!(
            self.node
                .iter()
                .all(|x| x.key.is_sign_positive() || x.key.is_nan()),
            "a negative key"
        );
        let n = self.node.len();
        self.n = n;
        let (mut sum, mut count) = (0.0, 0usize);
        for k in self.node.iter().map(|x| x.key) {
            if k.is_finite() {
                sum += k - now;
                count += 1;
            }
        }
        let mean = if count > 0 { sum / count as f64 } else { 1.0 };
        // About two events per bucket: the n keys spread over ~mean time after now.
        let width = if mean > 0.0 {
            2.0 * mean / n.max(1) as f64
        } else {
            1.0
        };
        self.slide = n < SLIDE_BELOW;
        self.rebuild_with(width, now);
        self.resized = 0;
    }

    /// The calendar as from [`SLIDE_BELOW`] spheres on (lists of the current round only),
    /// whatever its size: for the tests of both layouts.
    #[cfg(test)]
    fn in_rounds(mut self) -> Self {
        self.slide = false;
        let start = self.t0 + self.cur as f64 * self.width;
        self.rebuild_with(self.width, start);
        self
    }

    /// Times the bucket width was adapted since the last build.
    pub fn resized(&self) -> u32 {
        self.resized
    }

    /// Lays every key out again over buckets of `width` starting at `t0`.
    fn rebuild_with(&mut self, width: f64, t0: f64) {
        let n = self.n;
        let nb = n.next_power_of_two().max(16);
        // The tags of the headers (`n + 1 + b`) stay below `NONE`.
        debug_assert!(n + nb + 2 < NONE as usize, "{n} spheres");
        self.nb = nb;
        // Buckets narrower than a few units in the last place of the times cannot tell keys
        // apart, and below ~10^-308 the inverse width would be infinite (and a bucket NaN);
        // keys all tied, batch after batch, would otherwise narrow them without end.
        let finest = (4.0 * f64::EPSILON * t0.abs()).max(4.0 * f64::MIN_POSITIVE);
        let width = width.clamp(finest, MAX_WIDTH);
        self.width = width;
        self.inv_width = 1.0 / width;
        self.mask = nb - 1;
        self.t0 = t0;
        self.cur = 0;
        self.empty_run = 0;
        self.min = None;
        self.second = None;
        self.fresh = true;
        self.advanced = 0;
        self.moved = 0;
        self.ahead_bucket = 0;
        self.ahead_node = NONE;
        self.node.truncate(n);
        // (Exact: a doubling here would hold 16 bytes per sphere for nothing.)
        self.node.reserve_exact(1);
        self.node.push(LOOSE);
        self.first.clear();
        self.first.resize(nb + 2, NONE);
        for i in 0..n as u32 {
            self.place(i);
        }
    }

    /// Keeps about two events per bucket as the event rate changes (a gas heating up under
    /// shear, or cooling): every [`WIDTH_CHECK`] buckets or events moved, a mean far from two
    /// rebuilds the calendar. The order of events does not depend on the width.
    fn check_width(&mut self, per_bucket: f64) {
        self.advanced = 0;
        self.moved = 0;
        if !(0.5..=8.0).contains(&per_bucket) {
            let factor = if per_bucket > 0.0 {
                2.0 / per_bucket
            } else {
                4.0
            };
            // From the bucket of the last event, not from where a run of empty buckets has
            // got to (ahead of the present time, where the next keys would all be clamped).
            let start = self.t0 + self.last_event_bucket() as f64 * self.width;
            let resized = self.resized + 1;
            self.rebuild_with(self.width * factor.clamp(1.0 / 64.0, 64.0), start);
            self.resized = resized;
        }
    }

    /// Bucket of time `t`, saturated at [`FAR`] (and so for `∞` and NaN).
    #[inline(always)]
    fn bucket(&self, t: f64) -> usize {
        let b = (t - self.t0) * self.inv_width;
        if b < FAR as f64 {
            // b may be negative by rounding: taken to 0 (before the current bucket, so it
            // joins it). Through `i64`, whose conversion is one instruction (that to `usize`
            // takes several).
            b.max(0.0) as i64 as usize
        } else {
            FAR
        }
    }

    /// The node a link to `p` writes: `p`, or the sentinel for `NONE`.
    #[inline(always)]
    fn slot(&self, p: u32) -> usize {
        (p as usize).min(self.n)
    }

    /// The `prev` of the first sphere of list `h`.
    #[inline(always)]
    fn tag(&self, h: usize) -> u32 {
        (self.n + 1 + h) as u32
    }

    /// Puts sphere i where its key belongs: keys at or before the current bucket join it.
    #[inline]
    fn place(&mut self, i: u32) {
        let t = self.node[i as usize].key;
        let b = self.bucket(t).max(self.cur);
        if b == self.cur {
            if let Some(m) = self.min {
                if less((t, i), m) {
                    self.second = Some(m);
                    self.min = Some((t, i));
                } else if let Some(s) = self.second {
                    if less((t, i), s) {
                        self.second = Some((t, i));
                    }
                }
            }
        }
        let hdr = self.header_of(b);
        let h = self.first[hdr];
        let tag = self.tag(hdr);
        let x = &mut self.node[i as usize];
        x.next = h;
        x.prev = tag;
        let s = self.slot(h);
        self.node[s].prev = i;
        self.first[hdr] = i;
    }

    /// The header of the list that holds bucket `b` (at or after the current one).
    #[inline(always)]
    fn header_of(&self, b: usize) -> usize {
        // The first bucket whose keys wait in the overflow list.
        let end = if self.slide {
            self.cur + self.nb
        } else {
            (self.cur | self.mask) + 1
        };
        if b < end {
            b & self.mask
        } else {
            self.nb
        }
    }

    /// The memory that placing a key `t` will read first (the header of its list), asked
    /// for early: a key is known some work before it is set, and beyond the first-level
    /// cache the header is a wait in the middle of the event. Only a hint.
    #[inline(always)]
    pub fn prefetch_key(&self, t: f64) {
        // (Before the calendar is built there is nothing to ask for.)
        if let Some(h) = self.first.get(self.header_of(self.bucket(t).max(self.cur))) {
            crate::hint::prefetch(h);
        }
    }

    /// Takes sphere i out of its bucket or overflow list.
    #[inline]
    fn unlink(&mut self, i: u32) {
        let Node {
            prev: p, next: nx, ..
        } = self.node[i as usize];
        // `p` is a sphere, or names a header: the other write goes to the sentinel or the
        // spare header (selects: whether a sphere is first in its list is a coin toss).
        use std::hint::select_unpredictable as select;
        let to_header = p > self.n as u32;
        let sphere = select(to_header, self.n, p as usize);
        let header = select(
            to_header,
            (p as usize).wrapping_sub(self.n + 1),
            self.nb + 1,
        );
        self.node[sphere].next = nx;
        self.first[header] = nx;
        let s = self.slot(nx);
        self.node[s].prev = p;
    }

    /// The earliest `(time, sphere)`; `(∞, _)` when no key is finite. Always inlined: once
    /// per event, in the event loop.
    #[inline(always)]
    pub fn peek(&mut self) -> (f64, u32) {
        loop {
            if let Some(m) = self.min {
                return m;
            }
            let mut p = self.first[self.cur & self.mask];
            if p == NONE {
                if !self.advance_bucket() {
                    return (f64::INFINITY, 0);
                }
                continue;
            }
            self.empty_run = 0;
            // The current bucket holds about two events: a linear scan finds its earliest.
            // Keys are times, never negative, so their bits order as they do, and `(key,
            // sphere)` orders as one 96-bit integer: one comparison, and selects (which of
            // two random keys is earlier is a coin toss for a branch; on the `f64`s the
            // compiler made one).
            // The second earliest is kept too: when the earliest leaves, it is the earliest.
            use std::hint::select_unpredictable as select;
            let order = |k: u64, p: u32| (u128::from(k) << 32) | u128::from(p);
            let mut best = order(self.node[p as usize].key.to_bits(), p);
            let mut second = u128::MAX;
            let mut count = 1u32;
            p = self.node[p as usize].next;
            while p != NONE {
                let x = order(self.node[p as usize].key.to_bits(), p);
                let (before_best, before_second) = (x < best, x < second);
                second = select(before_best, best, select(before_second, x, second));
                best = select(before_best, x, best);
                count += 1;
                p = self.node[p as usize].next;
            }
            // Counted once per bucket, without a branch.
            self.moved += count * u32::from(self.fresh);
            self.fresh = false;
            let key = |x: u128| (f64::from_bits((x >> 32) as u64), x as u32);
            self.min = Some(key(best));
            // (No entry orders as `u128::MAX`: its sphere would be `NONE`.)
            self.second = (second != u128::MAX).then(|| key(second));
        }
    }

    /// Moves to the next bucket, laying the overflow list out again at every multiple of `nb`.
    /// A whole round of empty buckets, or [`WIDTH_CHECK`] of them without an event, starts
    /// the calendar again at the earliest key ([`EventQueue::restart_at_earliest`]). False when
    /// nothing finite is left.
    fn advance_bucket(&mut self) -> bool {
        self.cur += 1;
        self.fresh = true;
        self.empty_run += 1;
        if self.empty_run > self.nb {
            return self.restart_at_earliest();
        }
        if self.cur & self.mask == 0 {
            self.lay_out_overflow();
        }
        self.advanced += 1;
        // Many buckets, or many events through few buckets: time to look at the width (or,
        // with no event at all, to jump rather than widen blindly).
        if self.advanced >= WIDTH_CHECK || self.moved >= WIDTH_CHECK {
            if self.moved == 0 {
                return self.restart_at_earliest();
            }
            self.check_width(self.moved as f64 / self.advanced.max(1) as f64);
        }
        true
    }

    /// Every key lies far ahead of the current bucket: the calendar is laid out again from the
    /// earliest key (O(n), as rare as such gaps). With no finite key, false, and the current
    /// bucket goes back to where this run of empty buckets began, so that keys set next (at
    /// the present time) find buckets of their own.
    fn restart_at_earliest(&mut self) -> bool {
        let t_min = self.node[..self.n]
            .iter()
            .map(|x| x.key)
            .fold(f64::INFINITY, f64::min);
        if !t_min.is_finite() {
            // Every key is `∞` and waits in the overflow list: the lists are empty.
            self.cur = self.last_event_bucket();
            self.empty_run = 0;
            self.advanced = 0;
            self.moved = 0;
            self.ahead_bucket = 0;
            self.ahead_node = NONE;
            return false;
        }
        self.rebuild_with(self.width, t_min);
        true
    }

    /// The bucket where the current run of empty buckets began: that of the last event (or
    /// of the last lay-out that listed a key, or rebuild), at or before the present time.
    #[inline]
    fn last_event_bucket(&self) -> usize {
        self.cur - self.empty_run.min(self.cur)
    }

    /// Places every key of the overflow list again: those within `nb` buckets of the current
    /// one go to their lists, the others back to the overflow list. A key that goes to a list
    /// starts the count of empty buckets again (it lies ahead, within a round).
    fn lay_out_overflow(&mut self) {
        let over = self.nb;
        let mut p = self.first[over];
        self.first[over] = NONE;
        let tag = self.tag(over);
        let mut listed = false;
        while p != NONE {
            let nx = self.node[p as usize].next;
            self.place(p);
            listed |= self.node[p as usize].prev != tag;
            p = nx;
        }
        if listed {
            self.empty_run = 0;
        }
    }

    /// A sphere whose event comes a few events after the earliest, or `NONE`: a look-ahead
    /// that walks the lists of the next `AHEAD` (2) buckets one step per call, so that the
    /// event loop can ask for the memory of its coming events early (at large N every event
    /// otherwise waits for several misses in a row: the calendar's lists, then the sphere).
    /// The look-ahead moves nothing; a node it holds may move meanwhile, which only makes it a
    /// worse guess (its links always lead to spheres or to `NONE`).
    #[inline(always)]
    pub fn ahead(&mut self) -> u32 {
        let first = self.cur + 1;
        let last = self.cur + AHEAD;
        // Written with selects (`select_unpredictable`, which the compiler keeps as such):
        // whether a list has ended, or the current bucket has moved on, is a coin toss for a
        // branch. Out of the look-ahead's buckets: start at the first.
        use std::hint::select_unpredictable as select;
        let out = (self.ahead_bucket < first) | (self.ahead_bucket > last);
        let bucket = select(out, first, self.ahead_bucket);
        let from = select(out, NONE, self.ahead_node);
        let after = self.node[self.slot(from)].next;
        let node = select(from == NONE, self.first[bucket & self.mask], after);
        // Past the end of a list, on to the next bucket's first node (from the last bucket,
        // back to the first one's); an empty one there is skipped at the next call. That
        // first node is read either way.
        let end = node == NONE;
        let following = select(bucket < last, bucket + 1, first);
        let next_first = self.first[following & self.mask];
        let node = select(end, next_first, node);
        self.ahead_bucket = select(end, following, bucket);
        self.ahead_node = node;
        node
    }

    /// The memory of sphere `i`'s key and links, asked for early ([`EventQueue::ahead`]).
    #[inline(always)]
    pub fn prefetch(&self, i: u32) {
        crate::hint::prefetch(&self.node[i as usize]);
    }

    /// Sets the key of sphere `i`: a time, not negative (`+0.0` at the earliest; `∞` for no
    /// event).
    #[inline]
    pub fn update(&mut self, i: u32, t: f64) {
        debug_assert!(
            t.is_sign_positive() || t.is_nan(),
            "key {t} of sphere {i} is negative"
        );
        if let Some(m) = self.min {
            if m.1 == i {
                self.min = self.second.take();
            } else if self.second.is_some_and(|s| s.1 == i) {
                self.second = None;
            }
        }
        self.unlink(i);
        self.node[i as usize].key = t;
        self.place(i);
    }

    /// The key of sphere `i`.
    pub fn key(&self, i: u32) -> f64 {
        self.node[i as usize].key
    }

    /// Number of spheres queued.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Node>() * self.node.capacity() + 4 * self.first.capacity()
    }
}

/// Indexed binary min-heap of `(time, sphere)`.
#[derive(Clone, Debug, Default)]
pub struct HeapQueue {
    heap: Vec<(f64, u32)>,
    pos: Vec<u32>,
}

impl HeapQueue {
    /// Empties the heap, for spheres `0..n`.
    pub fn clear(&mut self, n: usize) {
        self.heap.clear();
        self.pos.clear();
        self.pos.resize(n, NONE);
    }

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

    /// True when empty.
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// The earliest `(time, sphere)`.
    #[inline(always)]
    pub fn peek(&self) -> (f64, u32) {
        self.heap[0]
    }

    /// Adds sphere i (not in the heap) with key t.
    #[inline]
    pub fn push(&mut self, i: u32, t: f64) {
        self.heap.push((t, i));
        let k = self.heap.len() - 1;
        self.pos[i as usize] = k as u32;
        self.sift_up(k);
    }

    /// Removes sphere i (in the heap).
    #[inline]
    pub fn remove(&mut self, i: u32) {
        let k = self.pos[i as usize] as usize;
        self.pos[i as usize] = NONE;
        let last = self.heap.pop().expect("sphere in the heap");
        if k < self.heap.len() {
            let old = self.heap[k];
            self.heap[k] = last;
            self.pos[last.1 as usize] = k as u32;
            if less(last, old) {
                self.sift_up(k);
            } else {
                self.sift_down(k);
            }
        }
    }

    /// Sets the key of sphere `i` (in the heap).
    #[inline]
    pub fn update(&mut self, i: u32, t: f64) {
        let k = self.pos[i as usize] as usize;
        let old = self.heap[k];
        self.heap[k].0 = t;
        if less((t, i), old) {
            self.sift_up(k);
        } else {
            self.sift_down(k);
        }
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.heap.capacity() * std::mem::size_of::<(f64, u32)>() + self.pos.capacity() * 4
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
        let mut best = (f64::INFINITY, 0);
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

    type Rng64 = rand_xoshiro::Xoshiro256PlusPlus;

    /// A calendar and the reference queue built from the same `n` keys, uniform over
    /// `[0, horizon)`, and the random source that drew them.
    fn calendar_and_reference(
        seed: u64,
        n: usize,
        horizon: f64,
    ) -> (EventQueue, ReferenceQueue, Rng64) {
        let mut rng = Rng64::seed_from_u64(seed);
        let keys: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..horizon)).collect();
        let mut cal = EventQueue::default();
        let mut reference = ReferenceQueue::default();
        cal.build(keys.iter().copied(), 0.0);
        reference.build(keys.iter().copied());
        (cal, reference, rng)
    }

    /// Events that become a thousand times more frequent than at the build (a gas heating up
    /// under shear): the calendar adapts its width and keeps the exact order.
    #[test]
    fn calendar_follows_a_changing_event_rate() {
        for rounds in [false, true] {
            let (cal, mut reference, mut rng) = calendar_and_reference(9, 1000, 1000.0);
            let mut cal = if rounds { cal.in_rounds() } else { cal };
            for step in 0..200_000 {
                let r = reference.peek();
                assert_eq!(cal.peek(), r, "rounds {rounds} step {step}");
                let nt = r.0 + rng.gen_range(0.0..1.0);
                cal.update(r.1, nt);
                reference.update(r.1, nt);
            }
            assert!(
                cal.resized() > 0,
                "the width never followed the faster events"
            );
        }
    }

    /// A calendar with no finite key says so, whatever its size (at least one width check
    /// of empty buckets, `WIDTH_CHECK`, within a round of them), in both layouts: from the
    /// start, and after every key has been set to `∞` in turn; and it pops in order again
    /// once keys are finite, from where time stood.
    #[test]
    fn a_calendar_without_finite_keys_says_so_and_goes_on() {
        for n in [3usize, 2049, 5000] {
            for rounds in [false, true] {
                let mut cal = EventQueue::default();
                cal.build((0..n).map(|_| f64::INFINITY), 0.0);
                let mut cal = if rounds { cal.in_rounds() } else { cal };
                assert_eq!(cal.peek(), (f64::INFINITY, 0), "n {n} rounds {rounds}");
                let (cal, mut reference, mut rng) = calendar_and_reference(4, n, 10.0);
                let mut cal = if rounds { cal.in_rounds() } else { cal };
                for _ in 0..n {
                    let (_, i) = cal.peek();
                    cal.update(i, f64::INFINITY);
                    reference.update(i, f64::INFINITY);
                }
                for _ in 0..3 {
                    assert_eq!(cal.peek(), (f64::INFINITY, 0), "n {n} rounds {rounds}");
                }
                // Finite keys again, from about the time of the last pop: the same pops as
                // the reference, and the keys in buckets of their own times (not all in the
                // current one, as if time had run on through the empty buckets).
                for i in 0..n as u32 {
                    let t = 10.0 + rng.gen_range(0.0..10.0);
                    cal.update(i, t);
                    reference.update(i, t);
                }
                let mut current = 0;
                let mut p = cal.first[cal.cur & cal.mask];
                while p != NONE {
                    current += 1;
                    p = cal.node[p as usize].next;
                }
                assert!(
                    current <= n / 2,
                    "n {n} rounds {rounds}: {current} in one bucket"
                );
                for step in 0..3 * n {
                    let r = reference.peek();
                    assert_eq!(cal.peek(), r, "n {n} rounds {rounds} step {step}");
                    let nt = r.0 + rng.gen_range(0.0..10.0);
                    cal.update(r.1, nt);
                    reference.update(r.1, nt);
                }
            }
        }
    }

    /// Batches of keys all tied, each far after the last (the narrowest buckets a calendar
    /// can make, again and again): the pops stay in order and the width stays bounded below
    /// by the resolution of the times (narrowed without end, it turned subnormal, its inverse
    /// infinite, and `peek` never returned).
    #[test]
    fn tied_batches_keep_the_width_finite() {
        for rounds in [false, true] {
            let n = 4096;
            let mut cal = EventQueue::default();
            cal.build((0..n).map(|_| 1.0), 0.0);
            let mut cal = if rounds { cal.in_rounds() } else { cal };
            let mut t = 1.0;
            for batch in 0..30 {
                for i in 0..n as u32 {
                    assert_eq!(cal.peek(), (t, i), "rounds {rounds} batch {batch}");
                    cal.update(i, t + 10.0);
                }
                t += 10.0;
            }
            // Each batch in one bucket narrows the buckets 64-fold (4096 events in one):
            // without a floor, 4 · 10^-4 / 64^29 ≈ 10^-56 by now, and subnormal after ~170.
            assert!(
                cal.width >= 4.0 * f64::EPSILON && cal.inv_width.is_finite(),
                "rounds {rounds}: width {}",
                cal.width
            );
        }
    }

    /// The look-ahead names spheres whose events come within the next few pops (the point
    /// of asking for their memory early), and asking it changes no pop.
    #[test]
    fn look_ahead_names_coming_events_and_changes_nothing() {
        let n = 5000;
        let (mut cal, mut reference, mut rng) = calendar_and_reference(11, n, 100.0);
        let steps = 100_000;
        let mut popped = Vec::with_capacity(steps);
        let mut named = Vec::with_capacity(steps);
        for step in 0..steps {
            let r = reference.peek();
            assert_eq!(cal.peek(), r, "step {step}");
            let a = cal.ahead();
            assert!(a == NONE || (a as usize) < n, "step {step}: {a}");
            named.push(a);
            popped.push(r.1);
            // A sphere's next event about one mean interval later (a steady event rate).
            let nt = r.0 + rng.gen_range(0.0..200.0);
            cal.update(r.1, nt);
            reference.update(r.1, nt);
        }
        let window = 8;
        let soon = (0..steps - window)
            .filter(|&s| popped[s + 1..=s + window].contains(&named[s]))
            .count();
        let fraction = soon as f64 / (steps - window) as f64;
        assert!(
            fraction > 0.6,
            "only {fraction:.3} of the names pop within {window} events"
        );
    }

    /// A key below 0 (or −0.0) would sort after every other in the bucket scan, whose keys'
    /// bits must order as the keys do; debug builds refuse one. (The engine gives none:
    /// `Engine::next_epoch_from_now`. Clamping keys here instead ran 5–9% slower.)
    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "is negative")]
    fn a_negative_key_is_refused_in_debug_builds() {
        let mut cal = EventQueue::default();
        cal.build([0.0, 1.0].into_iter(), 0.0);
        cal.update(0, -1e-13);
    }

    /// Drives the calendar, the heap and the reference with the access pattern of the event
    /// loop (pop the earliest, give it a later key; sometimes move any key, with ties and
    /// infinities) and requires the same earliest event at every step.
    #[test]
    fn calendar_and_heap_agree_with_the_reference_queue() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        for (n, rounds) in [1usize, 2, 7, 257, 2000]
            .into_iter()
            .flat_map(|n| [(n, false), (n, true)])
        {
            let keys: Vec<f64> = (0..n)
                .map(|i| {
                    if i % 50 == 49 {
                        f64::INFINITY
                    } else {
                        rng.gen_range(0.0..10.0)
                    }
                })
                .collect();
            let mut cal = EventQueue::default();
            let mut heap = HeapQueue::default();
            let mut reference = ReferenceQueue::default();
            cal.build(keys.iter().copied(), 0.0);
            if rounds {
                cal = cal.in_rounds();
            }
            heap.build(keys.iter().copied());
            reference.build(keys.iter().copied());
            let mut now = 0.0;
            for step in 0..20_000 {
                let r = reference.peek();
                assert_eq!(cal.peek(), r, "n {n} rounds {rounds} step {step}");
                if r.0.is_finite() {
                    assert_eq!(heap.peek(), r, "n {n} step {step}");
                    now = r.0;
                }
                let (j, nt) = match step % 7 {
                    // Any sphere, a time on a coarse grid (ties), sometimes far away.
                    0 => (
                        rng.gen_range(0..n) as u32,
                        now + (rng.gen_range(0.0..5.0) * 4.0f64).floor() / 4.0,
                    ),
                    1 => (rng.gen_range(0..n) as u32, now + rng.gen_range(0.0..500.0)),
                    2 => (r.1, f64::INFINITY),
                    _ => (r.1, now + rng.gen_range(0.0..3.0)),
                };
                cal.update(j, nt);
                heap.update(j, nt);
                reference.update(j, nt);
                assert_eq!(cal.key(j), nt);
            }
        }
    }
}
