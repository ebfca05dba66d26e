//! The neighbour grid: `M³` cubic cells of width `w = L/M ≥ d`, each a doubly linked list of
//! spheres, with the Lees–Edwards shift at the y faces.
//!
//! A sphere can only touch spheres in the 27 cells around its own, except across a sheared y
//! face: there the image row slides by `δ(t)`, and while the offset lies in
//! `[k w, (k+1) w)` (`k` = [`Boundary::k`]) a cell `cx` of the top row faces the four bottom
//! cells `cx − k − 2 … cx − k + 1`, and a cell of the bottom row the four top cells
//! `cx + k − 1 … cx + k + 2`. Cells that move with the flow slide against each other at every
//! row, and see only the columns in reach ([`Slide`]): two to four. Each neighbour cell is visited together with the image shift
//! (position and `v_x`) that brings its spheres next to the centre cell, so small grids
//! (`M < 4`) simply visit the same cell through several images.
//!
//! Besides the full neighbourhood, [`Scan::Face`] visits only the cells that become neighbours
//! when a sphere moves into an adjacent cell, and [`Scan::EpochColumn`] only the bottom column
//! that slides into a top cell's window when `k` grows by one.

use crate::boundary::{Boundary, Slide};
use crate::vec3::V3;

/// Most cells per side (coordinates are packed in 10 bits).
pub const MAX_PER_SIDE: usize = 1023;

/// No sphere / end of list.
pub const NONE: u32 = u32::MAX;

/// Which part of a neighbourhood to visit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scan {
    /// All neighbour cells.
    Full,
    /// The cells that became neighbours after a move by `dir` (±1) along `dim`.
    Face {
        /// Axis 0, 1, 2.
        dim: usize,
        /// Direction ±1.
        dir: i8,
    },
    /// The column across the top face that entered the window when `k` increased (co-moving
    /// cells: the column of the row above, for every row).
    EpochColumn,
}

