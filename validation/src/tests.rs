//! Our engine against the stored LIGGGHTS 3.8 results (reference-data/liggghts/), without LIGGGHTS
//! installed. `sablier validate liggghts collisions --live` re-runs LIGGGHTS for the same cases.

use super::liggghts;

/// Binary collisions (sphere-sphere and sphere-plane, head-on and oblique, with spin, sticking and
/// sliding): final velocities, angular velocities and contact duration. Both codes integrate the
/// same law (`hertz tangential history`) with velocity Verlet at the same time step from the same
/// initial state, so they agree to rounding: the tolerance 1e-6 (relative to the case's speed, spin
/// or duration) is the bound; the measured differences are below 1e-15.
#[test]
fn binary_collisions_match_liggghts() {
    let text = std::fs::read_to_string("reference-data/liggghts/collisions.csv").unwrap();
    assert!(text.contains("LIGGGHTS-PUBLIC 3.8"), "provenance header names the LIGGGHTS version");
    let reference = liggghts::read_reference(&text);
    let cases = liggghts::collision_cases();
    let mut compared = 0;
    for c in &cases {
        let ours = liggghts::run_sablier(c).unwrap();
        let rows = liggghts::compare(c, &ours, &reference, crate::validate::COLLISION_TOLERANCE);
        assert_eq!(rows.len(), 13, "{}: every quantity has a reference value", c.name);
        for r in &rows {
            assert!(r.agrees(), "{} {}: LIGGGHTS {:e}, sablier {:e}", r.case, r.quantity, r.liggghts, r.sablier);
        }
        compared += rows.len();
    }
    assert_eq!(compared, 13 * cases.len());
}

/// The duration estimator on a synthetic gap series that crosses zero at samples 1.5 and 4.5:
/// 3 samples of 0.1 s.
#[test]
fn duration_from_gaps_interpolates_crossings() {
    let gaps = [1.0, 0.5, -0.5, -1.0, -0.5, 0.5, 1.0];
    assert!((liggghts::duration_from_gaps(&gaps, 0.1) - 0.3).abs() < 1e-12);
}

/// A sphere released onto an inclined plane (LIGGGHTS: an STL mesh of two triangles; sablier: an
/// analytic plane), rolling (θ = 20°, μ = 0.6) and sliding (θ = 30°, μ = 0.1): position, velocity
/// and spin at 10 times over 0.1 s. Same law, integrator and time step: they agree to rounding
/// (measured ≤ 2e-14 relative); tolerance 1e-6. The rolling case also meets the analytic
/// x = (5/7) g sin θ t²/2 (tests/analytic.rs checks that law on its own). With rolling resistance
/// μ_r = 0.1: CDT rolling at 20° agrees to rounding too (2.7e-14, tolerance 1e-6); EPSD (η_r = 0.3)
/// rolling at 20° and resting at 4° within 1.5e-5 and 3.9e-4 (`INCLINE_EPSD_TOLERANCE`, 1e-3);
/// EPSD2 (LIGGGHTS `epsd2`: k_r = k_t R*², no dashpot) within 5.7e-7 and 6.7e-5, same tolerance.
#[test]
fn incline_matches_liggghts_mesh() {
    let text = std::fs::read_to_string("reference-data/liggghts/incline.csv").unwrap();
    let reference = liggghts::read_reference(&text);
    for c in super::incline::incline_cases() {
        let ours = super::incline::run_sablier_incline(&c).unwrap();
        let rows = super::incline::compare_incline(&c, &ours, &reference, c.tolerance());
        assert_eq!(rows.len(), 90, "{}: every quantity has a reference value", c.name);
        for r in &rows {
            assert!(r.agrees(), "{} {}: LIGGGHTS {:e}, sablier {:e}", r.case, r.quantity, r.liggghts, r.sablier);
        }
    }
}

