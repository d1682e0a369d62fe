//! The factor table of the I_LMF study (`sablier analyze RUN --factors`): what moves I_LMF, I_MF,
//! the exponents and the rate, for several placements of the averaging windows and averaging
//! times, from one run's snapshots (thesis 5.2).
//!
//! Each row is one window placement (`VARIANTS`) over one averaging time (the first `span`
//! seconds of the steady window, or all of it). Its numbers:
//! - I_LMF averaged over the windows of the lower and of the upper half (in ρ) of the fit range;
//! - I_MF by four definitions: the ratio of the grain-weighted mean wall and centre speeds over the
//!   fit range in ρ (what `sablier analyze` reports); the ratio of the window-averaged speeds over
//!   the same range (each ρ counted once); the ratio of the grain-weighted mean speeds of a wall
//!   region and a centre region spanning the same **heights** (Ketterhagen et al. 2009 as the
//!   thesis describes them, §1: "averaged v_w and v_c over a large region spanning along the hopper
//!   walls and the centerline"); and the mean of I_LMF over the fit range;
//! - the exponents n_c and n_w of power-law fits over the fit range;
//! - the mass discharge rate over the same time span, from `discharge.csv`.
//!
//! Errors: the delete-one jackknife over 10 consecutive time blocks of snapshots (Efron & Tibshirani,
//! *An Introduction to the Bootstrap*, 1993, ch. 11), which keeps the correlation between
//! neighbouring windows (they overlap) and between successive snapshots inside a block; the rate's
//! error is the standard error of its 10 block means.

use super::window::{Entry, free_surface_crop, steady_snapshots, vectors};
use sablier::Error;
use sablier::io::snapshot;
use sablier::io::table::CsvTable;
use sablier::measure::fit;
use sablier::measure::profiles::Profiles;
use sablier::measure::wallpath::WallPath;
use sablier::scene::Scene;
use std::path::Path;

/// A placement of the centre and wall windows (m), for grains of mean radius `r` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// Its name in the table.
    pub name: &'static str,
    /// Radius of the centre windows about the axis (m).
    pub centre_radius: f64,
    /// Distances from the wall of the wall windows (m).
    pub wall_band: (f64, f64),
}

/// The window placements of the table, for grains of mean radius `r` (m) and windows of side
/// `w` (m, thesis 6 mm) built from cells of side `cell` (m, thesis 2 mm):
/// - `today`: centre r < w/2, wall s in [0, w] (what `sablier analyze` uses);
/// - `wall_centred_r`: the wall window centred one radius from the wall, s in [R − w/2, R + w/2];
/// - `thesis_cells`: the thesis' construction (§5.1-5.2) on a grid of `cell`-wide cells anchored
///   at the wall and at the axis: the wall window is the cell holding s = R (the centres of the
///   grains touching the wall) with its neighbours on both sides, the centre window the ring cell
///   [0, cell) about the axis with its outer neighbour;
/// - `two_layers`: wider windows, centre r < w, wall s in [0, 2w] (two grain layers at the wall).
pub fn variants(r: f64, w: f64, cell: f64) -> Vec<Variant> {
    let k = (r / cell).floor();
    vec![
        Variant { name: "today", centre_radius: 0.5 * w, wall_band: (0.0, w) },
        Variant { name: "wall_centred_r", centre_radius: 0.5 * w, wall_band: (r - 0.5 * w, r + 0.5 * w) },
        Variant { name: "thesis_cells", centre_radius: 2.0 * cell, wall_band: ((k - 1.0) * cell, (k + 2.0) * cell) },
        Variant { name: "two_layers", centre_radius: w, wall_band: (0.0, 2.0 * w) },
    ]
}