/// The linear offsets of the cells a fast scan visits, by their number (so that the walks
/// are compiled for each).
#[derive(Clone, Copy, Debug)]
pub enum Offsets<'a> {
    /// A whole neighbourhood.
    Full(&'a [isize; 27]),
    /// The new cells after a move.
    Face(&'a [isize; 9]),
    /// A whole neighbourhood but the row across a sheared face.
    Full18(&'a [isize; 18]),
    /// The new cells after a move along x or z, but the row across a sheared face.
    Face6(&'a [isize; 6]),
    /// No cell (a move towards a sheared face brings only the row across it).
    Empty,
}

impl Offsets<'_> {
    /// The offsets as a slice.
    pub fn as_slice(&self) -> &[isize] {
        match self {
            Offsets::Full(o) => &o[..],
            Offsets::Face(o) => &o[..],
            Offsets::Full18(o) => &o[..],
            Offsets::Face6(o) => &o[..],
            Offsets::Empty => &[],
        }
    }
}

/// The cell lists.
#[derive(Clone, Debug)]
pub struct Cells {
    /// Linear offsets of the 27 neighbours of an interior cell.
    full_offsets: [isize; 27],
    /// Linear offsets of the 9 new neighbours after a move, by `[dim][dir > 0]`.
    face_offsets: [[[isize; 9]; 2]; 3],
    /// The same offsets on the grid padded by one ghost layer, `(M+2)³`.
    padded_full: [isize; 27],
    padded_face: [[[isize; 9]; 2]; 3],
    /// The padded offsets without the layer `dy = ±1` (index `[dy > 0]`): a row next to a
    /// sheared face sees the row across it through the Lees–Edwards image instead.
    padded_full_sheared: [[isize; 18]; 2],
    /// The same for the faces of moves along x (`[0]`) and z (`[1]`), by `[dy > 0][dir > 0]`.
    padded_face_sheared: [[[[isize; 6]; 2]; 2]; 2],
    /// Real cell of each padded cell, and the code of its periodic image shift.
    padded_cell: Vec<u32>,
    padded_code: Vec<u8>,
    /// Image shifts by code `(qx+1) + 3(qy+1) + 9(qz+1)`: `q L` per axis.
    shifts: [V3; 27],
    m: usize,
    w: f64,
    l: f64,
    /// The cells' edges along an axis: `c w` for `c < M`, and `L` (`edges[c]`, `edges[c + 1]`
    /// bound cell `c`).
    edges: Vec<f64>,
    head: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    /// Co-moving plans by `[near][scan][column]` for slides of `plans_k` columns
    /// ([`Cells::prepare_plans`]); empty, with `plans_k` = `usize::MAX`, until made.
    plans: Vec<ComovingPlan>,
    plans_k: usize,
}

impl Cells {
    /// An empty grid of `m³` cells over a box of edge `l`, for `n` spheres.
    pub fn new(m: usize, l: f64, n: usize) -> Self {
        // The linear offsets, on a grid of `side` cells per side, of the neighbours `d` that
        // `keep` keeps, in the order of the scans (dz, then dy, then dx): all of them, and by
        // `[dim][d[dim] > 0]` those of the faces.
        let stencil = |side: isize, keep: &dyn Fn([isize; 3]) -> bool| {
            let lin = |d: [isize; 3]| (d[2] * side + d[1]) * side + d[0];
            let mut full = Vec::new();
            let mut face: [[Vec<isize>; 2]; 3] = Default::default();
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let d = [dx, dy, dz];
                        if !keep(d) {
                            continue;
                        }
                        full.push(lin(d));
                        for dim in 0..3 {
                            if d[dim] != 0 {
                                face[dim][usize::from(d[dim] > 0)].push(lin(d));
                            }
                        }
                    }
                }
            }
            (full, face)
        };
        fn fixed<const K: usize>(v: &[isize]) -> [isize; K] {
            <[isize; K]>::try_from(v).expect("a stencil of known size")
        }
        let offsets = |side: isize| {
            let (full, face) = stencil(side, &|_| true);
            (fixed(&full), face.map(|f| [fixed(&f[0]), fixed(&f[1])]))
        };
        let (full_offsets, face_offsets) = offsets(m as isize);
        let (padded_full, padded_face) = offsets(m as isize + 2);
        // Without the layer dy = `skip` (the row across a sheared face), faces in x and z.
        let sheared = |skip: isize| {
            let (full, face) = stencil(m as isize + 2, &|d| d[1] != skip);
            (
                fixed(&full),
                [0, 2].map(|dim| [fixed(&face[dim][0]), fixed(&face[dim][1])]),
            )
        };
        let (bottom, top) = (sheared(-1), sheared(1));
        let padded_full_sheared = [bottom.0, top.0];
        let padded_face_sheared = [bottom.1, top.1];
        let pm = m + 2;
        let mut padded_cell = vec![0u32; pm * pm * pm];
        let mut padded_code = vec![0u8; pm * pm * pm];
        for pz in 0..pm {
            for py in 0..pm {
                for px in 0..pm {
                    let (x, qx) = wrap(px as isize - 1, m as isize);
                    let (y, qy) = wrap(py as isize - 1, m as isize);
                    let (z, qz) = wrap(pz as isize - 1, m as isize);
                    let p = (pz * pm + py) * pm + px;
                    padded_cell[p] = ((z as usize * m + y as usize) * m + x as usize) as u32;
                    padded_code[p] = ((qx + 1) + 3 * (qy + 1) + 9 * (qz + 1)) as u8;
                }
            }
        }
        let shifts = std::array::from_fn(|code| {
            let q = [
                (code % 3) as f64 - 1.0,
                ((code / 3) % 3) as f64 - 1.0,
                (code / 9) as f64 - 1.0,
            ];
            [q[0] * l, q[1] * l, q[2] * l]
        });
        let w = l / m as f64;
        Cells {
            full_offsets,
            face_offsets,
            padded_full,
            padded_face,
            padded_full_sheared,
            padded_face_sheared,
            padded_cell,
            padded_code,
            shifts,
            m,
            w,
            l,
            edges: (0..=m)
                .map(|c| if c == m { l } else { c as f64 * w })
                .collect(),
            head: vec![NONE; m * m * m],
            // One more slot each, never read: it takes the writes meant for "no sphere", so
            // that linking and unlinking do not branch on whether a neighbour exists.
            next: vec![NONE; n + 1],
            prev: vec![NONE; n + 1],
            plans: Vec::new(),
            plans_k: usize::MAX,
        }
    }

    /// Cells per side.
    #[inline(always)]
    pub fn m(&self) -> usize {
        self.m
    }

    /// Cell width.
    #[inline(always)]
    pub fn width(&self) -> f64 {
        self.w
    }

    /// Linear index of cell coordinates.
    #[inline(always)]
    pub fn index(&self, c: [usize; 3]) -> u32 {
        ((c[2] * self.m + c[1]) * self.m + c[0]) as u32
    }

    /// Cell coordinates packed into 30 bits (10 per axis), as spheres carry them.
    #[inline(always)]
    pub fn pack(c: [usize; 3]) -> u32 {
        (c[0] | (c[1] << 10) | (c[2] << 20)) as u32
    }

    /// Cell coordinates of a packed value.
    #[inline(always)]
    pub fn unpack(p: u32) -> [usize; 3] {
        let p = p as usize;
        [p & 1023, (p >> 10) & 1023, p >> 20]
    }

    /// Cell coordinates of a linear index.
    #[inline(always)]
    pub fn coords(&self, idx: u32) -> [usize; 3] {
        let idx = idx as usize;
        let m = self.m;
        [idx % m, (idx / m) % m, idx / (m * m)]
    }

    /// The cell coordinate of a position along one axis, clamped into the grid.
    #[inline(always)]
    pub fn coord_of(&self, x: f64) -> usize {
        // The conversion truncates towards zero and takes negative numbers (and NaN) to 0: the
        // floor, clamped, without a call of the library's `floor`.
        ((x / self.w) as usize).min(self.m - 1)
    }

    /// The cell of a position.
    pub fn cell_of(&self, r: V3) -> [usize; 3] {
        [
            self.coord_of(r[0]),
            self.coord_of(r[1]),
            self.coord_of(r[2]),
        ]
    }

    /// Lower and upper bound of cell coordinate `c` along an axis.
    #[inline(always)]
    pub fn bounds(&self, c: usize) -> (f64, f64) {
        // From the table of edges, the values `c w` and `(c + 1) w` (or `L` for the last cell)
        // would take.
        (self.edge(c), self.edge(c + 1))
    }

    /// Edge `c` (`0..=M`) along an axis: the lower edge of cell `c`, and the upper one of
    /// cell `c − 1` (`L` for the last).
    #[inline(always)]
    pub fn edge(&self, c: usize) -> f64 {
        self.edges[c]
    }

    /// First sphere of a cell.
    #[inline(always)]
    pub fn head(&self, cell: u32) -> u32 {
        self.head[cell as usize]
    }

    /// Next sphere in the same cell.
    #[inline(always)]
    pub fn next(&self, p: u32) -> u32 {
        self.next[p as usize]
    }

    /// The memory of sphere `p`'s links, asked for early.
    #[inline(always)]
    pub fn prefetch(&self, p: u32) {
        crate::hint::prefetch(&self.next[p as usize]);
        crate::hint::prefetch(&self.prev[p as usize]);
    }

    /// The first sphere of each of the 27 cells around `c` (9 runs of 3; at a face the runs
    /// are clamped into the grid), `NONE` for an empty cell: for asking early for their memory.
    #[inline(always)]
    pub fn heads_around(&self, c: [usize; 3], mut f: impl FnMut(u32)) {
        let m = self.m as isize;
        let base = self.index(c) as isize;
        let len = self.head.len();
        let last = (len as isize - 3).max(0);
        for dz in [-m * m, 0, m * m] {
            for dy in [-m, 0, m] {
                let k = (base + dz + dy - 1).clamp(0, last) as usize;
                for &h in &self.head[k..(k + 3).min(len)] {
                    f(h);
                }
            }
        }
    }

    /// The first sphere of each of the 9 cells that a crossing out of `c` along `dim` in
    /// direction `dir` brings into view (the layer beyond the next cell; at a face clamped
    /// into the grid), `NONE` for an empty cell: for asking early for their memory.
    #[inline(always)]
    pub fn heads_beyond(&self, c: [usize; 3], dim: usize, dir: i8, mut f: impl FnMut(u32)) {
        let m = self.m as isize;
        let stride = [1, m, m * m];
        let (a, b) = ((dim + 1) % 3, (dim + 2) % 3);
        let layer = self.index(c) as isize + 2 * isize::from(dir) * stride[dim];
        let last = self.head.len() as isize - 1;
        for da in [-stride[a], 0, stride[a]] {
            for db in [-stride[b], 0, stride[b]] {
                f(self.head[(layer + da + db).clamp(0, last) as usize]);
            }
        }
    }

    /// The row or plane `d` (−1, 0, +1) away from `x`, wrapped into `[0, M)`, and the image
    /// it is seen through (−1, 0, +1 box lengths), without a division.
    #[inline(always)]
    pub fn step(&self, x: usize, d: i8) -> (usize, f64) {
        match (x, d) {
            (0, -1) => (self.m - 1, -1.0),
            (x, 1) if x + 1 == self.m => (0, 1.0),
            (x, d) => ((x as isize + d as isize) as usize, 0.0),
        }
    }

    /// The first sphere of each cell that a co-moving scan `scan` from `c` visits (the cells
    /// of [`Cells::comoving_plan`]), `NONE` for an empty cell: for asking early for their
    /// memory.
    #[inline(always)]
    pub fn heads_comoving(&self, c: [usize; 3], scan: Scan, s: Slide, mut f: impl FnMut(u32)) {
        let m = self.m;
        let mut spare = None;
        let plan = self.comoving_plan_ref(c, scan, s, &mut spare);
        for span in &plan.rows[..plan.n_rows] {
            let ny = self.step(c[1], span.dy).0;
            for dz in plan.dz.0..=plan.dz.1 {
                let row = (self.step(c[2], dz).0 * m + ny) * m;
                let mut x = (span.x0 as usize).min(m - 1);
                for _ in 0..span.nx {
                    f(self.head[row + x]);
                    x += 1;
                    if x == m {
                        x = 0;
                    }
                }
            }
        }
    }

    /// The cell a co-moving crossing out of `c` along `dim` in direction `dir` enters, for
    /// the look-ahead: along y the column is a guess (the middle one of the three the move
    /// can give, see `Engine::cross_comoving`), which the hints tolerate.
    #[inline(always)]
    pub fn comoving_next(&self, c: [usize; 3], dim: usize, dir: i8, s: Slide) -> [usize; 3] {
        let m = self.m as isize;
        let mut n = c;
        n[dim] = wrap(c[dim] as isize + isize::from(dir), m).0 as usize;
        if dim == 1 {
            let k = s.k as isize;
            let shift = if dir > 0 { -k } else { k };
            n[0] = wrap(c[0] as isize + shift, m).0 as usize;
        }
        n
    }

    /// The slot a link to sphere `p` writes: `p`, or the spare one for `NONE`.
    #[inline(always)]
    fn slot(&self, p: u32) -> usize {
        (p as usize).min(self.prev.len() - 1)
    }

    /// Puts sphere `p` at the front of `cell`.
    pub fn insert(&mut self, p: u32, cell: u32) {
        let h = self.head[cell as usize];
        self.next[p as usize] = h;
        self.prev[p as usize] = NONE;
        let s = self.slot(h);
        self.prev[s] = p;
        self.head[cell as usize] = p;
    }

    /// Takes sphere `p` out of `cell`.
    pub fn remove(&mut self, p: u32, cell: u32) {
        let (pr, nx) = (self.prev[p as usize], self.next[p as usize]);
        // The head moves on only when p was the first; the link before p (the spare slot
        // when there is none) is set either way. Whether p is first, or last, is a coin toss
        // for a branch.
        let c = cell as usize;
        let first = pr == NONE;
        self.head[c] = std::hint::select_unpredictable(first, nx, self.head[c]);
        let s = self.slot(pr);
        self.next[s] = nx;
        let s = self.slot(nx);
        self.prev[s] = pr;
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        4 * (self.head.capacity() + self.next.capacity() + self.prev.capacity())
            + 5 * self.padded_cell.capacity()
            + std::mem::size_of::<ComovingPlan>() * self.plans.capacity()
            + 8 * self.edges.capacity()
    }

    /// Empties every cell.
    pub fn clear(&mut self) {
        self.head.fill(NONE);
        self.next.fill(NONE);
        self.prev.fill(NONE);
    }

    /// For a cell away from every face of the box, the linear offsets of the cells of `scan`
    /// around it (their images need no shift); `None` for cells at a face.
    #[inline(always)]
    pub fn interior_offsets(&self, c: [usize; 3], scan: Scan) -> Option<Offsets<'_>> {
        // 1 ≤ x ≤ M − 2 as one unsigned comparison (x = 0 wraps above), the three axes
        // joined without a branch each.
        let inner = |x: usize| x.wrapping_sub(1) < self.m.saturating_sub(2);
        if !(inner(c[0]) & inner(c[1]) & inner(c[2])) {
            return None;
        }
        match scan {
            Scan::Full => Some(Offsets::Full(&self.full_offsets)),
            Scan::Face { dim, dir } => {
                Some(Offsets::Face(&self.face_offsets[dim][usize::from(dir > 0)]))
            }
            Scan::EpochColumn => None,
        }
    }

    /// For a cell whose neighbourhood crosses no sheared face, the padded-grid index of the
    /// cell and the padded offsets of the cells of `scan`; each padded cell `p` stands for the
    /// real cell [`Cells::padded_target`]`(p)` seen through a periodic image.
    #[inline(always)]
    pub fn padded_offsets(
        &self,
        c: [usize; 3],
        scan: Scan,
        sheared: bool,
    ) -> Option<(usize, Offsets<'_>)> {
        let offsets = match scan {
            Scan::Full => Offsets::Full(&self.padded_full),
            Scan::Face { dim, dir } => Offsets::Face(&self.padded_face[dim][usize::from(dir > 0)]),
            Scan::EpochColumn => return None,
        };
        if sheared && (c[1] == 0 || c[1] + 1 == self.m) {
            return None;
        }
        let pm = self.m + 2;
        let base = ((c[2] + 1) * pm + c[1] + 1) * pm + c[0] + 1;
        Some((base, offsets))
    }

    /// For a cell of a row next to a sheared face (`m ≥ 2`), the padded-grid index of the cell,
    /// the padded offsets of the cells of `scan` in the rows that are not across the face, and
    /// which face the scan also looks across: `+1` for the top row (whose row above is the
    /// bottom one, through the Lees–Edwards image), `−1` for the bottom row, `0` when the scan
    /// does not reach across. `None` for other cells.
    #[inline(always)]
    pub fn sheared_row_offsets(
        &self,
        c: [usize; 3],
        scan: Scan,
    ) -> Option<(usize, Offsets<'_>, i8)> {
        let side: i8 = if c[1] + 1 == self.m {
            1
        } else if c[1] == 0 {
            -1
        } else {
            return None;
        };
        if self.m < 2 {
            return None;
        }
        let s = usize::from(side > 0);
        let (offsets, le) = match scan {
            Scan::Full => (Offsets::Full18(&self.padded_full_sheared[s]), side),
            Scan::Face { dim: 1, dir } if dir == side => (Offsets::Empty, side),
            Scan::Face { dim: 1, dir } => {
                (Offsets::Face(&self.padded_face[1][usize::from(dir > 0)]), 0)
            }
            Scan::Face { dim, dir } => (
                Offsets::Face6(&self.padded_face_sheared[s][dim / 2][usize::from(dir > 0)]),
                side,
            ),
            // The epoch column lies across the top face only: the top row sees it through
            // the Lees–Edwards image, the bottom row has none.
            Scan::EpochColumn => (Offsets::Empty, i8::from(side > 0)),
        };
        let pm = self.m + 2;
        let base = ((c[2] + 1) * pm + c[1] + 1) * pm + c[0] + 1;
        Some((base, offsets, le))
    }

    /// The columns `(lo, hi)` (unwrapped) of the row across a sheared face that `scan` visits
    /// from column `cx`, for the slide `s` (`side` as in [`Cells::sheared_row_offsets`]).
    #[inline(always)]
    pub fn sheared_window(&self, cx: usize, s: Slide, side: i8, scan: Scan) -> (isize, isize) {
        window(cx as isize, s, side as isize, scan)
    }

    /// `(c mod m, c div m)` for `−3m < c < 3m`, without a division.
    #[inline(always)]
    pub fn wrap(&self, c: isize) -> (isize, isize) {
        wrap(c, self.m as isize)
    }

    /// The real cell and image shift of padded cell `p`.
    #[inline(always)]
    pub fn padded_target(&self, p: usize) -> (u32, V3) {
        (
            self.padded_cell[p],
            self.shifts[self.padded_code[p] as usize],
        )
    }

    /// Calls `f(cell, shift_r, shift_vx)` for the cells of `scan` around cell `c`: adding the
    /// shift to a sphere's position (and `shift_vx` to its `v_x`) gives the image next to `c`.
    /// `t` is the clock time of the shift.
    #[inline(always)]
    pub fn for_each_neighbour(
        &self,
        c: [usize; 3],
        scan: Scan,
        bnd: &Boundary,
        t: f64,
        mut f: impl FnMut(u32, V3, f64),
    ) {
        // Fast path: a cell away from every face has plain neighbours at fixed offsets.
        if let Some(offsets) = self.interior_offsets(c, scan) {
            let base = self.index(c) as isize;
            for &o in offsets.as_slice() {
                f((base + o) as u32, [0.0; 3], 0.0);
            }
            return;
        }
        if let Some((base, offsets)) = self.padded_offsets(c, scan, bnd.sheared()) {
            for &o in offsets.as_slice() {
                let (cell, shift) = self.padded_target((base as isize + o) as usize);
                f(cell, shift, 0.0);
            }
            return;
        }
        self.for_each_neighbour_general(c, scan, bnd, t, f);
    }

    /// [`Cells::for_each_neighbour`] without the fast path for interior cells.
    #[inline(always)]
    pub fn for_each_neighbour_general(
        &self,
        c: [usize; 3],
        scan: Scan,
        bnd: &Boundary,
        t: f64,
        mut f: impl FnMut(u32, V3, f64),
    ) {
        let m = self.m as isize;
        let l = self.l;
        let sheared = bnd.sheared();
        let slide = bnd.slide(t);
        let (cx, cy, cz) = (c[0] as isize, c[1] as isize, c[2] as isize);
        let (dy_lo, dy_hi) = match scan {
            Scan::Face { dim: 1, dir } => (dir as isize, dir as isize),
            Scan::EpochColumn => (1, 1),
            _ => (-1, 1),
        };
        let (dz_lo, dz_hi) = match scan {
            Scan::Face { dim: 2, dir } => (dir as isize, dir as isize),
            _ => (-1, 1),
        };
        let mut delta = f64::NAN;
        for dy in dy_lo..=dy_hi {
            let (ny, qy) = wrap(cy + dy, m);
            let ny = ny as usize;
            // le = +1 across the top face, −1 across the bottom, 0 inside (or no shear).
            let le = if sheared { qy } else { 0 };
            if scan == Scan::EpochColumn && le != 1 {
                continue;
            }
            let (x_lo, x_hi) = window(cx, slide, le, scan);
            let (sx0, svx) = if le != 0 {
                if delta.is_nan() {
                    delta = bnd.delta_eff(t);
                }
                (le as f64 * delta, le as f64 * bnd.gl())
            } else {
                (0.0, 0.0)
            };
            let sy = qy as f64 * l;
            for dz in dz_lo..=dz_hi {
                let (nz, qz) = wrap(cz + dz, m);
                let sz = qz as f64 * l;
                let row = (nz as usize * self.m + ny) * self.m;
                for xx in x_lo..=x_hi {
                    let (nx, qx) = wrap(xx, m);
                    let sx = sx0 + qx as f64 * l;
                    f((row + nx as usize) as u32, [sx, sy, sz], svx);
                }
            }
        }
    }
}

