//! The grid file (`sweeps/*.json`) as written: its keys and structure read and checked, each
//! error naming its place in the file (`base.phi`, `grid.mu[2]`, `targets.lambda`). Value
//! types and ranges, and how the grid expands into jobs, are checked in [`crate::plan`].
//!
//! ```json
//! {"version": 1, "name": "quick", "description": "optional text",
//!  "base": {"n": 500, "phi": 0.01, "beta0": 0, "collisions": 1000, "discard": 300},
//!  "grid": {"e": [0.7, 0.9], "mu": [0.01, 0.1, 1, "inf"]},
//!  "replicas": 1, "seed": 1, "observables": ["T", "theta", "lambda"],
//!  "targets": {"lambda": 0.001}}
//! ```
//!
//! The scene fields are those of the engine's `Scene` (read from its serialisation, so a
//! field the engine adds is accepted without a change here). `seed` is set at the top level
//! only (replica `r` runs with `seed + r`); `observables` and `targets` at the top level or in
//! `base`, never as grid lists.

use std::collections::hash_map::Entry as Seen;
use std::collections::HashMap;

use granular_engine::params::is_infinity_word;
use granular_engine::{Observable, ObservableSet, Scene};
use serde_json::{Map, Value};

use crate::scene::MAX_SEED;

/// The grid-file version this program reads.
pub const VERSION: u64 = 1;

/// Keys of the top level of a grid file.
const TOP_KEYS: &[&str] = &[
    "version",
    "name",
    "description",
    "base",
    "grid",
    "replicas",
    "seed",
    "observables",
    "targets",
];

/// Scene fields that are set once for the whole sweep, never as grid lists.
const NOT_LISTS: &[&str] = &["seed", "observables", "targets"];

/// One value of one scene field, with where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The scene field.
    pub field: String,
    /// Its value as written (observables and targets as checked lists and maps).
    pub value: Value,
    /// Where it is in the file, e.g. `grid.mu[2]`.
    pub path: String,
}

impl Entry {
    /// The value as written, shortened if long.
    pub fn shown(&self) -> String {
        shown(&self.value)
    }
}

/// A grid file, structurally checked.
#[derive(Clone, Debug, PartialEq)]
pub struct RawGrid {
    /// The sweep's name.
    pub name: String,
    /// Single values: `base`, and the top-level `observables` and `targets`.
    pub base: Vec<Entry>,
    /// The lists of `grid`, by field name (alphabetical: the first varies slowest).
    pub axes: Vec<Vec<Entry>>,
    /// Replicas per point (default 1).
    pub replicas: u64,
    /// Seed of replica 0 (default 1).
    pub seed: u64,
}

/// The engine's scene fields with placeholder values: [`crate::scene::template`] as JSON.
pub fn scene_template() -> Map<String, Value> {
    match serde_json::to_value(crate::scene::template()) {
        Ok(Value::Object(map)) => map,
        _ => Map::new(),
    }
}

/// The scene fields without a default: those a grid must give (and `seed`, which it gives
/// at the top level).
pub fn required_fields() -> Vec<String> {
    let template = scene_template();
    template
        .keys()
        .filter(|k| {
            let mut obj = template.clone();
            obj.remove(*k);
            serde_json::from_value::<Scene>(Value::Object(obj)).is_err()
        })
        .cloned()
        .collect()
}

