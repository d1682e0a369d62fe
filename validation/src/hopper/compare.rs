//! The quantities of the hopper cases computed from either code's frames, and their comparison.

use super::*;
use sablier::contact::LiggghtsHertzHistory;
use sablier::measure::fit;
use sablier::measure::profiles::{ProfilePoint, Profiles};
use sablier::measure::wallpath::WallPath;
use sablier::run::Run;
use sablier::scene::Container;
use sablier::{Error, Particles, Vec3};
use std::path::Path;

/// A mean and its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Value.
    pub value: f64,
    /// Standard error (NaN where none is defined).
    pub error: f64,
}

/// The quantities of a case computed from a record, named as in the reference table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HopperQuantities {
    /// Kinetic energy (J) at the settling times listed in [`KE_TIMES`].
    pub kinetic_energy: Vec<f64>,
    /// Packing fraction at the end of settling, with the scatter of four height slices.
    pub packing_fraction: Option<Estimate>,
    /// Cone normal force on the grains per height band (N), bottom band first, at the end of the
    /// settling.
    pub band_force: Vec<f64>,
    /// Vertical force on the plate (N) at the end of the settling, and the total weight (N).
    pub plate_force: f64,
    /// Total weight of the grains (N).
    pub weight: f64,
    /// Discharge rate (grains/s) over the steady window with its block-averaged error.
    pub rate: Option<Estimate>,
    /// Profile points after the transient.
    pub profile: Vec<ProfilePoint>,
    /// Power-law exponents of v_c and v_w over the fitted range, with their block-averaged errors.
    pub exponent_c: Option<Estimate>,
    /// See `exponent_c`.
    pub exponent_w: Option<Estimate>,
    /// Kinetic energy at every settling frame: (time (s), energy (J)).
    pub ke_series: Vec<(f64, f64)>,
    /// Grains above the counting plane at every discharge frame: (time since the opening (s), count).
    pub remaining: Vec<(f64, f64)>,
    /// Loop wall time (s) and grain-steps per second.
    pub loop_time: f64,
    /// See `loop_time`.
    pub grain_steps_per_s: f64,
}

/// Settling times (s) at which the kinetic energy is compared.
pub const KE_TIMES: [f64; 6] = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5];

/// Rate (grains/s) from a series (time (s), grains remaining) over `[t0, t1]` (s): the mean slope,
/// with the standard error of the slopes of 6 equal consecutive blocks (block averaging; the blocks
/// of 0.05-0.2 s are longer than the correlation time of the outflow, a few grain passages).
pub fn rate_of_series(series: &[(f64, f64)], t0: f64, t1: f64) -> Option<Estimate> {
    let series: Vec<(f64, f64)> = series.iter().copied().filter(|s| s.0 >= t0 - 1e-9 && s.0 <= t1 + 1e-9).collect();
    let blocks = 6;
    if series.len() < 2 * blocks {
        return None;
    }
    let per = (series.len() - 1) / blocks;
    let slopes: Vec<f64> = (0..blocks)
        .map(|b| {
            let (a, z) = (series[b * per], series[(b + 1) * per]);
            (a.1 - z.1) / (z.0 - a.0)
        })
        .collect();
    let m = slopes.iter().sum::<f64>() / blocks as f64;
    let var = slopes.iter().map(|s| (s - m).powi(2)).sum::<f64>() / (blocks as f64 - 1.0);
    let total = (series[0].1 - series[blocks * per].1) / (series[blocks * per].0 - series[0].0);
    Some(Estimate { value: total, error: (var / blocks as f64).sqrt() })
}

/// The series `prefix@x` of case `name` in the reference, sorted by x.
pub fn reference_series_of(name: &str, reference: &[(String, String, f64)], prefix: &str) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = reference
        .iter()
        .filter(|(cn, _, _)| cn == name)
        .filter_map(|(_, q, y)| Some((q.strip_prefix(prefix)?.strip_prefix('@')?.parse::<f64>().ok()?, *y)))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// Compute the quantities of a record.