impl Cells {
    /// Co-moving cells (see `boundary.rs`): the rows, planes and columns a scan of `scan`
    /// around cell `c` visits, for the slide `s`. Cell `(cx, cy, cz)` is column `cx` of row
    /// `cy`'s own frame. Row `cy ± 1` slides by `±D` against row `cy`, so the neighbours of `c`
    /// there are the columns in reach, `cx − k − 1 … cx − k + near` above and
    /// `cx + k − near … cx + k + 1` below ([`Slide`]), for every row, the sheared face
    /// included. The caller adds the y and z images and, across the sheared face, the
    /// Lees–Edwards offset and velocity; pairs take their nearest x image (the windows span
    /// less than `L/2` when `M ≥ 7`).
    ///
    /// [`Scan::Face`] along x visits the column that entered each of the three rows' windows,
    /// along z the next plane of all three windows, and along y the window of the row beyond
    /// (the caller adds, with [`ComovingPlan::push_run`], the columns of the row left behind
    /// and of the new row that the move brought into view).
    ///
    /// The plans depend on the column, the scan and the slide only; those of the slide's `k`
    /// (which changes at epoch events alone) are taken from the table that
    /// [`Cells::prepare_plans`] made for it, any other computed here.
    #[inline(always)]
    pub fn comoving_plan(&self, c: [usize; 3], scan: Scan, s: Slide) -> ComovingPlan {
        let mut spare = None;
        *self.comoving_plan_ref(c, scan, s, &mut spare)
    }