/// Reads a grid file's text; the error says where and what is wrong.
pub fn parse(text: &str) -> Result<RawGrid, String> {
    let value: Value = serde_json::from_str(text).map_err(|e| not_json(text, &e))?;
    if let Some(path) = repeated_key(text) {
        return Err(format!("{path}: given twice; give each field once"));
    }
    let Value::Object(top) = value else {
        return Err(format!(
            "expected a JSON object with \"name\", \"base\" and \"grid\", got {}",
            shown(&value)
        ));
    };
    if let Some(key) = top.keys().find(|k| !TOP_KEYS.contains(&k.as_str())) {
        return Err(format!(
            "{key}: unknown field (known: {})",
            TOP_KEYS.join(", ")
        ));
    }
    // A file without a version is of this one, the only format there has been: the
    // specification's own example has none. A file of another version is refused, so that
    // a later format is never read as this one.
    match top.get("version") {
        None => {}
        Some(v) if whole(v) == Some(VERSION) => {}
        Some(v) => return Err(format!("version: expected {VERSION}, got {}", shown(v))),
    }
    let name = match top.get("name") {
        None => return Err("name: missing; name the sweep, e.g. \"name\": \"fig6\"".into()),
        // `;` joins a job's sweeps in `sweep export`: it cannot be part of a name.
        Some(Value::String(s)) if s.contains(';') => {
            return Err(format!(
                "name: {}: a name cannot hold ';' (sweep export joins a job's sweeps with it)",
                shown(&Value::String(s.clone()))
            ))
        }
        Some(Value::String(s)) if !s.trim().is_empty() && !s.contains(char::is_control) => {
            s.clone()
        }
        Some(v) => {
            return Err(format!(
                "name: expected a non-empty string on one line, got {}",
                shown(v)
            ))
        }
    };
    match top.get("description") {
        None | Some(Value::String(_)) => {}
        Some(v) => return Err(format!("description: expected a string, got {}", shown(v))),
    }
    let fields = scene_template();
    let base_map = object(&top, "base")?;
    let grid_map = object(&top, "grid")?;
    let known = |key: &str, path: &str| -> Result<(), String> {
        if key == "seed" {
            return Err(format!(
                "{path}: set the seed at the top level (\"seed\"); replica r of every point \
                 runs with seed + r"
            ));
        }
        if fields.contains_key(key) {
            return Ok(());
        }
        let names: Vec<&str> = fields
            .keys()
            .map(String::as_str)
            .filter(|k| *k != "seed")
            .collect();
        Err(format!(
            "{path}: unknown scene field (known: {})",
            names.join(", ")
        ))
    };

    let mut base = Vec::new();
    for (key, v) in &base_map {
        let path = format!("base.{key}");
        known(key, &path)?;
        let value = match key.as_str() {
            "observables" => observables(v, &path)?,
            "targets" => targets(v, &path)?,
            _ => v.clone(),
        };
        base.push(Entry {
            field: key.clone(),
            value,
            path,
        });
    }
    for key in ["observables", "targets"] {
        let Some(v) = top.get(key) else { continue };
        if base_map.contains_key(key) {
            return Err(format!(
                "{key}: also set in base.{key}; give it in one place"
            ));
        }
        let value = if key == "observables" {
            observables(v, key)?
        } else {
            targets(v, key)?
        };
        base.push(Entry {
            field: key.to_string(),
            value,
            path: key.to_string(),
        });
    }

    let mut axes = Vec::new();
    for (key, v) in &grid_map {
        let path = format!("grid.{key}");
        known(key, &path)?;
        if NOT_LISTS.contains(&key.as_str()) {
            return Err(format!(
                "{path}: cannot be a grid list; give it once, at the top level or in base"
            ));
        }
        if base_map.contains_key(key) {
            return Err(format!(
                "{path}: also set in base.{key}; give it in one place"
            ));
        }
        let list = match v {
            Value::Array(list) if !list.is_empty() => list,
            _ => {
                return Err(format!(
                    "{path}: expected a non-empty list of values, got {}",
                    shown(v)
                ))
            }
        };
        let mut axis: Vec<Entry> = Vec::with_capacity(list.len());
        // The first index of each value, so that a long list is checked in linear time.
        let mut seen: HashMap<ValueKey, usize> = HashMap::with_capacity(list.len());
        for (i, item) in list.iter().enumerate() {
            let e = Entry {
                field: key.clone(),
                value: item.clone(),
                path: format!("{path}[{i}]"),
            };
            match seen.entry(ValueKey::of(item)) {
                Seen::Occupied(first) => {
                    return Err(format!(
                        "{}: {} repeats {}; give each value once",
                        e.path,
                        e.shown(),
                        axis[*first.get()].path
                    ))
                }
                Seen::Vacant(slot) => {
                    slot.insert(i);
                }
            }
            axis.push(e);
        }
        axes.push(axis);
    }

    let replicas = match top.get("replicas") {
        None => 1,
        Some(v) => match whole(v) {
            Some(r) if r >= 1 => r,
            _ => {
                return Err(format!(
                    "replicas: expected an integer ≥ 1, got {}",
                    shown(v)
                ))
            }
        },
    };
    let seed = match top.get("seed") {
        None => 1,
        Some(v) => whole(v).filter(|&s| s <= MAX_SEED).ok_or_else(|| {
            format!(
                "seed: expected an integer in [0, 2^53 = {MAX_SEED}], got {}",
                shown(v)
            )
        })?,
    };
    // Replica r runs with seed + r: the last one too must be a seed.
    if seed.saturating_add(replicas - 1) > MAX_SEED {
        return Err(format!(
            "seed: {seed} with {replicas} replicas runs seeds up to {}, beyond 2^53 = {MAX_SEED}",
            seed as u128 + replicas as u128 - 1
        ));
    }
    Ok(RawGrid {
        name,
        base,
        axes,
        replicas,
        seed,
    })
}