pub fn quantities(c: &HopperCase, rec: &HopperRecord) -> Result<HopperQuantities, Error> {
    let scene = scene(c)?;
    let k = scene.container();
    let r = scene.grains.radius;
    let density = scene.grains.density;
    let mut q = HopperQuantities::default();
    for &t in &KE_TIMES {
        let f = rec.settling.iter().min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs()));
        q.kinetic_energy.push(f.map_or(f64::NAN, |f| f.kinetic_energy(density)));
    }
    if let Some(last) = rec.settling.last() {
        let top = band_top(&k, last, r);
        let (z0, z1) = (k.z_orifice + 4.0 * r, top - 4.0 * r);
        let mut p = Particles::new(false);
        for i in 0..last.id.len() {
            p.push_sphere(last.position[i], Vec3::zeros(), Vec3::zeros(), last.radius[i], density)?;
        }
        let whole = sablier::measure::discharge::packing_fraction(&p, density, z0, z1, |z| k.radius_at(z));
        let slices: Vec<f64> = (0..4)
            .filter_map(|s| {
                let h = (z1 - z0) / 4.0;
                sablier::measure::discharge::packing_fraction(
                    &p,
                    density,
                    z0 + s as f64 * h,
                    z0 + (s + 1) as f64 * h,
                    |z| k.radius_at(z),
                )
            })
            .collect();
        if let Some(w) = whole {
            let m = slices.iter().sum::<f64>() / slices.len() as f64;
            let sd = (slices.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 3.0).sqrt();
            q.packing_fraction = Some(Estimate { value: w, error: sd / 2.0 });
        }
        let (sin, cos) = k.theta.sin_cos();
        q.band_force = vec![0.0; BANDS];
        let (zb0, zb1) = (k.z_orifice, top);
        for (i, f) in rec.load.cone.iter().enumerate() {
            let x = last.position[i];
            let rh = (x.x * x.x + x.y * x.y).sqrt().max(1e-12);
            let inward = Vec3::new(-sin * x.x / rh, -sin * x.y / rh, cos);
            let b = ((x.z - zb0) / (zb1 - zb0) * BANDS as f64).floor().clamp(0.0, BANDS as f64 - 1.0) as usize;
            q.band_force[b] += f.dot(&inward);
        }
        q.plate_force = rec.load.plate.iter().map(|f| f.z).sum();
        q.weight = (0..last.id.len())
            .map(|i| density * 4.0 / 3.0 * std::f64::consts::PI * last.radius[i].powi(3) * scene.gravity)
            .sum();
    }
    let plane = k.z_orifice - scene.reinsert_below();
    let t_open = c.settle;
    q.ke_series = rec.settling.iter().map(|f| (f.time, f.kinetic_energy(density))).collect();
    q.remaining = rec
        .discharge
        .iter()
        .map(|f| (f.time - t_open, f.position.iter().filter(|x| x.z > plane).count() as f64))
        .collect();
    q.rate = rate_of_series(&q.remaining, TRANSIENT, c.discharge);
    let rho_top = k.z_cone_top;
    let steady: Vec<&Frame> = rec.discharge.iter().filter(|f| f.time >= t_open + TRANSIENT - 1e-9).collect();
    let profiles_of = |frames: &[&Frame]| {
        let mut prof = Profiles::new(WallPath::of(&k), 6e-3, 2e-3, rho_top);
        for f in frames {
            let keep: Vec<usize> = (0..f.id.len()).filter(|&i| f.position[i].z > k.z_orifice).collect();
            let pos: Vec<Vec3> = keep.iter().map(|&i| f.position[i]).collect();
            let vel: Vec<Vec3> = keep.iter().map(|&i| f.velocity[i]).collect();
            prof.add(&pos, &vel);
        }
        prof.points()
    };
    q.profile = profiles_of(&steady);
    let (lo, hi) = fit_range(&k);
    let exponents = |points: &[ProfilePoint]| {
        let fitted: Vec<&ProfilePoint> =
            points.iter().filter(|p| p.rho >= lo && p.rho <= hi && p.v_c.is_finite() && p.v_w.is_finite()).collect();
        let rho: Vec<f64> = fitted.iter().map(|p| p.rho).collect();
        let n = |v: Vec<f64>| fit::power_law(&rho, &v).map(|f| f.exponent);
        (n(fitted.iter().map(|p| p.v_c).collect()), n(fitted.iter().map(|p| p.v_w).collect()))
    };
    // The exponents' errors from 6 blocks of consecutive frames (block averaging): the regression's
    // own standard error assumes independent points, but neighbouring windows share grains.
    let (n_c, n_w) = exponents(&q.profile);
    let blocks = 6;
    let per = steady.len() / blocks;
    let block_n: Vec<Pair> =
        (0..blocks).filter(|_| per >= 2).map(|b| exponents(&profiles_of(&steady[b * per..(b + 1) * per]))).collect();
    type Pair = (Option<f64>, Option<f64>);
    let with_error = |value: Option<f64>, pick: fn(&Pair) -> Option<f64>| {
        let xs: Vec<f64> = block_n.iter().filter_map(pick).collect();
        let value = value?;
        let error = if xs.len() >= 3 {
            let m = xs.iter().sum::<f64>() / xs.len() as f64;
            (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() as f64 - 1.0) / xs.len() as f64).sqrt()
        } else {
            f64::NAN
        };
        Some(Estimate { value, error })
    };
    q.exponent_c = with_error(n_c, |b| b.0);
    q.exponent_w = with_error(n_w, |b| b.1);
    q.loop_time = rec.loop_time;
    q.grain_steps_per_s = rec.grain_steps / rec.loop_time;
    Ok(q)
}