/// Case 3, a packing of 3,000 grains settling in the closed cone (D = 12R), and a shortened case 4,
/// its first 0.6 s of discharge, against the stored LIGGGHTS runs of the same initial grains.
///
/// Settling: the kinetic energy at six times, the packing fraction, the cone's normal force in five
/// height bands and the plate's load. The settling is chaotic once grains collide, so the codes can
/// only agree as realisations do: σ is the scatter of five of our own realisations (initial
/// positions shifted by up to 0-4 nm); the 13 rows are asserted jointly, each within t σ√2 with the
/// Bonferroni-corrected 99 % quantile t = 9.219 (4 dof, `hopper::T99_4DOF_FAMILY13`), plus the
/// faceting error of LIGGGHTS' STL cone (5e-4 relative, `hopper::FACETING`). Discharge: the rate
/// over 0.3-0.6 s after the opening within the combined 2σ of the block errors of both codes
/// (LIGGGHTS' from its stored series of remaining grains).
#[test]
fn hopper_settling_and_short_discharge_match_liggghts() {
    use crate::validate::hopper;
    let text = std::fs::read_to_string("reference-data/liggghts/hopper.csv").unwrap();
    assert!(text.contains("LIGGGHTS-PUBLIC 3.8"), "provenance header names the LIGGGHTS version");
    let reference = liggghts::read_reference(&text);
    let full = hopper::hopper_cases().into_iter().find(|c| c.d_over_r == 12.0).unwrap();
    let short = hopper::HopperCase { discharge: 0.6, ..full.clone() };
    let ours = hopper::sablier_side(&short, true).unwrap();
    let rows = hopper::compare_settling(&short, &ours, &reference);
    assert_eq!(rows.len(), 6 + 1 + 5 + 1, "every settling quantity has a reference value");
    let joint = |r: &liggghts::Row| {
        (r.tolerance - hopper::FACETING) * hopper::T99_4DOF_FAMILY13 / hopper::T99_4DOF + hopper::FACETING
    };
    for r in &rows {
        println!(
            "{} {}: LIGGGHTS {:.4e}, sablier {:.4e}, relative difference {:.2e} (joint tolerance {:.2e})",
            r.case,
            r.quantity,
            r.liggghts,
            r.sablier,
            r.difference,
            joint(r)
        );
    }
    for r in &rows {
        assert!(
            r.difference <= joint(r),
            "{} {}: LIGGGHTS {:e}, sablier {:e} ({:.2e} > {:.2e})",
            r.case,
            r.quantity,
            r.liggghts,
            r.sablier,
            r.difference,
            joint(r)
        );
    }
    let lig =
        hopper::rate_of_series(&hopper::reference_series_of(&full.name, &reference, "remaining"), 0.3, 0.6).unwrap();
    let ours_rate = hopper::rate_of_series(&ours[0].remaining, 0.3, 0.6).unwrap();
    let sigma = (ours_rate.value - lig.value).abs() / (ours_rate.error.powi(2) + lig.error.powi(2)).sqrt();
    println!(
        "rate 0.3-0.6 s: LIGGGHTS {:.1} ± {:.1}, sablier {:.1} ± {:.1} grains/s ({sigma:.2} σ)",
        lig.value, lig.error, ours_rate.value, ours_rate.error
    );
    assert!(sigma <= 2.0, "discharge rates differ by {sigma:.2} σ");
}