/// A grid value as a key under which equal values fall together: numbers as numbers (`1` and
/// `1.0`, `0` and `-0.0` are the same; a spelling of ∞ such as `"inf"` or `"Infinity"` is the
/// number ∞), anything else by its JSON text.
#[derive(PartialEq, Eq, Hash)]
enum ValueKey {
    Number(u64),
    Text(String),
}

impl ValueKey {
    fn of(v: &Value) -> ValueKey {
        let number = match v {
            Value::String(s) if is_infinity_word(s) => Some(f64::INFINITY),
            _ => v.as_f64(),
        };
        match number {
            // `+ 0.0` takes −0 to +0; JSON has no NaN.
            Some(x) => ValueKey::Number((x + 0.0).to_bits()),
            None => ValueKey::Text(v.to_string()),
        }
    }
}

/// The object at `key` of the top level (an absent one is empty).
fn object(top: &Map<String, Value>, key: &str) -> Result<Map<String, Value>, String> {
    match top.get(key) {
        None => Ok(Map::new()),
        Some(Value::Object(m)) => Ok(m.clone()),
        Some(v) => Err(format!(
            "{key}: expected an object of scene fields, got {}",
            shown(v)
        )),
    }
}

/// A list of observable names, or `"all"`, as the list of their canonical names.
fn observables(v: &Value, path: &str) -> Result<Value, String> {
    let known = || Observable::names().join(", ");
    let list = match v {
        Value::String(s) if s == "all" => std::slice::from_ref(v),
        Value::Array(list) if !list.is_empty() => list.as_slice(),
        _ => {
            return Err(format!(
                "{path}: expected a non-empty list of observable names or \"all\", got {}",
                shown(v)
            ))
        }
    };
    let mut out = Vec::new();
    for (i, item) in list.iter().enumerate() {
        let at = if matches!(v, Value::Array(_)) {
            format!("{path}[{i}]")
        } else {
            path.into()
        };
        let Value::String(name) = item else {
            return Err(format!(
                "{at}: expected an observable name, got {}",
                shown(item)
            ));
        };
        let parsed = ObservableSet::parse_list(name)
            .ok()
            .filter(|p| !p.is_empty() && !name.contains(','))
            .ok_or_else(|| {
                format!(
                    "{at}: unknown observable \"{name}\" (known: {}, all)",
                    known()
                )
            })?;
        out.extend(parsed.into_iter().map(|o| Value::String(o.name())));
    }
    Ok(Value::Array(out))
}

/// `targets`: scalar observable name → target standard error > 0.
fn targets(v: &Value, path: &str) -> Result<Value, String> {
    let Value::Object(map) = v else {
        return Err(format!(
            "{path}: expected an object of observable → target standard error, got {}",
            shown(v)
        ));
    };
    for (name, t) in map {
        let scalars = Observable::target_names();
        if !scalars.contains(name) {
            return Err(format!(
                "{path}.{name}: not a scalar observable with a standard error (known: {})",
                scalars.join(", ")
            ));
        }
        if !matches!(t.as_f64(), Some(x) if x > 0.0) {
            return Err(format!(
                "{path}.{name}: expected a standard error > 0, got {}",
                shown(t)
            ));
        }
    }
    Ok(v.clone())
}

