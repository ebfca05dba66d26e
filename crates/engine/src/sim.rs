//! The event loop (paper Sec. II C; SPEC §2.2): pop the earliest event, check it is still
//! valid, run it, re-predict what it changed.
//!
//! Every sphere has one queued key, the earlier of its next cell crossing and its earliest
//! predicted collision (partner and the partner's stamp at prediction time). A collision whose
//! partner has changed since is stale: the sphere is re-predicted instead (lazy invalidation).
//! Invariant: for every pair that would touch at time `t` if nothing else happened, at least
//! one of the two has a key ≤ `t`. Collisions re-predict both spheres fully; a cell crossing
//! only scans the cells that just became neighbours; an epoch event (the Lees–Edwards offset
//! passing a cell width) scans the one bottom column that slid into the top row's window.
//!
//! Global events (samples, epochs) are kept outside the heap. Every `SYNC_CPP` collisions per
//! particle the engine synchronises: all spheres are brought to the present, the clock is
//! rebased to zero (so times stay small and precise in long runs), and cells and queue are
//! rebuilt from the state alone. Snapshots are taken only there, so a restored run repeats the
//! uninterrupted one bit for bit, whatever the checkpoint interval.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::boundary::Boundary;
use crate::cells::{Cells, ComovingPlan, Offsets, Scan, MAX_RUNS, NONE};
use crate::collision::CollisionRule;
use crate::counters::Counters;
use crate::error::{EngineError, SceneError};
use crate::init;
use crate::observables::{Layout, ObservableSet};
use crate::params::Scene;
use crate::particles::Kin;
use crate::predict::{exit_time_or_inf, exit_time_to, pair_time_or_inf, pair_time_or_inf2};
use crate::queue::EventQueue;
use crate::snapshot::Snapshot;
use crate::stats::Blocks;
use crate::vec3::{add, norm2, scale, sub, V3};

/// Collisions per particle between synchronisations (clock rebase, rebuild, snapshot point).
pub const SYNC_CPP: u64 = 100;

pub use crate::boundary::COMOVING_MIN_CELLS;

/// Cells per side from which a sheared scene gets co-moving cells by default. Fixed cells
/// count extra crossings from the mean flow, which grow with the box (and dominate while the
/// gas heats up from its cold initial state); co-moving cells scan the columns of the rows
/// above and below that are within reach, and take the nearest x image of every pair. In the
/// steady state of the reference scene they break even at about 26 cells per side (N = 8000,
/// 2% slower) and pay from 29 (N = 12 000, 6% faster; 32 cells 9%, 35 cells 19%); a dense
/// sheared gas (φ = 0.3) breaks even at 19–24 cells and gains 10–20% at 29; see
/// docs/performance.md. The count is of cells of a quarter of the mean free path (at least a
/// diameter), the width tuned at φ = 0.01, whatever the width of the scene's cells: the extra
/// crossings follow the ratio of the mean flow across the box (`γL/2`) to the thermal speed,
/// which in a sheared dilute gas scales as `γℓ`, so the ratio is set by `L/ℓ`. At φ = 0.001
/// (cells of 6.2 d, N = 64 000, 52 cells per side but 11 such cells) fixed cells run 1.2
/// times as fast as co-moving ones in the steady state.
pub const COMOVING_FROM_CELLS: usize = 28;

/// Whether a sheared scene gets co-moving cells by default (`m` cells per side): its box
/// spans [`COMOVING_FROM_CELLS`] cells of a quarter of the mean free path (at least a
/// diameter wide). At φ ≥ 0.01 with the automatic width that is `m ≥ 28`.
fn comoving_by_default(scene: &Scene, m: usize) -> bool {
    scene.box_length() / quarter_path_width(scene.phi) >= COMOVING_FROM_CELLS as f64
        && m >= COMOVING_MIN_CELLS
}

/// Ratio of the crossings of fixed cells to those of co-moving ones from which a small
/// dilute box takes co-moving cells at a synchronisation point (`Engine::choose_grid`).
const GRID_COMOVING_FROM: f64 = 1.25;

/// The ratio below which it takes fixed cells again.
const GRID_BACK_BELOW: f64 = 1.2;

/// Which neighbour grid an engine uses under shear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CellFrame {
    /// Co-moving cells for boxes of [`COMOVING_FROM_CELLS`] cells of a quarter of the mean
    /// free path and more, fixed ones below; small dilute boxes choose again at every
    /// synchronisation point by the crossings each grid would count
    /// (`Engine::choose_grid`).
    Auto,
    /// Cells fixed in the box.
    Lab,
    /// Cells that move with the mean flow whenever possible (shear and at least
    /// [`COMOVING_MIN_CELLS`] cells per side).
    Comoving,
}

/// Spheres from which the event loop asks ahead for the records of the spheres of its coming
/// events (`Engine::look_ahead`); below, it measured no faster.
pub const LOOK_AHEAD_FROM: usize = 2000;

/// Spheres from which the look-ahead also asks for the spheres those events will scan; below,
/// the state mostly fits in the caches and the extra work measured slower
/// (docs/performance.md).
pub const LOOK_DEEP_FROM: usize = 32_000;

/// The image shift of a plain neighbour: `x + (−0) = x` for every `x` (while `x + 0` turns
/// `−0` into `+0`), so the compiler drops the additions.
const NO_SHIFT: V3 = [-0.0; 3];

/// The compiled variants of the event loop, by neighbour grid: no shear (`PLAIN`), shear with
/// cells fixed in the box (`LAB`), shear with co-moving cells (`MOVING`). The hot functions
/// take the variant as a constant, so each is compiled without the tests of the others
/// (docs/performance.md: 5% fewer instructions for the unsheared scenes).
const PLAIN: u8 = 0;
const LAB: u8 = 1;
const MOVING: u8 = 2;

/// The predicted events of one sphere.
#[derive(Clone, Copy, Debug)]
struct Predicted {
    coll_t: f64,
    cross_t: f64,
    partner: u32,
    partner_stamp: u32,
    cross_dim: u8,
    cross_dir: i8,
}

impl Predicted {
    const NONE: Predicted = Predicted {
        coll_t: f64::INFINITY,
        cross_t: f64::INFINITY,
        partner: NONE,
        partner_stamp: 0,
        cross_dim: 0,
        cross_dir: 0,
    };

    #[inline(always)]
    fn key(&self) -> f64 {
        self.coll_t.min(self.cross_t)
    }
}

/// Why [`Engine::advance`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// At a synchronisation point: a snapshot may be taken; call `advance` again to go on.
    Paused,
    /// The run reached its number of collisions.
    Finished,
    /// The collision count given to [`Engine::advance_to`] was reached (not a
    /// synchronisation point: no snapshot here).
    Limit,
}

/// The simulation of one scene.
pub struct Engine {
    pub(crate) scene: Scene,
    pub(crate) obs: ObservableSet,
    rule: CollisionRule,
    tc_rule: CollisionRule,
    conservative: bool,
    pub(crate) bnd: Boundary,
    cells: Cells,
    pub(crate) kin: Vec<Kin>,
    pub(crate) spin: Vec<V3>,
    pub(crate) t_last: Vec<f64>,
    ev: Vec<Predicted>,
    queue: EventQueue,
    /// Clock time since the last rebase.
    pub(crate) now: f64,
    /// Time elapsed before the last rebase.
    pub(crate) elapsed: f64,
    pub(crate) counters: Counters,
    pub(crate) next_sample: f64,
    pub(crate) dt_sample: f64,
    /// The TC model's duration in the engine's time: `scene.tc` over the unit of speed.
    tc: f64,
    pub(crate) last_sample_t: f64,
    pub(crate) last_counters: Counters,
    pub(crate) lay: Layout,
    pub(crate) blocks: Blocks,
    pub(crate) evolution: Vec<[f64; 5]>,
    pub(crate) evo_stride: u64,
    pub(crate) evo_count: u64,
    pub(crate) stopped_by_target: bool,
    pub(crate) next_sync: u64,
    pub(crate) last_sync: (f64, u64),
    pub(crate) target: u64,
    pub(crate) discard: u64,
    pub(crate) e0: f64,
    pub(crate) p0: V3,
    pub(crate) rng: Xoshiro256PlusPlus,
    next_epoch: f64,
    same_time: u64,
    /// How far the event loop asks ahead for the memory of coming events: 0 not at all, 1
    /// their spheres' records, 2 also the spheres they will scan ([`Engine::look_ahead`]).
    look: u8,
    /// The sphere named by the look-ahead at the previous event.
    ahead_last: u32,
    /// The grid asked for: with `Auto`, small dilute boxes choose theirs again at every
    /// synchronisation point ([`Engine::choose_grid`]).
    pub(crate) frame: CellFrame,
}

/// Mean free path of the Enskog gas, `ℓ = 1/(√2 π n d² g(d))`, with the Carnahan–Starling
/// contact value `g(d) = (1 − φ/2)/(1 − φ)³`.
pub fn enskog_mean_free_path(phi: f64) -> f64 {
    let n = 6.0 * phi / std::f64::consts::PI;
    1.0 / (std::f64::consts::SQRT_2 * std::f64::consts::PI * n * carnahan_starling_g(phi))
}

/// Carnahan–Starling contact value of the pair correlation, `g(d) = (1 − φ/2)/(1 − φ)³`.
pub fn carnahan_starling_g(phi: f64) -> f64 {
    (1.0 - 0.5 * phi) / (1.0 - phi).powi(3)
}

/// Enskog collision frequency per particle, `ν = 4 n d² g(d) √(π T/m)`.
pub fn enskog_collision_frequency(phi: f64, temperature: f64) -> f64 {
    let n = 6.0 * phi / std::f64::consts::PI;
    4.0 * n * carnahan_starling_g(phi) * (std::f64::consts::PI * temperature).sqrt()
}

/// Thermal speeds within this factor of the gas's mean velocity, a rounding residue, end a
/// run ([`Engine::check_not_frozen`]).
const FROZEN_SPEED_RATIO: f64 = 1e3;