/// Clump drops (a tilted dimer landing on one end and tipping, a spinning trimer), LIGGGHTS
/// `fix multisphere` against our clumps, both with `hertz tangential history` at dt = 1e-6 s:
/// body centre, velocity and ω at 10 times. The integrators differ (our Gear-5, LIGGGHTS' rigid
/// scheme), so the codes cannot agree to rounding; the bound 2e-3 (relative to distance travelled,
/// largest speed, largest spin) is set about 3× above the measured 6.9e-4 and must stay well above
/// our own time-step error, checked here too: the same runs at dt/4 differ from those at dt by
/// 1.0e-4 and 2.0e-4 (first order: the contact onsets and the stick-slip switches are not smooth,
/// which Gear-5's higher derivatives do not follow), asserted below a fifth of the bound.
#[test]
fn clump_drops_match_liggghts_multisphere() {
    use crate::validate::clumps;
    let text = std::fs::read_to_string("reference-data/liggghts/clumps.csv").unwrap();
    assert!(text.contains("LIGGGHTS-PUBLIC 3.8"), "provenance header names the LIGGGHTS version");
    let reference = liggghts::read_reference(&text);
    for c in clumps::clump_drop_cases() {
        let ours = clumps::run_sablier_clump(&c, &reference, c.dt).unwrap();
        let rows = clumps::compare_clump(&c, &ours, &reference, crate::validate::CLUMP_TOLERANCE);
        assert_eq!(rows.len(), 90, "{}: every sample has a reference value", c.name);
        let worst = rows.iter().map(|r| r.difference).fold(0.0, f64::max);
        // Our own error: dt against dt/4, measured on the same scales.
        let fine = clumps::run_sablier_clump(&c, &reference, c.dt / 4.0).unwrap();
        let as_reference: Vec<(String, String, f64)> = reference
            .iter()
            .filter(|(n, q, _)| n == &c.name && q.starts_with("start_"))
            .cloned()
            .chain(fine.iter().map(|(q, v)| (c.name.clone(), q.clone(), *v)))
            .collect();
        let own = clumps::compare_clump(&c, &ours, &as_reference, crate::validate::CLUMP_TOLERANCE)
            .iter()
            .map(|r| r.difference)
            .fold(0.0, f64::max);
        println!("{}: largest difference to LIGGGHTS {worst:.2e}, ours dt vs dt/4 {own:.2e}", c.name);
        for r in &rows {
            assert!(r.agrees(), "{} {}: LIGGGHTS {:e}, sablier {:e}", r.case, r.quantity, r.liggghts, r.sablier);
        }
        assert!(own < 4e-4, "{}: our time-step error {own:e} is not small against the tolerance", c.name);
    }
}

/// A small packing: 100 touching dimers inserted by LIGGGHTS at random orientations settle for
/// 0.4 s in a 60 mm box; we start from LIGGGHTS' inserted state. Translational kinetic energy, mean
/// centre height and highest member top at 8 times. The settling is chaotic, so the bound of each
/// row is the spread of five of our realisations (centres moved by 1-5 nm), t σ √2 / |L|, plus the
/// drop cases' 2e-3 for the early, still deterministic samples; asserted jointly over the 24 rows
/// (t = 10.80, Bonferroni at 99 %), the per-row verdicts (t = 4.604) printed.
#[test]
fn dimer_packing_matches_liggghts_multisphere_statistically() {
    use crate::validate::{clumps, hopper};
    let text = std::fs::read_to_string("reference-data/liggghts/clumps.csv").unwrap();
    let reference = liggghts::read_reference(&text);
    let c = clumps::clump_pack_case();
    let mut runs = vec![clumps::run_sablier_pack(&c, &reference, 0.0).unwrap()];
    for shift in clumps::PACK_SHIFTS {
        runs.push(clumps::run_sablier_pack(&c, &reference, shift).unwrap());
    }
    let rows = clumps::compare_pack(&c, &runs, &reference, clumps::T99_4DOF_FAMILY24);
    assert_eq!(rows.len(), 24, "every sample has a reference value");
    let per_row = clumps::compare_pack(&c, &runs, &reference, hopper::T99_4DOF);
    println!("{} of 24 rows within their own 99 % bound", per_row.iter().filter(|r| r.agrees()).count());
    for r in &rows {
        println!(
            "{} LIGGGHTS {:.6e} sablier {:.6e} difference {:.2e} bound {:.2e}",
            r.quantity, r.liggghts, r.sablier, r.difference, r.tolerance
        );
        assert!(r.agrees(), "{}: LIGGGHTS {:e}, sablier {:e}", r.quantity, r.liggghts, r.sablier);
    }
    // The settled packing itself, more tightly than the joint bound (which allows 28 % there): the
    // last mean height within 3 % (measured 1.9 %; the spread σ of our realisations is 1.8 %).
    let last = rows.iter().find(|r| r.quantity == "mean_z@8").unwrap();
    assert!(last.difference < 0.03, "settled mean height {} vs {}", last.sablier, last.liggghts);
}

