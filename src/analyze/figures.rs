//! The figures of `sablier analyze`, drawn from the studies' results with the primitives of
//! [`super::plots`]: the velocity field and profiles (thesis Fig. 13, 14), α along the wall
//! (Fig. 23, 24), the force distributions (Fig. 25-27), the trajectories (Fig. 29), the force
//! network (Fig. 30) and the discharge rate.

use super::plots;
use super::studies::{ForceStudy, ProfileStudy, SpectraStudy};
use super::window::{column, vectors};
use super::{Gathered, Options, recent_start, summary_value};
use sablier::io::snapshot;
use sablier::io::table::Table;
use sablier::measure::pdf;
use sablier::{Error, Vec3};
use std::path::{Path, PathBuf};

/// The figures drawn: a note for the report (why none were drawn), each figure's caption and
/// PNG name (empty when it could not be drawn, the caption then saying why), and the files.
pub(super) struct Figures {
    /// A paragraph for the report when no figure could be drawn.
    pub(super) note: String,
    /// Caption and PNG file name of each figure.
    pub(super) images: Vec<(String, String)>,
    /// Every file written (PNG and SVG).
    pub(super) files: Vec<PathBuf>,
}

impl Figures {
    /// Record the figure `name` with `caption`, or why it was not drawn.
    fn add(&mut self, name: &str, caption: &str, r: Result<Vec<PathBuf>, String>) {
        match r {
            Ok(f) => {
                self.files.extend(f);
                self.images.push((caption.to_string(), format!("{name}.png")));
            }
            Err(e) => self.images.push((format!("{caption}: not drawn ({e})"), String::new())),
        }
    }
}

/// `log10 v`, NaN for `v ≤ 0`.
fn lg(v: f64) -> f64 {
    if v > 0.0 { v.log10() } else { f64::NAN }
}

/// Every figure of the run into `out`, if a font is found.
pub(super) fn draw(
    g: &Gathered,
    opt: &Options,
    p: &ProfileStudy,
    s: &SpectraStudy,
    f: &ForceStudy,
    out: &Path,
) -> Result<Figures, Error> {
    let mut gal = Figures { note: String::new(), images: Vec::new(), files: Vec::new() };
    if !plots::font_available() {
        gal.note = "No plots: no TrueType font found (set SABLIER_FONT to a .ttf file).\n\n".to_string();
        return Ok(gal);
    }
    profile_figures(&mut gal, g, opt, p, out);
    wall_figures(&mut gal, g, opt, s, f, out);
    trajectories(&mut gal, g, out);
    force_network(&mut gal, g, out)?;
    discharge(&mut gal, g, out);
    Ok(gal)
}

