//! End-to-end tests of scenes and runs: restart identity, reinsertion, and every bad input the
//! hopper issue lists (each must be an error naming the key, never a panic).

use rand::SeedableRng;
use sablier::contact::ThesisContact;
use sablier::io::checkpoint;
use sablier::run::{Phase, Run};
use sablier::scene::Model;
use sablier::scene::{Container, Fill, FillMethod, Geometry, GeometryKind, Grains, Scene, reinsert};
use sablier::{Error, Particles, Vec3};

/// The small hopper of the end-to-end tests ([`sablier::testing::small_hopper_scene`]).
fn small_scene() -> Scene {
    sablier::testing::small_hopper_scene()
}

fn thesis_run(scene: Scene) -> Run<ThesisContact> {
    let dt = scene.time_step().unwrap();
    Run::new(scene, dt).unwrap()
}

fn state_bits(r: &Run<ThesisContact>) -> Vec<u64> {
    let p = &r.world.particles;
    let mut v = vec![r.world.step_count, p.len() as u64];
    for i in 0..p.len() {
        for x in [p.position[i], p.velocity[i], p.omega[i], p.acceleration[i], p.snap[i]] {
            v.extend(x.iter().map(|c| c.to_bits()));
        }
        v.push(p.id[i] as u64);
    }
    v.extend(r.world.neighbours.pair_history.iter().flat_map(|h| h.spring.iter().map(|c| c.to_bits())));
    if let Some(c) = &r.outflow {
        v.extend(c.grains.iter().copied());
    }
    v
}

/// A run of 2N steps and a run of N steps, checkpoint (through bytes), restore and N more steps end
/// with the same bits: positions, velocities, Gear derivatives, contact springs, outflow counts.
/// The checkpoint falls after the opening, so it carries the discharge state too.
#[test]
fn restart_gives_identical_bits() {
    // 2 × 50,000 steps of 1.15 µs: the orifice opens at 3 ms, the first grains are reinserted near
    // 60 ms, the checkpoint falls at 58 ms.
    let n = 50_000;
    let mut straight = thesis_run(small_scene());
    for _ in 0..2 * n {
        straight.step().unwrap();
    }
    let mut first = thesis_run(small_scene());
    for _ in 0..n {
        first.step().unwrap();
    }
    assert_eq!(first.phase, Phase::Discharging, "the checkpoint should fall in the discharge");
    let bytes = checkpoint::to_bytes(&first);
    drop(first);
    let mut resumed = checkpoint::from_bytes::<ThesisContact>(&bytes, "memory").unwrap();
    for _ in 0..n {
        resumed.step().unwrap();
    }
    assert!(straight.world.contact_count() > 0, "the test must exercise contacts");
    assert!(straight.reinserted > 0, "the test must exercise the reinsertion");
    assert_eq!(state_bits(&straight), state_bits(&resumed));
}

/// A truncated or corrupt checkpoint is an error that says so.
#[test]
fn bad_checkpoints_are_errors() {
    let run = thesis_run(small_scene());
    let bytes = checkpoint::to_bytes(&run);
    let msg = |r: Result<Run<ThesisContact>, Error>| match r {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a bad checkpoint was accepted"),
    };
    assert!(msg(checkpoint::from_bytes(&bytes[..bytes.len() / 2], "x")).contains("truncated"));
    let mut corrupt = bytes.clone();
    let k = corrupt.len() - 10;
    corrupt[k] ^= 0x55;
    assert!(msg(checkpoint::from_bytes(&corrupt, "x")).contains("corrupt"));
    assert!(msg(checkpoint::from_bytes(b"hello", "x")).contains("not a sablier checkpoint"));
    assert!(msg(checkpoint::from_bytes(&[], "x")).contains("not a sablier checkpoint"));
}