/// Fuzzing the LIGGGHTS outputs the harness parses (issue 23): a `dump custom` text of a hopper
/// frame (11 columns) and of a clump frame (10), a log with its `RESULT` and `Loop time of` lines,
/// a `gap.txt`, and a stored reference table, each mutated 1-3 times (a number replaced by NaN,
/// ±inf, 1e±308, 2^64, a word; a line deleted, duplicated or cut; the text truncated; a byte
/// flipped) and given to `dump_frames`, `frame_of_rows`, `body_state`, `collision_result`,
/// `loop_time` and `read_reference`. No panic, every input answered within 1 s (microseconds in
/// practice), and what comes back is consistent: a hopper frame's columns of equal length with
/// ids from LIGGGHTS' 1-based ones, a collision result finite or an error saying what is wrong.
/// 300 inputs of each here; `SABLIER_FUZZ_CASES=N cargo test --release --bin sablier fuzz_liggghts
/// -- --nocapture` tries N and prints the counts.
#[test]
fn fuzz_liggghts_outputs() {
    use rand::{Rng, SeedableRng};
    let n: usize = std::env::var("SABLIER_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(300);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(20261222);
    let atoms = |cols: usize, k: usize| {
        let mut t = format!(
            "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{k}\nITEM: BOX BOUNDS ff ff ff\n-0.1 0.1\n-0.1 0.1\n0 0.5\nITEM: ATOMS id",
            1000
        );
        for c in 1..cols {
            t += &format!(" c{c}");
        }
        t.push('\n');
        for i in 1..=k {
            let row: Vec<String> = std::iter::once(i.to_string())
                .chain((1..cols).map(|c| format!("{:e}", 1e-3 * (i * c) as f64)))
                .collect();
            t += &(row.join(" ") + "\n");
        }
        t
    };
    let hopper = atoms(11, 40) + &atoms(11, 40).replace("\n1000\n", "\n2000\n");
    let clump = atoms(10, 3);
    let log = "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)\nLoop time of 1.25 on 1 procs for 100 steps with 2 atoms\n\
               RESULT 1 0 0 0 0 0 -1 0 0 0 0 0\nLoop time of 0.5 on 1 procs for 50 steps with 2 atoms\n";
    let gaps: String = (0..200).map(|k| format!("{:e}\n", 1e-4 * ((k as f64) - 100.0).abs() - 5e-3)).collect();
    let reference = "# LIGGGHTS 3.8.0, 2026-12-12\ncase,quantity,value\nhead_on,v1x,-0.5\nhead_on,duration,1.2e-4\n";
    let values = ["nan", "inf", "-inf", "1e308", "-1e308", "1e-308", "18446744073709551616", "word", "", "-0"];
    let mutate = |rng: &mut rand_chacha::ChaCha8Rng, text: &str| -> String {
        let mut t = text.to_string();
        for _ in 0..rng.gen_range(1..=3) {
            let mut lines: Vec<String> = t.lines().map(String::from).collect();
            match rng.gen_range(0..6) {
                0 if !lines.is_empty() => {
                    // A number or word replaced.
                    let k = rng.gen_range(0..lines.len());
                    let mut words: Vec<String> = lines[k].split(' ').map(String::from).collect();
                    let j = rng.gen_range(0..words.len());
                    words[j] = values[rng.gen_range(0..values.len())].to_string();
                    lines[k] = words.join(" ");
                }
                1 if !lines.is_empty() => {
                    lines.remove(rng.gen_range(0..lines.len()));
                }
                2 if !lines.is_empty() => {
                    let k = rng.gen_range(0..lines.len());
                    lines.insert(k, lines[k].clone());
                }
                3 if !lines.is_empty() => {
                    let k = rng.gen_range(0..lines.len());
                    let cut = rng.gen_range(0..=lines[k].len());
                    lines[k] = lines[k].chars().take(cut).collect();
                }
                4 => {
                    let cut = rng.gen_range(0..=t.len());
                    return t.chars().take(cut).collect();
                }
                _ => {
                    let mut b = t.clone().into_bytes();
                    if !b.is_empty() {
                        let k = rng.gen_range(0..b.len());
                        b[k] ^= 1 << rng.gen_range(0..7);
                    }
                    lines = String::from_utf8_lossy(&b).lines().map(String::from).collect();
                }
            }
            t = lines.join("\n") + "\n";
        }
        t
    };
    let (mut frames, mut results, mut refused, mut rows) = (0usize, 0usize, 0usize, 0usize);
    let mut slowest = std::time::Duration::ZERO;
    for case in 0..n {
        let start = std::time::Instant::now();
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            for (k, f) in liggghts::dump_frames(&mutate(&mut rng, &hopper)).iter().enumerate() {
                let frame = super::hopper::peer::frame_of_rows(k as f64, &f.1);
                let m = frame.id.len();
                assert!(frame.radius.len() == m && frame.position.len() == m && frame.velocity.len() == m);
                assert!(frame.omega.len() == m && frame.id.iter().all(|&i| i < u32::MAX));
                frames += 1;
            }
            for f in liggghts::dump_frames(&mutate(&mut rng, &clump)) {
                let _ = super::clumps::body_state(&f.1, &[0.005, 0.005, 0.004]);
            }
            match liggghts::collision_result(&mutate(&mut rng, log), &mutate(&mut rng, &gaps), 1e-6) {
                Ok(r) => {
                    assert!(
                        r.v1.iter().chain(r.w1.iter()).chain(r.v2.iter()).chain(r.w2.iter()).all(|x| x.is_finite())
                    );
                    results += 1;
                }
                Err(what) => {
                    assert!(what.contains("RESULT"), "{what}");
                    refused += 1;
                }
            }
            let t = super::hopper::peer::loop_time(&mutate(&mut rng, log));
            assert!(t.is_finite() && t >= 0.0, "loop time {t}");
            rows += liggghts::read_reference(&mutate(&mut rng, reference)).len();
        }));
        let took = start.elapsed();
        slowest = slowest.max(took);
        assert!(outcome.is_ok(), "case {case} panicked");
        assert!(took.as_secs_f64() < 1.0, "case {case} took {took:?}");
    }
    println!(
        "{n} inputs of each: {frames} hopper frames read, {results} collision results and {refused} refused, \
         {rows} reference rows; slowest input {slowest:?}"
    );
    assert!(frames > 0 && results > 0 && refused > 0, "the mutations must leave some inputs valid and spoil others");
}