    /// [`Cells::comoving_plan`] without the copy of a plan from the table: a reference to
    /// it, or to `spare`, where a plan not in the table is computed.
    #[inline(always)]
    pub fn comoving_plan_ref<'a>(
        &'a self,
        c: [usize; 3],
        scan: Scan,
        s: Slide,
        spare: &'a mut Option<ComovingPlan>,
    ) -> &'a ComovingPlan {
        if s.k == self.plans_k {
            let kind = match scan {
                Scan::Full => 0,
                Scan::Face { dim, dir } => 1 + 2 * dim + usize::from(dir > 0),
                Scan::EpochColumn => PLAN_KINDS - 1,
            };
            let at = (s.near.min(2) * PLAN_KINDS + kind) * self.m + c[0];
            if let Some(plan) = self.plans.get(at) {
                return plan;
            }
        }
        spare.insert(self.compute_plan(c, scan, s))
    }

    /// Makes the table of co-moving plans for slides of `k` columns (every `near`, scan and
    /// column), which [`Cells::comoving_plan`] then reads instead of computing them.
    pub fn prepare_plans(&mut self, k: usize) {
        if self.plans_k == k {
            return;
        }
        self.plans.clear();
        for near in 0..3 {
            for scan in PLAN_SCANS {
                for cx in 0..self.m {
                    let plan = self.compute_plan([cx, 0, 0], scan, Slide { k, near });
                    self.plans.push(plan);
                }
            }
        }
        self.plans_k = k;
    }

    /// [`Cells::comoving_plan`], computed.
    #[inline(always)]
    fn compute_plan(&self, c: [usize; 3], scan: Scan, s: Slide) -> ComovingPlan {
        let m = self.m as isize;
        let cx = c[0] as isize;
        let (dy_lo, dy_hi) = match scan {
            Scan::Face { dim: 1, dir } => (dir, dir),
            Scan::EpochColumn => (1, 1),
            _ => (-1, 1),
        };
        let dz = match scan {
            Scan::Face { dim: 2, dir } => (dir, dir),
            _ => (-1, 1),
        };
        let mut plan = ComovingPlan {
            rows: [RowSpan {
                dy: 0,
                x0: 0,
                nx: 0,
            }; MAX_RUNS],
            n_rows: 0,
            dz,
        };
        for dy in dy_lo..=dy_hi {
            let (x_lo, x_hi) = window(cx, s, dy as isize, scan);
            plan.push_run(dy, x_lo, x_hi, m);
        }
        plan
    }
}