/// serde's error for a file that is not JSON, with a hint where the error sits on a word
/// that Python's `json.dumps` writes for a float JSON has no way to write (`Infinity`,
/// `NaN`): μ = ∞ is `"inf"`.
fn not_json(text: &str, e: &serde_json::Error) -> String {
    let at = text
        .lines()
        .nth(e.line().saturating_sub(1))
        .and_then(|l| {
            let col = e.column().saturating_sub(1);
            // The column is a byte offset of the line, at or just past the word's start.
            l.get(col.saturating_sub(1)..).or_else(|| l.get(col..))
        })
        .unwrap_or("");
    // A value where a value may stand (not a word inside a string: a missing comma before
    // "NaN" is no NaN).
    let at = at.trim_start_matches(|c: char| c.is_ascii_whitespace() || ",:[".contains(c));
    let hint = if at.starts_with("Infinity") || at.starts_with("-Infinity") {
        " (JSON has no infinity: write \"inf\" for μ = ∞)"
    } else if at.starts_with("NaN") {
        " (JSON has no NaN, and no field takes one)"
    } else {
        ""
    };
    format!("not valid JSON: {e}{hint}")
}

/// An integer of the file, also written as a float (`3.0`, as numpy writes one), as the
/// integer fields of a scene take it; `None` for anything else (a fraction, a negative
/// number, a float beyond 2^53). A float is taken as it reads (`1e-400` is 0).
pub fn whole(v: &Value) -> Option<u64> {
    v.as_u64().or_else(|| {
        v.as_f64()
            .filter(|x| x.fract() == 0.0 && (0.0..=9_007_199_254_740_992.0).contains(x))
            .map(|x| x as u64)
    })
}

/// A JSON value as written, shortened if long.
pub fn shown(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 40 {
        let head: String = s.chars().take(37).collect();
        format!("{head}...")
    } else {
        s
    }
}