/// A value and its error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Value {
    /// The estimate.
    pub value: f64,
    /// Its jackknife (or block) standard error.
    pub error: f64,
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Window placement.
    pub variant: &'static str,
    /// Averaging time span (s).
    pub t_from: f64,
    /// See `t_from`.
    pub t_to: f64,
    /// Snapshots averaged.
    pub snapshots: usize,
    /// Fit range in ρ (m) and the boundary between its halves.
    pub rho: (f64, f64, f64),
    /// Mean I_LMF over the windows of the lower half of the fit range.
    pub i_lmf_lower: Value,
    /// Mean I_LMF over the upper half.
    pub i_lmf_upper: Value,
    /// I_MF: grain-weighted mean speeds over the fit range in ρ.
    pub i_mf_rho_grains: Value,
    /// I_MF: window-averaged speeds over the fit range in ρ.
    pub i_mf_rho_windows: Value,
    /// I_MF: grain-weighted mean speeds over regions at the same heights.
    pub i_mf_height: Value,
    /// I_MF: the mean of I_LMF over the fit range.
    pub i_mf_mean_lmf: Value,
    /// Exponent of v_c.
    pub n_c: Value,
    /// Exponent of v_w.
    pub n_w: Value,
    /// Mass discharge rate over the span (kg/s).
    pub rate: Value,
}

/// The statistics of one set of sums, in the order of [`Row`]'s values less the rate.
/// `fit`: the fit range and its midpoint in ρ (m); `wall_max`: the largest ρ of a wall window
/// below the free-surface crop (m); `height`: the height of a wall window's centre at ρ (m).
fn statistics(
    sums: &[Vec<(f64, u64)>; 2],
    step: f64,
    fit: (f64, f64, f64),
    wall_max: f64,
    height: &dyn Fn(f64) -> f64,
) -> [f64; 8] {
    let (lo, mid, hi) = fit;
    let rho = |k: usize| (k as f64 + 0.5) * step;
    let mean = |w: usize, k: usize| {
        let (s, n) = sums[w][k];
        if n == 0 { f64::NAN } else { s / n as f64 }
    };
    let ks: Vec<usize> = (0..sums[0].len()).filter(|&k| rho(k) >= lo && rho(k) <= hi).collect();
    let avg = |v: Vec<f64>| {
        let v: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
    };
    let ilmf = |k: usize| mean(1, k) / mean(0, k);
    let lower = avg(ks.iter().filter(|&&k| rho(k) < mid).map(|&k| ilmf(k)).collect());
    let upper = avg(ks.iter().filter(|&&k| rho(k) >= mid).map(|&k| ilmf(k)).collect());
    let pooled = |w: usize, keep: &dyn Fn(usize) -> bool| {
        let (s, n) =
            (0..sums[w].len()).filter(|&k| keep(k)).fold((0.0, 0u64), |a, k| (a.0 + sums[w][k].0, a.1 + sums[w][k].1));
        s / n as f64
    };
    let in_fit = |k: usize| rho(k) >= lo && rho(k) <= hi;
    let rho_grains = pooled(1, &in_fit) / pooled(0, &in_fit);
    let rho_windows = avg(ks.iter().map(|&k| mean(1, k)).collect()) / avg(ks.iter().map(|&k| mean(0, k)).collect());
    // The same heights: centre windows at z = ρ in [lo, hi], wall windows whose centre height is in
    // [lo, hi] and whose ρ is within the profiles (below the crop).
    let wall_at_height = |k: usize| {
        let z = height(rho(k));
        z >= lo && z <= hi && rho(k) <= wall_max
    };
    let height_ratio = pooled(1, &wall_at_height) / pooled(0, &in_fit);
    let mean_lmf = avg(ks.iter().map(|&k| ilmf(k)).collect());
    let rhos: Vec<f64> = ks.iter().map(|&k| rho(k)).collect();
    let exponent = |w: usize| {
        fit::power_law(&rhos, &ks.iter().map(|&k| mean(w, k)).collect::<Vec<_>>()).map_or(f64::NAN, |f| f.exponent)
    };
    [lower, upper, rho_grains, rho_windows, height_ratio, mean_lmf, exponent(0), exponent(1)]
}

/// The delete-one jackknife over blocks: the full estimate and its standard error.
fn jackknife(full: f64, partial: &[f64]) -> Value {
    let n = partial.len() as f64;
    let m = partial.iter().sum::<f64>() / n;
    let var = (n - 1.0) / n * partial.iter().map(|x| (x - m).powi(2)).sum::<f64>();
    Value { value: full, error: var.sqrt() }
}

