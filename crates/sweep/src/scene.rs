//! A job's scene as the sweep sees it: its canonical JSON, its identity hash, its short label,
//! and its parameters by name (for `sweep query --by/--where` and `sweep export`).
//!
//! The canonical JSON of a validated [`Scene`] is `serde_json::to_string(&scene)`: the field
//! order is fixed by the struct, floats are written in their shortest round-trip form, μ = ∞
//! as `"inf"`, and the observables as a sorted list without repeats (see
//! [`canonicalise`]). The identity of a job is the 128-bit FNV-1a hash of that text, in hex.
//! So the same point planned twice, or by two sweeps, is one job.

use std::cmp::Ordering;
use std::collections::BTreeMap;

use granular_engine::params::{fmt_value, is_infinity_word};
use granular_engine::{Observable, Scene};
use serde_json::Value;

/// Scene fields that are not parameters of a point (lists and maps).
const NOT_PARAMS: &[&str] = &["observables", "targets"];

/// Brings a scene to its canonical form: the observables spelled out (an empty list becomes
/// the engine's default set, the observables of the targets are added), sorted, without
/// repeats. (`-0.0` is made `0.0` before the scene is built, see [`crate::plan`].)
pub fn canonicalise(scene: &mut Scene) {
    let mut obs = if scene.observables.is_empty() {
        Observable::DEFAULT.to_vec()
    } else {
        std::mem::take(&mut scene.observables)
    };
    obs.extend(
        scene
            .targets
            .keys()
            .filter_map(|k| Observable::from_name(k).ok()),
    );
    obs.sort();
    obs.dedup();
    // What another named observable brings with it (`Observable::implies`, measured by
    // `Scene::observable_set`) asks for nothing more beside it, and leaves the job's identity
    // as it was.
    let implied: Vec<Observable> = obs.iter().filter_map(|o| o.implies()).collect();
    obs.retain(|o| !implied.contains(o));
    scene.observables = obs;
}

/// The canonical JSON text of a canonicalised scene.
pub fn canonical_json(scene: &Scene) -> String {
    // Serialising a plain struct of numbers, strings and lists cannot fail.
    serde_json::to_string(scene).expect("a Scene always serialises")
}

/// The identity of a job: 128-bit FNV-1a of its canonical JSON, as 32 hex digits.
pub fn scene_hash(canonical: &str) -> String {
    format!("{:032x}", fnv1a128(canonical.as_bytes()))
}

/// 128-bit FNV-1a (offset basis `0x6c62272e07bb014262b821756295c58d`, prime `2^88 + 0x13b`).
pub fn fnv1a128(bytes: &[u8]) -> u128 {
    const OFFSET_BASIS: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;
    bytes.iter().fold(OFFSET_BASIS, |hash, &byte| {
        (hash ^ u128::from(byte)).wrapping_mul(PRIME)
    })
}

/// A short human label, e.g. `e=0.9 β0=0 μ=0.1 φ=0.01 N=500 seed=1`, with `γ=…` after `φ`
/// when the shear rate is not the default 1 (`γ=0`: no shear) and `𝓘=…` when the moment of
/// inertia is not the default 2/5.
pub fn label(scene: &Scene) -> String {
    let shear = if scene.shear == 1.0 {
        String::new()
    } else {
        format!(" γ={}", fmt_value(scene.shear))
    };
    // The moment of inertia where it is not the solid sphere's 2/5, the default.
    let inertia = if scene.inertia == Scene::new(2, 0.01, 1.0, -1.0, 0.0).inertia {
        String::new()
    } else {
        format!(" 𝓘={}", fmt_value(scene.inertia))
    };
    format!(
        "e={} β0={} μ={} φ={}{shear}{inertia} N={} seed={}",
        fmt_value(scene.e),
        fmt_value(scene.beta0),
        fmt_value(scene.mu),
        fmt_value(scene.phi),
        scene.n,
        scene.seed
    )
}

/// The largest seed: 2^53, the largest integer up to which every integer is a `f64`, so that a
/// seed is shown, compared and exported (CSV, JSON read as doubles) exactly.
pub const MAX_SEED: u64 = 1 << 53;

/// The value of a scene parameter, for grouping, filtering and display.
#[derive(Clone, Debug, PartialEq)]
pub enum Param {
    /// A number (`mu` may be infinite).
    Num(f64),
    /// A word, e.g. `vdf_reference = cells`.
    Text(String),
    /// `null`: chosen by the engine (`cell_size`).
    Auto,
}