/// Chung & Ooi's tests 1-8 with Hertz-Mindlin (`sablier validate benchmarks`,
/// [`crate::validate::benchmarks`]): every case against its theory (Hertz's duration and peak
/// overlap, the set restitution, impulse theory where the contact slides throughout, with the
/// tolerances stated there) and against the stored LIGGGHTS 3.8 results of the same cases (same
/// law, integrator and step: 1e-6 on the normal components and the duration, 5e-4 on the
/// tangential ones for a stick-slip decision taken the other way, `STICK_SLIP_TOLERANCE`). The
/// strongly damped impulse rows are information (`DAMPED_BELOW`): they must show the law's known
/// excess of friction, 5-15 %, and LIGGGHTS must show the same, or the explanation is wrong.
#[test]
fn chung_ooi_benchmarks_match_theory_and_liggghts() {
    use super::benchmarks as b;
    let text = std::fs::read_to_string("reference-data/liggghts/benchmarks.csv").unwrap();
    assert!(text.contains("LIGGGHTS-PUBLIC 3.8"), "provenance header names the LIGGGHTS version");
    let reference = liggghts::read_reference(&text);
    let cases = b::benchmark_cases();
    assert_eq!(cases.iter().map(|c| c.test).collect::<std::collections::BTreeSet<_>>().len(), 8);
    let (mut judged, mut information, mut peer) = (0, 0, 0);
    for (bench, (ours, rows)) in cases.iter().zip(b::run_all(&cases).unwrap()) {
        for r in &rows {
            if r.information {
                information += 1;
                let excess = r.sablier / r.theory - 1.0;
                assert!((0.05..0.15).contains(&excess), "{} {}: excess {excess}", r.case, r.quantity);
            } else {
                judged += 1;
                assert!(r.agrees(), "{} {}: sablier {:e}, theory {:e}", r.case, r.quantity, r.sablier, r.theory);
            }
        }
        let lig = b::compare_liggghts(bench, &ours, &reference);
        assert_eq!(lig.len(), 13, "{}: every quantity has a LIGGGHTS value", bench.case.name);
        for r in lig {
            assert!(r.agrees(), "{} {}: LIGGGHTS {:e}, sablier {:e}", r.case, r.quantity, r.liggghts, r.sablier);
            peer += 1;
        }
    }
    println!("{judged} theory rows agree, {information} information rows, {peer} LIGGGHTS rows agree");
    assert!(judged >= 150 && information >= 60, "{judged} judged, {information} information rows");
}

