//! Store files that `sweep` cannot use, through the real binary: an empty file or an SQLite
//! database without tables where a store must exist, a damaged store (our application id,
//! version 0, tables present), a read-only store (for the commands that write) and a store
//! with a corrupt page. Each gives one line naming the file, exit status 2, and leaves the file
//! byte for byte as it was.

mod util;

use std::path::Path;
use std::process::Command;

use util::{grid, Dir, Run};

/// The commands that read a store or expect one to exist.
const EXISTING: &[&[&str]] = &[
    &["status"],
    &["query", "lambda", "--by", "mu"],
    &["export"],
    &["plot", "lambda", "--by", "mu", "-o", "fig.svg"],
    &["run", "--workers", "1"],
];

/// A directory with a grid file `g.json` of two tiny jobs.
fn dir_with_grid(name: &str) -> Dir {
    let dir = Dir::new(name);
    dir.write("g.json", &grid("g", 100, 400, "0.1, 1", 1));
    dir
}

/// A directory with a planned store `sweep.db`, its WAL folded into the file.
fn planned(name: &str) -> Dir {
    let dir = dir_with_grid(name);
    dir.ok(&["plan", "g.json"]);
    assert!(!dir.file("sweep.db-wal").exists(), "plan left a WAL behind");
    dir
}

fn bytes(dir: &Dir) -> Vec<u8> {
    std::fs::read(dir.file("sweep.db")).expect("read the store file")
}

/// Exit status 2, one line on stderr that names the file and says `what`.
#[track_caller]
fn assert_refused(run: &Run, what: &str) {
    assert_eq!(run.code, Some(2), "{run}");
    assert_eq!(run.stderr.lines().count(), 1, "{run}");
    assert!(run.stderr.ends_with('\n'), "{run}");
    assert!(run.stderr.starts_with("error: sweep.db: "), "{run}");
    assert!(run.stderr.contains(what), "wanted {what:?}:\n{run}");
}

/// Runs every command of `commands` and requires each to refuse the store, leaving its bytes
/// and the rest of the directory as they were.
#[track_caller]
fn assert_all_refused(dir: &Dir, commands: &[&[&str]], what: &str) {
    let before = bytes(dir);
    for args in commands {
        let run = dir.sweep(args);
        assert_refused(&run, what);
        assert!(
            bytes(dir) == before,
            "sweep {args:?} changed the store file"
        );
    }
    assert!(!dir.file("fig.svg").exists(), "a figure was drawn");
}

#[test]
fn an_empty_file_is_not_turned_into_a_store() {
    let dir = dir_with_grid("store-files-empty");
    dir.write("sweep.db", "");
    assert_all_refused(&dir, EXISTING, "not a sweep store (empty file)");
    let run = dir.sweep(&["status"]);
    assert_eq!(
        run.stderr,
        "error: sweep.db: not a sweep store (empty file); plan a sweep first \
         (sweep plan GRID.json --db sweep.db)\n"
    );
    assert!(bytes(&dir).is_empty());
    // Planning is what makes a store, an empty file included.
    dir.ok(&["plan", "g.json"]);
    dir.ok(&["status"]);
}

#[test]
fn an_sqlite_file_without_tables_is_not_turned_into_a_store() {
    let dir = dir_with_grid("store-files-no-tables");
    let raw = dir.raw();
    raw.execute_batch("CREATE TABLE t (x INTEGER); DROP TABLE t;")
        .unwrap();
    drop(raw);
    assert!(!bytes(&dir).is_empty());
    assert_all_refused(
        &dir,
        EXISTING,
        "not a sweep store (an SQLite database without tables); plan a sweep first",
    );
}

#[test]
fn a_store_with_version_0_and_tables_is_refused_as_damaged_in_one_line() {
    let dir = planned("store-files-version-0");
    let raw = dir.raw();
    raw.pragma_update(None, "user_version", 0).unwrap();
    drop(raw);
    assert!(!dir.file("sweep.db-wal").exists());
    let mut commands = EXISTING.to_vec();
    commands.push(&["plan", "g.json"]);
    assert_all_refused(&dir, &commands, "damaged sweep store: user_version 0 but ");
    let run = dir.sweep(&["status"]);
    assert!(!run.stderr.contains("CREATE TABLE"), "{run}");
}

/// Makes a file read-only for this process until dropped: `chmod a-w`, or `chattr +i` when
/// that does not stop this process (root). `None` when neither does.
struct ReadOnly<'a>(&'a Path, bool);

impl<'a> ReadOnly<'a> {
    fn new(path: &'a Path) -> Option<ReadOnly<'a>> {
        let writable = || std::fs::OpenOptions::new().write(true).open(path).is_ok();
        let mut perms = std::fs::metadata(path).unwrap().permissions();
        perms.set_readonly(true);
        std::fs::set_permissions(path, perms).unwrap();
        let mut guard = ReadOnly(path, false);
        if writable() {
            guard.1 = Command::new("chattr")
                .arg("+i")
                .arg(path)
                .status()
                .is_ok_and(|s| s.success());
            if writable() {
                return None;
            }
        }
        Some(guard)
    }
}

impl Drop for ReadOnly<'_> {
    fn drop(&mut self) {
        if self.1 {
            let _ = Command::new("chattr").arg("-i").arg(self.0).status();
        }
        if let Ok(meta) = std::fs::metadata(self.0) {
            let mut perms = meta.permissions();
            #[allow(
                clippy::permissions_set_readonly_false,
                reason = "undoing set_readonly"
            )]
            perms.set_readonly(false);
            let _ = std::fs::set_permissions(self.0, perms);
        }
    }
}