/// The density at which the cell width was tuned (the paper's): cells of a quarter of the
/// mean free path hold 0.45 spheres on average there.
const CELL_TUNED_PHI: f64 = 0.01;

/// Cells per side of the grid a scene starts with: its `cell_size` (or the automatic one) in
/// the box edge, at least 1, at most [`crate::cells::MAX_PER_SIDE`].
pub fn cells_per_side_for(scene: &Scene) -> usize {
    let w = scene.cell_size.unwrap_or_else(|| auto_cell_size(scene.phi));
    ((scene.box_length() / w).floor() as usize).clamp(1, crate::cells::MAX_PER_SIDE)
}

/// The cell width chosen for a density when the scene does not fix it: a quarter of the mean
/// free path, but no wider than cells holding as many spheres on average as those at
/// `CELL_TUNED_PHI` (0.45), and never below the diameter. Fewer cell crossings per collision
/// on one side, fewer spheres per scanned cell on the other (see docs/performance.md). The
/// mean free path grows as 1/φ, the spacing of the spheres only as φ^(−1/3): below φ = 0.01 a
/// quarter of the former would put ~50 spheres in a cell at φ = 0.001, and every scan would
/// try them all.
pub fn auto_cell_size(phi: f64) -> f64 {
    // The same mean occupancy `n w³` as at the tuned density (exactly its width there).
    let same_occupancy = quarter_path_width(CELL_TUNED_PHI) * (CELL_TUNED_PHI / phi).cbrt();
    quarter_path_width(phi).min(same_occupancy.max(1.0))
}

/// A quarter of the mean free path, and never below the diameter: the cell width tuned at
/// `CELL_TUNED_PHI`, and the unit in which [`COMOVING_FROM_CELLS`] counts.
fn quarter_path_width(phi: f64) -> f64 {
    (0.25 * enskog_mean_free_path(phi)).max(1.0)
}

/// Keeps in `best` the earlier of it and `candidate` (time, sphere, its stamp); of two at the
/// same time the one already kept stays. A full scan (`full`) starts from no collision, and its
/// first hits keep improving on each other: whether one does is a coin toss for a branch, so
/// it takes a select. A face scan starts from the sphere's earliest collision so far, which
/// its few candidates seldom beat: a branch.
#[inline(always)]
fn keep_earliest(best: &mut (f64, u32, u32), candidate: (f64, u32, u32), full: bool) {
    if full {
        *best = std::hint::select_unpredictable(candidate.0 < best.0, candidate, *best);
    } else if candidate.0 < best.0 {
        *best = candidate;
    }
}

impl Engine {
    /// Builds the initial state of a scene (validated first).
    pub fn new(scene: &Scene) -> Result<Engine, SceneError> {
        Self::new_with_frame(scene, CellFrame::Auto)
    }

    /// [`Engine::new`] with a chosen neighbour grid (for benchmarks, and for testing the two
    /// grids against each other). The physics is the same.
    pub fn new_with_frame(scene: &Scene, frame: CellFrame) -> Result<Engine, SceneError> {
        scene.validate()?;
        let n = scene.n;
        let l = scene.box_length();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(scene.seed);
        let pos = init::positions(n, l, scene.phi, &mut rng)?;
        // Initial temperatures `T0 = θ0 = (γ d)²` (1 without shear): `√T0` is exactly `γ`.
        let u = scene.speed_unit();
        let t0 = u * u;
        let mut vel = init::gaussian_vectors(n, t0, &mut rng);
        let spin = init::gaussian_vectors(n, 4.0 * t0 / scene.inertia, &mut rng);
        let mut e = Self::empty(scene.clone(), rng);
        let m = e.cells.m();
        let comoving = match frame {
            CellFrame::Auto => comoving_by_default(scene, m),
            CellFrame::Lab => false,
            CellFrame::Comoving => m >= COMOVING_MIN_CELLS,
        };
        if scene.shear != 0.0 && comoving {
            e.bnd = Boundary::new_comoving(l, scene.shear, m);
        }
        e.frame = frame;
        for (v, r) in vel.iter_mut().zip(&pos) {
            v[0] += e.bnd.profile(r[1]);
        }
        e.kin = pos
            .iter()
            .zip(&vel)
            .map(|(r, v)| Kin {
                r: *r,
                t: 0.0,
                v: *v,
                cell: 0,
                stamp: 0,
            })
            .collect();
        e.spin = spin;
        e.t_last = vec![f64::NEG_INFINITY; n];
        e.dt_sample = 1.0 / enskog_collision_frequency(scene.phi, t0);
        e.next_sample = e.dt_sample;
        let (en, p) = e.energy_momentum();
        e.e0 = en;
        e.p0 = p;
        e.rebuild();
        Ok(e)
    }