/// Reinsertion keeps the grain count, creates no overlap (brute-force check over all pairs) and puts
/// every grain inside the container, for every placement rule; dropped grains start at least two
/// largest radii above the packing's highest grain.
#[test]
fn reinsertion_keeps_count_and_creates_no_overlap() {
    use reinsert::ReinsertAt;
    let scene = Scene {
        grains: Grains { count: 800, ..Grains::default() },
        fill: Fill { method: FillMethod::Random, ..Fill::default() },
        ..Scene::default()
    };
    let run0 = thesis_run(scene);
    for at in [ReinsertAt::ColumnTop, ReinsertAt::SurfaceArea, ReinsertAt::Drop] {
        let mut run = run0.clone();
        let c: Container = run.container.clone();
        let p = &mut run.world.particles;
        let n = p.len();
        // Drop 100 grains below the orifice, then reinsert them.
        let which: Vec<usize> = (0..100).map(|k| k * 7).collect();
        for &k in &which {
            p.position[k] = Vec3::new(0.0, 0.0, c.z_orifice - 0.5 - k as f64 * 0.02);
        }
        let top = p.position.iter().map(|x| x.z).fold(f64::MIN, f64::max);
        let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let placed = reinsert::reinsert(p, &which, &c, 1e-4, Vec3::new(0.0, 0.0, -10.0), at, &mut rng);
        assert_eq!(placed.len(), which.len(), "{at:?}: every grain finds a place");
        assert_eq!(p.len(), n);
        for i in 0..n {
            assert!(c.clearance(&p.position[i]) >= p.radius[i], "{at:?}: grain {i} crosses a wall");
            for j in 0..i {
                let d = (p.position[i] - p.position[j]).norm();
                assert!(d >= p.radius[i] + p.radius[j], "{at:?}: grains {i} and {j} overlap after reinsertion");
            }
        }
        for &k in &which {
            assert_eq!(p.velocity[k], Vec3::zeros());
            assert!(p.position[k].z > c.z_orifice);
            if at == ReinsertAt::Drop {
                assert!(p.position[k].z >= top + 2.0 * r_max - 1e-12, "{at:?}: grain {k} not dropped from above");
            }
        }
    }
}

/// A reinsertion planned from the packing's top layers alone (what a distributed run gathers) is
/// the one planned from all its grains, bit for bit, or is refused: for each placement rule and
/// cuts 1-32 largest radii below the highest grain, [`reinsert::place`] on the grains above the
/// cut either returns the same positions and leaves the random generator in the same state, or
/// returns none and leaves the generator untouched. Shallow cuts must be refused (a column's
/// height there may come from a grain below the cut) and deep ones accepted, else the test
/// tests neither branch; claiming a shallow cut complete gives other positions, so the
/// comparison can fail.
#[test]
fn reinsertion_from_the_top_layers_is_the_reinsertion_from_all_grains() {
    use rand::RngCore;
    use reinsert::{ReinsertAt, place, tops};
    let scene = Scene {
        grains: Grains { count: 800, ..Grains::default() },
        fill: Fill { method: FillMethod::Random, ..Fill::default() },
        ..Scene::default()
    };
    let mut run = thesis_run(scene);
    let c: Container = run.container.clone();
    let p = &mut run.world.particles;
    let which: Vec<usize> = (0..60).map(|k| k * 11).collect();
    for &k in &which {
        p.position[k] = Vec3::new(0.0, 0.0, c.z_orifice - 0.5 - k as f64 * 0.02);
    }
    let radii: Vec<f64> = which.iter().map(|&k| p.radius[k]).collect();
    let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
    let top = p.position.iter().map(|x| x.z).fold(f64::MIN, f64::max);
    let all = tops(p, 0..p.len(), c.z_orifice);
    let gap = 1e-4;
    for at in [ReinsertAt::ColumnTop, ReinsertAt::SurfaceArea, ReinsertAt::Drop] {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let whole = place(&all, &radii, r_max, f64::NEG_INFINITY, &c, gap, at, &mut rng).expect("all grains read");
        let after = rng.next_u64();
        let (mut refused, mut accepted) = (0, 0);
        for depth in [1.0, 2.0, 4.0, 8.0, 16.0, 32.0] {
            let cut = top - depth * r_max;
            let some = tops(p, 0..p.len(), cut.max(c.z_orifice));
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
            match place(&some, &radii, r_max, cut, &c, gap, at, &mut rng) {
                Some(places) => {
                    accepted += 1;
                    assert!(places == whole, "{at:?}: other positions from the grains {depth} R_max deep");
                    assert_eq!(rng.next_u64(), after, "{at:?}: other draws from the grains {depth} R_max deep");
                }
                None => {
                    refused += 1;
                    let fresh = rand_chacha::ChaCha8Rng::seed_from_u64(5).next_u64();
                    assert_eq!(rng.next_u64(), fresh, "{at:?}: a refused plan moved the generator");
                }
            }
        }
        assert!(refused > 0 && accepted > 0, "{at:?}: {refused} cuts refused, {accepted} accepted");
        if at == ReinsertAt::ColumnTop {
            let shallow = tops(p, 0..p.len(), top - r_max);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
            let wrong = place(&shallow, &radii, r_max, f64::NEG_INFINITY, &c, gap, at, &mut rng);
            assert!(wrong.as_ref() != Some(&whole), "the top layer alone claimed complete gives the same positions");
        }
    }
}

