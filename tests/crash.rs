//! Killed runs and full disks (issue 23). A small hopper is run once without interruption; the
//! same run is then killed with SIGKILL at random moments and aborted half-way through chosen file
//! writes (snapshots, tables, checkpoints: `SABLIER_FAULT_WRITE=N:abort`, src/io/fault.rs), and
//! resumed each time, and it must end with the same outputs and final checkpoint, bit for bit. After
//! every kill, each file a reader takes as valid must read back (the checkpoint restores, every
//! snapshot of the index opens, the tables parse), and the checkpoint must be at most one
//! checkpoint interval behind the last snapshot on disk. A full disk (`N:full`) stops the run with
//! a message naming the file, the error and the intact checkpoint, from which the run resumes to the
//! same bits. Finally the memory and disk estimate of `sablier check` bounds what the run used.

use rand::{Rng, SeedableRng};
use sablier::io::checkpoint::{self, RunVisitor};
use sablier::run::Run;
use sablier::scene::SceneLaw;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

/// The scene: the built-in hopper cut to 300 grains and 0.4 s, Verlet at its advised step, with
/// checkpoints every 0.02 s, snapshots every 0.01 s and VTK frames every 0.05 s, so that every
/// kind of write happens often (about 20 s on one core).
const SETS: [&str; 10] = [
    "grains.count=300",
    "integration.integrator=\"verlet\"",
    "fill.settle_max_time=0.1",
    "fill.settle_min_time=0.05",
    "discharge.duration=0.3",
    "discharge.transient=0.1",
    "output.checkpoint_interval=0.02",
    "output.snapshot_interval=0.01",
    "output.vtk_interval=0.05",
    "output.energy_interval=0.001",
];
const CHECKPOINT_INTERVAL: f64 = 0.02;
const SNAPSHOT_INTERVAL: f64 = 0.01;

fn sablier() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sablier"));
    c.stdout(Stdio::null()).stderr(Stdio::piped()).env_remove("SABLIER_FAULT_WRITE");
    c
}

/// `sablier run` of the scene into `dir`, new or resumed (when a checkpoint is there).
fn run_command(dir: &Path) -> Command {
    let mut c = sablier();
    if dir.join("checkpoint.bin").exists() {
        c.args(["run", "--quiet", "--threads", "1", "--resume"]).arg(dir);
    } else {
        c.args(["run", "--quiet", "--threads", "1", "--overwrite", "--out"]).arg(dir);
        for s in SETS {
            c.args(["--set", s]);
        }
    }
    c
}

/// The uninterrupted run, made once for every test of this file, and its wall time.
fn reference_run() -> &'static (tempfile::TempDir, PathBuf, Duration) {
    static DIR: OnceLock<(tempfile::TempDir, PathBuf, Duration)> = OnceLock::new();
    DIR.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("reference");
        let start = std::time::Instant::now();
        let out = run_command(&dir).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        (tmp, dir, start.elapsed())
    })
}

/// The uninterrupted run's folder.
fn reference() -> &'static Path {
    &reference_run().1
}

/// Every file of a run folder below `dir` (relative paths), leaving out temporary files.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_none_or(|x| x != "tmp") {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// The two run folders hold the same outputs bit for bit: every file but run.log, and summary.csv
/// without its timing and memory rows.
fn assert_same_outputs(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(fa, fb, "the same files");
    for f in fa {
        let name = f.to_string_lossy();
        if name == "run.log" {
            continue;
        }
        let (x, y) = (std::fs::read(a.join(&f)).unwrap(), std::fs::read(b.join(&f)).unwrap());
        if name == "summary.csv" {
            let keep = |t: &[u8]| {
                String::from_utf8_lossy(t)
                    .lines()
                    .filter(|l| {
                        !["wall_time,", "steps_per_second,", "grain_steps_per_second,", "peak_memory,"]
                            .iter()
                            .any(|p| l.starts_with(p))
                    })
                    .map(String::from)
                    .collect::<Vec<_>>()
            };
            assert_eq!(keep(&x), keep(&y), "summary.csv");
        } else {
            assert!(x == y, "{name} differs ({} and {} bytes)", x.len(), y.len());
        }
    }
}

/// The time (s) of a checkpoint file's run.
fn checkpoint_time(path: &Path) -> Result<f64, sablier::Error> {
    struct Time;
    impl RunVisitor for Time {
        type Output = f64;
        fn visit<L: SceneLaw>(self, run: Run<L>) -> f64 {
            run.world.time
        }
    }
    checkpoint::visit(path, Time)
}

/// What a reader finds valid in a run folder after a kill: the checkpoint restores, every snapshot
/// the index lists opens, the tables parse; and the time the checkpoint lost, against the latest
/// snapshot on disk (s).
fn check_after_kill(dir: &Path) -> f64 {
    let ckpt = dir.join("checkpoint.bin");
    let t_ckpt = if ckpt.exists() {
        checkpoint_time(&ckpt).unwrap_or_else(|e| panic!("a checkpoint left by a kill must restore: {e}"))
    } else {
        0.0
    };
    for t in ["energy.csv", "discharge.csv", "snapshots/index.csv"] {
        let p = dir.join(t);
        if p.exists() {
            let mut r = csv::ReaderBuilder::new().comment(Some(b'#')).from_path(&p).unwrap();
            for row in r.records() {
                row.unwrap_or_else(|e| panic!("{t}: {e}"));
            }
        }
    }
    let mut t_snap: f64 = 0.0;
    let snaps = dir.join("snapshots");
    if snaps.exists() {
        for e in std::fs::read_dir(&snaps).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "parquet") {
                let (names, cols) =
                    sablier::io::snapshot::read_table(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                assert!(!names.is_empty() && cols.iter().all(|c| c.len() == cols[0].len()));
            }
        }
        let index = std::fs::read_to_string(snaps.join("index.csv")).unwrap_or_default();
        for line in index.lines().skip(1) {
            let cols: Vec<&str> = line.split(',').collect();
            let k: u64 = cols[0].parse().unwrap();
            assert!(snaps.join(format!("grains_{k:06}.parquet")).exists(), "index lists snapshot {k}");
        }
        // The latest snapshot written, listed or not: how far the run had got (its time from
        // the reference run's index: the same run, the same times).
        let mut k = 0;
        while snaps.join(format!("grains_{:06}.parquet", k + 1)).exists() {
            k += 1;
        }
        if snaps.join(format!("grains_{k:06}.parquet")).exists() {
            t_snap = reference_snapshot_time(k).expect("the reference run has every snapshot");
        }
    }
    (t_snap - t_ckpt).max(0.0)
}

