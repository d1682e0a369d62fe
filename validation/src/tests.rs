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
/// x = (5/7) g sin θ t²/2 (tests/analytic.rs checks that law on its own).
#[test]
fn incline_matches_liggghts_mesh() {
    let text = std::fs::read_to_string("reference-data/liggghts/incline.csv").unwrap();
    let reference = liggghts::read_reference(&text);
    for c in liggghts::incline_cases() {
        let ours = liggghts::run_sablier_incline(&c).unwrap();
        let rows = liggghts::compare_incline(&c, &ours, &reference, crate::validate::INCLINE_TOLERANCE);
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