/// The surface height of a frame: the lowest of the highest grain per 2R ring about the axis, as
/// in the analysis (`analyze`), but at least the orifice.
fn band_top(k: &Container, f: &Frame, r: f64) -> f64 {
    let rings = (k.top_radius / (2.0 * r)).ceil() as usize;
    let mut high = vec![f64::NEG_INFINITY; rings.max(1)];
    for x in &f.position {
        let ring = (((x.x * x.x + x.y * x.y).sqrt() / (2.0 * r)) as usize).min(high.len() - 1);
        high[ring] = high[ring].max(x.z);
    }
    high.iter().copied().filter(|h| h.is_finite()).fold(f64::INFINITY, f64::min).max(k.z_orifice + 8.0 * r)
}

/// The ρ range of the power-law fits (m): from 1.5 times the orifice height (above the arch
/// region) to half way up the cone. Without reinsertion the surface falls during the discharge;
/// the lower half of the cone stays inside the packing in every case here.
fn fit_range(k: &Container) -> (f64, f64) {
    let lo = 1.5 * k.z_orifice;
    (lo, lo.max(0.5 * (k.z_orifice + k.z_cone_top)))
}

/// The quantities as reference rows `(case, quantity, value)`.
pub fn reference_rows(c: &HopperCase, q: &HopperQuantities) -> Vec<(String, String, f64)> {
    let mut v = Vec::new();
    let mut push = |name: String, x: f64| v.push((c.name.clone(), name, x));
    for (t, e) in KE_TIMES.iter().zip(&q.kinetic_energy) {
        push(format!("ke@{t}"), *e);
    }
    if let Some(p) = q.packing_fraction {
        push("packing_fraction".into(), p.value);
        push("packing_fraction_err".into(), p.error);
    }
    for (b, f) in q.band_force.iter().enumerate() {
        push(format!("cone_force_band{b}"), *f);
    }
    push("plate_force".into(), q.plate_force);
    push("weight".into(), q.weight);
    if let Some(r) = q.rate {
        push("rate".into(), r.value);
        push("rate_err".into(), r.error);
    }
    if let Some(e) = q.exponent_c {
        push("n_c".into(), e.value);
        push("n_c_err".into(), e.error);
    }
    if let Some(e) = q.exponent_w {
        push("n_w".into(), e.value);
        push("n_w_err".into(), e.error);
    }
    for p in &q.profile {
        if p.n_c > 0 && p.n_w > 0 {
            let at = format!("{:.3}", p.rho);
            push(format!("v_c@{at}"), p.v_c);
            push(format!("v_c_err@{at}"), p.v_c_err);
            push(format!("v_w@{at}"), p.v_w);
            push(format!("v_w_err@{at}"), p.v_w_err);
        }
    }
    for (t, e) in &q.ke_series {
        push(format!("ke_series@{t:.3}"), *e);
    }
    for (t, n) in &q.remaining {
        push(format!("remaining@{t:.3}"), *n);
    }
    push("walltime_loop".into(), q.loop_time);
    push("walltime_grain_steps_per_s".into(), q.grain_steps_per_s);
    v
}