/// Kinds of scan a table of co-moving plans holds: full, the six faces, the epoch column.
const PLAN_KINDS: usize = 8;

/// The scans of a table of co-moving plans, in the order of its kinds.
const PLAN_SCANS: [Scan; PLAN_KINDS] = [
    Scan::Full,
    Scan::Face { dim: 0, dir: -1 },
    Scan::Face { dim: 0, dir: 1 },
    Scan::Face { dim: 1, dir: -1 },
    Scan::Face { dim: 1, dir: 1 },
    Scan::Face { dim: 2, dir: -1 },
    Scan::Face { dim: 2, dir: 1 },
    Scan::EpochColumn,
];

/// Most runs of columns in a co-moving scan: the three rows of a full scan, or after a move in
/// y the row beyond and a run on either side in the row left behind and in the new row.
pub const MAX_RUNS: usize = 5;

/// One row of a co-moving scan: its offset, first column (in `[0, M)`, wrapping on), and number
/// of columns.
#[derive(Clone, Copy, Debug)]
pub struct RowSpan {
    /// Row offset −1, 0, +1.
    pub dy: i8,
    /// First column.
    pub x0: u32,
    /// Columns.
    pub nx: u8,
}

/// What a co-moving scan visits: runs of columns in rows, and the range of planes.
#[derive(Clone, Copy, Debug)]
pub struct ComovingPlan {
    /// The runs, `n_rows` of them.
    pub rows: [RowSpan; MAX_RUNS],
    /// Runs in use.
    pub n_rows: usize,
    /// First and last plane offset.
    pub dz: (i8, i8),
}