/// The velocity field (Fig. 13), the profiles with their fits (Fig. 14a) and I_LMF (Fig. 14b).
fn profile_figures(gal: &mut Figures, g: &Gathered, opt: &Options, p: &ProfileStudy, out: &Path) {
    let (field, c, scene) = (&g.field, &g.c, &g.scene);
    let (pts, lo, hi, centre, wall_fit) = (&p.pts, p.lo, p.hi, p.centre, p.wall_fit);
    let valid = |rho: f64| p.valid(rho);
    let cells: Vec<(f64, f64, f64)> = field
        .cells()
        .into_iter()
        .filter(|cell| cell.speed.is_finite())
        .filter(|cell| cell.z <= c.z_orifice || cell.r <= c.radius_at(cell.z) + opt.field_cell)
        .map(|cell| (cell.r, cell.z, cell.speed.log10()))
        .collect();
    gal.add(
        "velocity_field",
        "Velocity field, log10 of the mean speed (thesis Fig. 13)",
        plots::field(&out.join("velocity_field"), &format!("{}: log10 |v| (m/s)", scene.name), &cells, opt.field_cell),
    );
    let inside: Vec<_> = pts.iter().filter(|p| valid(p.rho)).collect();
    let mut series = vec![
        plots::Series {
            name: "v_c (centre)".into(),
            points: inside.iter().map(|p| (lg(p.rho), lg(p.v_c))).collect(),
            color: plots::palette(0),
            markers: true,
            errors: vec![],
        },
        plots::Series {
            name: "v_w (wall)".into(),
            points: inside.iter().map(|p| (lg(p.rho), lg(p.v_w))).collect(),
            color: plots::palette(1),
            markers: true,
            errors: vec![],
        },
    ];
    for (k, (name, f)) in [("centre", centre), ("wall", wall_fit)].into_iter().enumerate() {
        if let Some(f) = f {
            series.push(plots::Series {
                name: format!("{name} fit: n = {:.2} ± {:.2}", f.exponent, f.exponent_error),
                points: [lo, hi].iter().map(|&x| (lg(x), lg(f.prefactor * x.powf(-f.exponent)))).collect(),
                color: plots::palette(k),
                markers: false,
                errors: vec![],
            });
        }
    }
    gal.add(
        "profiles",
        "Centre and wall velocity profiles, log-log (thesis Fig. 14a)",
        plots::xy(&out.join("profiles"), "Velocity profiles", "log10 ρ (m)", "log10 v (m/s)", &series),
    );
    let series = vec![plots::Series {
        name: "I_LMF = v_w / v_c".into(),
        points: pts.iter().filter(|p| valid(p.rho)).map(|p| (p.rho, p.i_lmf)).collect(),
        color: plots::palette(2),
        markers: true,
        errors: pts.iter().filter(|p| valid(p.rho)).map(|p| p.i_lmf_err).collect(),
    }];
    gal.add(
        "i_lmf",
        "Local mass flow index (thesis Fig. 14b)",
        plots::xy(&out.join("i_lmf"), "Local mass flow index", "ρ (m)", "I_LMF", &series),
    );
}

/// α along the wall (Fig. 23), against ρ/D (Fig. 24 inset), the force PDFs (Fig. 25, 27) and the
/// mean force per ring (Fig. 26).
fn wall_figures(gal: &mut Figures, g: &Gathered, opt: &Options, s: &SpectraStudy, f: &ForceStudy, out: &Path) {
    let (wf, d, r, rho0) = (&g.wf, g.d, g.r, g.rho0);
    let (alpha, smooth, all, mean_all) = (&s.alpha, &s.smooth, &f.all, f.mean_all);
    let mut series: Vec<plots::Series> = (0..4)
        .map(|a| plots::Series {
            name: ["θ = 0", "θ = π/2", "θ = π", "θ = 3π/2"][a].into(),
            points: (0..wf.bins).map(|j| (wf.rho_star(j) + 0.5 * opt.wall_bin, alpha[j][a])).collect(),
            color: plots::palette(a + 3),
            markers: true,
            errors: vec![],
        })
        .collect();
    series.push(plots::Series {
        name: "mean, 5-point running average".into(),
        points: (0..wf.bins).map(|j| (wf.rho_star(j) + 0.5 * opt.wall_bin, smooth[j])).collect(),
        color: plots::palette(0),
        markers: false,
        errors: vec![],
    });
    gal.add(
        "alpha",
        "Spectral exponent α along the wall (thesis Fig. 23)",
        plots::xy(&out.join("alpha"), "α of the wall-force spectra", "ρ* (m)", "α", &series),
    );
    let series = vec![plots::Series {
        name: format!("D = {:.0} R", d / r),
        points: (0..wf.bins).map(|j| ((wf.rho_star(j) + 0.5 * opt.wall_bin + rho0) / d, smooth[j])).collect(),
        color: plots::palette(0),
        markers: false,
        errors: vec![],
    }];
    gal.add(
        "alpha_collapse",
        "α against ρ/D (thesis Fig. 24, inset)",
        plots::xy(&out.join("alpha_collapse"), "α against ρ/D", "ρ/D", "α", &series),
    );
    let mut series = Vec::new();
    let pooled: Vec<f64> = all.iter().map(|v| v / mean_all).collect();
    let (cx, dy, _) = pdf::density(&pooled, 0.1, 10.0);
    series.push(plots::Series {
        name: "whole wall".into(),
        points: cx.iter().zip(&dy).map(|(x, y)| (*x, lg(*y))).collect(),
        color: plots::palette(0),
        markers: false,
        errors: vec![],
    });
    let step = (wf.bins / 4).max(1);
    for (k, j) in (0..wf.bins).step_by(step).enumerate() {
        let ring = &wf.rings[j];
        if ring.len() < 100 {
            continue;
        }
        let m = ring.iter().sum::<f64>() / ring.len() as f64;
        let (cx, dy, _) = pdf::density(&ring.iter().map(|v| v / m).collect::<Vec<_>>(), 0.2, 10.0);
        series.push(plots::Series {
            name: format!("ρ* = {:.3} m", wf.rho_star(j)),
            points: cx.iter().zip(&dy).map(|(x, y)| (*x, lg(*y))).collect(),
            color: plots::palette(k + 1),
            markers: true,
            errors: vec![],
        });
    }
    gal.add(
        "force_pdf",
        "PDF of the normal wall force normalised by its mean (thesis Fig. 25, 27)",
        plots::xy(&out.join("force_pdf"), "Wall-force distributions", "F_n / <F_n>", "log10 PDF", &series),
    );
    let series = vec![plots::Series {
        name: "mean normal force per contact".into(),
        points: wf
            .rings
            .iter()
            .enumerate()
            .filter(|(_, r)| !r.is_empty())
            .map(|(j, r)| (wf.rho_star(j), r.iter().sum::<f64>() / r.len() as f64))
            .collect(),
        color: plots::palette(1),
        markers: true,
        errors: vec![],
    }];
    gal.add(
        "ring_force",
        "Mean force per ring (thesis Fig. 26)",
        plots::xy(&out.join("ring_force"), "Mean wall force per 6 mm ring", "ρ* (m)", "<F_n> (N)", &series),
    );
}