impl Param {
    /// From the text of `--where KEY=VALUE`.
    pub fn parse(text: &str) -> Param {
        match text.trim() {
            t if is_infinity_word(t) => Param::Num(f64::INFINITY),
            "auto" | "null" => Param::Auto,
            // Only finite numbers: `1e999` is no spelling of ∞ (nor is `nan` a number).
            t => match t.parse::<f64>() {
                Ok(x) if x.is_finite() => Param::Num(x),
                _ => Param::Text(t.to_string()),
            },
        }
    }

    /// Numbers in increasing order (`inf` after every finite one), then words, then `auto`.
    pub fn order(&self, other: &Param) -> Ordering {
        let rank = |p: &Param| match p {
            Param::Num(_) => 0,
            Param::Text(_) => 1,
            Param::Auto => 2,
        };
        match (self, other) {
            (Param::Num(a), Param::Num(b)) => a.total_cmp(b),
            (Param::Text(a), Param::Text(b)) => a.cmp(b),
            _ => rank(self).cmp(&rank(other)),
        }
    }

    /// For people: `0.1`, `inf`, `cells`, `auto`.
    pub fn show(&self) -> String {
        match self {
            Param::Num(x) => fmt_value(*x),
            Param::Text(t) => t.clone(),
            Param::Auto => "auto".to_string(),
        }
    }

    /// For JSON: integers as integers, `"inf"` as in scenes, `null` for `auto`.
    pub fn to_json(&self) -> Value {
        match self {
            Param::Num(x) if x.fract() == 0.0 && x.abs() < 1e15 => Value::from(*x as i64),
            Param::Num(x) => crate::table::json_num(*x),
            Param::Text(t) => Value::String(t.clone()),
            Param::Auto => Value::Null,
        }
    }

    /// For CSV (pandas): the number, the word, or empty for `auto`.
    pub fn csv(&self) -> String {
        match self {
            Param::Num(x) => crate::table::csv_num(*x),
            Param::Text(t) => t.clone(),
            Param::Auto => String::new(),
        }
    }
}

/// The parameters of a scene: every field with a single value (all but the observables and
/// targets), by name.
pub fn params(scene: &Scene) -> BTreeMap<String, Param> {
    let Ok(Value::Object(map)) = serde_json::to_value(scene) else {
        return BTreeMap::new();
    };
    map.into_iter()
        .filter(|(k, _)| !NOT_PARAMS.contains(&k.as_str()))
        .filter_map(|(k, v)| {
            let p = match v {
                Value::Number(n) => Param::Num(n.as_f64()?),
                Value::String(s) if s == "inf" => Param::Num(f64::INFINITY),
                Value::String(s) => Param::Text(s),
                Value::Null => Param::Auto,
                _ => return None,
            };
            Some((k, p))
        })
        .collect()
}

/// The parameters of a scene with every optional field at its default (the required ones at
/// arbitrary values): their names, kinds and defaults.
pub fn default_params() -> BTreeMap<String, Param> {
    params(&template())
}

/// A scene with every optional field at its default and the required ones at placeholder
/// values: the fields' names, kinds and defaults ([`default_params`], the grid files' checks).
pub fn template() -> Scene {
    Scene::new(2, 0.01, 1.0, -1.0, 0.0)
}

/// The names of the scene parameters, alphabetical.
pub fn param_names() -> Vec<String> {
    default_params().into_keys().collect()
}