impl ComovingPlan {
    /// Adds the columns `lo … hi` (unwrapped, `−2m ≤ lo < 3m`, wrapped here into `[0, m)`) of
    /// row offset `dy`; nothing when `hi < lo`.
    #[inline(always)]
    pub fn push_run(&mut self, dy: i8, lo: isize, hi: isize, m: isize) {
        if lo <= hi {
            // −2m ≤ lo < 3m: wrapped by selects.
            let mut x0 = lo;
            for _ in 0..2 {
                x0 = if x0 < 0 { x0 + m } else { x0 };
                x0 = if x0 >= m { x0 - m } else { x0 };
            }
            self.rows[self.n_rows] = RowSpan {
                dy,
                x0: x0 as u32,
                nx: (hi - lo + 1) as u8,
            };
            self.n_rows += 1;
        }
    }
}

/// The first and last column (unwrapped) that `scan` visits, from a cell in column `cx`, in a
/// row that is slid against it by `side` (0: not slid, +1: the row above a sliding boundary,
/// −1: the row below): three columns, or those in reach across a sliding boundary
/// ([`Slide`]: four in the lab frame), and of those only the one entered by an x move or the
/// epoch column.
#[inline(always)]
fn window(cx: isize, s: Slide, side: isize, scan: Scan) -> (isize, isize) {
    let (k, near) = (s.k as isize, s.near as isize);
    let (lo, hi) = match side {
        0 => (cx - 1, cx + 1),
        1 => (cx - k - 1, cx - k + near),
        _ => (cx + k - near, cx + k + 1),
    };
    match scan {
        Scan::Face { dim: 0, dir } if dir > 0 => (hi, hi),
        Scan::Face { dim: 0, .. } | Scan::EpochColumn => (lo, lo),
        _ => (lo, hi),
    }
}