/// Number of time blocks of the errors.
const BLOCKS: usize = 10;

/// Mass rate (kg/s) over [t_from, t_to] from `discharge.csv`, with the standard error of 10 block
/// means.
fn rate(dir: &Path, t_from: f64, t_to: f64) -> Result<Value, Error> {
    let path = dir.join("discharge.csv");
    let table = sablier::io::table::Table::read(&path)?;
    let mut bins = Vec::new();
    for row in &table.rows {
        let f: Vec<f64> = row.iter().map(|x| x.parse::<f64>().unwrap_or(f64::NAN)).collect();
        if f.len() < 4 || f.iter().take(4).any(|x| !x.is_finite()) {
            return Err(sablier::io::table::Table::malformed(&path, row));
        }
        if f[0] >= t_from - 1e-9 && f[1] <= t_to + 1e-9 {
            bins.push((f[1] - f[0], f[3]));
        }
    }
    if bins.len() < BLOCKS {
        return Ok(Value { value: f64::NAN, error: f64::NAN });
    }
    let total = bins.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    let per = bins.len() / BLOCKS;
    let means: Vec<f64> = (0..BLOCKS)
        .map(|b| {
            let s = bins[b * per..(b + 1) * per].iter().fold((0.0, 0.0), |a, x| (a.0 + x.0, a.1 + x.1));
            s.1 / s.0
        })
        .collect();
    let m = means.iter().sum::<f64>() / BLOCKS as f64;
    let sd = (means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (BLOCKS as f64 - 1.0)).sqrt();
    Ok(Value { value: total.1 / total.0, error: sd / (BLOCKS as f64).sqrt() })
}