/// Run a case in sablier with every initial position shifted by a random vector of components up
/// to `shift` (m, seeded by its value; 0: no shift): another realisation of the same settling (the
/// packing is chaotic, so 1e-9 m grows to grain-size differences once the grains collide), to
/// measure how far two runs of one code scatter. Settling only.
pub fn run_sablier_settling_realisation(c: &HopperCase, shift: f64) -> Result<HopperRecord, Error> {
    let scene = scene(c)?;
    let dt = case_dt(&scene)?;
    let mut world = Run::<LiggghtsHertzHistory>::new(scene, dt)?.world;
    if shift != 0.0 {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(shift.to_bits());
        for x in world.particles.position.iter_mut() {
            *x += Vec3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)) * shift;
        }
    }
    settle(&mut world, c, dt)
}

/// The settling quantities by name (case 3).
fn settling_values(q: &HopperQuantities) -> Vec<(String, f64)> {
    let mut v: Vec<(String, f64)> =
        KE_TIMES.iter().zip(&q.kinetic_energy).map(|(t, e)| (format!("ke@{t}"), *e)).collect();
    if let Some(p) = q.packing_fraction {
        v.push(("packing_fraction".into(), p.value));
    }
    for (b, f) in q.band_force.iter().enumerate() {
        v.push((format!("cone_force_band{b}"), *f));
    }
    v.push(("plate_force".into(), q.plate_force));
    v
}

/// The 99 % quantile of χ²/dof with `dof` degrees of freedom (Wilson-Hilferty approximation,
/// good to 1 % for dof ≥ 3).
pub fn chi2_99_per_dof(dof: usize) -> f64 {
    let k = dof as f64;
    let z = 2.326_347_874; // the standard normal 99 % quantile
    (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3)
}

/// Settling rows: each quantity of our main run against LIGGGHTS, relative to the LIGGGHTS value.
/// The settling is chaotic once grains collide, so the two codes can only agree as two realisations
/// do: σ is the standard deviation of our [`REALISATIONS`] realisations, the difference of two
/// independent realisations has σ√2, and the row agrees within `T99_4DOF · σ√2` (99 %) plus the
/// mesh's [`FACETING`] error. Before the grains collide (t ≤ 0.05 s) σ is tiny and the faceting
/// term is the tolerance.
pub fn compare_settling(
    c: &HopperCase,
    realisations: &[HopperQuantities],
    reference: &[(String, String, f64)],
) -> Vec<crate::validate::liggghts::Row> {
    let lig = |n: &str| reference.iter().find(|(cn, q, _)| cn == &c.name && q == n).map(|r| r.2);
    let values: Vec<Vec<(String, f64)>> = realisations.iter().map(settling_values).collect();
    let Some(main) = values.first() else { return Vec::new() };
    main.iter()
        .enumerate()
        .filter_map(|(k, (name, ours))| {
            let l = lig(name)?;
            let xs: Vec<f64> = values.iter().filter_map(|v| v.get(k).map(|x| x.1)).collect();
            let m = xs.iter().sum::<f64>() / xs.len() as f64;
            let sd = (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() as f64 - 1.0)).sqrt();
            let scale = l.abs().max(1e-300);
            Some(crate::validate::liggghts::Row {
                case: c.name.clone(),
                quantity: name.clone(),
                liggghts: l,
                sablier: *ours,
                difference: (ours - l).abs() / scale,
                tolerance: T99_4DOF * sd * std::f64::consts::SQRT_2 / scale + FACETING,
                basis: crate::validate::liggghts::Basis::Relative,
            })
        })
        .collect()
}

