//! The thesis' figures of the velocity field (Fig. 13) and of the wall forces (chapter 6: Fig.
//! 21-28) on `docs/thesis/README.md`, drawn from the kept cases' analysis tables:
//! `velocity_field.png`, `alpha.csv` (α(ρ*) per azimuth, their mean and its running average over
//! 5 bins), `force_pdf.csv` (the PDF of F/⟨F⟩ pooled and per 6 mm ring) and `force_rings.csv`
//! (each ring's contacts, mean force and tail verdict). The force time series of Fig. 21 and their
//! spectra (Fig. 22) are not kept (tens of MB per case): `sablier analyze RUN` draws them in a run
//! folder.

use super::thesis_report::Case;
use crate::analyze::plots::{self, Series};
use sablier::Error;
use sablier::io::table::Table;
use std::fmt::Write as _;
use std::path::Path;

/// The wall-force tables of one kept case.
#[derive(Clone, Debug, Default)]
pub struct Forces {
    /// α(ρ*): (ρ* (m), ρ/D, α at the azimuths 0, π/2, π, 3π/2, their mean, the running mean over 5 bins).
    pub alpha: Vec<(f64, f64, [f64; 4], f64, f64)>,
    /// The pooled PDF: (F/⟨F⟩, density).
    pub pooled: Vec<(f64, f64)>,
    /// Each ring's PDF: (ρ* (m), [(F/⟨F⟩, density)]).
    pub rings: Vec<(f64, Vec<(f64, f64)>)>,
    /// Each ring's mean normal force: (ρ* (m), ⟨F⟩ (N), tail verdict).
    pub ring_means: Vec<(f64, f64, String)>,
}

/// Read the wall-force tables of the kept case in `dir` (empty where a table is missing).
pub fn read_forces(dir: &Path) -> Result<Forces, Error> {
    let a = dir.join("analysis");
    let mut f = Forces::default();
    let read = |name: &str| -> Result<Option<Table>, Error> {
        let p = a.join(name);
        if p.exists() { Table::read(&p).map(Some) } else { Ok(None) }
    };
    let num = |t: &Table, row: &[String], c: &str| t.column(c).and_then(|k| Table::number(row, k)).unwrap_or(f64::NAN);
    if let Some(t) = read("alpha.csv")? {
        for r in &t.rows {
            let az = ["alpha_theta0", "alpha_theta_pi_2", "alpha_theta_pi", "alpha_theta_3pi_2"].map(|c| num(&t, r, c));
            f.alpha.push((
                num(&t, r, "rho_star_m"),
                num(&t, r, "rho_over_d"),
                az,
                num(&t, r, "alpha_mean"),
                num(&t, r, "alpha_running5"),
            ));
        }
    }
    if let Some(t) = read("force_pdf.csv")? {
        let ring = t.column("ring");
        for r in &t.rows {
            let point = (num(&t, r, "f_over_mean"), num(&t, r, "density"));
            match ring.and_then(|k| r.get(k)).map(String::as_str) {
                Some("all") => f.pooled.push(point),
                Some(_) => {
                    let rs = num(&t, r, "rho_star_m");
                    match f.rings.last_mut() {
                        Some(last) if last.0 == rs => last.1.push(point),
                        _ => f.rings.push((rs, vec![point])),
                    }
                }
                None => {}
            }
        }
    }
    if let Some(t) = read("force_rings.csv")? {
        let tail = t.column("tail");
        for r in t.rows.iter().filter(|r| r.first().is_some_and(|v| v != "all")) {
            let verdict = tail.and_then(|k| r.get(k)).cloned().unwrap_or_default();
            f.ring_means.push((num(&t, r, "rho_star_m"), num(&t, r, "mean_force_N"), verdict));
        }
    }
    Ok(f)
}