/// The factor table of the run in `dir` for averaging spans `spans` (s; `f64::INFINITY`: the whole
/// steady window), windows of side `window` (m) every `step` (m) built from cells of `cell` (m);
/// written to `dir/analysis/factors.csv` as well, and I_LMF(ρ) of each placement over the whole
/// window to `dir/analysis/factors_profiles.csv`.
pub fn factors(dir: &Path, spans: &[f64], window: f64, step: f64, cell: f64) -> Result<Vec<Row>, Error> {
    let scene = Scene::from_run_folder(dir)?;
    let c = scene.container();
    if c.kind != sablier::scene::GeometryKind::Hopper {
        return Err(Error::invalid("run", dir.display(), "a hopper run (the factor table compares heights on a cone)"));
    }
    let r = scene.grains.radius;
    let path = WallPath::of(&c);
    let chosen: Vec<Entry> = steady_snapshots(dir, &scene)?;
    let z_crop = free_surface_crop(dir, &chosen, &scene)?;
    let (rho_top, _) = path.at_height(z_crop);
    let lo = path.rho0() + 2.0 * r;
    let hi = rho_top.min(z_crop) - window;
    let fit = (lo, 0.5 * (lo + hi), hi);
    let wall_max = rho_top - window;
    let (sin, cos) = scene.theta().sin_cos();
    let t0 = chosen[0].time;
    let vars = variants(r, window, cell);
    // One set of profiles per (span, variant).
    let mut sets: Vec<(f64, f64, Variant, Profiles)> = Vec::new();
    let t_last = chosen[chosen.len() - 1].time;
    let mut covered_all = false;
    for &span in spans {
        let t1 = if span.is_finite() { t0 + span } else { f64::INFINITY };
        // A span as long as the window or longer is the whole window: once only.
        if covered_all {
            continue;
        }
        covered_all = t1 >= t_last - 1e-9;
        for v in &vars {
            let p = Profiles::new(path, window, step, rho_top.max(z_crop)).with_bands(v.centre_radius, v.wall_band);
            sets.push((t0, t1, *v, p));
        }
    }
    for e in &chosen {
        let p = dir.join("snapshots").join(format!("grains_{:06}.parquet", e.index));
        let (names, cols) = snapshot::read_table(&p)?;
        let x = vectors(&names, &cols, ["x_m", "y_m", "z_m"], &p)?;
        let v = vectors(&names, &cols, ["vx_m_s", "vy_m_s", "vz_m_s"], &p)?;
        for (a, b, _, prof) in sets.iter_mut() {
            if e.time >= *a - 1e-9 && e.time <= *b + 1e-9 {
                prof.add(&x, &v);
            }
        }
    }
    let dt = scene.output.snapshot_interval;
    let mut rows = Vec::new();
    for (a, _, v, prof) in &sets {
        let n = prof.snapshots();
        if n < 2 * BLOCKS {
            continue;
        }
        let t_to = chosen.iter().filter(|e| e.time >= *a - 1e-9).nth(n - 1).map_or(f64::NAN, |e| e.time);
        let s_mid = 0.5 * (v.wall_band.0 + v.wall_band.1);
        let height = |rho: f64| rho * sin + s_mid * cos;
        let total = prof.sums(0..n);
        let full = statistics(&total, step, fit, wall_max, &height);
        let per = n / BLOCKS;
        let partial: Vec<[f64; 8]> = (0..BLOCKS)
            .map(|b| {
                let block = prof.sums(b * per..(b + 1) * per);
                let mut rest = total.clone();
                for w in 0..2 {
                    for (x, y) in rest[w].iter_mut().zip(&block[w]) {
                        x.0 -= y.0;
                        x.1 -= y.1;
                    }
                }
                statistics(&rest, step, fit, wall_max, &height)
            })
            .collect();
        let val = |i: usize| jackknife(full[i], &partial.iter().map(|p| p[i]).collect::<Vec<_>>());
        rows.push(Row {
            variant: v.name,
            t_from: *a - 0.5 * dt,
            t_to: t_to + 0.5 * dt,
            snapshots: n,
            rho: fit,
            i_lmf_lower: val(0),
            i_lmf_upper: val(1),
            i_mf_rho_grains: val(2),
            i_mf_rho_windows: val(3),
            i_mf_height: val(4),
            i_mf_mean_lmf: val(5),
            n_c: val(6),
            n_w: val(7),
            rate: rate(dir, *a - 0.5 * dt, t_to + 0.5 * dt)?,
        });
    }
    let out = dir.join("analysis");
    std::fs::create_dir_all(&out).map_err(|e| sablier::io::io_err(&out, e))?;
    sablier::io::write_atomic(&out.join("factors.csv"), table(&rows).as_bytes())?;
    // I_LMF(ρ) of each placement over the whole window (the last set of each variant).
    let whole: Vec<&(f64, f64, Variant, Profiles)> = sets.iter().rev().take(vars.len()).rev().collect();
    let mut header = vec!["rho_m".to_string()];
    for (_, _, v, _) in &whole {
        let n = v.name;
        header.extend([format!("v_c_{n}_m_s"), format!("v_w_{n}_m_s"), format!("i_lmf_{n}"), format!("i_lmf_err_{n}")]);
    }
    let mut s = CsvTable::new(&header.iter().map(String::as_str).collect::<Vec<_>>());
    let points: Vec<Vec<sablier::measure::profiles::ProfilePoint>> = whole.iter().map(|w| w.3.points()).collect();
    for k in 0..points[0].len() {
        let rho = points[0][k].rho;
        if rho < fit.0 || rho > fit.2 {
            continue;
        }
        let mut row = vec![format!("{rho:.4}")];
        for p in &points {
            row.extend([
                format!("{:.5e}", p[k].v_c),
                format!("{:.5e}", p[k].v_w),
                format!("{:.5}", p[k].i_lmf),
                format!("{:.5}", p[k].i_lmf_err),
            ]);
        }
        s.row(row);
    }
    sablier::io::write_atomic(&out.join("factors_profiles.csv"), s.finish().as_bytes())?;
    Ok(rows)
}

/// [`factors`] with the thesis' window sizes ([`super::Options::default`]) over the first `span`
/// seconds (s) of the steady window and over all of it: what `sablier analyze --factors` and the
/// studies write.
pub fn factors_default(dir: &Path, span: f64) -> Result<Vec<Row>, Error> {
    let o = super::Options::default();
    factors(dir, &[span, f64::INFINITY], o.profile_window, o.profile_step, o.field_cell)
}