/// Parses a scene stored by `sweep plan`.
pub fn parse_stored(json: &str) -> Result<Scene, String> {
    let scene: Scene =
        serde_json::from_str(json).map_err(|e| format!("stored scene does not parse: {e}"))?;
    scene
        .validate()
        .map_err(|e| format!("stored scene is invalid: {e}"))?;
    Ok(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a128_matches_published_test_vectors() {
        // FNV reference test suite (Landon Curt Noll), 128-bit FNV-1a.
        assert_eq!(fnv1a128(b""), 0x6c62272e07bb014262b821756295c58d);
        assert_eq!(fnv1a128(b"a"), 0xd228cb696f1a8caf78912b704e4a8964);
        assert_eq!(fnv1a128(b"foobar"), 0x343e1662793c64bf6f0d3597ba446f18);
    }

    #[test]
    fn canonical_form_ignores_observable_order_and_repeats() {
        let mut a = Scene::new(100, 0.01, 0.9, 0.0, f64::INFINITY);
        a.observables = vec![Observable::Lambda, Observable::T, Observable::Lambda];
        let mut b = Scene::new(100, 0.01, 0.9, 0.0, f64::INFINITY);
        b.observables = vec![Observable::T];
        b.targets.insert("lambda".into(), 0.01);
        a.targets.insert("lambda".into(), 0.01);
        canonicalise(&mut a);
        canonicalise(&mut b);
        let (ja, jb) = (canonical_json(&a), canonical_json(&b));
        assert_eq!(ja, jb);
        assert_eq!(scene_hash(&ja), scene_hash(&jb));
        assert!(ja.contains(r#""mu":"inf""#), "{ja}");
        assert!(ja.contains(r#""observables":["T","lambda"]"#), "{ja}");
        let mut c = b.clone();
        c.seed = 2;
        assert_ne!(scene_hash(&canonical_json(&c)), scene_hash(&jb));
    }

    /// The end of a tail fit named beside its exponent changes no job: `all` (which names
    /// both) is the job it was before the end was reported. Named alone, it stays.
    #[test]
    fn a_tail_fits_end_beside_its_exponent_is_implied() {
        use granular_engine::observables::Comp;
        let mut a = Scene::new(100, 0.01, 0.9, 0.0, f64::INFINITY);
        a.observables = vec![Observable::Alpha(Comp::Cx), Observable::TailMax(Comp::Cx)];
        let mut b = a.clone();
        b.observables = vec![Observable::Alpha(Comp::Cx)];
        canonicalise(&mut a);
        canonicalise(&mut b);
        assert_eq!(canonical_json(&a), canonical_json(&b));
        let mut c = a.clone();
        c.observables = vec![Observable::T, Observable::TailMax(Comp::Omz)];
        canonicalise(&mut c);
        assert!(c.observables.contains(&Observable::TailMax(Comp::Omz)));
    }

    /// The label names the shear rate and the moment of inertia only where they are not the
    /// defaults.
    #[test]
    fn the_label_names_what_is_not_the_default() {
        let mut s = Scene::new(500, 0.01, 0.9, 0.0, f64::INFINITY);
        s.seed = 21;
        assert_eq!(label(&s), "e=0.9 β0=0 μ=inf φ=0.01 N=500 seed=21");
        s.inertia = 0.25;
        s.shear = 0.0;
        assert_eq!(
            label(&s),
            "e=0.9 β0=0 μ=inf φ=0.01 γ=0 𝓘=0.25 N=500 seed=21"
        );
    }

    #[test]
    fn an_empty_observable_list_is_spelled_out() {
        let mut s = Scene::new(100, 0.01, 0.9, 0.0, 0.1);
        canonicalise(&mut s);
        assert_eq!(s.observables, Observable::DEFAULT);
    }

    #[test]
    fn stored_scenes_round_trip_exactly() {
        let mut s = Scene::new(100, 0.0123456789012345, 0.9, 0.1, 0.3);
        s.cell_size = Some(1.7);
        canonicalise(&mut s);
        let json = canonical_json(&s);
        let back = parse_stored(&json).unwrap();
        assert_eq!(back, s);
        assert_eq!(canonical_json(&back), json);
        assert!(parse_stored("{}").unwrap_err().contains("does not parse"));
    }

    #[test]
    fn params_and_labels() {
        let s = Scene::new(500, 0.01, 0.9, 0.0, f64::INFINITY);
        assert_eq!(label(&s), "e=0.9 β0=0 μ=inf φ=0.01 N=500 seed=1");
        let p = params(&s);
        assert_eq!(p["mu"], Param::Num(f64::INFINITY));
        assert_eq!(p["n"], Param::Num(500.0));
        assert_eq!(p["cell_size"], Param::Auto);
        assert!(!p.contains_key("observables") && !p.contains_key("targets"));
        assert_eq!(param_names(), p.keys().cloned().collect::<Vec<_>>());
    }

    #[test]
    fn params_parse_show_and_sort() {
        // One spelling rule of ∞ everywhere: inf or infinity, in any case; never an
        // overflowing number.
        for word in ["inf", "Inf", "INFINITY", "infinity"] {
            assert_eq!(Param::parse(word), Param::Num(f64::INFINITY), "{word}");
        }
        assert_eq!(Param::parse("1e999"), Param::Text("1e999".into()));
        assert_eq!(Param::parse(" 0.9"), Param::Num(0.9));
        assert_eq!(Param::parse("auto"), Param::Auto);
        assert_eq!(Param::parse("cells"), Param::Text("cells".into()));
        let mut v = vec![
            Param::Auto,
            Param::Num(f64::INFINITY),
            Param::Num(1.0),
            Param::Num(0.01),
        ];
        v.sort_by(Param::order);
        assert_eq!(
            v,
            vec![
                Param::Num(0.01),
                Param::Num(1.0),
                Param::Num(f64::INFINITY),
                Param::Auto
            ]
        );
        assert_eq!(Param::Num(f64::INFINITY).show(), "inf");
        assert_eq!(Param::Num(500.0).to_json(), Value::from(500));
        assert_eq!(Param::Num(0.5).to_json(), serde_json::json!(0.5));
        assert_eq!(Param::Auto.csv(), "");
    }
}