    /// An engine for `scene` with no spheres yet (for `new` and for restoring snapshots).
    pub(crate) fn empty(scene: Scene, rng: Xoshiro256PlusPlus) -> Engine {
        let l = scene.box_length();
        let m = cells_per_side_for(&scene);
        let n = scene.n;
        let rule = CollisionRule::new(scene.e, scene.beta0, scene.mu, scene.inertia);
        let half_n = n as f64 / 2.0;
        let obs = scene.observable_set();
        let lay = Layout::new(&obs, &scene);
        Engine {
            obs,
            tc_rule: rule.elastic_smooth(),
            conservative: scene.is_conservative(),
            rule,
            // Chosen by `new_with_frame`, or restored from a snapshot.
            bnd: Boundary::new(l, scene.shear, m),
            cells: Cells::new(m, l, n),
            kin: Vec::new(),
            spin: Vec::new(),
            t_last: Vec::new(),
            ev: vec![Predicted::NONE; n],
            queue: EventQueue::default(),
            now: 0.0,
            elapsed: 0.0,
            counters: Counters::default(),
            next_sample: 0.0,
            dt_sample: 0.0,
            tc: scene.tc / scene.speed_unit(),
            last_sample_t: 0.0,
            last_counters: Counters::default(),
            blocks: Blocks::new(lay.dim),
            lay,
            evolution: Vec::new(),
            evo_stride: 1,
            evo_count: 0,
            stopped_by_target: false,
            next_sync: SYNC_CPP * (n as u64 / 2).max(1),
            last_sync: (0.0, 0),
            target: (scene.collisions * half_n).round().max(1.0) as u64,
            discard: (scene.discard * half_n).round() as u64,
            e0: 0.0,
            p0: [0.0; 3],
            rng,
            next_epoch: f64::INFINITY,
            same_time: 0,
            look: u8::from(n >= LOOK_AHEAD_FROM) + u8::from(n >= LOOK_DEEP_FROM),
            ahead_last: NONE,
            frame: CellFrame::Auto,
            scene,
        }
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Collisions so far.
    pub fn collisions(&self) -> u64 {
        self.counters.collisions
    }

    /// Collisions per particle so far, `2 × collisions / N`.
    pub fn collisions_per_particle(&self) -> f64 {
        2.0 * self.counters.collisions as f64 / self.scene.n as f64
    }

    /// Event counters.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Simulated time since the start.
    pub fn time(&self) -> f64 {
        self.elapsed + self.now
    }

    /// Cells per side of the neighbour grid.
    pub fn cells_per_side(&self) -> usize {
        self.cells.m()
    }

    /// True when the run has reached its number of collisions.
    pub fn finished(&self) -> bool {
        self.counters.collisions >= self.target
    }

    /// Runs events until the next synchronisation point or the end of the run.
    pub fn advance(&mut self) -> Result<Status, EngineError> {
        self.advance_to(u64::MAX)
    }

    /// Like [`Engine::advance`], but also stops once `limit` collisions are done. Stopping
    /// there changes nothing in the state: the run goes on exactly as if it had not stopped.
    pub fn advance_to(&mut self, limit: u64) -> Result<Status, EngineError> {
        match (self.variant(), self.look) {
            (PLAIN, 0) => self.advance_in::<PLAIN, 0>(limit),
            (PLAIN, 1) => self.advance_in::<PLAIN, 1>(limit),
            (PLAIN, _) => self.advance_in::<PLAIN, 2>(limit),
            (LAB, 0) => self.advance_in::<LAB, 0>(limit),
            (LAB, 1) => self.advance_in::<LAB, 1>(limit),
            (LAB, _) => self.advance_in::<LAB, 2>(limit),
            (_, 0) => self.advance_in::<MOVING, 0>(limit),
            (_, 1) => self.advance_in::<MOVING, 1>(limit),
            (_, _) => self.advance_in::<MOVING, 2>(limit),
        }
    }

    /// The variant of the event loop for this engine's grid (which `choose_grid` may change at
    /// a synchronisation point).
    fn variant(&self) -> u8 {
        if self.bnd.comoving() {
            MOVING
        } else if self.bnd.sheared() {
            LAB
        } else {
            PLAIN
        }
    }

    /// [`Engine::advance_to`] compiled for variant `F` of the event loop.
    fn advance_in<const F: u8, const LOOK: u8>(
        &mut self,
        limit: u64,
    ) -> Result<Status, EngineError> {
        debug_assert_eq!(F, self.variant());
        if self.finished() {
            return Ok(Status::Finished);
        }
        if self.counters.collisions >= limit {
            return Ok(Status::Limit);
        }
        let same_time_limit = 1_000_000 + 100 * self.scene.n as u64;
        loop {
            let (tp, i) = self.queue.peek();
            if LOOK > 0 {
                self.look_ahead::<F, LOOK>();
            }
            let tg = self.next_sample.min(self.next_epoch);
            if tg <= tp {
                if self.next_sample <= self.next_epoch {
                    self.now = self.next_sample;
                    self.take_sample();
                } else {
                    self.now = self.next_epoch;
                    self.epoch_event::<F>();
                }
                continue;
            }
            if !(tp >= self.now && tp.is_finite()) {
                return Err(EngineError::BadEventTime {
                    particle: i,
                    time: tp,
                    now: self.now,
                });
            }
            if tp == self.now {
                self.same_time += 1;
                if self.same_time > same_time_limit {
                    return Err(EngineError::Stuck {
                        count: self.same_time,
                        time: self.time(),
                    });
                }
            } else {
                self.same_time = 0;
            }
            self.now = tp;
            self.counters.events += 1;
            let e = self.ev[i as usize];
            if e.coll_t <= e.cross_t {
                let j = e.partner;
                if self.kin[j as usize].stamp != e.partner_stamp {
                    self.counters.stale += 1;
                    self.repredict::<F>(i);
                    continue;
                }
                self.collide::<F>(i, j)?;
                if self.counters.collisions >= self.target {
                    // The end is checked as the synchronisation points are: a gas that froze
                    // since the last one (its temperature then mostly the rounding drift)
                    // gives an error, not results.
                    self.check_not_frozen()?;
                    return Ok(Status::Finished);
                }
                if self.counters.collisions >= self.next_sync {
                    let took = self.sync();
                    self.check_progress(took)?;
                    self.check_not_frozen()?;
                    if self.targets_reached() {
                        self.stopped_by_target = true;
                        self.target = self.counters.collisions;
                        return Ok(Status::Finished);
                    }
                    return Ok(Status::Paused);
                }
                if self.counters.collisions >= limit {
                    return Ok(Status::Limit);
                }
            } else {
                self.cross::<F>(i, e.cross_dim as usize, e.cross_dir);
            }
        }
    }

    /// Asks for the memory of coming events, so that their cache misses overlap with the work
    /// of this one (at large N an event otherwise waits for several misses in a row: the
    /// calendar's lists, the sphere's records, the cells' heads, the spheres scanned). The
    /// calendar names a sphere whose event comes within the next few
    /// ([`EventQueue::ahead`]); its records are asked for now, and at the next event (depth 2,
    /// once they are in) the spheres its event will scan: the 27 cells around it for a
    /// collision, the 9 a crossing brings into view. Only hints: nothing here changes a
    /// result.
    #[inline(always)]
    fn look_ahead<const F: u8, const LOOK: u8>(&mut self) {
        let a = self.queue.ahead();
        if a != NONE {
            self.prefetch_sphere(a);
        }
        if LOOK < 2 {
            return;
        }
        let b = std::mem::replace(&mut self.ahead_last, a);
        if b != NONE {
            let last = self.kin.len() - 1;
            let fetch = |h: u32| crate::hint::prefetch(&self.kin[(h as usize).min(last)]);
            let c = Cells::unpack(self.kin[b as usize].cell);
            let e = &self.ev[b as usize];
            if F == MOVING {
                // The rows above and below are slid: the cells of the co-moving plan.
                let s = self.bnd.slide(self.now);
                if e.coll_t <= e.cross_t {
                    self.cells.heads_comoving(c, Scan::Full, s, fetch);
                } else {
                    let (dim, dir) = (e.cross_dim as usize, e.cross_dir);
                    let next = self.cells.comoving_next(c, dim, dir, s);
                    self.cells
                        .heads_comoving(next, Scan::Face { dim, dir }, s, fetch);
                }
            } else if e.coll_t <= e.cross_t {
                self.cells.heads_around(c, fetch);
            } else {
                self.cells
                    .heads_beyond(c, e.cross_dim as usize, e.cross_dir, fetch);
            }
        }
    }

    /// Asks for the memory a coming event of sphere `a` will touch first (its records, its
    /// calendar node and its cell links), so that the misses of the coming events overlap
    /// with the work of this one.
    #[inline(always)]
    fn prefetch_sphere(&self, a: u32) {
        crate::hint::prefetch(&self.kin[a as usize]);
        crate::hint::prefetch(&self.ev[a as usize]);
        self.queue.prefetch(a);
        self.cells.prefetch(a);
    }

    /// Runs to the end of the run.
    pub fn run(&mut self) -> Result<(), EngineError> {
        while self.advance()? == Status::Paused {}
        Ok(())
    }

    /// Executes the collision of i and j now.
    fn collide<const F: u8>(&mut self, i: u32, j: u32) -> Result<(), EngineError> {
        let now = self.now;
        let (iu, ju) = (i as usize, j as usize);
        self.kin[iu].advance(now);
        self.kin[ju].advance(now);
        let mut dr = sub(self.kin[ju].r, self.kin[iu].r);
        let mut dv = sub(self.kin[ju].v, self.kin[iu].v);
        self.bnd.nearest_image(&mut dr, &mut dv, now);
        let k = scale(1.0 / norm2(dr).sqrt(), dr);
        let tc = self.tc;
        // The TC model switches dissipation off; a conservative scene has none to switch off.
        let tc_fired = tc > 0.0
            && !self.conservative
            && (now - self.t_last[iu] < tc || now - self.t_last[ju] < tc);
        let rule = if tc_fired { &self.tc_rule } else { &self.rule };
        // The impulse depends on the relative velocity only: compute it with the image of j,
        // apply it to both spheres as they are stored.
        let out = rule.impulse(k, scale(-1.0, dv), self.spin[iu], self.spin[ju]);
        let jv = out.impulse;
        self.kin[iu].v = add(self.kin[iu].v, jv);
        self.kin[ju].v = sub(self.kin[ju].v, jv);
        if rule.is_rough() {
            let dw = rule.spin_kick(k, jv);
            self.spin[iu] = add(self.spin[iu], dw);
            self.spin[ju] = add(self.spin[ju], dw);
        }
        for p in [iu, ju] {
            if !(norm2(self.kin[p].v).is_finite() && norm2(self.spin[p]).is_finite()) {
                return Err(EngineError::NonFinite { particle: p as u32 });
            }
            self.kin[p].stamp = self.kin[p].stamp.wrapping_add(1);
            self.t_last[p] = now;
        }
        let c = &mut self.counters;
        c.collisions += 1;
        c.tc_collisions += u64::from(tc_fired);
        c.sliding += u64::from(out.sliding);
        c.dissipated += out.energy_loss;
        if self.lay.pressure.is_some() {
            for (a, ra) in dr.iter().enumerate() {
                for (b, jb) in jv.iter().enumerate() {
                    c.virial[3 * a + b] += ra * jb;
                }
            }
        }
        self.repredict::<F>(i);
        self.repredict::<F>(j);
        Ok(())
    }

    /// Earliest collision of sphere i among the cells of `scan`, given now.
    #[inline(always)]
    fn scan_collisions<const F: u8>(&self, i: u32, scan: Scan, best: &mut (f64, u32, u32)) {
        let ki = self.kin[i as usize];
        let ri = ki.pos_at(self.now);
        self.scan_from::<F>(i, ri, ki.v, Cells::unpack(ki.cell), scan, best);
    }

    /// [`Engine::scan_collisions`] for sphere i at `ri` now, with velocity `vi`, in cell `c`
    /// (as the sphere holds them: for a sphere just brought to the present, which a crossing
    /// has, its stored position is `ri`).
    #[inline(always)]
    fn scan_from<const F: u8>(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        c: [usize; 3],
        scan: Scan,
        best: &mut (f64, u32, u32),
    ) {
        let now = self.now;
        if F == MOVING {
            // The runs of the co-moving plan of `scan` ([`Cells::comoving_plan`]).
            let mut spare = None;
            let plan = self
                .cells
                .comoving_plan_ref(c, scan, self.bnd.slide(now), &mut spare);
            self.walk_comoving(i, ri, vi, c, plan, matches!(scan, Scan::Full), best);
            return;
        }
        // The cells of a dilute gas are mostly empty, and a branch on whether a cell is would
        // be mispredicted about as often as not. The fast paths therefore gather the head of
        // every cell without a branch (a slot is written either way and kept only for a
        // sphere), and then try the heads two at a time, each pair of heads followed by the
        // further spheres of their cells (rarer: their links are read for the heads only,
        // not for every cell of the scan). Each walk keeps its own array of heads
        // (`walk_interior`, `walk_padded`, `walk_comoving`, ...): a shared helper taking the
        // array and its length by reference measured 3–9% slower. The walks are compiled for
        // 9 and 27 cells, so the array of heads is as long as the scan.
        if let Some(offsets) = self.cells.interior_offsets(c, scan) {
            let base = self.cells.index(c) as isize;
            match offsets {
                Offsets::Face(o) => self.walk_interior(i, ri, vi, base, o, best),
                Offsets::Full(o) => self.walk_interior(i, ri, vi, base, o, best),
                _ => unreachable!("interior offsets are whole faces or neighbourhoods"),
            }
        } else if let Some((base, offsets)) = self.cells.padded_offsets(c, scan, F == LAB) {
            self.walk_padded_any(i, ri, vi, base, offsets, best);
        } else if let Some((base, offsets, le)) =
            self.cells.sheared_row_offsets(c, scan).filter(|_| F == LAB)
        {
            // A row next to a sheared face: the rows on this side through the ghost layer,
            // the row across through the Lees–Edwards image (the epoch column: that row
            // alone).
            self.walk_padded_any(i, ri, vi, base, offsets, best);
            if le != 0 {
                self.walk_across(i, ri, vi, c, scan, le, best);
            }
        } else {
            self.cells
                .for_each_neighbour_general(c, scan, &self.bnd, now, |cell, shift, svx| {
                    self.scan_cell::<false>(i, ri, vi, cell, shift, svx, best);
                });
        }
    }

    /// The walk of a cell away from every face: `K` cells at fixed offsets from `base`, all
    /// seen as they are (see `scan_collisions` on the gathering of heads).
    #[inline(always)]
    fn walk_interior<const K: usize>(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        base: isize,
        offsets: &[isize; K],
        best: &mut (f64, u32, u32),
    ) {
        let full = K == 27;
        let mut heads = [NONE; K];
        let mut n = 0;
        for &o in offsets {
            let h = self.cells.head((base + o) as u32);
            heads[n] = h;
            n += usize::from(h != NONE);
        }
        self.try_listed::<false>(i, ri, vi, n, |k| (heads[k], NO_SHIFT, -0.0), full, best);
    }

    /// [`Engine::walk_padded`] compiled for each length of offsets.
    #[inline(always)]
    fn walk_padded_any(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        base: usize,
        offsets: Offsets<'_>,
        best: &mut (f64, u32, u32),
    ) {
        match offsets {
            Offsets::Face(o) => self.walk_padded(i, ri, vi, base, o, best),
            Offsets::Full(o) => self.walk_padded(i, ri, vi, base, o, best),
            Offsets::Full18(o) => self.walk_padded(i, ri, vi, base, o, best),
            Offsets::Face6(o) => self.walk_padded(i, ri, vi, base, o, best),
            Offsets::Empty => {}
        }
    }

    /// The walk of the row across a sheared face (`le = +1` from the top row, `−1` from the
    /// bottom one) for cells fixed in the box: the columns of [`Cells::sheared_window`] in the
    /// planes of `scan`, seen through the Lees–Edwards image (offset `δ`, velocity `γL`) and
    /// their periodic images in x and z, as in `Cells::for_each_neighbour_general`.
    #[allow(clippy::too_many_arguments)] // The hot loop's state, passed by value on purpose.
    #[inline(always)]
    fn walk_across(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        c: [usize; 3],
        scan: Scan,
        le: i8,
        best: &mut (f64, u32, u32),
    ) {
        let m = self.cells.m();
        let l = self.bnd.length();
        let full = matches!(scan, Scan::Full);
        let (x_lo, x_hi) = self
            .cells
            .sheared_window(c[0], self.bnd.slide(self.now), le, scan);
        let ny = if le > 0 { 0 } else { m - 1 };
        let q = f64::from(le);
        let (sx0, sy, svx) = (q * self.bnd.delta_eff(self.now), q * l, q * self.bnd.gl());
        let (dz_lo, dz_hi) = match scan {
            Scan::Face { dim: 2, dir } => (dir as isize, dir as isize),
            _ => (-1, 1),
        };
        // At most 3 planes × 4 columns; each head with its image in x and z.
        let mut heads = [(NONE, 0i8, 0i8); 12];
        let mut n = 0;
        for dz in dz_lo..=dz_hi {
            let (nz, qz) = self.cells.wrap(c[2] as isize + dz);
            let row = (nz as usize * m + ny) * m;
            for xx in x_lo..=x_hi {
                let (nx, qx) = self.cells.wrap(xx);
                let cell = (row + nx as usize) as u32;
                let h = self.cells.head(cell);
                heads[n] = (h, qx as i8, qz as i8);
                n += usize::from(h != NONE);
            }
        }
        self.try_listed::<false>(
            i,
            ri,
            vi,
            n,
            |k| {
                let (p, qx, qz) = heads[k];
                (p, [sx0 + f64::from(qx) * l, sy, f64::from(qz) * l], svx)
            },
            full,
            best,
        );
    }

    /// The walk of a cell at a periodic face: `K` cells of the padded grid around `base`, each
    /// a real cell seen through its image.
    #[inline(always)]
    fn walk_padded<const K: usize>(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        base: usize,
        offsets: &[isize; K],
        best: &mut (f64, u32, u32),
    ) {
        // The 27 cells of a full scan, or the 18 of one next to a sheared face.
        let full = K >= 18;
        let mut heads = [(NONE, 0u32); K];
        let mut n = 0;
        for &o in offsets {
            let pc = (base as isize + o) as usize;
            let (cell, _) = self.cells.padded_target(pc);
            let h = self.cells.head(cell);
            heads[n] = (h, pc as u32);
            n += usize::from(h != NONE);
        }
        self.try_listed::<false>(
            i,
            ri,
            vi,
            n,
            |k| {
                let (p, pc) = heads[k];
                (p, self.cells.padded_target(pc as usize).1, 0.0)
            },
            full,
            best,
        );
    }

    /// The walk of a co-moving plan from cell `c`: every run of columns in every plane, each
    /// row and plane seen through its image (the Lees–Edwards offset and velocity across the
    /// sheared face), the heads gathered without a branch and tried two at a time as in
    /// `scan_collisions`, each pair at its nearest x image.
    #[allow(clippy::too_many_arguments)] // The hot loop's state, passed by value on purpose.
    #[inline(always)]
    fn walk_comoving(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        c: [usize; 3],
        plan: &ComovingPlan,
        full: bool,
        best: &mut (f64, u32, u32),
    ) {
        let m = self.cells.m();
        if (1..m - 1).contains(&c[1]) && (1..m - 1).contains(&c[2]) {
            // Away from the y and z faces every row and plane is seen as it is.
            self.walk_runs::<false>(i, ri, vi, c, plan, full, best);
        } else {
            self.walk_runs::<true>(i, ri, vi, c, plan, full, best);
        }
    }

    /// [`Engine::walk_comoving`] with the images of the rows and planes (`IMAGES`), or, for a
    /// cell away from the y and z faces, without: no image then but the nearest x one of each
    /// pair, and no record of which run and plane each head came from.
    #[allow(clippy::too_many_arguments)] // The hot loop's state, passed by value on purpose.
    #[inline(always)]
    fn walk_runs<const IMAGES: bool>(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        c: [usize; 3],
        plan: &ComovingPlan,
        full: bool,
        best: &mut (f64, u32, u32),
    ) {
        let m = self.cells.m();
        let l = self.bnd.length();
        let (delta, gl) = (self.bnd.delta_eff(self.now), self.bnd.gl());
        // Per run: the row's first cell and its image (x, y, v_x); per plane: its first cell
        // and z image. A head carries its run and plane as `4 run + plane`.
        let mut rows = [(0usize, 0.0, 0.0, 0.0); MAX_RUNS];
        for (row, span) in rows.iter_mut().zip(&plan.rows[..plan.n_rows]) {
            *row = if IMAGES {
                let (ny, qy) = self.cells.step(c[1], span.dy);
                (ny * m, qy * delta, qy * l, qy * gl)
            } else {
                (
                    (c[1] as isize + isize::from(span.dy)) as usize * m,
                    0.0,
                    0.0,
                    0.0,
                )
            };
        }
        let (dz0, dz1) = plan.dz;
        let mut planes = [(0usize, 0.0); 3];
        for (plane, dz) in planes.iter_mut().zip(dz0..=dz1) {
            *plane = if IMAGES {
                let (nz, qz) = self.cells.step(c[2], dz);
                (nz * m * m, qz * l)
            } else {
                ((c[2] as isize + isize::from(dz)) as usize * m * m, 0.0)
            };
        }
        let n_planes = (dz1 - dz0 + 1) as usize;
        let image = |code: u8| {
            if IMAGES {
                let (_, sx, sy, svx) = rows[usize::from(code >> 2)];
                ([sx, sy, planes[usize::from(code & 3)].1], svx)
            } else {
                (NO_SHIFT, -0.0)
            }
        };
        // At most 3 rows × 3 planes × 4 columns (a full scan of cells of one diameter).
        let mut heads = [NONE; 36];
        let mut codes = [0u8; 36];
        let mut n = 0;
        for (r, span) in plan.rows[..plan.n_rows].iter().enumerate() {
            for (p, &(plane, _)) in planes[..n_planes].iter().enumerate() {
                let row = plane + rows[r].0;
                let code = (4 * r + p) as u8;
                for j in 0..usize::from(span.nx) {
                    let x = span.x0 as usize + j;
                    let x = if x >= m { x - m } else { x };
                    let cell = (row + x) as u32;
                    let h = self.cells.head(cell);
                    heads[n] = h;
                    if IMAGES {
                        codes[n] = code;
                    }
                    n += usize::from(h != NONE);
                }
            }
        }
        self.try_listed::<true>(
            i,
            ri,
            vi,
            n,
            |k| {
                let (shift, svx) = image(codes[k]);
                (heads[k], shift, svx)
            },
            full,
            best,
        );
    }

    /// Earliest collision of sphere i (at `ri` now, velocity `vi`) with the spheres of one
    /// cell, seen through the image `shift` (and `svx` added to their `v_x`); with `NEAREST_X`
    /// the x separation is taken to its nearest periodic image (co-moving cells).
    #[allow(clippy::too_many_arguments)] // The hot loop's state, passed by value on purpose.
    #[inline(always)]
    fn scan_cell<const NEAREST_X: bool>(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        cell: u32,
        shift: V3,
        svx: f64,
        best: &mut (f64, u32, u32),
    ) {
        let mut p = self.cells.head(cell);
        while p != NONE {
            self.try_pair::<NEAREST_X>(i, ri, vi, p, shift, svx, false, best);
            p = self.cells.next(p);
        }
    }

    /// [`Engine::try_pair`] for the `n` gathered heads `get(0..n)` (sphere, image shift,
    /// `v_x` shift) and the further spheres of their cells: the heads in that order, two at a
    /// time, each pair followed by the further spheres of its two cells, seen through the
    /// heads' images; `full` for a full scan (see [`Engine::try_pair2`]). The order is fixed
    /// by the cells' lists, and of equal times the first found stays.
    #[allow(clippy::too_many_arguments)] // The hot loop's state, passed by value on purpose.
    #[inline(always)]
    fn try_listed<const NEAREST_X: bool>(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        n: usize,
        get: impl Fn(usize) -> (u32, V3, f64),
        full: bool,
        best: &mut (f64, u32, u32),
    ) {
        // An odd last head is tried in both lanes, and the further spheres of its cell twice:
        // the same times twice, and of equal times the first found stays, so the result is
        // that of trying them once (without a branch on whether `n` is odd).
        let mut k = 0;
        while k < n {
            let b = (k + 1).min(n - 1);
            let (a, b) = (get(k), get(b));
            self.try_pair2::<NEAREST_X>(i, ri, vi, a, b, full, best);
            for (h, shift, svx) in [a, b] {
                let mut p = self.cells.next(h);
                while p != NONE {
                    self.try_pair::<NEAREST_X>(i, ri, vi, p, shift, svx, full, best);
                    p = self.cells.next(p);
                }
            }
            k += 2;
        }
    }

    /// [`Engine::try_pair`] for two spheres `(sphere, shift, v_x shift)`, first `a` then `b`,
    /// with their pair times computed together ([`pair_time_or_inf2`]).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // The hot loop's state, passed by value on purpose.
    fn try_pair2<const NEAREST_X: bool>(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        a: (u32, V3, f64),
        b: (u32, V3, f64),
        full: bool,
        best: &mut (f64, u32, u32),
    ) {
        let now = self.now;
        let (ka, kb) = (&self.kin[a.0 as usize], &self.kin[b.0 as usize]);
        let (ra, rb) = (ka.pos_at(now), kb.pos_at(now));
        let mut dr: [[f64; 2]; 3] =
            std::array::from_fn(|x| [ra[x] + a.1[x] - ri[x], rb[x] + b.1[x] - ri[x]]);
        if NEAREST_X {
            for d in &mut dr[0] {
                *d = self.bnd.nearest_x(*d);
            }
        }
        let dv = [
            [ka.v[0] + a.2 - vi[0], kb.v[0] + b.2 - vi[0]],
            [ka.v[1] - vi[1], kb.v[1] - vi[1]],
            [ka.v[2] - vi[2], kb.v[2] - vi[2]],
        ];
        // Neither pair touches (most do not): nothing to keep, since a time of ∞ never
        // replaces the earliest so far.
        let Some(tau) = pair_time_or_inf2(dr, dv) else {
            return;
        };
        // As in `try_pair`: a sphere never pairs with itself, and of equal times the first
        // found stays.
        for (t, (p, k)) in tau.into_iter().zip([(a.0, ka), (b.0, kb)]) {
            let t = if p == i { f64::INFINITY } else { now + t };
            keep_earliest(best, (t, p, k.stamp), full);
        }
    }

    /// Keeps in `best` the earlier of its collision and that of i with p (through the image
    /// `shift`, `svx`). Of two at the same time the first found stays, so a scan visits its
    /// cells and spheres in a fixed order. With `full` (a full scan) the earlier is kept with
    /// a select rather than a branch ([`keep_earliest`]).
    #[allow(clippy::too_many_arguments)] // The hot loop's state, passed by value on purpose.
    #[inline(always)]
    fn try_pair<const NEAREST_X: bool>(
        &self,
        i: u32,
        ri: V3,
        vi: V3,
        p: u32,
        shift: V3,
        svx: f64,
        full: bool,
        best: &mut (f64, u32, u32),
    ) {
        if p == i {
            return;
        }
        let now = self.now;
        let kp = &self.kin[p as usize];
        let rp = kp.pos_at(now);
        let mut dr = [
            rp[0] + shift[0] - ri[0],
            rp[1] + shift[1] - ri[1],
            rp[2] + shift[2] - ri[2],
        ];
        if NEAREST_X {
            dr[0] = self.bnd.nearest_x(dr[0]);
        }
        let dv = [kp.v[0] + svx - vi[0], kp.v[1] - vi[1], kp.v[2] - vi[2]];
        let t = now + pair_time_or_inf(dr, dv);
        keep_earliest(best, (t, p, kp.stamp), full);
    }

    /// Next cell crossing of sphere i: time, axis, direction. Written so that the signs of
    /// the velocity and the choice of axis compile to selects, not to branches on the data.
    #[inline(always)]
    fn crossing<const F: u8>(&self, i: u32) -> (f64, u8, i8) {
        let k = self.kin[i as usize];
        let c = Cells::unpack(k.cell);
        let mut best = (f64::INFINITY, 0u8, 0i8);
        for (a, &ca) in c.iter().enumerate() {
            let (tau, dir) = if a == 0 && F == MOVING {
                // In the frame of the row: the position from the column's lower edge (nearest
                // image) and the velocity relative to the row.
                let (lo, hi) = self.cells.bounds(ca);
                let s = self.bnd.row_offset(c[1], k.t);
                let xi = self.bnd.nearest_x(k.r[0] - s - lo);
                exit_time_or_inf(xi, k.v[0] - self.bnd.row_velocity(c[1]), 0.0, hi - lo)
            } else {
                // The edge ahead: the upper one when moving up, else the lower.
                let v = k.v[a];
                exit_time_to(k.r[a], v, self.cells.edge(ca + usize::from(v > 0.0)))
            };
            // `max(now)` as a select: the same value (now is never NaN, and a NaN time gives
            // now either way), without the code that `f64::max` needs for a NaN operand.
            let t = k.t + tau;
            let t = if t > self.now { t } else { self.now };
            let earlier = t < best.0;
            best.0 = if earlier { t } else { best.0 };
            best.1 = if earlier { a as u8 } else { best.1 };
            best.2 = if earlier { dir } else { best.2 };
        }
        best
    }

    /// Predicts every event of sphere i afresh and requeues it.
    fn repredict<const F: u8>(&mut self, i: u32) {
        let p = self.predict_full::<F>(i);
        self.ev[i as usize] = p;
        self.queue.update(i, p.key());
    }

    fn predict_full<const F: u8>(&self, i: u32) -> Predicted {
        let mut best = (f64::INFINITY, NONE, 0);
        self.scan_collisions::<F>(i, Scan::Full, &mut best);
        let (cross_t, cross_dim, cross_dir) = self.crossing::<F>(i);
        Predicted {
            coll_t: best.0,
            cross_t,
            partner: best.1,
            partner_stamp: best.2,
            cross_dim,
            cross_dir,
        }
    }

    /// Moves sphere i into the next cell along `dim` in direction `dir`. Out of line, as the
    /// compiler chose before the loop had variants: inlined, the loop ran no faster.
    #[inline(never)]
    fn cross<const F: u8>(&mut self, i: u32, dim: usize, dir: i8) {
        if F == MOVING {
            self.cross_comoving(i, dim, dir);
            return;
        }
        let now = self.now;
        let iu = i as usize;
        self.kin[iu].advance(now);
        let old = self.kin[iu].cell;
        let mut c = Cells::unpack(old);
        let m = self.cells.m() as isize;
        let nc = c[dim] as isize + dir as isize;
        let mut full = false;
        if nc < 0 || nc >= m {
            if dim == 1 && F == LAB {
                let Kin { r, v, .. } = &mut self.kin[iu];
                self.bnd.wrap_y(r, v, now, dir);
                c[1] = if dir > 0 { 0 } else { (m - 1) as usize };
                c[0] = self.cells.coord_of(r[0]);
                full = true;
                self.counters.le_crossings += 1;
            } else {
                self.kin[iu].r[dim] -= f64::from(dir) * self.bnd.length();
                c[dim] = nc.rem_euclid(m) as usize;
            }
        } else {
            c[dim] = nc as usize;
        }
        let old_idx = self.cells.index(Cells::unpack(old));
        self.cells.remove(i, old_idx);
        self.cells.insert(i, self.cells.index(c));
        self.kin[iu].cell = Cells::pack(c);
        self.counters.cell_crossings += 1;
        if full {
            self.repredict::<F>(i);
            return;
        }
        let mut p = self.ev[iu];
        let mut best = (p.coll_t, p.partner, p.partner_stamp);
        // The next crossing first: the new key is the earlier of it and the collision kept,
        // unless the scan finds an earlier one (rarer), so its place in the calendar can be
        // asked for before the scan.
        (p.cross_t, p.cross_dim, p.cross_dir) = self.crossing::<F>(i);
        self.queue.prefetch_key(p.key());
        let Kin { r, v, .. } = self.kin[iu];
        self.scan_from::<F>(i, r, v, c, Scan::Face { dim, dir }, &mut best);
        (p.coll_t, p.partner, p.partner_stamp) = best;
        self.ev[iu] = p;
        self.queue.update(i, p.key());
    }

    /// [`Engine::cross`] for co-moving cells. Along x and z the sphere moves to the next
    /// column or plane of its row; along y it enters the next row (across the sheared face
    /// alike), whose frame is slid by `D`: its column there follows from its position, and
    /// the columns it brings into view are those of the row beyond in reach of it, and the
    /// runs of the row left behind and of the new row that were not neighbours before.
    fn cross_comoving(&mut self, i: u32, dim: usize, dir: i8) {
        let now = self.now;
        let iu = i as usize;
        self.kin[iu].advance(now);
        let l = self.bnd.length();
        let m = self.cells.m();
        let old = Cells::unpack(self.kin[iu].cell);
        let mut c = old;
        let at_edge = |x: usize| if dir > 0 { x + 1 == m } else { x == 0 };
        let step = |x: usize| {
            if dir > 0 {
                if x + 1 == m {
                    0
                } else {
                    x + 1
                }
            } else if x == 0 {
                m - 1
            } else {
                x - 1
            }
        };
        let mut plan = None;
        match dim {
            0 => {
                c[0] = step(c[0]);
                // Keep the stored x in the box (the cells, not x, wrap here).
                let x = &mut self.kin[iu].r[0];
                if !(0.0..l).contains(x) {
                    *x = self.bnd.reduce(*x);
                }
            }
            2 => {
                if at_edge(c[2]) {
                    self.kin[iu].r[2] -= f64::from(dir) * l;
                }
                c[2] = step(c[2]);
            }
            _ => {
                if at_edge(c[1]) {
                    let Kin { r, v, .. } = &mut self.kin[iu];
                    self.bnd.wrap_y(r, v, now, dir);
                    self.counters.le_crossings += 1;
                }
                c[1] = step(c[1]);
                let x = self.kin[iu].r[0];
                c[0] = self
                    .cells
                    .coord_of(self.bnd.reduce(x - self.bnd.row_offset(c[1], now)));
                // The new column b lies within one of a − k (up) or a + k (down), for the old
                // column a and the slide k. Besides the row beyond, two rows change their
                // windows: the old row, now below (up) or above (down), is seen through the
                // columns in reach of b instead of a − 1 … a + 1, and the new row through
                // b − 1 … b + 1 instead of the columns in reach of a. Each adds at most a run
                // of columns on either side.
                let s = self.bnd.slide(now);
                let mi = m as isize;
                let (a, k, near) = (old[0] as isize, s.k as isize, s.near as isize);
                let centre = if dir > 0 { a - k } else { a + k };
                let b = [centre, centre - 1, centre + 1]
                    .into_iter()
                    .find(|&x| x.rem_euclid(mi) == c[0] as isize);
                plan = b.map(|b| {
                    let mut plan = self.cells.comoving_plan(c, Scan::Face { dim, dir }, s);
                    let (behind, reached) = if dir > 0 {
                        ((b + k - near, b + k + 1), (a - k - 1, a - k + near))
                    } else {
                        ((b - k - 1, b - k + near), (a + k - near, a + k + 1))
                    };
                    for (dy, from, seen) in
                        [(-dir, behind, (a - 1, a + 1)), (0, (b - 1, b + 1), reached)]
                    {
                        plan.push_run(dy, from.0, from.1.min(seen.0 - 1), mi);
                        plan.push_run(dy, from.0.max(seen.1 + 1), from.1, mi);
                    }
                    plan
                });
            }
        }
        self.cells.remove(i, self.cells.index(old));
        self.cells.insert(i, self.cells.index(c));
        self.kin[iu].cell = Cells::pack(c);
        self.counters.cell_crossings += 1;
        let mut p = self.ev[iu];
        let mut best = (p.coll_t, p.partner, p.partner_stamp);
        if dim != 1 {
            self.scan_collisions::<MOVING>(i, Scan::Face { dim, dir }, &mut best);
        } else if let Some(plan) = plan {
            let ki = self.kin[iu];
            self.walk_comoving(i, ki.pos_at(now), ki.v, c, &plan, false, &mut best);
        } else {
            // Rounding put the sphere outside the three expected columns: look everywhere.
            self.repredict::<MOVING>(i);
            return;
        }
        (p.coll_t, p.partner, p.partner_stamp) = best;
        (p.cross_t, p.cross_dim, p.cross_dir) = self.crossing::<MOVING>(i);
        self.ev[iu] = p;
        self.queue.update(i, p.key());
    }

    /// The time of the next epoch event, not before the present: a synchronisation point
    /// that falls within rounding of an epoch time rebases the clock to 0 with that epoch a
    /// few units in the last place behind it, and it runs now (otherwise the clock would
    /// step back, below 0).
    fn next_epoch_from_now(&self) -> f64 {
        let t = self.bnd.next_epoch_time();
        if t < self.now {
            self.now
        } else {
            t
        }
    }

    /// The Lees–Edwards offset passed a cell width (lab-frame cells: the top row gains a
    /// column of neighbours), or adjacent rows slid by another cell width (co-moving cells:
    /// every row gains a column of neighbours in the row above).
    fn epoch_event<const F: u8>(&mut self) {
        self.bnd.advance_epoch();
        self.next_epoch = self.next_epoch_from_now();
        if F == MOVING {
            self.cells.prepare_plans(self.bnd.slide(self.now).k);
        }
        self.counters.epochs += 1;
        let m = self.cells.m();
        let rows = if F == MOVING { 0..m } else { m - 1..m };
        for cz in 0..m {
            for cy in rows.clone() {
                for cx in 0..m {
                    self.epoch_scan::<F>(self.cells.index([cx, cy, cz]));
                }
            }
        }
    }

    /// The epoch scan of every sphere of one cell.
    fn epoch_scan<const F: u8>(&mut self, cell: u32) {
        let mut p = self.cells.head(cell);
        while p != NONE {
            let mut e = self.ev[p as usize];
            let mut best = (e.coll_t, e.partner, e.partner_stamp);
            self.scan_collisions::<F>(p, Scan::EpochColumn, &mut best);
            if best.0 < e.coll_t {
                (e.coll_t, e.partner, e.partner_stamp) = best;
                self.ev[p as usize] = e;
                self.queue.update(p, e.key());
            }
            p = self.cells.next(p);
        }
    }

    /// Kinetic energy in the frame of the imposed flow (translational + rotational) and the
    /// total peculiar momentum.
    pub(crate) fn energy_momentum(&self) -> (f64, V3) {
        let i_phys = self.scene.inertia / 4.0;
        let mut e = 0.0;
        let mut p = [0.0; 3];
        for (k, w) in self.kin.iter().zip(&self.spin) {
            let c = self.peculiar(k);
            e += 0.5 * norm2(c) + 0.5 * i_phys * norm2(*w);
            p = add(p, c);
        }
        (e, p)
    }

    /// At a synchronisation point: an error once the thermal motion of the spheres is within
    /// a factor [`FROZEN_SPEED_RATIO`] of the mean velocity that rounding leaves in a gas of
    /// zero total momentum (~10^−17 of the initial speeds). A gas that cools without shear
    /// gets there (its temperature falls exponentially in the collisions, ~10^−9 per 100
    /// collisions per particle at e = 0.8 with friction): from then on it moves as a rigid
    /// body, whose cell crossings outnumber its collisions ever more, and the run would not
    /// end.
    fn check_not_frozen(&self) -> Result<(), EngineError> {
        let n = self.kin.len() as f64;
        let (sum2, p) = self.kin.iter().fold((0.0, [0.0; 3]), |(s, p), k| {
            let c = self.peculiar(k);
            (s + norm2(c), add(p, c))
        });
        let drift2 = norm2(p) / (n * n);
        let thermal2 = (sum2 / n - drift2).max(0.0);
        if drift2 > 0.0 && thermal2 < FROZEN_SPEED_RATIO.powi(2) * drift2 {
            return Err(EngineError::Frozen {
                temperature: thermal2 / 3.0,
                drift: drift2.sqrt(),
                collisions_per_particle: self.collisions_per_particle(),
            });
        }
        Ok(())
    }

    /// Whether every target standard error of the scene is reached (never without targets),
    /// each with confidence ([`crate::stats::Estimate::surely_below`]: by an error from a
    /// confirmed blocking plateau, with room for its own scatter).
    fn targets_reached(&self) -> bool {
        if self.scene.targets.is_empty() || self.blocks.len() < 16 {
            return false;
        }
        // Only an error from a confirmed plateau: one from the coarsest level may read low
        // (short runs of a slowly decorrelating quantity), and stopping on it would keep it.
        self.scene.targets.iter().all(|(name, &target)| {
            crate::observables::Observable::from_name(name)
                .map(|o| self.estimate(o).surely_below(target))
                .unwrap_or(false)
        })
    }

    /// True when the run ended early because its target errors were reached.
    pub fn stopped_by_target(&self) -> bool {
        self.stopped_by_target
    }

    /// Brings every sphere to now, rebases the clock to zero and rebuilds cells and queue;
    /// returns the time the synchronisation interval that ends here took.
    fn sync(&mut self) -> f64 {
        let now = self.now;
        let comoving = self.bnd.comoving();
        for k in &mut self.kin {
            k.advance(now);
            k.t = 0.0;
            k.stamp = 0;
            if comoving {
                // Co-moving cells let x leave the box between events; the physics does not
                // care, the precision of long runs does.
                k.r[0] = self.bnd.reduce(k.r[0]);
            }
        }
        for t in &mut self.t_last {
            *t -= now;
        }
        self.next_sample -= now;
        self.last_sample_t -= now;
        self.bnd.rebase(now);
        self.elapsed += now;
        self.now = 0.0;
        // The sampling interval follows the mean free time of the last interval.
        let (t_prev, c_prev) = self.last_sync;
        let took = self.elapsed - t_prev;
        let dc = self.counters.collisions - c_prev;
        if dc > 0 {
            self.dt_sample = took * self.scene.n as f64 / (2.0 * dc as f64);
        }
        // A sample due further away than the whole interval just ended was planned from an
        // interval that no longer holds: the first, from the initial temperature, for a gas
        // that then heated by orders of magnitude (a very dilute one, whose collisions are
        // rare at T = 1, took no sample for ~10^3 collisions per particle at φ = 10^-4). It
        // is planned again from now. (A gas near its steady state, or one heating as the
        // paper's grids do, always has its next sample within the interval: no change there.)
        if self.next_sample > took {
            self.next_sample = self.dt_sample;
        }
        self.last_sync = (self.elapsed, self.counters.collisions);
        self.next_sync += SYNC_CPP * (self.scene.n as u64 / 2).max(1);
        self.counters.syncs += 1;
        self.choose_grid();
        self.rebuild();
        took
    }

    /// Refuses a synchronisation interval (50 N collisions) that took no time: pairs that
    /// collide again and again at one instant without separating, as in an inelastic
    /// collapse. (The count of events at one time, [`EngineError::Stuck`], starts again at
    /// each synchronisation point, so alone it never sees a collapse that spans them.)
    fn check_progress(&self, took: f64) -> Result<(), EngineError> {
        if took > 0.0 {
            return Ok(());
        }
        let hint = if self.scene.e == 0.0 {
            "at e = 0 a collision leaves its pair at rest against each other (to rounding), which \
             the TC model cannot undo: use e > 0"
                .to_string()
        } else if self.scene.tc == 0.0 {
            "set tc > 0 (the TC model)".to_string()
        } else {
            format!(
                "the TC model (tc = {}) did not prevent it: a longer tc may",
                self.scene.tc
            )
        };
        Err(EngineError::NoProgress {
            collisions_per_particle: SYNC_CPP as f64,
            time: self.time(),
            hint,
        })
    }

    /// At a synchronisation point, a small dilute sheared box (automatic grid, cells at least
    /// two diameters wide, fewer than [`COMOVING_FROM_CELLS`] cells of a quarter of the mean
    /// free path) takes the grid that its gas makes faster. Fixed cells cross in x at the rate
    /// `Σ|v_x|/w`, co-moving ones at `Σ|v_x − u_row|/w` (kinetic theory: the flux through the
    /// faces), y and z alike; with `R` the ratio of all crossings, fixed over co-moving, a
    /// co-moving event costs about 1.2 times a fixed one at these sizes, so the box takes
    /// co-moving cells from `R ≥ 1.25` and fixed ones again below 1.2. A cold, strongly
    /// sheared gas (small `e`, strong friction) has the larger `R`. The choice depends on the
    /// state alone, so a run and its resumption from any checkpoint choose alike.
    fn choose_grid(&mut self) {
        let m = self.cells.m();
        let eligible = self.frame == CellFrame::Auto
            && self.scene.shear != 0.0
            && m >= COMOVING_MIN_CELLS
            && self.cells.width() >= 2.0
            && !comoving_by_default(&self.scene, m);
        if !eligible {
            return;
        }
        let (mut fixed, mut moving) = (0.0, 0.0);
        for k in &self.kin {
            let cy = self.cells.coord_of(k.r[1]);
            let rest = k.v[1].abs() + k.v[2].abs();
            fixed += k.v[0].abs() + rest;
            moving += (k.v[0] - self.bnd.row_velocity(cy)).abs() + rest;
        }
        let ratio = fixed / moving;
        let comoving = if self.bnd.comoving() {
            ratio >= GRID_BACK_BELOW
        } else {
            ratio >= GRID_COMOVING_FROM
        };
        if comoving != self.bnd.comoving() {
            if !comoving {
                // Fixed cells hold x in the box; co-moving ones let it drift between syncs.
                for k in &mut self.kin {
                    k.r[0] = self.bnd.reduce(k.r[0]);
                }
            }
            self.bnd = self.bnd.with_grid(comoving, self.scene.shear);
            self.counters.grid_changes += 1;
        }
    }

    /// Rebuilds the cells from the positions and predicts every event afresh.
    pub(crate) fn rebuild(&mut self) {
        if self.bnd.comoving() {
            self.cells.prepare_plans(self.bnd.slide(self.now).k);
        }
        self.cells.clear();
        for i in 0..self.kin.len() {
            let mut c = self.cells.cell_of(self.kin[i].r);
            if self.bnd.comoving() {
                let x = self.kin[i].r[0] - self.bnd.row_shift(c[1], self.now);
                c[0] = self.cells.coord_of(self.bnd.reduce(x));
            }
            let idx = self.cells.index(c);
            self.kin[i].cell = Cells::pack(c);
            self.cells.insert(i as u32, idx);
        }
        for i in 0..self.kin.len() {
            self.ev[i] = match self.variant() {
                PLAIN => self.predict_full::<PLAIN>(i as u32),
                LAB => self.predict_full::<LAB>(i as u32),
                _ => self.predict_full::<MOVING>(i as u32),
            };
        }
        self.queue
            .build(self.ev.iter().map(Predicted::key), self.now);
        self.next_epoch = self.next_epoch_from_now();
        self.same_time = 0;
    }

    /// The state at this synchronisation point, from which [`Engine::restore`] continues
    /// exactly. Only valid when `advance` has just returned (or the engine was just built).
    pub fn snapshot(&self) -> Snapshot {
        assert!(
            self.now == 0.0,
            "snapshots are taken at synchronisation points only"
        );
        Snapshot::of(self)
    }

    /// Positions of every sphere now, in the box (for tests and diagnostics).
    pub fn positions(&self) -> Vec<V3> {
        let comoving = self.bnd.comoving();
        self.kin
            .iter()
            .map(|k| {
                let mut r = k.pos_at(self.now);
                if comoving {
                    // Co-moving cells do not wrap x at the box edge (see `cross_comoving`).
                    r[0] = self.bnd.reduce(r[0]);
                }
                r
            })
            .collect()
    }

    /// Velocities of every sphere.
    pub fn velocities(&self) -> Vec<V3> {
        self.kin.iter().map(|k| k.v).collect()
    }

    /// Spins of every sphere.
    pub fn spins(&self) -> Vec<V3> {
        self.spin.clone()
    }

    /// Box edge.
    pub fn box_length(&self) -> f64 {
        self.bnd.length()
    }

    /// The Lees–Edwards boundary (offset, profile).
    pub fn boundary(&self) -> &Boundary {
        &self.bnd
    }

    /// Current clock time since the last rebase (0 at synchronisation points).
    pub fn clock(&self) -> f64 {
        self.now
    }

    /// Bytes held by the engine state, event records, queue and cells (capacities).
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.kin.capacity() * size_of::<Kin>()
            + self.spin.capacity() * size_of::<V3>()
            + self.t_last.capacity() * size_of::<f64>()
            + self.ev.capacity() * size_of::<Predicted>()
            + self.queue.memory_bytes()
            + self.cells.memory_bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    impl Engine {
        /// The general walk alone (what the rows at the sheared faces took before their own
        /// walks), for comparison.
        fn scan_general(&self, i: u32, scan: Scan, best: &mut (f64, u32, u32)) {
            let ki = self.kin[i as usize];
            let ri = ki.pos_at(self.now);
            let c = Cells::unpack(ki.cell);
            self.cells.for_each_neighbour_general(
                c,
                scan,
                &self.bnd,
                self.now,
                |cell, shift, svx| {
                    self.scan_cell::<false>(i, ri, ki.v, cell, shift, svx, best);
                },
            );
        }
    }

    /// The steady state forgets the initial state: a gas started 900 times hotter than the
    /// scene's initial temperature, which cools onto the steady state, and one started at
    /// it, which heats onto it, give the same T, θ and Λ within their errors.
    #[test]
    fn the_steady_state_does_not_depend_on_the_initial_temperature() {
        let mut s = Scene::new(250, 0.01, 0.7, 0.0, f64::INFINITY);
        s.collisions = 1000.0;
        s.discard = 300.0;
        s.seed = 4;
        let run = |factor: f64| {
            let mut e = Engine::new(&s).unwrap();
            // The velocities about the imposed flow and the spins scaled at t = 0.
            for i in 0..e.kin.len() {
                let c = e.peculiar(&e.kin[i]);
                let u = e.kin[i].v[0] - c[0];
                e.kin[i].v = [u + factor * c[0], factor * c[1], factor * c[2]];
                e.spin[i] = scale(factor, e.spin[i]);
            }
            e.rebuild();
            let t0 = e.sample(false)[e.lay.t];
            e.run().unwrap();
            (t0, e.report())
        };
        let (cold_t0, cold) = run(1.0);
        let (hot_t0, hot) = run(30.0);
        let steady_t = cold.stats.iter().find(|(n, _)| n == "T").unwrap().1.mean;
        // One starts below the steady temperature, the other above it.
        assert!(
            cold_t0 < 0.5 * steady_t && hot_t0 > 2.0 * steady_t,
            "{cold_t0} {hot_t0} {steady_t}"
        );
        for name in ["T", "theta", "lambda"] {
            let pick = |r: &crate::Report| r.stats.iter().find(|(n, _)| n == name).unwrap().1;
            let (a, b) = (pick(&cold), pick(&hot));
            let sigma = (a.stderr.powi(2) + b.stderr.powi(2)).sqrt();
            assert!(
                (a.mean - b.mean).abs() < 4.0 * sigma,
                "{name}: {} ± {} from T0 = {cold_t0}, {} ± {} from T0 = {hot_t0}",
                a.mean,
                a.stderr,
                b.mean,
                b.stderr
            );
        }
    }

    /// A conservative perfectly rough gas (`e = 1`, `β = 1`) started with no spin at all
    /// (`θ0 = 0`, `T0 = 1`) relaxes to its equilibrium, Maxwell–Boltzmann's: equipartition
    /// (`θ/(θ+T) = 1/2`, with `T + θ = T0` by the conservation of energy), Gaussian velocities and
    /// spins (kurtosis 3), and spin directions uncorrelated with the velocities
    /// (`Λ = 1/3`, Eq. 16): none of them holds at the start, where every `Ω_i = 0`.
    #[test]
    fn a_rough_gas_started_without_spin_reaches_equipartition_and_uncorrelated_spins() {
        let mut s = Scene::new(1000, 0.01, 1.0, 1.0, f64::INFINITY);
        s.shear = 0.0;
        s.collisions = 600.0;
        s.discard = 100.0;
        s.seed = 9;
        s.observables = crate::observables::ObservableSet::parse_list(
            "T,theta,ratio,lambda,kurtosis.Cx,kurtosis.Omx,kurtosis.Omz",
        )
        .unwrap();
        let mut e = Engine::new(&s).unwrap();
        e.spin.iter_mut().for_each(|w| *w = [0.0; 3]);
        e.rebuild();
        let start = e.sample(false);
        assert_eq!(start[e.lay.theta], 0.0);
        e.run().unwrap();
        let r = e.report();
        assert!(r.steady, "{:?}", r.steady_reason);
        let stat = |name: &str| r.stats.iter().find(|(n, _)| n == name).unwrap().1;
        let (t, theta) = (stat("T").mean, stat("theta").mean);
        // Up to the energy of the mean spin, which Ω leaves out (Eq. 14), about θ/N.
        let t0 = start[e.lay.t];
        assert!(
            (t + theta - t0).abs() < 4.0 * theta / 1000.0,
            "energy: {t} + {theta} vs {t0}"
        );
        for (name, want) in [
            ("ratio", 0.5),
            ("lambda", 1.0 / 3.0),
            ("kurtosis.Cx", 3.0),
            ("kurtosis.Omx", 3.0),
            ("kurtosis.Omz", 3.0),
        ] {
            let est = stat(name);
            assert!(
                (est.mean - want).abs() < 4.0 * est.stderr,
                "{name}: {} ± {} against {want}",
                est.mean,
                est.stderr
            );
        }
    }

    /// Eqs. 14 and 16 on a state made by hand: every peculiar velocity along x, the spins about
    /// their mean at angles `a_i` from it in the x–y plane, and a mean spin on top that the
    /// estimators must take away. Then `T = ⟨C²⟩/3`, `θ = (𝓘/12)⟨Ω²⟩` and
    /// `Λ = ⟨cos² a_i⟩` exactly, whatever the mean spin; a pairing of one sphere's velocity
    /// with another's spin, or Ω taken without the mean removed, gives other values.
    #[test]
    fn temperatures_and_lambda_of_a_state_made_by_hand() {
        let mut s = Scene::new(200, 0.01, 0.9, 0.0, f64::INFINITY);
        s.shear = 0.0;
        let mut e = Engine::new(&s).unwrap();
        let n = e.kin.len();
        let mean_spin = [0.7, -1.3, 2.1];
        let mut lambda = 0.0;
        for i in 0..n {
            // Pairs at a and a + π: the Ω_i sum to zero.
            let a = 0.05 * (i / 2) as f64
                + if i % 2 == 1 {
                    std::f64::consts::PI
                } else {
                    0.0
                };
            let speed = 1.0 + 0.01 * i as f64;
            let spin = 2.0 + 0.003 * (i / 2) as f64;
            e.kin[i].v = [if i % 3 == 0 { -speed } else { speed }, 0.0, 0.0];
            e.spin[i] = add(mean_spin, [spin * a.cos(), spin * a.sin(), 0.0]);
            lambda += a.cos().powi(2);
        }
        let c2: f64 = e.kin.iter().map(|k| k.v[0] * k.v[0]).sum();
        let w2: f64 = e.spin.iter().map(|w| norm2(sub(*w, mean_spin))).sum();
        let got = e.sample(false);
        let nf = n as f64;
        assert!((got[e.lay.t] - c2 / (3.0 * nf)).abs() < 1e-12);
        assert!((got[e.lay.theta] - s.inertia / 12.0 * w2 / nf).abs() < 1e-12);
        assert!((got[e.lay.lambda] - lambda / nf).abs() < 1e-12);
        // Not the value of uncorrelated directions: the test can tell.
        assert!((lambda / nf - 1.0 / 3.0).abs() > 0.1, "{}", lambda / nf);
    }

    /// The automatic cell width: a quarter of the mean free path at φ = 0.01 (to the bit:
    /// the paper's runs keep their grid), the mean occupancy of those cells below it, the
    /// diameter above.
    #[test]
    fn automatic_cells_hold_at_most_the_occupancy_of_the_tuned_density() {
        let occupancy = |phi: f64| 6.0 * phi / std::f64::consts::PI * auto_cell_size(phi).powi(3);
        assert_eq!(auto_cell_size(0.01), 0.25 * enskog_mean_free_path(0.01));
        let tuned = occupancy(0.01);
        assert!((0.44..0.46).contains(&tuned), "{tuned}");
        for phi in [1e-4, 0.001, 0.003, 0.009] {
            // A quarter of the mean free path would hold 5 spheres at φ = 0.003, 48 at 0.001.
            assert!(0.25 * enskog_mean_free_path(phi) > auto_cell_size(phi));
            let o = occupancy(phi);
            assert!((o - tuned).abs() < 1e-12, "phi {phi}: {o} spheres per cell");
        }
        for phi in [0.011, 0.02] {
            assert_eq!(auto_cell_size(phi), 0.25 * enskog_mean_free_path(phi));
            assert!(occupancy(phi) < tuned);
        }
        for phi in [0.03, 0.1, 0.3, 0.5] {
            assert_eq!(auto_cell_size(phi), 1.0);
        }
    }

    /// The default grid under shear: at φ = 0.01 co-moving from 28 cells per side, as
    /// tuned; below, only once the box spans as many mean free paths.
    #[test]
    fn comoving_cells_by_default_follow_the_box_in_mean_free_paths() {
        let cells = |s: &Scene| (s.box_length() / auto_cell_size(s.phi)).floor() as usize;
        for n in (8000..60_000).step_by(1000) {
            let s = Scene::new(n, 0.01, 0.9, 0.0, 0.1);
            let m = cells(&s);
            assert_eq!(
                comoving_by_default(&s, m),
                m >= COMOVING_FROM_CELLS,
                "n {n}"
            );
        }
        // φ = 0.001: 52 cells per side of 6.2 d at N = 64 000, but 2.7 mean free paths.
        let s = Scene::new(64_000, 0.001, 0.9, 0.0, 0.1);
        assert!(cells(&s) >= COMOVING_FROM_CELLS && !comoving_by_default(&s, cells(&s)));
        let s = Scene::new(3_000_000, 0.001, 0.9, 0.0, 0.1);
        assert!(comoving_by_default(&s, cells(&s)));
    }

    /// The look-ahead only hints: each of its depths, on each variant of the loop, runs the
    /// same trajectory bit for bit (positions, velocities, clocks, counters).
    #[test]
    fn look_ahead_changes_no_result() {
        for (phi, shear, frame) in [
            (0.01, 0.0, CellFrame::Lab),
            (0.3, 0.0, CellFrame::Lab),
            (0.01, 1.0, CellFrame::Lab),
            (0.01, 1.0, CellFrame::Comoving),
        ] {
            let n = 3000;
            let mut s = crate::params::Scene::new(n, phi, 0.9, 0.0, 0.1);
            s.shear = shear;
            s.collisions = 100.0;
            s.discard = 10.0;
            let runs: Vec<_> = (0..3u8)
                .map(|look| {
                    let mut e = Engine::new_with_frame(&s, frame).unwrap();
                    e.look = look;
                    e.advance_to(4 * n as u64).unwrap();
                    let bits: Vec<u64> = e
                        .kin
                        .iter()
                        .flat_map(|k| k.r.into_iter().chain(k.v).chain([k.t]))
                        .map(f64::to_bits)
                        .collect();
                    (bits, e.counters.events, e.counters.stale, e.variant())
                })
                .collect();
            assert!(runs[0].1 > 4 * n as u64, "phi {phi}: too few events");
            for (look, run) in runs.iter().enumerate().skip(1) {
                assert!(
                    run == &runs[0],
                    "phi {phi} shear {shear} {frame:?}: depth {look}"
                );
            }
        }
    }

    /// A synchronisation point that falls just before an epoch time rebases the clock to 0
    /// with that epoch a few units in the last place behind it (a negative time): the next
    /// epoch then runs at 0, and the clock never steps back below it (the calendar takes no
    /// key below 0). Searched over boxes, grids and shear rates until such a state shows.
    #[test]
    fn an_epoch_just_behind_a_rebased_clock_runs_now() {
        use rand::{Rng, SeedableRng};
        let mut s = crate::params::Scene::new(60, 0.05, 0.9, 0.0, 0.1);
        s.collisions = 10.0;
        s.discard = 1.0;
        let mut e = Engine::new(&s).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut behind = 0;
        for _ in 0..2000 {
            let (m, l, gamma) = (
                rng.gen_range(3..30usize),
                rng.gen_range(3.0..100.0),
                rng.gen_range(0.01..2.0),
            );
            let mut b = if rng.gen_bool(0.5) {
                Boundary::new_comoving(l, gamma, m.max(7))
            } else {
                Boundary::new(l, gamma, m)
            };
            let target: f64 = rng.gen_range(1.0..2000.0);
            while b.next_epoch_time() <= target {
                b.advance_epoch();
            }
            // The last time before the epoch, as the clock at a sync there.
            b.rebase(f64::from_bits(b.next_epoch_time().to_bits() - 1));
            e.bnd = b;
            e.now = 0.0;
            let t = e.next_epoch_from_now();
            assert!(t >= 0.0, "next epoch at {t}");
            behind += usize::from(e.bnd.next_epoch_time() < 0.0);
        }
        assert!(
            behind > 10,
            "no state with the epoch behind the clock: {behind}"
        );
    }

    /// The fast walks (interior offsets, the ghost layer at periodic faces, and at the rows
    /// next to the sheared faces the ghost-layer offsets on one side and the Lees–Edwards row
    /// across, which also serves the epoch column) find, for every sphere and every scan, the
    /// same earliest collision as the general walk, which visits each cell's list in order:
    /// with shear, as its offset passes several cell widths, and without. Dense cells of one
    /// diameter put several spheres in a cell, so the further spheres of the cells are tried
    /// too.
    #[test]
    fn fast_walks_find_what_the_general_walk_finds() {
        let faces = [-1i8, 1]
            .into_iter()
            .flat_map(|dir| (0..3).map(move |dim| Scan::Face { dim, dir }));
        let scans: Vec<Scan> = [Scan::Full, Scan::EpochColumn]
            .into_iter()
            .chain(faces)
            .collect();
        let cases = [
            (400, 0.05, None, 1.0),
            (300, 0.2, Some(1.0), 1.0),
            (60, 0.01, None, 1.0),
            (400, 0.05, None, 0.0),
            (500, 0.3, Some(1.0), 0.0),
        ];
        for (n, phi, cell_size, shear) in cases {
            let mut s = crate::params::Scene::new(n, phi, 0.9, 0.0, 0.1);
            s.cell_size = cell_size;
            s.shear = shear;
            s.collisions = 100.0;
            s.discard = 10.0;
            let mut e = Engine::new_with_frame(&s, CellFrame::Lab).unwrap();
            assert_eq!(e.variant(), if shear > 0.0 { LAB } else { PLAIN });
            let m = e.cells.m();
            let (mut checked, mut found, mut at_sheared_rows) = (0, 0, 0);
            let mut ks = std::collections::BTreeSet::new();
            for _ in 0..6 {
                let next = e.collisions() + n as u64;
                e.advance_to(next).unwrap();
                ks.insert(e.bnd.k());
                for i in 0..n as u32 {
                    let c = Cells::unpack(e.kin[i as usize].cell);
                    for &scan in &scans {
                        let mut fast = (f64::INFINITY, NONE, 0);
                        if shear > 0.0 {
                            e.scan_collisions::<LAB>(i, scan, &mut fast);
                        } else {
                            e.scan_collisions::<PLAIN>(i, scan, &mut fast);
                        }
                        let mut general = (f64::INFINITY, NONE, 0);
                        e.scan_general(i, scan, &mut general);
                        assert_eq!(fast, general, "n {n} sphere {i} cell {c:?} {scan:?}");
                        checked += 1;
                        found += usize::from(fast.0.is_finite());
                        at_sheared_rows += usize::from(c[1] == 0 || c[1] + 1 == m);
                    }
                }
            }
            assert!(
                checked > 2000 && found > 200 && at_sheared_rows > 200,
                "{checked} scans, {found} collisions, {at_sheared_rows} at the sheared rows"
            );
            if shear > 0.0 {
                assert!(ks.len() > 1, "the window shift never changed: {ks:?}");
            }
        }
    }
}