/// Uniform over the surface's area: on a surface that is flat for x < 0 and inclined at 30° for
/// x > 0 (a square layer of touching grains of one size, whose roughness the two-diameter slope
/// estimate averages out exactly), the inclined half, of the same horizontal area, receives
/// 1/cos 30° = 1.155 times the grains of the flat half. 4,000 placements: the ratio's sampling
/// error is about 3.4 %, so the window [1.07, 1.24] is more than 2σ on each side, and the default
/// rule (ratio 1) falls outside it.
#[test]
fn surface_area_reinsertion_follows_the_slope() {
    use reinsert::ReinsertAt;
    let scene = Scene { geometry: Geometry { theta_deg: 60.0, ..Geometry::default() }, ..Scene::default() };
    let c = scene.container();
    let r = 0.005;
    let z0 = c.z_orifice + 0.15;
    let half = 0.6 * c.radius_at(z0);
    let mut p = Particles::new(false);
    let tan = 30f64.to_radians().tan();
    let steps = (half / (2.0 * r)).floor() as i64;
    for i in -steps..=steps {
        for j in -steps..=steps {
            let (x, y) = (i as f64 * 2.0 * r, j as f64 * 2.0 * r);
            let z = z0 + if x > 0.0 { x * tan } else { 0.0 };
            p.push_sphere(Vec3::new(x, y, z), Vec3::zeros(), Vec3::zeros(), r, 8000.0).unwrap();
        }
    }
    // The grain that is reinserted again and again, sent back below the orifice each time.
    let k = p.len();
    p.push_sphere(Vec3::new(0.0, 0.0, c.z_orifice - 0.1), Vec3::zeros(), Vec3::zeros(), r, 8000.0).unwrap();
    let mut count = |at: ReinsertAt| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut flat, mut inclined) = (0u32, 0u32);
        while flat + inclined < 4_000 {
            let placed = reinsert::reinsert(&mut p, &[k], &c, 1e-4, Vec3::new(0.0, 0.0, -10.0), at, &mut rng);
            assert_eq!(placed, vec![k]);
            let x = p.position[k];
            // Only the interior of the two halves, away from the kink and the layer's edges.
            if x.y.abs() < half - 4.0 * r && x.x.abs() < half - 4.0 * r && x.x.abs() > 4.0 * r {
                if x.x > 0.0 { inclined += 1 } else { flat += 1 }
            }
            p.position[k] = Vec3::new(0.0, 0.0, c.z_orifice - 0.1);
        }
        inclined as f64 / flat as f64
    };
    // The disc is drawn at the highest grain's height, wider than the layer: points off the layer
    // land on the plate or the cone and are not counted.
    let area = count(ReinsertAt::SurfaceArea);
    assert!((1.07..=1.24).contains(&area), "surface_area: inclined/flat {area}");
    let uniform = count(ReinsertAt::ColumnTop);
    assert!((0.92..=1.08).contains(&uniform), "column_top: inclined/flat {uniform}");
}

/// In a running discharge the grain count stays constant, grains leave and come back.
#[test]
fn steady_discharge_keeps_grain_count() {
    let mut run = thesis_run(small_scene());
    while !run.finished() {
        run.step().unwrap();
        assert_eq!(run.world.particles.len(), 150);
    }
    let out = run.outflow.as_ref().unwrap().total();
    assert!(out > 0 && run.reinserted > 0, "discharged {out}, reinserted {}", run.reinserted);
    // Conservation: every counted grain was reinserted or still lies below the counting plane.
    let plane = run.container.z_orifice - run.scene.reinsert_below();
    let below = run.world.particles.position.iter().filter(|x| x.z < plane).count() as u64;
    assert_eq!(out, run.reinserted + below);
}