/// Trajectories of the grains in the slice |y| < R over the last 0.15 s (Fig. 29).
fn trajectories(gal: &mut Figures, g: &Gathered, out: &Path) {
    let (recent, r, c, scene, chosen) = (&g.recent, g.r, &g.c, &g.scene, &g.chosen);
    let t_last = chosen[chosen.len() - 1].time;
    if let Some((ids0, x0)) = recent.first() {
        let in_slice: std::collections::HashSet<u32> =
            ids0.iter().zip(x0).filter(|(_, x)| x.y.abs() < r).map(|(id, _)| *id).collect();
        let mut paths: std::collections::BTreeMap<u32, Vec<(f64, f64)>> = Default::default();
        for (ids, xs) in recent {
            for (id, x) in ids.iter().zip(xs) {
                if in_slice.contains(id) {
                    paths.entry(*id).or_default().push((x.x, x.z));
                }
            }
        }
        // Split a path where the grain jumps (a reinsertion) and drop what fell below the orifice.
        let mut lines: Vec<(Vec<(f64, f64)>, f64)> = Vec::new();
        for p in paths.into_values() {
            let mut cur: Vec<(f64, f64)> = Vec::new();
            for q in p {
                let jump = cur.last().is_some_and(|l: &(f64, f64)| (l.0 - q.0).hypot(l.1 - q.1) > 4.0 * r);
                if jump || q.1 < c.z_orifice - 2.0 * r {
                    if !cur.is_empty() {
                        lines.push((std::mem::take(&mut cur), 1.0));
                    }
                    if q.1 < c.z_orifice - 2.0 * r {
                        continue;
                    }
                }
                cur.push(q);
            }
            if !cur.is_empty() {
                lines.push((cur, 1.0));
            }
        }
        gal.add(
            "trajectories",
            &format!(
                "Trajectories over the last {:.2} s in a slice 2R wide through the axis (thesis Fig. 29)",
                t_last - recent_start(chosen, t_last)
            ),
            plots::lines(&out.join("trajectories"), &format!("{}: trajectories", scene.name), &lines),
        );
    }
}

