//! Hostile input (issue 23): mutated scene files, `--set KEY=VALUE` values, checkpoint bytes and
//! snapshot files through what `sablier check`, `sablier run --resume` and `sablier analyze` do
//! with them. Every input must be answered, never panic, within a time bound, and a refusal must
//! say what was wrong.
//!
//! The default tests try a few hundred inputs of each kind from a fixed seed (under a second in
//! all). The long run sets the count, e.g.
//! `SABLIER_FUZZ_CASES=100000 cargo test --release --test fuzz -- --nocapture`; each test prints how
//! many inputs it tried and how they were answered.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sablier::contact::ThesisContact;
use sablier::io::checkpoint;
use sablier::run::Run;
use sablier::scene::Scene;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

/// Inputs per test: `SABLIER_FUZZ_CASES`, or `default`.
fn cases(default: usize) -> usize {
    std::env::var("SABLIER_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// The most one input may take. The checks take microseconds to milliseconds here (the slowest
/// part, the time-step advice, scans the amplification map's spectral radius a few hundred times);
/// 5 s is a bound a slow CI runner meets and a hang does not.
const BOUND: Duration = Duration::from_secs(5);

/// Values that break parsers and ranges: not-a-numbers, infinities, extremes, subnormals, signs,
/// integers beyond 64 bits, other TOML types, unbalanced text.
const HOSTILE: [&str; 22] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "1e-300",
    "0",
    "-0.0",
    "-1",
    "18446744073709551615",
    "999999999999999999999999",
    "4294967296",
    "\"text\"",
    "\"\"",
    "[1, 2]",
    "[]",
    "{ a = 1 }",
    "true",
    "1e300",
    "\"silo\"",
    "[",
];

/// Every scene shipped with sablier, as text.
fn shipped_scenes() -> Vec<String> {
    let mut texts = Vec::new();
    for dir in ["scenes", "scenes/thesis", "scenes/liggghts"] {
        let mut paths: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        paths.sort();
        for p in paths.into_iter().filter(|p| p.extension().is_some_and(|e| e == "toml")) {
            texts.push(std::fs::read_to_string(p).unwrap());
        }
    }
    texts
}

/// One to three mutations of `text`: a value replaced by a hostile one, a line deleted or
/// duplicated, the text truncated, a byte flipped, a stray table or key inserted.
fn mutate(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut s = text.to_string();
    for _ in 0..rng.gen_range(1..=3) {
        let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
        if lines.is_empty() {
            lines.push(String::new());
        }
        let k = rng.gen_range(0..lines.len());
        match rng.gen_range(0..8) {
            0..=2 => {
                if let Some((key, _)) = lines[k].split_once('=') {
                    lines[k] = format!("{key}= {}", HOSTILE.choose(rng).unwrap());
                }
            }
            3 => {
                lines.remove(k);
            }
            4 => {
                let l = lines[k].clone();
                lines.insert(k, l);
            }
            5 => {
                let stray = ["[stray]\nx = 1", "unknown_key = 3", "[grains.extra]", "[[grains]]", "=", "a.b.c = 1"];
                lines.insert(k, stray.choose(rng).unwrap().to_string());
            }
            6 => {
                let joined = lines.join("\n");
                let mut cut = rng.gen_range(0..=joined.len());
                while !joined.is_char_boundary(cut) {
                    cut -= 1;
                }
                lines = joined[..cut].lines().map(str::to_string).collect();
            }
            _ => {
                let mut bytes = lines.join("\n").into_bytes();
                if !bytes.is_empty() {
                    let i = rng.gen_range(0..bytes.len());
                    bytes[i] ^= 1 << rng.gen_range(0..8);
                }
                lines = String::from_utf8_lossy(&bytes).lines().map(str::to_string).collect();
            }
        }
        s = lines.join("\n");
    }
    s
}

/// `good` truncated, with 1-4 bits flipped, or with 1-63 random bytes appended.
fn damage(good: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut bytes = good.to_vec();
    match rng.gen_range(0..3) {
        0 => bytes.truncate(rng.gen_range(0..good.len())),
        1 => {
            for _ in 0..rng.gen_range(1..=4) {
                let i = rng.gen_range(0..bytes.len());
                bytes[i] ^= 1 << rng.gen_range(0..8);
            }
        }
        _ => bytes.extend((0..rng.gen_range(1..64)).map(|_| rng.r#gen::<u8>())),
    }
    bytes
}

/// What `sablier check` does with a scene before printing: validate, advise the time step, build
/// the container and the clump template. `Ok` when the scene passes, the error's text otherwise.
fn check(scene: &Scene) -> Result<(), String> {
    let advice = scene.advice().map_err(|e| e.to_string())?;
    let dt = scene.time_step().map_err(|e| e.to_string())?;
    let _ = advice.check(dt);
    let _ = scene.container();
    let _ = scene.clump_template();
    let _ = scene.mean_grain_volume();
    Ok(())
}

/// Run `f` on `input`: it must return within [`BOUND`] without panicking, and a refusal must
/// carry a message. Returns whether the input was accepted.
fn answered(what: &str, input: &str, f: impl FnOnce() -> Result<(), String>) -> bool {
    let start = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(f));
    let took = start.elapsed();
    let outcome = outcome.unwrap_or_else(|_| panic!("{what}: a panic on the input\n---\n{input}\n---"));
    assert!(took < BOUND, "{what}: {took:?} on the input\n---\n{input}\n---");
    if let Err(message) = &outcome {
        assert!(!message.trim().is_empty(), "{what}: an empty error on\n---\n{input}\n---");
    }
    outcome.is_ok()
}

/// Mutated shipped scenes through parsing, validation and the advice.
#[test]
fn mutated_scene_files_are_answered() {
    let scenes = shipped_scenes();
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let n = cases(300);
    let mut accepted = 0;
    for _ in 0..n {
        let text = mutate(scenes.choose(&mut rng).unwrap(), &mut rng);
        let ok = answered("scene file", &text, || {
            Scene::from_toml_str(&text, "fuzz.toml").map_err(|e| e.to_string()).and_then(|s| check(&s))
        });
        accepted += ok as usize;
    }
    println!("scene files: {n} mutated inputs, {accepted} accepted, {} refused with a message", n - accepted);
    assert!(accepted > 0 && accepted < n, "the mutations should both keep and break scenes");
}

/// `--set KEY=VALUE` with real keys (and misspelt or stray ones) and hostile values, on the
/// built-in scene and a thesis scene.
#[test]
fn hostile_set_values_are_answered() {
    let keys = [
        "grains.count",
        "grains.radius",
        "grains.density",
        "grains.radius_tolerance",
        "grains.shape",
        "geometry.kind",
        "geometry.theta_deg",
        "geometry.orifice_diameter",
        "geometry.top_radius",
        "geometry.height",
        "geometry.edge_radius",
        "model.kind",
        "model.e",
        "model.damping",
        "model.k_t",
        "model.gamma_t",
        "model.mu_static",
        "model.mu_dynamic",
        "model.young",
        "integration.dt",
        "integration.integrator",
        "fill.method",
        "fill.settle_max_time",
        "discharge.duration",
        "discharge.reinsert_interval",
        "output.snapshot_interval",
        "output.checkpoint_interval",
        "gravity",
        "seed",
        "grains",
        "grains.count.x",
        "no.such.key",
        "",
        ".",
    ];
    let bases = [
        Scene::default_small(),
        Scene::from_file(std::path::Path::new("scenes/thesis/d8r_theta60_kt100.toml")).unwrap(),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    let n = cases(300);
    let mut accepted = 0;
    for _ in 0..n {
        let sets: Vec<String> = (0..rng.gen_range(1..=2))
            .map(|_| {
                let key = keys.choose(&mut rng).unwrap();
                match rng.gen_range(0..4) {
                    0 => key.to_string(), // no `=`
                    _ => format!("{key}={}", HOSTILE.choose(&mut rng).unwrap()),
                }
            })
            .collect();
        let base = bases.choose(&mut rng).unwrap();
        let ok = answered("--set", &sets.join(" "), || {
            base.with_overrides(&sets).map_err(|e| e.to_string()).and_then(|s| check(&s))
        });
        accepted += ok as usize;
    }
    println!("--set: {n} inputs, {accepted} accepted, {} refused with a message", n - accepted);
    assert!(accepted < n, "hostile values must be refused");
}

/// A checkpoint of a small run, truncated, with bytes flipped or junk appended: refused by name
/// (the CRC-32 or the header catches it); and with its CRC recomputed after a flip inside the
/// payload (a consistent but wrong file), restored or refused, never a panic, and a restored one
/// steps on or stops with an error.
#[test]
fn damaged_checkpoints_are_refused() {
    let scene = Scene { grains: sablier::scene::Grains { count: 60, ..Default::default() }, ..Scene::default_small() };
    let dt = scene.time_step().unwrap();
    let mut run = Run::<ThesisContact>::new(scene, dt).unwrap();
    for _ in 0..50 {
        run.step().unwrap();
    }
    let good = checkpoint::to_bytes(&run);
    if let Err(e) = checkpoint::from_bytes::<ThesisContact>(&good, "good") {
        panic!("the undamaged checkpoint: {e}");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(25);
    let n = cases(200);
    let (mut refused, mut restored) = (0, 0);
    for k in 0..n {
        let fix_crc = k % 4 == 3;
        let mut bytes = damage(&good, &mut rng);
        if fix_crc && bytes.len() > 25 {
            // Make the header consistent with the damaged payload: length and CRC recomputed.
            let payload = bytes[25..].to_vec();
            bytes[13..21].copy_from_slice(&(payload.len() as u64).to_le_bytes());
            bytes[21..25].copy_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        }
        let label =
            format!("checkpoint mutation {k} ({} bytes{})", bytes.len(), if fix_crc { ", CRC fixed" } else { "" });
        let ok = answered("checkpoint", &label, || {
            let mut run = checkpoint::from_bytes::<ThesisContact>(&bytes, "fuzz.bin").map_err(|e| e.to_string())?;
            // A restored file steps on, or stops with an error (a NaN, an escaped grain), never a panic.
            for _ in 0..20 {
                if let Err(e) = run.step() {
                    assert!(!e.to_string().is_empty());
                    break;
                }
            }
            Ok(())
        });
        if ok {
            assert!(fix_crc || bytes == good, "{label}: a damaged file read as valid");
            restored += 1;
        } else {
            refused += 1;
        }
    }
    println!("checkpoints: {n} damaged inputs, {refused} refused with a message, {restored} restored (CRC fixed)");
}

/// A snapshot of the stored small run (the Parquet table `sablier analyze` reads), truncated, with
/// bits flipped or junk appended: read back or refused with a message, never a panic.
#[test]
fn damaged_snapshots_are_answered() {
    let good = std::fs::read("tests/data/small_run/snapshots/grains_000015.parquet").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("grains.parquet");
    let mut rng = ChaCha8Rng::seed_from_u64(26);
    let n = cases(200);
    let mut read = 0;
    for k in 0..n {
        let bytes = damage(&good, &mut rng);
        std::fs::write(&path, &bytes).unwrap();
        let label = format!("snapshot mutation {k} ({} bytes)", bytes.len());
        let ok = answered("snapshot", &label, || {
            sablier::io::snapshot::read_table(&path).map(|_| ()).map_err(|e| e.to_string())
        });
        read += ok as usize;
    }
    println!("snapshots: {n} damaged inputs, {read} read back, {} refused with a message", n - read);
}