/// A flat-bottomed silo (Θ = 0) discharges through its orifice only: while it runs, no grain lies
/// just below the floor (z in (−3R, −R)) farther from the axis than the orifice radius plus R (a
/// grain leaving through the hole drifts less than that in the 2R it takes to get there; one
/// pushed through the floor would be anywhere), no grain escapes, and grains leave and come back.
#[test]
fn flat_bottomed_silo_discharges_through_the_orifice_only() {
    let mut scene = small_scene();
    scene.geometry = Geometry {
        kind: GeometryKind::Silo,
        theta_deg: 0.0,
        orifice_diameter: 0.05,
        top_radius: Some(0.05),
        height: Some(0.1),
        ..Geometry::default()
    };
    scene.fill.settle_max_time = 0.05;
    scene.fill.settle_min_time = 0.04;
    let mut run = thesis_run(scene);
    let r = run.scene.grains.radius;
    let r_o = run.container.orifice_radius;
    let mut steps = 0;
    while !run.finished() {
        run.step().unwrap();
        steps += 1;
        if steps % 100 == 0 {
            for x in &run.world.particles.position {
                if x.z < -r && x.z > -3.0 * r {
                    let rad = x.x.hypot(x.y);
                    assert!(rad < r_o + r, "grain at r = {rad} m just below the floor, t = {}", run.world.time);
                }
            }
        }
    }
    let out = run.outflow.as_ref().unwrap().total();
    assert!(out > 20 && run.reinserted > 0, "discharged {out}, reinserted {}", run.reinserted);
}

fn error_of(scene: Scene) -> String {
    match scene.validate() {
        Err(e) => e.to_string(),
        Ok(()) => panic!("accepted: {scene:?}"),
    }
}

/// Every bad input of the issue is an error that names the key, the value and the allowed range.
#[test]
fn bad_inputs_name_the_key() {
    let base = Scene::default;
    let mut s = base();
    s.grains.radius = -5e-3;
    assert!(error_of(s).contains("`grains.radius`: -0.005"));
    let mut s = base();
    s.grains.radius = 0.0;
    assert!(error_of(s).contains("`grains.radius`"));
    let mut s = base();
    s.grains.density = 0.0;
    assert!(error_of(s).contains("`grains.density`: 0 (allowed: a finite value > 0 kg/m³)"));
    let mut s = base();
    if let Model::Thesis(k) = &mut s.model {
        k.e = -1.0;
    }
    assert!(error_of(s).contains("`model.e`"));
    let mut s = base();
    s.model = Model::Liggghts(sablier::contact::LiggghtsKeys { young: 0.0, ..Default::default() });
    assert!(error_of(s).contains("`model.young`"));
    let mut s = base();
    if let Model::Thesis(k) = &mut s.model {
        k.mu_dynamic = 0.9;
    }
    assert!(error_of(s).contains("`model.mu_dynamic`: 0.9 (allowed: 0 <= mu_dynamic <= mu_static = 0.8)"));
    let mut s = base();
    s.geometry.top_radius = Some(0.1);
    s.geometry.orifice_diameter = 0.3;
    assert!(error_of(s).contains("`geometry.orifice_diameter`"));
    let mut s = base();
    s.geometry.top_radius = Some(0.1);
    assert!(error_of(s).contains("`grains.count`: 20000 (allowed: at most"));
    let mut s = base();
    s.grains.radius = f64::NAN;
    assert!(error_of(s).contains("`grains.radius`: NaN"));
    // Wall friction: its own range, and only the keys of the chosen law.
    let mut s = base();
    if let Model::Thesis(k) = &mut s.model {
        k.wall_mu_static = Some(0.2);
    }
    assert!(
        error_of(s).contains("`model.wall_mu_dynamic`: 0.6 (allowed: 0 <= wall_mu_dynamic <= wall_mu_static = 0.2)")
    );
    let e = Scene::from_toml_str("[model]\nwall_friction = 0.3\n", "s.toml").unwrap_err().to_string();
    assert!(e.contains("unknown field `wall_friction`") && e.contains("model.kind = \"thesis\""), "{e}");
    s = base();
    s.model = Model::Liggghts(sablier::contact::LiggghtsKeys { wall_friction: Some(-0.3), ..Default::default() });
    assert!(error_of(s).contains("`model.wall_friction`"));
    // Clump keys: members only for shape = "clump", Verlet not for clumps.
    let mut s = base();
    s.grains.members = vec![[0.0, 0.0, 0.0, 0.005]];
    assert!(error_of(s).contains("`grains.members`"));
    let mut s = base();
    s.grains.shape = sablier::scene::Shape::Dimer;
    s.integration.integrator = sablier::scene::IntegratorKind::Verlet;
    assert!(error_of(s).contains("`integration.integrator`"));
    // Θ = 0 is a flat-bottomed silo; a hopper needs a cone.
    let mut s = base();
    s.geometry.theta_deg = 0.0;
    assert!(error_of(s).contains("`geometry.theta_deg`: 0 (allowed: an angle in (0, 90) degrees)"));
    let mut s = base();
    s.geometry.kind = GeometryKind::Silo;
    s.geometry.theta_deg = -5.0;
    assert!(
        error_of(s)
            .contains("`geometry.theta_deg`: -5 (allowed: an angle in [0, 90) degrees (0: a flat-bottomed silo)")
    );
    let mut s = base();
    s.grains.shape = sablier::scene::Shape::Clump;
    assert!(error_of(s).contains("`grains.members`: none"));
}