/// `(c mod m, c div m)` for `−3m < c < 3m`, without a division.
#[inline(always)]
fn wrap(mut c: isize, m: isize) -> (isize, isize) {
    let mut q = 0;
    while c < 0 {
        c += m;
        q -= 1;
    }
    while c >= m {
        c -= m;
        q += 1;
    }
    (c, q)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The look-ahead's hints name the cells the scans will visit: away from the faces,
    /// `heads_around` gives the heads of a full scan's 27 cells, and `heads_beyond` those of
    /// the face scan that follows the crossing; on grids of 1 and 2 cells per side they stay
    /// in bounds.
    #[test]
    fn look_ahead_hints_name_the_scanned_cells() {
        let (m, l) = (8, 24.0);
        let n = m * m * m;
        let mut cells = Cells::new(m, l, n);
        // One sphere per cell, numbered as its cell: a head names its cell.
        for k in 0..n as u32 {
            cells.insert(k, k);
        }
        let bnd = Boundary::new(l, 0.0, m);
        let sorted = |mut v: Vec<u32>| {
            v.sort_unstable();
            v
        };
        let heads_of = |c: [usize; 3], scan: Scan| {
            sorted(
                visited(&cells, c, scan, &bnd)
                    .into_iter()
                    .map(|(cell, _)| cells.head(cell))
                    .collect(),
            )
        };
        for c in [[3, 3, 3], [2, 5, 4], [5, 2, 2]] {
            let mut around = Vec::new();
            cells.heads_around(c, |h| around.push(h));
            assert_eq!(sorted(around), heads_of(c, Scan::Full), "{c:?}");
            for dim in 0..3 {
                for dir in [-1i8, 1] {
                    let mut next = c;
                    next[dim] = (next[dim] as isize + isize::from(dir)) as usize;
                    let mut beyond = Vec::new();
                    cells.heads_beyond(c, dim, dir, |h| beyond.push(h));
                    assert_eq!(
                        sorted(beyond),
                        heads_of(next, Scan::Face { dim, dir }),
                        "{c:?} {dim} {dir}"
                    );
                }
            }
        }
        for m in [1, 2] {
            let cells = Cells::new(m, 3.0 * m as f64, 4);
            for c in [[0, 0, 0], [m - 1, m - 1, m - 1]] {
                let mut around = 0;
                cells.heads_around(c, |_| around += 1);
                assert_eq!(around, 9 * (m * m * m).min(3), "m {m}");
                for dim in 0..3 {
                    for dir in [-1i8, 1] {
                        let mut beyond = 0;
                        cells.heads_beyond(c, dim, dir, |_| beyond += 1);
                        assert_eq!(beyond, 9, "m {m}");
                    }
                }
            }
        }
    }

    /// The co-moving hints name the cells of the windows: rows slid by `k` columns against
    /// each other, row `y + 1` seen through columns `x − k − 1 … x − k + near` and row `y − 1`
    /// through `x + k − near … x + k + 1`; a face scan visits the column, plane or row it
    /// brings into view. And the guessed column after a crossing in y is the middle one of the
    /// three the move can give.
    #[test]
    fn comoving_hints_name_the_cells_of_the_windows() {
        let m = 9;
        let n = m * m * m;
        let mut cells = Cells::new(m, 27.0, n);
        for q in 0..n as u32 {
            cells.insert(q, q);
        }
        let md = |x: isize| x.rem_euclid(m as isize) as usize;
        let cell = |x: isize, y: isize, z: isize| ((md(z) * m + md(y)) * m + md(x)) as u32;
        for (k, near) in [(0, 2), (1, 0), (4, 1), (8, 2), (3, 0)] {
            let slide = Slide { k, near };
            for c in [[0, 0, 0], [4, 4, 4], [8, 3, 7], [2, 8, 1]] {
                let [x, y, z] = c.map(|v| v as isize);
                let (k, near) = (k as isize, near as isize);
                // Columns of the window in row offset dy, and the planes and rows scanned.
                let columns = |dy: isize| match dy {
                    0 => (x - 1, x + 1),
                    1 => (x - k - 1, x - k + near),
                    _ => (x + k - near, x + k + 1),
                };
                let expect = |scan: Scan| {
                    let mut v = Vec::new();
                    for dy in -1..=1isize {
                        for dz in -1..=1isize {
                            let (lo, hi) = columns(dy);
                            let (lo, hi) = match scan {
                                Scan::Face { dim: 0, dir: 1 } => (hi, hi),
                                Scan::Face { dim: 0, .. } => (lo, lo),
                                Scan::Face { dim: 1, dir } if dy != isize::from(dir) => continue,
                                Scan::Face { dim: 2, dir } if dz != isize::from(dir) => continue,
                                _ => (lo, hi),
                            };
                            for cx in lo..=hi {
                                v.push(cell(cx, y + dy, z + dz));
                            }
                        }
                    }
                    v.sort_unstable();
                    v
                };
                let mut scans = vec![Scan::Full];
                for dim in 0..3 {
                    for dir in [-1i8, 1] {
                        scans.push(Scan::Face { dim, dir });
                    }
                }
                for scan in scans {
                    let mut got = Vec::new();
                    cells.heads_comoving(c, scan, slide, |h| got.push(h));
                    got.sort_unstable();
                    assert_eq!(got, expect(scan), "{slide:?} {c:?} {scan:?}");
                }
                // Up, the new column is x − k − 1, x − k or x − k + 1; down, x + k ± 1 or x + k.
                let up = cells.comoving_next(c, 1, 1, slide);
                assert_eq!(up, [md(x - k), md(y + 1), c[2]]);
                let down = cells.comoving_next(c, 1, -1, slide);
                assert_eq!(down, [md(x + k), md(y - 1), c[2]]);
                let ahead = cells.comoving_next(c, 2, 1, slide);
                assert_eq!(ahead, [c[0], c[1], md(z + 1)]);
            }
        }
    }

    /// The (cell, rounded shift) pairs a scan visits, through the fast paths or the general one.
    fn scanned(
        cells: &Cells,
        c: [usize; 3],
        scan: Scan,
        bnd: &Boundary,
        general: bool,
    ) -> Vec<(u32, [i64; 3])> {
        let mut out = Vec::new();
        let mut push = |cell: u32, s: V3, _| out.push((cell, s.map(|x| x.round() as i64)));
        if general {
            cells.for_each_neighbour_general(c, scan, bnd, 0.0, &mut push);
        } else {
            cells.for_each_neighbour(c, scan, bnd, 0.0, &mut push);
        }
        out
    }

    fn visited(cells: &Cells, c: [usize; 3], scan: Scan, bnd: &Boundary) -> Vec<(u32, [i64; 3])> {
        scanned(cells, c, scan, bnd, false)
    }

    /// The fast paths and the general scan visit the same (cell, shift) pairs.
    fn assert_fast_equals_general(cells: &Cells, c: [usize; 3], scan: Scan, bnd: &Boundary) {
        let mut fast = visited(cells, c, scan, bnd);
        let mut general = visited_general(cells, c, scan, bnd);
        fast.sort();
        general.sort();
        assert_eq!(fast, general, "m {} {scan:?} {c:?}", cells.m());
    }

    fn visited_general(
        cells: &Cells,
        c: [usize; 3],
        scan: Scan,
        bnd: &Boundary,
    ) -> Vec<(u32, [i64; 3])> {
        scanned(cells, c, scan, bnd, true)
    }

    #[test]
    fn full_scan_without_shear_is_27_distinct_images() {
        let cells = Cells::new(5, 10.0, 1);
        let bnd = Boundary::new(10.0, 0.0, 5);
        let v = visited(&cells, [0, 4, 2], Scan::Full, &bnd);
        assert_eq!(v.len(), 27);
        let mut d = v.clone();
        d.sort();
        d.dedup();
        assert_eq!(d.len(), 27);
        // A one-cell grid visits its only cell through all 27 images.
        let one = Cells::new(1, 3.0, 1);
        let b1 = Boundary::new(3.0, 0.0, 1);
        let v = visited(&one, [0, 0, 0], Scan::Full, &b1);
        assert_eq!(v.len(), 27);
        assert!(v.iter().all(|(c, _)| *c == 0));
    }

    #[test]
    fn interior_offsets_match_the_general_scan() {
        let cells = Cells::new(6, 12.0, 1);
        let bnd = Boundary::new(12.0, 1.0, 6);
        let scans = [
            Scan::Full,
            Scan::Face { dim: 0, dir: 1 },
            Scan::Face { dim: 1, dir: -1 },
            Scan::Face { dim: 2, dir: 1 },
        ];
        for scan in scans {
            assert_fast_equals_general(&cells, [2, 3, 4], scan, &bnd);
        }
    }

    #[test]
    fn padded_offsets_match_the_general_scan_at_faces() {
        for m in [1usize, 2, 3, 6] {
            let l = 2.0 * m as f64 + 1.0;
            let cells = Cells::new(m, l, 1);
            let bnd = Boundary::new(l, 0.0, m);
            let scans = [
                Scan::Full,
                Scan::Face { dim: 0, dir: -1 },
                Scan::Face { dim: 1, dir: 1 },
                Scan::Face { dim: 2, dir: -1 },
            ];
            for scan in scans {
                for c in [[0, 0, 0], [m - 1, 0, m - 1], [0, m - 1, m / 2]] {
                    assert_fast_equals_general(&cells, c, scan, &bnd);
                }
            }
        }
    }

    #[test]
    fn faces_are_the_new_cells_of_a_move() {
        let cells = Cells::new(6, 12.0, 1);
        let bnd = Boundary::new(12.0, 0.0, 6);
        for dim in 0..3 {
            for dir in [-1i8, 1] {
                let from = [2usize, 0, 5];
                let mut to = from;
                let moved = to[dim] as isize + dir as isize;
                if !(0..6).contains(&moved) {
                    // Through a periodic face the sphere's own coordinates shift too.
                    continue;
                }
                to[dim] = moved as usize;
                let old = visited(&cells, from, Scan::Full, &bnd);
                let new = visited(&cells, to, Scan::Full, &bnd);
                let mut added: Vec<_> = new.into_iter().filter(|x| !old.contains(x)).collect();
                let mut face = visited(&cells, to, Scan::Face { dim, dir }, &bnd);
                added.sort();
                face.sort();
                assert_eq!(added, face, "dim {dim} dir {dir}");
            }
        }
    }

    /// The co-moving windows hold every column of the rows above and below that lies within a
    /// diameter of the cell, by the geometry of the slid rows (the x extents of the two cells,
    /// nearest image), and nothing beyond the margin of the reach: for cells from one to five
    /// diameters wide, at times through many epochs.
    #[test]
    fn comoving_windows_hold_the_columns_within_a_diameter() {
        for (m, w) in [(7usize, 1.0), (9, 1.3), (12, 2.5), (12, 2.9), (7, 5.0)] {
            let l = m as f64 * w;
            let cells = Cells::new(m, l, 1);
            let mut bnd = Boundary::new_comoving(l, 0.7, m);
            let mut seen_near = [false; 3];
            for step in 0..4000 {
                let t = step as f64 * 0.0173 * w;
                while bnd.next_epoch_time() <= t {
                    bnd.advance_epoch();
                }
                let slide = bnd.slide(t);
                seen_near[slide.near] = true;
                // Row 1 is slid by D against row 0 (and row 0 by −D against row 1).
                let d = bnd.row_offset(1, t) - bnd.row_offset(0, t);
                for cx in 0..m {
                    let plan = cells.comoving_plan([cx, 1, 1], Scan::Full, slide);
                    for (dy, sign) in [(1i8, 1.0), (-1, -1.0)] {
                        let span = plan.rows[..plan.n_rows]
                            .iter()
                            .find(|r| r.dy == dy)
                            .expect("a full scan visits both neighbour rows");
                        let window: Vec<usize> = (0..span.nx as usize)
                            .map(|j| (span.x0 as usize + j) % m)
                            .collect();
                        for x in 0..m {
                            // Left edge of column x against the left edge of cx, nearest image.
                            let mut u = (x as f64 - cx as f64) * w + sign * d;
                            u -= (u / l).round() * l;
                            let gap = (u - w).max(-u - w).max(0.0);
                            let inside = window.contains(&x);
                            assert!(
                                inside || gap >= 1.0,
                                "w {w}, t {t}, {slide:?}: column {x} at {gap} from {cx} (dy {dy}) \
                                 is not in {window:?}"
                            );
                            assert!(
                                !inside || gap < 1.0 + 1e-5 * w,
                                "w {w}, t {t}, {slide:?}: column {x} at {gap} from {cx} (dy {dy}) \
                                 is in {window:?}"
                            );
                        }
                    }
                }
            }
            // Cells over two diameters wide keep one near column or none, narrower ones one or
            // two, cells of one diameter always two (the four columns of the lab frame).
            let expect = if w > 2.0 {
                [true, true, false]
            } else if w > 1.0 {
                [false, true, true]
            } else {
                [false, false, true]
            };
            assert_eq!(seen_near, expect, "w {w}");
        }
    }

    /// The table of plans gives, for every slide, scan and column, the plan computed for it;
    /// a slide of another `k` is computed.
    #[test]
    fn the_table_of_plans_is_the_computed_plans() {
        let m = 9;
        let mut cells = Cells::new(m, 27.0, 1);
        let key = |p: ComovingPlan| {
            let rows: Vec<(i8, u32, u8)> = p.rows[..p.n_rows]
                .iter()
                .map(|r| (r.dy, r.x0, r.nx))
                .collect();
            (rows, p.dz)
        };
        for k in [0, 1, 4, 8] {
            cells.prepare_plans(k);
            for near in 0..3 {
                for scan in PLAN_SCANS {
                    for cx in 0..m {
                        for other in [k, k + 1] {
                            let s = Slide { k: other, near };
                            let c = [cx, 2, 3];
                            assert_eq!(
                                key(cells.comoving_plan(c, scan, s)),
                                key(cells.compute_plan(c, scan, s)),
                                "k {k} slide {s:?} {scan:?} column {cx}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn sheared_top_row_sees_four_shifted_bottom_cells() {
        let m = 6;
        let cells = Cells::new(m, 12.0, 1);
        let mut bnd = Boundary::new(12.0, 1.0, m);
        bnd.advance_epoch(); // k = 1
        let v = visited(&cells, [3, 5, 0], Scan::Full, &bnd);
        // 9 rows-inside (dy = −1, 0) × 3 + one row across × 4 columns × 3.
        assert_eq!(v.len(), 18 + 12);
        let across: Vec<usize> = v
            .iter()
            .filter(|(_, s)| s[1] == 12)
            .map(|(c, _)| cells.coords(*c)[0])
            .collect();
        for x in [0usize, 1, 2, 3] {
            assert!(across.contains(&x), "{across:?}");
        }
        // When k grows to 2, exactly the column cx − k − 2 = −1 → 5 is new.
        bnd.advance_epoch();
        let col = visited(&cells, [3, 5, 0], Scan::EpochColumn, &bnd);
        assert_eq!(col.len(), 3);
        assert!(col.iter().all(|(c, _)| cells.coords(*c)[0] == 5));
    }

    #[test]
    fn list_insert_and_remove() {
        let mut cells = Cells::new(2, 4.0, 3);
        cells.insert(0, 1);
        cells.insert(1, 1);
        cells.insert(2, 1);
        cells.remove(1, 1);
        let mut p = cells.head(1);
        let mut seen = vec![];
        while p != NONE {
            seen.push(p);
            p = cells.next(p);
        }
        assert_eq!(seen, vec![2, 0]);
    }
}