/// The normal-force network of the last snapshot in the slice |y| < R (Fig. 30), when the run
/// wrote its grain-grain contacts.
fn force_network(gal: &mut Figures, g: &Gathered, out: &Path) -> Result<(), Error> {
    let (recent, r, scene, chosen) = (&g.recent, g.r, &g.scene, &g.chosen);
    let snap = |kind: &str, k: u64| g.dir.join("snapshots").join(format!("{kind}_{k:06}.parquet"));
    let last = &chosen[chosen.len() - 1];
    let contacts_path = snap("contacts", last.index);
    if contacts_path.exists() {
        let (names, cols) = snapshot::read_table(&contacts_path)?;
        let (a, b) =
            (column(&names, &cols, "grain_a", &contacts_path)?, column(&names, &cols, "grain_b", &contacts_path)?);
        let f = vectors(&names, &cols, ["fx_N", "fy_N", "fz_N"], &contacts_path)?;
        let (ids, xs) = recent.last().expect("the last snapshot is recent");
        let pos: std::collections::HashMap<u32, Vec3> = ids.iter().copied().zip(xs.iter().copied()).collect();
        let mut segs = Vec::new();
        for k in 0..a.len() {
            let (Some(pa), Some(pb)) = (pos.get(&(a[k] as u32)), pos.get(&(b[k] as u32))) else { continue };
            if pa.y.abs() < r && pb.y.abs() < r {
                let n = (pb - pa).normalize();
                segs.push((vec![(pa.x, pa.z), (pb.x, pb.z)], (-f[k]).dot(&n).max(0.0)));
            }
        }
        let mean = segs.iter().map(|s| s.1).sum::<f64>() / segs.len().max(1) as f64;
        let segs: Vec<_> = segs.into_iter().map(|(p, w)| (p, 2.0 * w / mean.max(1e-300))).collect();
        gal.add(
            "force_network",
            "Normal-force network in a slice 2R wide, width ∝ force (thesis Fig. 30)",
            plots::lines(
                &out.join("force_network"),
                &format!("{}: force network at t = {:.3} s", scene.name, last.time),
                &segs,
            ),
        );
    } else {
        gal.add(
            "force_network",
            "Normal-force network (thesis Fig. 30)",
            Err("the run has no grain-grain contacts; set output.grain_contacts = true".into()),
        );
    }
    Ok(())
}

/// The discharge rate against time, beside Beverloo's.
fn discharge(gal: &mut Figures, g: &Gathered, out: &Path) {
    let dir = &g.dir;
    if let Ok(table) = Table::read(&dir.join("discharge.csv")) {
        let rate: Vec<(f64, f64)> = table
            .rows
            .iter()
            .filter_map(|f| {
                let f: Vec<f64> = f.iter().filter_map(|x| x.parse().ok()).collect();
                (f.len() >= 6).then(|| (0.5 * (f[0] + f[1]), f[5]))
            })
            .collect();
        let t_end = rate.last().map_or(1.0, |p| p.0);
        let t_start = rate.first().map_or(0.0, |p| p.0);
        let bev = summary_value(dir, "beverloo_mass_rate");
        let mut series = vec![plots::Series {
            name: "sablier".into(),
            points: rate,
            color: plots::palette(0),
            markers: false,
            errors: vec![],
        }];
        if let Some(b) = bev {
            series.push(plots::Series {
                name: "Beverloo (C = 0.58, k = 1.5)".into(),
                points: vec![(t_start, b), (t_end, b)],
                color: plots::palette(1),
                markers: false,
                errors: vec![],
            });
        }
        gal.add(
            "discharge",
            "Discharge rate against time and Beverloo",
            plots::xy(&out.join("discharge"), "Discharge rate", "t (s)", "mass rate (kg/s)", &series),
        );
    }
}