/// The path (`base.e`) of the first key that an object of `text` (valid JSON) repeats:
/// `serde_json` keeps the last of them, and a grid file would silently lose the first.
fn repeated_key(text: &str) -> Option<String> {
    use serde::de::{DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
    use std::fmt;

    /// Walks one value; `path` is where it sits, `found` takes the first repeated key.
    struct Walk<'a> {
        path: String,
        found: &'a mut Option<String>,
    }
    impl<'de> DeserializeSeed<'de> for Walk<'_> {
        type Value = ();
        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
            d.deserialize_any(self)
        }
    }
    impl<'de> Visitor<'de> for Walk<'_> {
        type Value = ();
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("any JSON value")
        }
        fn visit_bool<E>(self, _: bool) -> Result<(), E> {
            Ok(())
        }
        fn visit_i64<E>(self, _: i64) -> Result<(), E> {
            Ok(())
        }
        fn visit_u64<E>(self, _: u64) -> Result<(), E> {
            Ok(())
        }
        fn visit_f64<E>(self, _: f64) -> Result<(), E> {
            Ok(())
        }
        fn visit_str<E>(self, _: &str) -> Result<(), E> {
            Ok(())
        }
        fn visit_unit<E>(self) -> Result<(), E> {
            Ok(())
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
            let mut k = 0;
            loop {
                let path = format!("{}[{k}]", self.path);
                let walk = Walk {
                    path,
                    found: &mut *self.found,
                };
                if seq.next_element_seed(walk)?.is_none() {
                    return Ok(());
                }
                k += 1;
            }
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
            let mut seen = std::collections::HashSet::new();
            while let Some(key) = map.next_key::<String>()? {
                let path = if self.path.is_empty() {
                    key.clone()
                } else {
                    format!("{}.{key}", self.path)
                };
                if !seen.insert(key) && self.found.is_none() {
                    *self.found = Some(path.clone());
                }
                map.next_value_seed(Walk {
                    path,
                    found: &mut *self.found,
                })?;
            }
            Ok(())
        }
    }
    let mut found = None;
    let mut de = serde_json::Deserializer::from_str(text);
    let walk = Walk {
        path: String::new(),
        found: &mut found,
    };
    // The text parsed as JSON already; a failure here can only be one of its limits.
    walk.deserialize(&mut de).ok()?;
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(body: &str) -> Result<RawGrid, String> {
        parse(&format!(r#"{{"version": 1, "name": "t", {body}}}"#))
    }

    #[test]
    fn a_full_grid_reads_every_key() {
        let g = grid(
            r#""base": {"n": 100, "phi": 0.01, "cell_size": null, "observables": ["T"]},
               "grid": {"mu": [0.1, "inf"], "e": [0.9]}, "replicas": 2, "seed": 7,
               "targets": {"T": 0.5}, "description": "x""#,
        )
        .unwrap();
        assert_eq!(g.name, "t");
        let fields: Vec<&str> = g.base.iter().map(|e| e.field.as_str()).collect();
        assert_eq!(fields, ["cell_size", "n", "observables", "phi", "targets"]);
        assert_eq!(g.axes.len(), 2);
        assert_eq!(g.axes[0][0].field, "e", "axes in alphabetical order");
        assert_eq!(g.axes[1][1].value, Value::String("inf".into()));
        assert_eq!(g.axes[1][1].path, "grid.mu[1]");
        assert_eq!((g.replicas, g.seed), (2, 7));
    }

    /// The top-level integers take a whole float as the scene fields do (`3.0`, as numpy
    /// writes one), and nothing else.
    #[test]
    fn top_level_integers_may_be_written_as_whole_floats() {
        let g = parse(
            r#"{"version": 1.0, "name": "t", "base": {"n": 100}, "replicas": 2.0, "seed": 7.0}"#,
        )
        .unwrap();
        assert_eq!((g.replicas, g.seed), (2, 7));
        for (body, err) in [
            (
                r#""replicas": 1.5"#,
                "replicas: expected an integer ≥ 1, got 1.5",
            ),
            (r#""seed": -1.0"#, "seed: expected an integer in [0, 2^53"),
            (r#""seed": 1e300"#, "seed: expected an integer in [0, 2^53"),
        ] {
            let got = grid(&format!(r#""base": {{"n": 100}}, {body}"#)).unwrap_err();
            assert!(got.starts_with(err), "{body}: {got}");
        }
        let got = parse(r#"{"version": 2.0, "name": "t", "base": {"n": 100}}"#).unwrap_err();
        assert!(got.starts_with("version: expected 1, got 2.0"), "{got}");
    }

    #[test]
    fn defaults_apply_when_keys_are_absent() {
        let g = grid(r#""base": {"n": 100}"#).unwrap();
        assert_eq!((g.replicas, g.seed), (1, 1));
        assert!(g.axes.is_empty());
        // The largest seed, 2^53, is a seed.
        let g = grid(r#""base": {"n": 100}, "seed": 9007199254740992"#).unwrap();
        assert_eq!(g.seed, MAX_SEED);
    }

    #[test]
    fn observables_are_spelled_out() {
        let g = grid(r#""observables": "all""#).unwrap();
        let Value::Array(list) = &g.base[0].value else {
            panic!("a list")
        };
        assert_eq!(list.len(), Observable::all().len());
    }

    #[test]
    fn errors_name_the_place() {
        let cases = [
            (
                r#""grid": {"foo": [1]}"#,
                "grid.foo: unknown scene field (known: ",
            ),
            (
                r#""grid": {"e": 0.9}"#,
                "grid.e: expected a non-empty list of values, got 0.9",
            ),
            (
                r#""grid": {"e": [1, 1.0]}"#,
                "grid.e[1]: 1.0 repeats grid.e[0]; give each value once",
            ),
            (
                r#""base": {"e": 1}, "grid": {"e": [0.9]}"#,
                "grid.e: also set in base.e",
            ),
            (
                r#""base": {"seed": 3}"#,
                "base.seed: set the seed at the top level",
            ),
            (
                r#""grid": {"observables": [["T"]]}"#,
                "grid.observables: cannot be a grid list",
            ),
            (
                r#""seed": 18014398509481985"#,
                "seed: expected an integer in [0, 2^53 = 9007199254740992], got 18014398509481985",
            ),
            (
                r#""seed": -1"#,
                "seed: expected an integer in [0, 2^53 = 9007199254740992], got -1",
            ),
            (
                r#""seed": 9007199254740991, "replicas": 3"#,
                "seed: 9007199254740991 with 3 replicas runs seeds up to 9007199254740993, beyond",
            ),
            (
                r#""replicas": 0"#,
                "replicas: expected an integer ≥ 1, got 0",
            ),
            (
                r#""observables": ["T", "x"]"#,
                "observables[1]: unknown observable \"x\"",
            ),
            (
                r#""targets": {"T": -1}"#,
                "targets.T: expected a standard error > 0, got -1",
            ),
            (
                r#""targets": {"vdf": 1}"#,
                "targets.vdf: not a scalar observable",
            ),
            (
                r#""targets": {"tail_xmax.Cx": 0.1}"#,
                "targets.tail_xmax.Cx: not a scalar observable with a standard error",
            ),
            (r#""extra": 1"#, "extra: unknown field"),
            (
                r#""base": {"e": 0.9, "e": 0.5}"#,
                "base.e: given twice; give each field once",
            ),
        ];
        for (body, want) in cases {
            let err = grid(body).unwrap_err();
            assert!(
                err.starts_with(want),
                "{body}\n  got:  {err}\n  want: {want}"
            );
        }
        assert!(parse("[1]")
            .unwrap_err()
            .starts_with("expected a JSON object"));
        assert!(parse("{").unwrap_err().starts_with("not valid JSON"));
        // What Python's json.dumps writes for float('inf') and float('nan').
        for (value, hint) in [
            (
                "Infinity",
                "(JSON has no infinity: write \"inf\" for μ = ∞)",
            ),
            (
                "-Infinity",
                "(JSON has no infinity: write \"inf\" for μ = ∞)",
            ),
            ("NaN", "(JSON has no NaN, and no field takes one)"),
        ] {
            let text = format!("{{\"name\": \"t\",\n \"grid\": {{\"mu\": [0.1, {value}]}}}}");
            let err = parse(&text).unwrap_err();
            assert!(
                err.starts_with("not valid JSON: ")
                    && err.contains("at line 2 column")
                    && err.ends_with(hint),
                "{value}: {err}"
            );
        }
        // No hint elsewhere, nor for the words in a string after a missing comma.
        for text in [
            r#"{"a": [1, x]}"#,
            r#"{"name": "t", "grid": {"mu": [0.1 "NaN"]}}"#,
            r#"{"name": "t", "grid": {"mu": [0.1, "inf" "Infinity"]}}"#,
        ] {
            let err = parse(text).unwrap_err();
            assert!(!err.contains("JSON has no"), "{text}: {err}");
        }
        // Without a version a file is read as version 1 (the specification's example
        // has none); with another version it is refused.
        let spec = r#"{"name": "fig6", "base": {"phi": 0.01, "n": 8000, "collisions": 25000,
            "discard": 8000, "observables": ["T", "theta", "lambda"]},
            "grid": {"e": [0.5, 1.0], "beta0": [-0.5, 0, 0.5, 1], "mu": [0.01, 0.1, 1, 10, "inf"]},
            "replicas": 1, "seed": 1}"#;
        let versioned = spec.replacen('{', r#"{"version": 1, "#, 1);
        assert_eq!(parse(spec).unwrap(), parse(&versioned).unwrap());
        assert_eq!(
            parse(r#"{"version": 2, "name": "x"}"#).unwrap_err(),
            "version: expected 1, got 2"
        );
    }

    #[test]
    fn the_fields_without_defaults_are_required() {
        let r = required_fields();
        for f in [
            "n",
            "phi",
            "e",
            "beta0",
            "mu",
            "collisions",
            "discard",
            "seed",
        ] {
            assert!(r.iter().any(|x| x == f), "{f} in {r:?}");
        }
        assert!(!r.iter().any(|x| x == "shear" || x == "cell_size"), "{r:?}");
    }

    #[test]
    fn long_values_are_shortened() {
        let v: Value = serde_json::from_str(&format!("\"{}\"", "x".repeat(100))).unwrap();
        assert_eq!(shown(&v).chars().count(), 40);
    }
}