/// The wall friction keys reach the grain-wall law, and only it.
#[test]
fn wall_friction_sets_the_wall_law_only() {
    let mut scene = small_scene();
    let Model::Thesis(k) = &mut scene.model else { panic!("a thesis scene") };
    (k.wall_mu_static, k.wall_mu_dynamic) = (Some(0.3), Some(0.2));
    let run = thesis_run(scene);
    assert_eq!((run.world.wall_law.tangential.mu_static, run.world.wall_law.tangential.mu_dynamic), (0.3, 0.2));
    assert_eq!((run.world.law.tangential.mu_static, run.world.law.tangential.mu_dynamic), (0.8, 0.6));
}

/// A time step beyond the stability limit is an error that prints the numbers.
#[test]
fn unstable_time_step_is_an_error_with_numbers() {
    let mut s = Scene::default();
    s.integration.dt = Some(1e-5);
    let advice = s.advice().unwrap();
    let e = advice.check(s.time_step().unwrap()).unwrap_err().to_string();
    assert!(e.contains("1.000e-5 s is beyond the stability limit") && e.contains("--force"), "{e}");
}

/// Unknown or misspelt keys are errors naming the key and the nearest known one.
#[test]
fn misspelt_keys_suggest_the_nearest() {
    let e = Scene::from_toml_str("[grains]\ndensty = 8000.0\n", "bad.toml").unwrap_err().to_string();
    assert!(e.contains("unknown field `densty`") && e.contains("did you mean `density`?"), "{e}");
    assert!(e.contains("line 2"), "the error gives the line: {e}");
    let e = Scene::from_toml_str("sed = 3\n", "bad.toml").unwrap_err().to_string();
    assert!(e.contains("did you mean `seed`?"), "{e}");
    let e = Scene::from_toml_str("[geometry]\nkind = \"funnel\"\n", "bad.toml").unwrap_err().to_string();
    assert!(e.contains("funnel") && e.contains("hopper"), "{e}");
    let e = Scene::from_toml_str("[grains]\ncount = -3\n", "bad.toml").unwrap_err().to_string();
    assert!(e.contains("count"), "{e}");
}

/// A grain pushed through the cone wall, or a NaN, stops the run with an error naming the grain
/// and the step.
#[test]
fn escaping_or_nan_grain_stops_the_run() {
    let mut run = thesis_run(small_scene());
    let c = run.container.clone();
    let id = run.world.particles.id[5];
    // Outside the cone, at mid height, by 3 cm.
    let z = 0.5 * (c.z_orifice + c.z_cone_top);
    run.world.particles.position[5] = Vec3::new(z / c.theta.tan() + 0.03, 0.0, z);
    let e = (0..10_000).find_map(|_| run.step().err()).expect("an error").to_string();
    assert!(e.contains(&format!("grain {id} at step")) && e.contains("through the cone wall"), "{e}");

    let mut run = thesis_run(small_scene());
    run.world.particles.velocity[3].x = f64::NAN;
    let id = run.world.particles.id[3];
    let e = run.step().unwrap_err().to_string();
    assert!(e.contains(&format!("grain {id} at step 1")) && e.contains("non-finite"), "{e}");
}