#[test]
fn a_read_only_store_is_refused_with_its_name() {
    let dir = planned("store-files-read-only");
    let before = bytes(&dir);
    let path = dir.file("sweep.db");
    let Some(guard) = ReadOnly::new(&path) else {
        eprintln!("skipped: cannot make {} read-only here", path.display());
        return;
    };
    let run = dir.sweep(&["run", "--workers", "1"]);
    assert_refused(&run, "store is read-only");
    // It can still be read.
    let status = dir.sweep(&["status"]);
    assert_eq!(status.code, Some(0), "{status}");
    drop(guard);
    assert!(bytes(&dir) == before, "the store file changed");
    assert_eq!(
        dir.store().status().unwrap().counts.pending,
        2,
        "nothing ran"
    );
}

#[test]
fn a_store_with_a_corrupt_page_is_refused_with_its_name() {
    let dir = planned("store-files-corrupt");
    let (root, page_size) = page_of(&dir, "jobs");
    let mut file = bytes(&dir);
    let start = (root - 1) * page_size;
    file[start..start + page_size].fill(0xff);
    std::fs::write(dir.file("sweep.db"), &file).unwrap();
    // Every command checks the pages first: a query would otherwise read "0 done jobs".
    let mut commands = EXISTING.to_vec();
    commands.push(&["plan", "g.json"]);
    assert_all_refused(&dir, &commands, "damaged sweep store: ");
}

/// The page of a table or index `name` of the store in `dir`: its number and size.
fn page_of(dir: &Dir, name: &str) -> (usize, usize) {
    let raw = dir.raw();
    let page_size: usize = raw
        .pragma_query_value(None, "page_size", |r| r.get(0))
        .unwrap();
    let root: usize = raw
        .query_row(
            "SELECT rootpage FROM sqlite_master WHERE name = ?1",
            [name],
            |r| r.get(0),
        )
        .unwrap();
    (root, page_size)
}

/// An index that lost track of its table, every page sound: the index of the jobs' hashes
/// (their identity) taken, page for page, from a store of two other jobs, so that it names
/// hashes the table does not hold and none of those it does. Read, the store would answer as
/// usual; planned again, it would take a job it holds for a new one and store the scene twice
/// under one identity. Every command refuses it, plan included.
#[test]
fn a_store_whose_index_disagrees_with_its_table_is_refused() {
    let dir = planned("store-files-index");
    let other = Dir::new("store-files-index-other");
    other.write("g.json", &grid("g", 100, 400, "0.2, 2", 1));
    other.ok(&["plan", "g.json"]);
    let index = "sqlite_autoindex_jobs_1";
    let (root, size) = page_of(&dir, index);
    assert_eq!(page_of(&other, index), (root, size), "the same layout");
    let start = (root - 1) * size;
    let mut file = bytes(&dir);
    let theirs = bytes(&other);
    assert_ne!(file[start..start + size], theirs[start..start + size]);
    file[start..start + size].copy_from_slice(&theirs[start..start + size]);
    std::fs::write(dir.file("sweep.db"), &file).unwrap();
    // Every page is sound: only the index's rows are wrong.
    let quick: String = dir
        .raw()
        .query_row("PRAGMA quick_check", [], |r| r.get(0))
        .unwrap();
    assert_eq!(quick, "ok");
    let mut commands = EXISTING.to_vec();
    commands.push(&["plan", "g.json"]);
    assert_all_refused(&dir, &commands, &format!("missing from index {index}"));
}

/// A membership of a sweep that names a job the store does not hold (written with the
/// references unchecked): refused by every command, naming the tables.
#[test]
fn a_store_with_a_reference_to_a_missing_job_is_refused() {
    let dir = planned("store-files-reference");
    let raw = dir.raw();
    raw.pragma_update(None, "foreign_keys", false).unwrap();
    raw.execute(
        "INSERT INTO sweep_jobs (sweep_id, job_id) VALUES (1, 99)",
        [],
    )
    .unwrap();
    raw.pragma_update(None, "wal_checkpoint", "TRUNCATE")
        .unwrap();
    drop(raw);
    let mut commands = EXISTING.to_vec();
    commands.push(&["plan", "g.json"]);
    assert_all_refused(
        &dir,
        &commands,
        "damaged sweep store: a row of sweep_jobs refers to a row of jobs that the store does not hold",
    );
}

