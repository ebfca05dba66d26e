//! Fixtures of the `sweep` binary tests: a fresh directory per test, the binary run in it,
//! whole-output comparison with a readable diff, and direct looks into the store.

#![allow(dead_code, reason = "each test binary uses a different subset")]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use granular_store::{JobRow, Scalar, Store};

/// A fresh, empty directory for one test, under cargo's per-target test tmpdir; kept after
/// the test for inspection, emptied when the test runs again.
pub struct Dir {
    root: PathBuf,
}

impl Dir {
    pub fn new(name: &str) -> Dir {
        let root = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join("sweep-cli")
            .join(name);
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).expect("create the test directory");
        Dir { root }
    }

    pub fn path(&self) -> &Path {
        &self.root
    }

    /// A file in the directory.
    pub fn file(&self, name: &str) -> PathBuf {
        self.root.join(name)
    }

    /// Writes a file in the directory.
    pub fn write(&self, name: &str, text: &str) {
        std::fs::write(self.file(name), text).expect("write a test file");
    }

    /// `sweep ARGS` in this directory, not yet run.
    pub fn command(&self, args: &[&str]) -> Command {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_sweep"));
        cmd.args(args).current_dir(&self.root).stdin(Stdio::null());
        cmd
    }

    /// Runs `sweep ARGS` to its end.
    pub fn sweep(&self, args: &[&str]) -> Run {
        let out = self.command(args).output().expect("run sweep");
        Run::from(out, args)
    }

    /// Runs `sweep ARGS` and requires exit status 0.
    pub fn ok(&self, args: &[&str]) -> Run {
        let run = self.sweep(args);
        assert_eq!(run.code, Some(0), "sweep {args:?} failed:\n{run}");
        run
    }

    /// Starts `sweep ARGS` with stdout and stderr captured.
    pub fn spawn(&self, args: &[&str]) -> Child {
        self.command(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start sweep")
    }

    /// The store of this directory (`sweep.db`).
    pub fn store(&self) -> Store {
        Store::open(self.file("sweep.db")).expect("open the test store")
    }

    /// A raw SQLite connection to the store, for tampering.
    pub fn raw(&self) -> rusqlite::Connection {
        rusqlite::Connection::open(self.file("sweep.db")).expect("open the test store raw")
    }
}

/// A finished run of the binary.
pub struct Run {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
    args: String,
}

impl Run {
    pub fn from(out: Output, args: &[&str]) -> Run {
        Run {
            code: out.status.code(),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
            args: args.join(" "),
        }
    }
}

impl std::fmt::Display for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "$ sweep {}\nexit: {:?}\n--- stdout\n{}--- stderr\n{}---",
            self.args, self.code, self.stdout, self.stderr
        )
    }
}

/// Asserts that two texts are equal, printing a line diff if not (after ripgrep's `eqnice!`).
#[track_caller]
pub fn assert_text(expected: &str, got: &str) {
    if expected == got {
        return;
    }
    let (e, g): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), got.lines().collect());
    let mut diff = String::new();
    for i in 0..e.len().max(g.len()) {
        match (e.get(i), g.get(i)) {
            (Some(a), Some(b)) if a == b => diff.push_str(&format!("  {a}\n")),
            (a, b) => {
                if let Some(a) = a {
                    diff.push_str(&format!("- {a}\n"));
                }
                if let Some(b) = b {
                    diff.push_str(&format!("+ {b}\n"));
                }
            }
        }
    }
    panic!("texts differ (- expected, + got):\n{diff}");
}

/// Polls `f` every 5 ms until it is true, failing after `timeout`.
#[track_caller]
pub fn wait_for(what: &str, timeout: Duration, mut f: impl FnMut() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Sends a signal (`INT` for Ctrl-C, `TERM`) to a child.
#[cfg(unix)]
pub fn signal(child: &Child, name: &str) {
    let status = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .expect("run kill");
    assert!(status.success(), "kill -{name} failed");
}

/// Waits for a child and collects its output.
pub fn finish(child: Child, args: &[&str]) -> Run {
    Run::from(child.wait_with_output().expect("wait for sweep"), args)
}

/// Every scalar of every done job, by job hash then name: (mean, stderr, blocks) as bits,
/// so NaNs compare equal and nothing is rounded.
pub fn results(store: &Store) -> BTreeMap<String, BTreeMap<String, (u64, u64, u32)>> {
    let jobs: BTreeMap<_, _> = store
        .jobs(None)
        .unwrap()
        .into_iter()
        .map(|j| (j.id, j.hash))
        .collect();
    let mut out: BTreeMap<String, BTreeMap<String, (u64, u64, u32)>> = BTreeMap::new();
    for row in store.scalars(None).unwrap() {
        let s: Scalar = row.scalar;
        out.entry(jobs[&row.job].clone())
            .or_default()
            .insert(s.name, (s.mean.to_bits(), s.stderr.to_bits(), s.blocks));
    }
    out
}

/// One job's series rows: (name, idx) → (mean, stderr) as bits.
pub type Series = BTreeMap<(String, u32), (u64, u64)>;

/// Every series row of every job, by hash.
pub fn series(store: &Store) -> BTreeMap<String, Series> {
    let mut out = BTreeMap::new();
    for job in store.jobs(None).unwrap() {
        let rows = store
            .series(job.id)
            .unwrap()
            .into_iter()
            .map(|p| ((p.name, p.idx), (p.mean.to_bits(), p.stderr.to_bits())))
            .collect();
        out.insert(job.hash, rows);
    }
    out
}

/// The jobs of the store, by id.
pub fn jobs(store: &Store) -> Vec<JobRow> {
    store.jobs(None).unwrap()
}

/// A grid file of `jobs` small jobs (`mus` × `replicas`) of `n` spheres and `cpp` collisions
/// per particle.
pub fn grid(name: &str, n: usize, cpp: u32, mus: &str, replicas: u32) -> String {
    format!(
        r#"{{"version": 1, "name": "{name}",
  "base": {{"n": {n}, "phi": 0.01, "e": 0.9, "beta0": 0, "collisions": {cpp}, "discard": {}}},
  "grid": {{"mu": [{mus}]}},
  "replicas": {replicas}, "seed": 3, "observables": ["T", "lambda"]}}
"#,
        cpp / 4
    )
}
