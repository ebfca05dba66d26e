//! `sweep plot`: figures of a statistic against a parameter and of one job's curves, as SVG.

use std::process::Command;

fn sweep(dir: &std::path::Path, args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sweep"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run sweep");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn draws_series_and_curves() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep-plot");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("g.json"),
        r#"{"version": 1, "name": "p", "base": {"n": 80, "phi": 0.02, "e": 0.8, "beta0": 0,
            "collisions": 300, "discard": 100},
            "grid": {"mu": [0.1, 1, "inf"]},
            "observables": ["T", "lambda", "vdf", "gr", "profile", "alpha.Cx", "delta.Cx"]}"#,
    )
    .unwrap();
    // Elastic smooth spheres under shear never reach a steady state (nothing dissipates the
    // heat of the shear): a point that must be drawn hollow.
    std::fs::write(
        dir.join("q.json"),
        r#"{"version": 1, "name": "q", "base": {"n": 80, "phi": 0.02, "e": 1, "beta0": -1,
            "collisions": 300, "discard": 100},
            "grid": {"mu": [1, "inf"]}, "observables": ["T", "lambda", "gr"]}"#,
    )
    .unwrap();
    assert_eq!(sweep(&dir, &["plan", "g.json"]).0, 0);
    assert_eq!(sweep(&dir, &["plan", "q.json"]).0, 0);
    let (code, err) = sweep(&dir, &["run", "--workers", "2"]);
    assert_eq!(code, 0, "{err}");

    let (code, err) = sweep(&dir, &["plot", "lambda", "--by", "mu", "-o", "lambda.svg"]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(dir.join("lambda.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for text in ["Λ against μ", "∞", "Λ = 1/3 (uncorrelated)"] {
        assert!(svg.contains(text), "no {text} in the figure");
    }
    // The log axis is labelled at its decades alone, as plain numbers.
    let texts: Vec<&str> = svg.lines().map(str::trim).collect();
    for tick in ["0.1", "1"] {
        assert!(texts.contains(&tick), "no tick {tick} in the figure");
    }
    // A point of a run that was not steady is hollow (a ring over a white disc, drawn after
    // every filled marker so that none hides it), a steady one filled, and the note says so;
    // at μ = ∞ the marker is a square.
    let out = Command::new(env!("CARGO_BIN_EXE_sweep"))
        .args(["query", "lambda", "--by", "mu", "--format", "json"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let q: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let points: Vec<&serde_json::Value> = q["series"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| s["points"].as_array().unwrap())
        .collect();
    let unsteady = points
        .iter()
        .filter(|p| p["mu"].as_f64().is_some_and(f64::is_finite))
        .filter(|p| p["steady_replicas"] != p["replicas"])
        .count();
    let hollow = svg
        .lines()
        .filter(|l| l.starts_with("<circle") && l.contains(r#"fill="none""#))
        .filter(|l| l.contains(r#"stroke-width="2""#))
        .count();
    assert!(unsteady >= 1, "{points:?}");
    assert_eq!(hollow, unsteady, "{points:?}");
    let lines: Vec<&str> = svg.lines().collect();
    let circle = |l: &&str, ring: bool| {
        l.starts_with("<circle")
            && l.contains(r#"fill="none""#) == ring
            && (!ring || l.contains(r#"stroke-width="2""#))
            && !l.contains(r##"fill="#FFFFFF""##)
    };
    let last_filled = lines.iter().rposition(|l| circle(l, false));
    let first_ring = lines.iter().position(|l| circle(l, true));
    assert!(first_ring > last_filled, "{svg}");
    // The squares are of pixels, also where one finite μ beside ∞ makes the x range short
    // (sweep q): not of data units, which the axes stretch differently.
    let squares = |svg: &str| {
        svg.lines()
            .filter(|l| l.starts_with("<rect") && !l.contains(r#"width="900""#))
            .filter(|l| {
                l.contains(r#"width="8" height="8""#)
                    || (l.contains(r#"width="10" height="10""#) && l.contains(r#"fill="none""#))
            })
            .count()
    };
    assert_eq!(squares(&svg), 2, "{svg}");
    let (code, err) = sweep(
        &dir,
        &[
            "plot", "lambda", "--by", "mu", "--sweep", "q", "-o", "q.svg",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let q_svg = std::fs::read_to_string(dir.join("q.svg")).unwrap();
    assert_eq!(squares(&q_svg), 1, "{q_svg}");
    let any_unsteady = points.iter().any(|p| p["steady_replicas"] != p["replicas"]);
    assert_eq!(
        svg.contains("hollow markers: runs not steady"),
        any_unsteady
    );
    for curve in ["vdf", "gr", "profile"] {
        let file = format!("{curve}.svg");
        let (code, err) = sweep(&dir, &["plot", curve, "--job", "1", "-o", &file]);
        assert_eq!(code, 0, "{curve}: {err}");
        let svg = std::fs::read_to_string(dir.join(&file)).unwrap();
        assert!(svg.contains(&format!("{curve} of job 1")), "{curve}");
        // The figure names the job's scene, first of sweep p.
        assert!(
            svg.contains("e=0.8 β0=0 μ=0.1 φ=0.02 N=80 seed="),
            "{curve}"
        );
    }
    // Several jobs' curves together: one panel a column, each job in its colour, named in
    // the legend by what sets it apart; the title gives what they share.
    let (code, err) = sweep(
        &dir,
        &["plot", "gr", "--job", "1", "--job", "2", "-o", "gr12.svg"],
    );
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(dir.join("gr12.svg")).unwrap();
    let texts: Vec<&str> = svg.lines().map(str::trim).collect();
    for text in ["gr of jobs 1, 2: g", "μ=0.1 (job 1)", "μ=1 (job 2)"] {
        assert!(texts.contains(&text), "no {text} in {svg}");
    }
    assert!(
        texts.iter().any(|t| t.starts_with("e=0.8 β0=0 φ=0.02")),
        "{svg}"
    );
    let (code, err) = sweep(
        &dir,
        &["plot", "gr", "--job", "1", "--job", "1", "-o", "gr11.svg"],
    );
    assert_eq!((code, err.trim()), (2, "error: --job: job 1 given twice"));
    assert!(!dir.join("gr11.svg").exists());
    // A curve of a run that was not steady says so, with the reason (job 4, of sweep q).
    let (code, err) = sweep(&dir, &["plot", "gr", "--job", "4", "-o", "gr4.svg"]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(dir.join("gr4.svg")).unwrap();
    assert!(
        svg.contains("not steady: no dissipation under shear"),
        "{svg}"
    );
    // The end of the tail fit exported as a value alone, having no standard error.
    let out = Command::new(env!("CARGO_BIN_EXE_sweep"))
        .args(["export", "--format", "csv"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let csv = String::from_utf8(out.stdout).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"tail_xmax.Cx") && header.contains(&"alpha.Cx_stderr"));
    assert!(!header.contains(&"tail_xmax.Cx_stderr"), "{header:?}");
    // The numbers behind the curves: `export --format json --curves`.
    let out = Command::new(env!("CARGO_BIN_EXE_sweep"))
        .args(["export", "--format", "json", "--curves"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let jobs: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let first = &jobs[0];
    for curve in ["vdf", "gr", "profile"] {
        let c = &first["curves"][curve];
        let x = c["x"]
            .as_array()
            .unwrap_or_else(|| panic!("no {curve}: {first}"));
        assert!(!x.is_empty() && c["y"].is_object(), "{curve}");
    }
    assert!(
        first["curves"].get("run").is_none(),
        "the run record is no curve"
    );
    let lambda = first["series"]["lambda"].as_array().unwrap();
    assert!(!lambda.is_empty() && lambda[0]["collisions_per_particle"].is_number());
    // PNG: the same figure rendered.
    let (code, err) = sweep(&dir, &["plot", "lambda", "--by", "mu", "-o", "lambda.png"]);
    assert_eq!(code, 0, "{err}");
    let png = std::fs::read(dir.join("lambda.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000);
    // Bad requests: exit 2 with the reason, no file.
    for (args, needle) in [
        (
            vec!["plot", "lambda", "--by", "mu", "-o", "x.pdf"],
            ".svg or .png",
        ),
        (
            vec!["plot", "nope", "--job", "1", "-o", "n.svg"],
            "no curve",
        ),
        (vec!["plot", "lambda", "-o", "n.svg"], "--by"),
        (
            vec!["plot", "lambda", "--by", "nope", "-o", "n.svg"],
            "unknown parameter",
        ),
        // A word, or the engine's `auto`, has no place on an axis.
        (
            vec!["plot", "lambda", "--by", "vdf_reference", "-o", "n.svg"],
            "is not a number",
        ),
        (
            vec!["plot", "lambda", "--by", "cell_size", "-o", "n.svg"],
            "the value auto is not a number",
        ),
    ] {
        let (code, err) = sweep(&dir, &args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!dir.join("x.pdf").exists() && !dir.join("n.svg").exists());

    // The figure is written to a new file beside it and renamed: a user's file of any name
    // there is never touched, and a failed write leaves nothing behind.
    std::fs::write(dir.join("lambda.partial"), "my notes").unwrap();
    let (code, err) = sweep(&dir, &["plot", "lambda", "--by", "mu", "-o", "lambda.svg"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("lambda.partial")).unwrap(),
        "my notes"
    );
    std::fs::create_dir(dir.join("taken.svg")).unwrap();
    let before: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    let (code, err) = sweep(&dir, &["plot", "lambda", "--by", "mu", "-o", "taken.svg"]);
    assert_ne!(code, 0, "{err}");
    assert!(err.contains("taken.svg"), "{err}");
    let after: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(after.len(), before.len(), "{after:?}");
    // A name near the file system's limit of 255 bytes, and a symbolic link, whose target
    // is replaced (the link stays).
    let long = format!("{}.svg", "x".repeat(250));
    let (code, err) = sweep(&dir, &["plot", "lambda", "--by", "mu", "-o", &long]);
    assert_eq!(code, 0, "{err}");
    std::os::unix::fs::symlink("target.svg", dir.join("link.svg")).unwrap();
    let (code, err) = sweep(&dir, &["plot", "lambda", "--by", "mu", "-o", "link.svg"]);
    assert_eq!(code, 0, "{err}");
    assert!(dir.join("link.svg").is_symlink());
    assert!(std::fs::read_to_string(dir.join("target.svg"))
        .unwrap()
        .starts_with("<svg"));
}