/// The time (s) of snapshot `k` of the reference run.
fn reference_snapshot_time(k: u64) -> Option<f64> {
    let index = std::fs::read_to_string(reference().join("snapshots/index.csv")).ok()?;
    index.lines().skip(1).find(|l| l.starts_with(&format!("{k},"))).and_then(|l| l.split(',').nth(2)?.parse().ok())
}

/// Killed with SIGKILL at random moments and aborted half-way through chosen writes, resumed each
/// time: the same outputs and final checkpoint as the uninterrupted run, nothing invalid left
/// behind at any kill, and at most one checkpoint interval (plus the snapshot spacing by which
/// progress is seen) lost at each.
#[test]
fn killed_and_resumed_runs_end_with_the_same_bits() {
    let reference = reference();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("killed");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    let mut kills = 0;
    // Six SIGKILLs at random moments, then four aborts inside the 5th, 40th, 120th and 300th file
    // write of a process (tables, snapshots, frames and checkpoints alike), then to the end.
    for round in 0usize.. {
        let mut cmd = run_command(&dir);
        let abort_at = round.checked_sub(6).and_then(|k| [5, 40, 120, 300].get(k).copied());
        if let Some(n) = abort_at {
            cmd.env("SABLIER_FAULT_WRITE", format!("{n}:abort"));
        }
        let mut child = cmd.spawn().unwrap();
        if round < 6 {
            // A moment within the run whatever the machine's speed: 5-30 % of the uninterrupted
            // run's wall time (a fixed 0.3-3 s let the run finish first on a fast machine).
            std::thread::sleep(reference_run().2.mul_f64(rng.gen_range(0.05..0.3)).max(Duration::from_millis(100)));
            if child.try_wait().unwrap().is_none() {
                child.kill().unwrap();
                kills += 1;
            }
        }
        let status = child.wait().unwrap();
        if status.success() {
            break;
        }
        assert!(round < 40, "the run does not finish");
        let lost = check_after_kill(&dir);
        assert!(
            lost <= CHECKPOINT_INTERVAL + SNAPSHOT_INTERVAL + 1e-9,
            "{lost} s lost at round {round}: more than one checkpoint interval"
        );
    }
    println!("{kills} SIGKILLs landed inside the run");
    assert!(kills >= 3, "only {kills} kills landed inside the run");
    assert_same_outputs(reference, &dir);
}

/// A disk that fills during the run: it stops with exit code 1, naming the file, the error and
/// the checkpoint left, which restores; resumed on a disk with room, the run ends with the
/// uninterrupted run's bits.
#[test]
fn a_full_disk_stops_the_run_with_its_checkpoint_intact() {
    let reference = reference();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("full");
    let out = run_command(&dir).env("SABLIER_FAULT_WRITE", "100:full").output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("No space left on device") && err.contains(".tmp"), "{err}");
    assert!(err.contains("last checkpoint (t = ") && err.contains("is intact") && err.contains("--resume"), "{err}");
    let t = checkpoint_time(&dir.join("checkpoint.bin")).unwrap();
    assert!(t > 0.0 && err.contains(&format!("(t = {t:.4} s)")), "{t} {err}");
    let mut left = vec![dir.clone()];
    while let Some(d) = left.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            assert!(
                p.extension().is_none_or(|x| x != "tmp"),
                "a failed write leaves no temporary file: {}",
                p.display()
            );
            if p.is_dir() {
                left.push(p);
            }
        }
    }
    let out = run_command(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_outputs(reference, &dir);
}

/// The estimate `sablier check` prints bounds what the run used, within a factor of 4: its peak
/// resident memory (summary.csv, VmHWM) and the bytes of its folder.
#[test]
fn the_resource_estimate_bounds_the_run() {
    let reference = reference();
    let scene = sablier::scene::Scene::default_small().with_overrides(&SETS.map(String::from)).unwrap();
    let r = scene.resources();
    let summary = std::fs::read_to_string(reference.join("summary.csv")).unwrap();
    let peak: f64 = summary
        .lines()
        .find(|l| l.starts_with("peak_memory,"))
        .and_then(|l| l.split(',').nth(1)?.parse().ok())
        .expect("summary.csv has peak_memory");
    assert!(peak <= r.memory && r.memory <= 4.0 * peak, "memory: estimate {} B, peak {peak} B", r.memory);
    let used: u64 = files(reference).iter().map(|f| std::fs::metadata(reference.join(f)).unwrap().len()).sum();
    let used = used as f64;
    assert!(used <= r.disk() && r.disk() <= 4.0 * used, "disk: estimate {} B ({r:?}), used {used} B", r.disk());
}