/// Chung & Ooi's test 4 elastic beside Maw, Barber & Fawcett's theory with micro-slip
/// ([`super::mdr`], `benchmarks::mbf_rows`, docs/validation.md §5b). Where the contact slides
/// throughout (ψ₁ beyond 1.3 × 4χ) ours meets it in the centre's tangential restitution to
/// `IMPULSE_TOLERANCE` and in the spin to `SPIN_TOLERANCE` (our torque's lever R − ξ/2). Below 4χ the law, without micro-slip, differs, and the test holds the sign
/// that explains it: our contact springs back more (ψ₂ above MBF's at every angle), since its
/// spring stores the tangential energy that MBF's slipping annulus dissipates; and it differs by at
/// least 0.1 at some angle, so that an accidental agreement would show.
#[test]
fn chung_ooi_test4_beside_maw_barber_fawcett() {
    use super::benchmarks as b;
    let cases: Vec<b::Bench> =
        b::benchmark_cases().into_iter().filter(|c| c.test == 4 && c.case.name.ends_with("_elastic")).collect();
    assert_eq!(cases.len(), b::TEST4_ANGLES.len());
    let ours: Vec<liggghts::CollisionResult> = b::run_all(&cases).unwrap().into_iter().map(|r| r.0).collect();
    let rows = b::mbf_rows(&cases, &ours);
    let bound = 4.0 * b::test4_chi();
    let mut largest: f64 = 0.0;
    for r in &rows {
        let d = r.psi2[0] - r.psi2[1];
        if r.psi1 > 1.3 * bound {
            assert!((r.e_t[0] / r.e_t[1] - 1.0).abs() <= b::IMPULSE_TOLERANCE, "θ = {}: {r:?}", r.theta_deg);
            assert!((r.spin[0] / r.spin[1] - 1.0).abs() <= b::SPIN_TOLERANCE, "θ = {}: {r:?}", r.theta_deg);
        } else if r.psi1 < 0.85 * bound {
            assert!(d > 0.0, "θ = {}: {r:?}", r.theta_deg);
            largest = largest.max(d);
        }
    }
    assert!(largest > 0.1, "largest difference below 4χ: {largest}");
}