/// The rows as CSV (values and errors in adjacent columns).
pub fn table(rows: &[Row]) -> String {
    let mut s = CsvTable::new(&[
        "variant",
        "t_from_s",
        "t_to_s",
        "snapshots",
        "rho_lo_m",
        "rho_mid_m",
        "rho_hi_m",
        "i_lmf_lower",
        "i_lmf_lower_err",
        "i_lmf_upper",
        "i_lmf_upper_err",
        "i_mf_rho_grains",
        "i_mf_rho_grains_err",
        "i_mf_rho_windows",
        "i_mf_rho_windows_err",
        "i_mf_height",
        "i_mf_height_err",
        "i_mf_mean_lmf",
        "i_mf_mean_lmf_err",
        "n_c",
        "n_c_err",
        "n_w",
        "n_w_err",
        "rate_kg_s",
        "rate_kg_s_err",
    ]);
    for r in rows {
        let mut row = vec![
            r.variant.to_string(),
            format!("{:.4}", r.t_from),
            format!("{:.4}", r.t_to),
            r.snapshots.to_string(),
            format!("{:.4}", r.rho.0),
            format!("{:.4}", r.rho.1),
            format!("{:.4}", r.rho.2),
        ];
        for v in [
            r.i_lmf_lower,
            r.i_lmf_upper,
            r.i_mf_rho_grains,
            r.i_mf_rho_windows,
            r.i_mf_height,
            r.i_mf_mean_lmf,
            r.n_c,
            r.n_w,
            r.rate,
        ] {
            row.extend([format!("{:.4}", v.value), format!("{:.4}", v.error)]);
        }
        s.row(row);
    }
    s.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Radial flow with v_c = ρ^−2 and v_w = 0.7 ρ^−2, one grain per window: every ρ-based index
    /// is 0.7 and both exponents are 2 (to rounding: the fit is exact on exact power laws); the
    /// index over equal heights on a 60° cone compares the wall at ρ = z / sin Θ with the axis at
    /// ρ = z, so it is 0.7 sin² Θ = 0.525 in the continuum, to 1 % with 2 mm windows over a
    /// 0.2 m range (the window sums sample ρ^−2 at uniform spacing on both sides).
    #[test]
    fn radial_flow_gives_the_analytic_indices() {
        let step = 0.002;
        let bins = 200;
        let rho = |k: usize| (k as f64 + 0.5) * step;
        let sums = [
            (0..bins).map(|k| (rho(k).powi(-2), 1u64)).collect::<Vec<_>>(),
            (0..bins).map(|k| (0.7 * rho(k).powi(-2), 1u64)).collect::<Vec<_>>(),
        ];
        let sin = 60f64.to_radians().sin();
        let s = statistics(&sums, step, (0.05, 0.15, 0.25), 0.35, &|r| r * sin);
        for (i, x) in s.iter().enumerate().take(6) {
            if i != 4 {
                assert!((x - 0.7).abs() < 1e-12, "statistic {i}: {x}");
            }
        }
        assert!((s[4] / (0.7 * sin * sin) - 1.0).abs() < 0.01, "equal heights: {}", s[4]);
        assert!((s[6] - 2.0).abs() < 1e-9 && (s[7] - 2.0).abs() < 1e-9, "exponents {} {}", s[6], s[7]);
    }

    /// For the mean of block values x_b, the delete-one jackknife error equals the standard error
    /// of the mean, sd / √n (Efron & Tibshirani 1993, eq. 11.5).
    #[test]
    fn jackknife_of_a_mean_is_its_standard_error() {
        let x: Vec<f64> = (1..=10).map(|k| (k * k) as f64).collect();
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let partial: Vec<f64> = x.iter().map(|xi| (m * n - xi) / (n - 1.0)).collect();
        let sem = (x.iter().map(|xi| (xi - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        let j = jackknife(m, &partial);
        assert!((j.error / sem - 1.0).abs() < 1e-12, "{} {sem}", j.error);
    }
}