/// A case's label in a legend: D/R, and k_t where the figure mixes both.
fn label(c: &Case) -> String {
    let kt = if c.k_t >= 1e4 { format!("{:.0e}", c.k_t) } else { format!("{}", c.k_t) };
    format!("D = {:.0}R, Θ = {:.0}°, k_t = {kt}", c.d_over_r, c.theta_deg)
}

/// Draw `series` as `out/figNUMBER.png` (and .svg) and link it from `md`; nothing where no font
/// can be loaded (the page says so).
fn figure(md: &mut String, out: &Path, number: &str, axes: (&str, &str), series: &[Series]) -> Result<(), Error> {
    if series.iter().all(|s| s.points.is_empty()) {
        let _ = writeln!(md, "The kept cases hold no data for this figure yet.\n");
        return Ok(());
    }
    if !plots::font_available() {
        let _ = writeln!(md, "(No font to draw with on the machine that wrote this page.)\n");
        return Ok(());
    }
    plots::xy(&out.join(format!("fig{number}")), &format!("thesis Fig. {number}"), axes.0, axes.1, series)
        .map_err(|e| Error::invalid("plot", e, "a plot that draws"))?;
    let _ = writeln!(md, "![Fig. {number}](fig{number}.png)\n");
    Ok(())
}

fn line(name: String, points: Vec<(f64, f64)>, k: usize, markers: bool) -> Series {
    Series { name, points, color: plots::palette(k), markers, errors: Vec::new() }
}

/// log10 of the positive densities of a PDF, the log-linear axes the thesis judges tails on.
fn log_pdf(p: &[(f64, f64)]) -> Vec<(f64, f64)> {
    p.iter().filter(|q| q.1 > 0.0).map(|q| (q.0, q.1.log10())).collect()
}

/// Up to `n` rings spread evenly over `rings` (every one when there are fewer).
fn spread<T>(rings: &[T], n: usize) -> Vec<&T> {
    if rings.len() <= n || n < 2 {
        return rings.iter().take(n).collect();
    }
    (0..n).map(|k| &rings[k * (rings.len() - 1) / (n - 1)]).collect()
}