/// Discharge rows (case 4): the rate and the exponents within the combined 2σ (block-averaged
/// errors of both codes), the profiles v_c, v_w and I_LMF by χ²/dof over non-overlapping windows
/// against its 99 % quantile.
pub fn compare_discharge(
    c: &HopperCase,
    ours: &HopperQuantities,
    reference: &[(String, String, f64)],
) -> Vec<crate::validate::liggghts::Row> {
    use crate::validate::liggghts::{Basis, Row};
    let lig = |n: &str| reference.iter().find(|(cn, q, _)| cn == &c.name && q == n).map(|r| r.2);
    let mut rows = Vec::new();
    let mut sigma = |name: &str, ours: Option<Estimate>| {
        if let (Some(o), Some(l), Some(le)) = (ours, lig(name), lig(&format!("{name}_err"))) {
            rows.push(Row {
                case: c.name.clone(),
                quantity: name.to_string(),
                liggghts: l,
                sablier: o.value,
                difference: (o.value - l).abs() / (o.error.powi(2) + le.powi(2)).sqrt(),
                tolerance: 2.0,
                basis: Basis::Sigma,
            });
        }
    };
    sigma("rate", ours.rate);
    sigma("n_c", ours.exponent_c);
    sigma("n_w", ours.exponent_w);
    let k = scene(c).map(|s| s.container());
    let (lo, hi) = k.as_ref().map_or((0.0, 0.0), fit_range);
    // Profiles over the fitted range, where both codes have a finite value and error at a point.
    type Pick = fn(&ProfilePoint) -> (f64, f64);
    let picks: [(&str, Pick); 3] =
        [("v_c", |p| (p.v_c, p.v_c_err)), ("v_w", |p| (p.v_w, p.v_w_err)), ("i_lmf", |p| (p.i_lmf, p.i_lmf_err))];
    for (name, pick) in picks {
        let mut chi2 = 0.0;
        let mut dof = 0;
        let (mut lsum, mut osum) = (0.0, 0.0);
        // Every third point: windows of 6 mm every 2 mm overlap, and χ² needs independent points.
        for p in ours.profile.iter().filter(|p| p.rho >= lo && p.rho <= hi).step_by(3) {
            let at = format!("{:.3}", p.rho);
            let l = match name {
                "i_lmf" => match (
                    lig(&format!("v_c@{at}")),
                    lig(&format!("v_c_err@{at}")),
                    lig(&format!("v_w@{at}")),
                    lig(&format!("v_w_err@{at}")),
                ) {
                    (Some(c), Some(ce), Some(w), Some(we)) => {
                        let i = w / c;
                        Some((i, i * ((we / w).powi(2) + (ce / c).powi(2)).sqrt()))
                    }
                    _ => None,
                },
                _ => lig(&format!("{name}@{at}")).zip(lig(&format!("{name}_err@{at}"))),
            };
            let (o, oe) = pick(p);
            if let Some((l, le)) = l {
                let var = oe * oe + le * le;
                if o.is_finite() && l.is_finite() && var.is_finite() && var > 0.0 {
                    chi2 += (o - l).powi(2) / var;
                    dof += 1;
                    lsum += l;
                    osum += o;
                }
            }
        }
        if dof >= 3 {
            rows.push(Row {
                case: c.name.clone(),
                quantity: format!("{name} profile, mean over {dof} points (ρ {lo:.3}-{hi:.3} m)"),
                liggghts: lsum / dof as f64,
                sablier: osum / dof as f64,
                difference: chi2 / dof as f64,
                tolerance: chi2_99_per_dof(dof),
                basis: Basis::ChiSquare,
            });
        }
    }
    rows
}

/// The run time row (case 5): grain-steps per second of both codes, one thread each, on the whole
/// case (settling and discharge, frames included: LIGGGHTS writes its dumps, we copy the frames).
pub fn compare_run_time(
    c: &HopperCase,
    ours: &HopperQuantities,
    reference: &[(String, String, f64)],
) -> Option<crate::validate::liggghts::Row> {
    let l = reference.iter().find(|(cn, q, _)| cn == &c.name && q == "walltime_grain_steps_per_s")?.2;
    Some(crate::validate::liggghts::Row {
        case: c.name.clone(),
        quantity: "grain-steps per second, 1 thread (run time)".into(),
        liggghts: l,
        sablier: ours.grain_steps_per_s,
        difference: ours.grain_steps_per_s / l,
        tolerance: f64::NAN,
        basis: crate::validate::liggghts::Basis::Info,
    })
}

/// Our side of a case for the comparison: the main run and the shifted settling realisations, on
/// one thread (as LIGGGHTS runs); the main run's quantities first.
pub fn sablier_side(c: &HopperCase, with_discharge: bool) -> Result<Vec<HopperQuantities>, Error> {
    sablier::sched::pool(1)?.install(|| {
        let main = if with_discharge { run_sablier_hopper(c)? } else { run_sablier_settling_realisation(c, 0.0)? };
        let mut out = vec![quantities(c, &main)?];
        for k in 1..REALISATIONS {
            let shift = 1e-9 * k as f64;
            out.push(quantities(c, &run_sablier_settling_realisation(c, shift)?)?);
        }
        Ok(out)
    })
}