/// The written-out default scene is the built-in one.
#[test]
fn small_hopper_file_is_the_builtin_scene() {
    let s = Scene::from_file(std::path::Path::new("scenes/small_hopper.toml")).unwrap();
    assert_eq!(Scene { name: "default".into(), ..s }, Scene::default_small());
}

/// Every shipped scene parses and validates, and its time step is stable.
#[test]
fn shipped_scenes_are_valid() {
    let mut count = 0;
    for dir in ["scenes", "scenes/thesis", "scenes/liggghts"] {
        let Ok(entries) = std::fs::read_dir(dir) else { continue };
        for e in entries {
            let path = e.unwrap().path();
            if path.extension().is_some_and(|x| x == "toml") {
                let s = Scene::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                let advice = s.advice().unwrap();
                advice.check(s.time_step().unwrap()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                count += 1;
            }
        }
    }
    assert!(count >= 14, "expected the thesis cases, found {count} scenes");
}

/// Checkpoint format 7 (format 6 and the rolling springs) stores the scene as TOML text and no
/// law: it reads back to the same run,
/// its laws taken from its scene (a law changed in memory before writing comes back as the scene
/// says); formats 1-2, 3 and 4 (the scene field by field) and 5 (the laws field by field) are refused
/// with a message naming the sablier that reads them, and a later version is refused naming the
/// version read.
#[test]
fn older_checkpoint_formats_are_refused_by_name() {
    let mut run = thesis_run(small_scene());
    for _ in 0..2_000 {
        run.step().unwrap();
    }
    assert!(!run.world.neighbours.reach().is_empty(), "a build sets the reach");
    let header = |version: u32, payload: &[u8]| {
        let mut bytes = b"SABLIER\0".to_vec();
        bytes.extend_from_slice(&version.to_le_bytes());
        bytes.push(0);
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
        bytes.extend_from_slice(payload);
        bytes
    };
    let new = checkpoint::from_bytes::<ThesisContact>(&checkpoint::to_bytes(&run), "v6").unwrap();
    assert_eq!(new.world.neighbours.reach(), run.world.neighbours.reach());
    assert_eq!(new.scene, run.scene, "the scene reads back from its text exactly");
    assert_eq!(new.world.particles.position, run.world.particles.position);
    assert_eq!(new.world.law, run.world.law);
    let mut tampered = run.clone();
    tampered.world.law.tangential.stiffness = 1234.0;
    tampered.world.wall_law.tangential.mu_static = 0.01;
    let back = checkpoint::from_bytes::<ThesisContact>(&checkpoint::to_bytes(&tampered), "v6").unwrap();
    assert_eq!((back.world.law, back.world.wall_law), run.scene.laws::<ThesisContact>().unwrap(), "the scene's laws");
    for (old, commit) in [(1, "bb2ba8c"), (2, "37c6a08"), (3, "e59b15b"), (4, "e59b15b"), (5, "7f881da")] {
        let bytes = header(old, &bincode::serialize(&run).unwrap());
        let Err(e) = checkpoint::from_bytes::<ThesisContact>(&bytes, "old") else {
            panic!("version {old} must be refused")
        };
        assert!(e.to_string().contains(&format!("format version {old}")) && e.to_string().contains(commit), "{e}");
    }
    // Format 6 (the run and the reach, written before rolling resistance) still reads, without
    // rolling springs; a later version is refused naming the versions read.
    let v6 = header(6, &bincode::serialize(&(&run, run.world.neighbours.reach())).unwrap());
    let back = checkpoint::from_bytes::<ThesisContact>(&v6, "v6").unwrap();
    assert_eq!(back.world.particles.position, run.world.particles.position);
    assert_eq!(back.world.neighbours.reach(), run.world.neighbours.reach());
    assert!(back.world.neighbours.pair_rolling.is_empty());
    let v8 = header(8, &bincode::serialize(&run).unwrap());
    let Err(e) = checkpoint::from_bytes::<ThesisContact>(&v8, "v8") else { panic!("a version 8 file must be refused") };
    assert!(e.to_string().contains("versions 6 to 7"), "{e}");
}

/// Outside the library's own tests the list of laws holds the thesis, LIGGGHTS and Hertz-Mindlin laws (the
/// toy law of `scene::law::tests` is built for those tests only).
#[test]
fn the_list_of_laws_outside_the_tests() {
    assert_eq!(Model::kinds(), ["thesis", "liggghts", "hertz_mindlin"]);
    assert_eq!(Model::tags(), [0, 1, 2]);
    let e = Scene::from_toml_str("[model]\nkind = \"toy\"\n", "s.toml").unwrap_err().to_string();
    assert!(e.contains("unknown model.kind `toy`, expected one of `thesis`, `liggghts`, `hertz_mindlin`"), "{e}");
}

/// The checkpoints kept in `tests/data/checkpoints/`, one per format version ever written
/// (issue 23): each either resumes or is refused naming the sablier that reads it. `v6.bin` is a
/// 60-grain run of the built-in scene (its scene beside it, `v6.scene.toml`) stopped by a full disk
/// at t = 0.04 s, written on 2026-12-22 (the engine of 00d07fc); resumed to its end it must give
/// the same grains, bit for bit, as a fresh run of that scene, so it also guards the engine's bits.
/// `v1.bin`-`v5.bin` were written on 2026-12-22 by the last sablier of each format (bb2ba8c,
/// 37c6a08, 40784de, e59b15b, 7f881da, each built from its commit: the last checkpoint of a 60-grain
/// run of its built-in scene with 0.2 s of discharge, 45-46 kB): each must be refused with a message
/// that names its version and that commit. `v7.bin` (format 7, the rolling springs after the run)
/// is the same run with EPSD rolling resistance (μ_r = 0.1, `v7.scene.toml`), written on 2026-12-22
/// by the engine of 2baafb3 plus the rolling resistance (`SABLIER_FAULT_WRITE=7:full sablier run
/// v7.scene.toml`): it carries wound springs, and resumes to the bits of a fresh run too.
#[test]
fn stored_checkpoints_resume_or_are_refused() {
    let dir = std::path::Path::new("tests/data/checkpoints");
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|x| x != "bin") {
            continue;
        }
        seen += 1;
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let version: u32 = name.trim_start_matches('v').parse().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes[8..12], version.to_le_bytes(), "{name}: the header's version");
        if version < 6 {
            let commit = ["bb2ba8c", "37c6a08", "e59b15b", "e59b15b", "7f881da"][version as usize - 1];
            let Err(e) = checkpoint::read::<ThesisContact>(&path) else { panic!("{name} must be refused") };
            let e = e.to_string();
            assert!(e.contains(&format!("format version {version}")) && e.contains(commit), "{name}: {e}");
            continue;
        }
        let mut run = checkpoint::read::<ThesisContact>(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(run.world.time > 0.0 && !run.finished(), "{}: a run stopped half-way", path.display());
        if version >= 7 {
            let nl = &run.world.neighbours;
            assert!(nl.pair_rolling.iter().chain(&nl.wall_rolling).any(|s| s.norm() > 0.0), "{name}: wound springs");
        }
        while !run.finished() {
            run.steps(1000).unwrap();
        }
        let scene = Scene::from_file(&path.with_extension("scene.toml")).unwrap();
        let dt = scene.time_step().unwrap();
        let mut fresh = Run::<ThesisContact>::new(scene, dt).unwrap();
        while !fresh.finished() {
            fresh.steps(1000).unwrap();
        }
        assert_eq!(run.world.step_count, fresh.world.step_count);
        assert!(
            run.world.particles.position == fresh.world.particles.position
                && run.world.particles.velocity == fresh.world.particles.velocity,
            "{}: resumed and fresh runs differ; if the engine's results were changed on purpose, make the \
             file again (see this test's doc)",
            path.display()
        );
    }
    assert_eq!(seen, 7, "a stored checkpoint of each version 1-7");
}