/// A store in a directory that does not exist: plan names the missing directory (and creates
/// nothing), the reading commands say there is no store.
#[test]
fn a_store_in_a_missing_directory_is_refused_naming_the_directory() {
    let dir = dir_with_grid("store-files-no-dir");
    let run = dir.sweep(&["plan", "g.json", "--db", "nodir/x.db"]);
    assert_eq!(run.code, Some(2), "{run}");
    assert_eq!(
        run.stderr, "error: nodir/x.db: cannot create the store: no directory nodir\n",
        "{run}"
    );
    assert!(!dir.file("nodir").exists());
    dir.write("afile", "");
    let run = dir.sweep(&["plan", "g.json", "--db", "afile/x.db"]);
    assert_eq!(run.code, Some(2), "{run}");
    assert_eq!(
        run.stderr, "error: afile/x.db: cannot create the store: afile is not a directory\n",
        "{run}"
    );
    let run = dir.sweep(&["status", "--db", "nodir/x.db"]);
    assert_eq!(run.code, Some(2), "{run}");
    assert!(run.stderr.contains("no such store"), "{run}");
    // A directory where the store file should be, for every command.
    std::fs::create_dir(dir.file("adir")).unwrap();
    for args in [
        &["plan", "g.json"][..],
        &["status"],
        &["run", "--workers", "1"],
    ] {
        let run = dir.sweep(&[args, &["--db", "adir"]].concat());
        assert_eq!(run.code, Some(2), "{run}");
        assert_eq!(
            run.stderr, "error: adir: is a directory, not a store file\n",
            "{run}"
        );
    }
    assert_eq!(std::fs::read_dir(dir.file("adir")).unwrap().count(), 0);
}

/// SQLite gives `:memory:` (a database in memory) and `file:…` (a URI) meanings of their own;
/// as `--db` they are files of those names, so a plan is kept and read back.
#[test]
fn store_names_that_sqlite_reserves_are_plain_files() {
    let dir = dir_with_grid("store-files-reserved-names");
    for name in [":memory:", "file:weird.db"] {
        let run = dir.ok(&["plan", "g.json", "--db", name]);
        assert!(run.stdout.contains("2 new"), "{run}");
        assert!(dir.file(name).is_file(), "no file {name}:\n{run}");
        let run = dir.ok(&["status", "--db", name]);
        let planned = |l: &str| l.split_whitespace().take(3).eq(["g", "2", "2"]);
        assert!(run.stdout.lines().any(planned), "{run}");
        let run = dir.ok(&["plan", "g.json", "--db", name]);
        assert!(
            run.stdout.contains("0 new, 2 already in the store"),
            "{run}"
        );
    }
    assert!(
        !dir.file("weird.db").exists(),
        "file:weird.db opened as a URI"
    );
}

#[test]
fn a_store_with_values_or_scenes_it_never_writes_is_refused_naming_the_row() {
    // SQLite keeps whatever it is given, whatever a column's declared type; a store edited by
    // hand (or by another program) may hold what this program never writes. Each such edit is
    // refused by every command, in one line naming the table, column and row, before anything
    // is read from it or written to it.
    let cases: &[(&str, &str)] = &[
        (
            "UPDATE jobs SET wall_s = 'x' WHERE id = 1",
            "damaged sweep store: jobs.wall_s of id 1 holds text 'x'",
        ),
        (
            "UPDATE jobs SET attempts = 1.5 WHERE id = 2",
            "damaged sweep store: jobs.attempts of id 2 holds real 1.5",
        ),
        (
            "INSERT INTO scalars VALUES (1, 'T', 1.0, -1.0, 5, 10.0, 1.0)",
            "damaged sweep store: scalars.stderr of job_id 1 holds real -1.0",
        ),
        (
            "DROP INDEX jobs_state_id",
            "damaged sweep store: index jobs_state_id is missing",
        ),
        (
            "CREATE TRIGGER t AFTER UPDATE ON jobs BEGIN SELECT 1; END",
            "damaged sweep store: trigger t on jobs is not ours",
        ),
        // The hash is the job's identity: an edited scene would run and be reported under
        // the identity of another.
        (
            "UPDATE jobs SET scene = json_set(scene, '$.e', 0.5) WHERE id = 1",
            "damaged sweep store: the scene of job 1 is not the scene its hash names",
        ),
        // Text that is not UTF-8 (a flipped bit), found as it is read: this one names no row.
        (
            "UPDATE jobs SET worker = CAST(x'61ff62' AS TEXT) WHERE id = 1",
            "damaged sweep store: a text value is not UTF-8 (file left untouched)",
        ),
    ];
    for (i, (sql, what)) in cases.iter().enumerate() {
        let dir = planned(&format!("store-files-tampered-{i}"));
        dir.raw().execute_batch(sql).unwrap();
        assert!(!dir.file("sweep.db-wal").exists());
        let mut commands = EXISTING.to_vec();
        commands.push(&["plan", "g.json"]);
        assert_all_refused(&dir, &commands, what);
    }
    // A table of the user's own beside the store's is left alone.
    let dir = planned("store-files-own-table");
    dir.raw()
        .execute_batch("CREATE TABLE notes (job INTEGER, text TEXT)")
        .unwrap();
    dir.ok(&["status"]);
}