/// Overlay plots of a case in `dir`: kinetic energy of the settling, grains remaining during the
/// discharge, v_c(ρ) and v_w(ρ) with their error bars, I_LMF(ρ); both codes on each. Returns the
/// files written (PNG and SVG); none without a font.
pub fn plots(
    c: &HopperCase,
    ours: &HopperQuantities,
    reference: &[(String, String, f64)],
    dir: &Path,
) -> Result<Vec<std::path::PathBuf>, Error> {
    use crate::analyze::plots::{Series, font_available, palette, xy};
    if !font_available() {
        return Ok(Vec::new());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.display().to_string(), source: e })?;
    let err = |e: String| Error::Io { path: dir.display().to_string(), source: std::io::Error::other(e) };
    let line = |name: &str, k: usize, points: Vec<(f64, f64)>, errors: Vec<f64>| Series {
        name: name.to_string(),
        points,
        color: palette(k),
        markers: !errors.is_empty(),
        errors,
    };
    let log = |v: &[(f64, f64)]| v.iter().map(|&(t, e)| (t, e.log10())).collect::<Vec<_>>();
    let mut files = Vec::new();
    let lig_ke = reference_series_of(&c.name, reference, "ke_series");
    files.extend(
        xy(
            &dir.join(format!("{}_settling_energy", c.name)),
            &format!("{}: settling, orifice closed", c.name),
            "t (s)",
            "log10 kinetic energy (J)",
            &[line("LIGGGHTS", 1, log(&lig_ke), vec![]), line("sablier", 0, log(&ours.ke_series), vec![])],
        )
        .map_err(err)?,
    );
    let lig_n = reference_series_of(&c.name, reference, "remaining");
    files.extend(
        xy(
            &dir.join(format!("{}_remaining", c.name)),
            &format!("{}: discharge without reinsertion", c.name),
            "t since opening (s)",
            "grains above the counting plane",
            &[line("LIGGGHTS", 1, lig_n, vec![]), line("sablier", 0, ours.remaining.clone(), vec![])],
        )
        .map_err(err)?,
    );
    let lig = |n: &str| reference_series_of(&c.name, reference, n);
    let (lvc, lvce, lvw, lvwe) = (lig("v_c"), lig("v_c_err"), lig("v_w"), lig("v_w_err"));
    let ours_pts = |f: fn(&ProfilePoint) -> (f64, f64)| -> (Vec<(f64, f64)>, Vec<f64>) {
        ours.profile.iter().filter(|p| p.n_c > 0 && p.n_w > 0).map(|p| ((p.rho, f(p).0), f(p).1)).unzip()
    };
    let (ovc, ovce) = ours_pts(|p| (p.v_c, p.v_c_err));
    let (ovw, ovwe) = ours_pts(|p| (p.v_w, p.v_w_err));
    let (oil, oile) = ours_pts(|p| (p.i_lmf, p.i_lmf_err));
    let errs = |v: &[(f64, f64)]| v.iter().map(|x| x.1).collect::<Vec<_>>();
    files.extend(
        xy(
            &dir.join(format!("{}_profiles", c.name)),
            &format!("{}: v_c and v_w after the transient", c.name),
            "ρ (m)",
            "speed (m/s)",
            &[
                line("LIGGGHTS v_c", 1, lvc.clone(), errs(&lvce)),
                line("sablier v_c", 0, ovc, ovce),
                line("LIGGGHTS v_w", 3, lvw.clone(), errs(&lvwe)),
                line("sablier v_w", 2, ovw, ovwe),
            ],
        )
        .map_err(err)?,
    );
    let lil: (Vec<(f64, f64)>, Vec<f64>) = lvc
        .iter()
        .zip(&lvce)
        .zip(lvw.iter().zip(&lvwe))
        .filter(|((c, _), (w, _))| (c.0 - w.0).abs() < 1e-9)
        .map(|((c, ce), (w, we))| {
            let i = w.1 / c.1;
            ((c.0, i), i * ((we.1 / w.1).powi(2) + (ce.1 / c.1).powi(2)).sqrt())
        })
        .unzip();
    files.extend(
        xy(
            &dir.join(format!("{}_i_lmf", c.name)),
            &format!("{}: local mass flow index", c.name),
            "ρ (m)",
            "I_LMF = v_w / v_c",
            &[line("LIGGGHTS", 1, lil.0, lil.1), line("sablier", 0, oil, oile)],
        )
        .map_err(err)?,
    );
    Ok(files)
}