/// Append the sections of Fig. 13 and Fig. 21-28 to `md`, with their plots in `out`.
pub fn write_sections(md: &mut String, cases: &[Case], out: &Path) -> Result<(), Error> {
    let theta60 = |c: &Case| c.theta_deg == 60.0;
    // Fig. 13: the velocity fields of D = 8R, 16R, 24R side by side.
    let _ = writeln!(md, "\n## Thesis Fig. 13: velocity fields, Θ = 60°, D = 8R, 16R, 24R\n");
    let field: Vec<&Case> = [8.0, 16.0, 24.0]
        .iter()
        .filter_map(|d| cases.iter().find(|c| theta60(c) && c.k_t == 100.0 && c.d_over_r == *d))
        .collect();
    if field.is_empty() {
        let _ = writeln!(md, "No case of this figure has run yet.");
    } else {
        let _ = writeln!(
            md,
            "Mean speed on 2 mm cells over the steady window, log colour scale (the thesis: iso-velocity \
             curves cross the whole hopper for D = 8R and close near the wall for 16R and 24R).\n"
        );
        let _ = writeln!(md, "| {} |", field.iter().map(|c| label(c)).collect::<Vec<_>>().join(" | "));
        let _ = writeln!(md, "|{}", "---|".repeat(field.len()));
        let cells: Vec<String> =
            field.iter().map(|c| format!("![{0}](cases/{0}/analysis/velocity_field.png)", c.name)).collect();
        let _ = writeln!(md, "| {} |\n", cells.join(" | "));
    }
    let _ = writeln!(
        md,
        "\n## Thesis Fig. 21-22: normal-force series on wall bins and their spectra (D = 12R, k_t = 1e5 N/m)\n\n\
         The series are not kept with a case (tens of MB); `sablier analyze runs/thesis/d12r_theta60_kt1e5` \
         draws them, with the spectra and their fits, in that run folder. Their fitted exponents are the α of \
         Fig. 23-24 below.\n"
    );
    // Fig. 23: α(ρ*) per azimuth and their mean, for the case of Fig. 21 (or its k_t = 100 twin).
    let _ = writeln!(md, "## Thesis Fig. 23: α(ρ*) at four azimuths and their average\n");
    let twin = ["d12r_theta60_kt1e5", "d12r_theta60_kt100"]
        .iter()
        .find_map(|n| cases.iter().find(|c| c.name == *n && !c.forces.alpha.is_empty()));
    match twin {
        None => {
            let _ = writeln!(md, "No case of this figure has run yet.\n");
        }
        Some(c) => {
            let f = &c.forces;
            let _ = writeln!(md, "Case `{}` (the thesis draws D = 12R, k_t = 1e5; plateau ≈ 1.8).\n", c.name);
            let mut s: Vec<Series> = (0..4)
                .map(|a| {
                    let name = ["θ = 0", "θ = π/2", "θ = π", "θ = 3π/2"][a].to_string();
                    line(name, f.alpha.iter().map(|p| (p.0, p.2[a])).collect(), a, true)
                })
                .collect();
            s.push(line("mean".into(), f.alpha.iter().map(|p| (p.0, p.3)).collect(), 4, false));
            figure(md, out, "23", ("ρ* (m)", "α"), &s)?;
        }
    }
    // Fig. 24: α(ρ*) of every orifice, and against ρ/D (the thesis' inset).
    let _ = writeln!(md, "## Thesis Fig. 24: α(ρ*) for every orifice, and against ρ/D (inset)\n");
    let series: Vec<&Case> = cases.iter().filter(|c| theta60(c) && !c.forces.alpha.is_empty()).collect();
    let s: Vec<Series> = series
        .iter()
        .enumerate()
        .map(|(k, c)| line(label(c), c.forces.alpha.iter().map(|p| (p.0, p.4)).collect(), k, false))
        .collect();
    let _ = writeln!(
        md,
        "Running mean over 5 bins of the azimuthal mean (the thesis: plateau ≈ 1.8 independent of D, \
         and the curves collapse against ρ/D).\n"
    );
    figure(md, out, "24", ("ρ* (m)", "α (running mean of 5)"), &s)?;
    let s: Vec<Series> = series
        .iter()
        .enumerate()
        .map(|(k, c)| line(label(c), c.forces.alpha.iter().map(|p| (p.1, p.4)).collect(), k, false))
        .collect();
    figure(md, out, "24_inset", ("ρ / D", "α (running mean of 5)"), &s)?;
    // Fig. 25: the pooled PDFs.
    let _ = writeln!(md, "## Thesis Fig. 25: PDF of the wall normal force over the whole hopper\n");
    let s: Vec<Series> =
        cases.iter().enumerate().map(|(k, c)| line(label(c), log_pdf(&c.forces.pooled), k, false)).collect();
    let _ = writeln!(md, "Every kept case (the thesis: exponential tails above about 4 ⟨F⟩).\n");
    figure(md, out, "25", ("F / ⟨F⟩", "log10 PDF"), &s)?;
    // Fig. 26: mean force per ring.
    let _ = writeln!(md, "## Thesis Fig. 26: mean wall force per ring\n");
    let s: Vec<Series> = cases
        .iter()
        .filter(|c| theta60(c))
        .enumerate()
        .map(|(k, c)| line(label(c), c.forces.ring_means.iter().map(|r| (r.0, r.1)).collect(), k, true))
        .collect();
    let _ = writeln!(
        md,
        "Θ = 60° cases (the thesis: the mean rises from the free surface down to a maximum, then drops \
         near the orifice).\n"
    );
    figure(md, out, "26", ("ρ* (m)", "⟨F⟩ per contact (N)"), &s)?;
    // Fig. 27 and 28: ring PDFs of D = 12R and 24R.
    for (number, d, claim) in [
        (
            "27",
            12.0,
            "exponential at the outlet (ρ* = 0), Gaussian-like from ρ* ≈ 0.018 to 0.168 m, exponential again \
             near the free surface",
        ),
        ("28", 24.0, "Gaussian-like over most of the hopper, exponential near the free surface (ρ* ≈ 0.246 m)"),
    ] {
        let _ = writeln!(md, "## Thesis Fig. {number}: force PDFs per 6 mm ring, D = {d:.0}R\n");
        let chosen: Vec<&Case> =
            cases.iter().filter(|c| theta60(c) && c.d_over_r == d && !c.forces.rings.is_empty()).collect();
        if chosen.is_empty() {
            let _ = writeln!(md, "No case of this figure has run yet.\n");
            continue;
        }
        for c in chosen {
            let f = &c.forces;
            let gauss = f.ring_means.iter().filter(|r| super::thesis_report::gaussian_like(&r.2)).count();
            let _ = writeln!(
                md,
                "`{}`: {gauss} of {} rings classified Gaussian-like (src/measure/pdf.rs, tested on synthetic \
                 samples of the ring sizes). The thesis: {claim}. Six rings spread over the hopper, on the \
                 log-linear axes the thesis judges by eye:\n",
                c.name,
                f.ring_means.len()
            );
            let s: Vec<Series> = spread(&f.rings, 6)
                .iter()
                .enumerate()
                .map(|(k, (rs, p))| line(format!("ρ* = {rs:.3} m"), log_pdf(p), k, true))
                .collect();
            let stem = if c.k_t == 100.0 { number.to_string() } else { format!("{number}_kt{:.0e}", c.k_t) };
            figure(md, out, &stem, ("F / ⟨F⟩", "log10 PDF"), &s)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rings are spread evenly, first and last included, and kept whole when there are few.
    #[test]
    fn spread_takes_the_ends_and_even_steps() {
        let v: Vec<usize> = (0..11).collect();
        assert_eq!(spread(&v, 6).into_iter().copied().collect::<Vec<_>>(), [0, 2, 4, 6, 8, 10]);
        assert_eq!(spread(&v[..3], 6).len(), 3);
        assert_eq!((spread(&v, 1).len(), spread(&v, 0).len()), (1, 0));
    }

    /// The tables of a kept case are read by column name: the pooled PDF apart from the rings, the
    /// rings grouped by ρ*, the `all` row of force_rings.csv left out.
    #[test]
    fn forces_are_read_by_column() {
        let tmp = tempfile::tempdir().unwrap();
        let a = tmp.path().join("analysis");
        std::fs::create_dir_all(&a).unwrap();
        std::fs::write(
            a.join("force_pdf.csv"),
            "ring,rho_star_m,f_over_mean,density\nall,NaN,0.05,1.0\n0,0.0000,0.05,2.0\n0,0.0000,0.15,1.5\n1,0.0060,0.05,3.0\n",
        )
        .unwrap();
        std::fs::write(
            a.join("force_rings.csv"),
            "rho_star_m,contacts,mean_force_N,tail\nall,10,0.5,Exponential\n0.0000,5,0.4,Exponential\n0.0060,5,0.6,GaussianLike\n",
        )
        .unwrap();
        let f = read_forces(tmp.path()).unwrap();
        assert_eq!(f.pooled, [(0.05, 1.0)]);
        assert_eq!(f.rings.len(), 2);
        assert_eq!(f.rings[0].1, [(0.05, 2.0), (0.15, 1.5)]);
        assert_eq!(f.ring_means[1], (0.006, 0.6, "GaussianLike".to_string()));
        // The label `sablier analyze` writes is the one the page counts.
        assert!(super::super::thesis_report::gaussian_like(&f.ring_means[1].2));
        assert!(f.alpha.is_empty());
    }
}
