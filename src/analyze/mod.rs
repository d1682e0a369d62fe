//! `sablier analyze RUN_DIR`: the thesis studies (chapters 5-6) from a run's snapshots, written as
//! CSV tables and a Markdown report into `RUN_DIR/analysis/`.
//!
//! The analysis window is the steady discharge: the snapshots taken while discharging, from the
//! opening plus the scene's `discharge.transient` on. The free surface is cropped: the field and
//! the profiles stop 4R below the lowest point of the surface (the highest grain of each 2R-wide
//! ring about the axis) over the window, where the reinsertion dynamics dominates (thesis Fig. 13).

pub mod factors;
pub mod plots;
mod window;

use crate::io::snapshot;
use crate::measure::field::VelocityField;
use crate::measure::fit;
use crate::measure::pdf::{self, Tail};
use crate::measure::profiles::Profiles;
use crate::measure::spectrum;
use crate::measure::wallforce::{AZIMUTHS, WallForces};
use crate::measure::wallpath::{Segment, WallPath};
use crate::scene::Scene;
use crate::{Error, Vec3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
pub use window::summary_value;
use window::{Entry, column, free_surface_crop, steady_snapshots, vectors};

/// Sizes of the analyses (m), the thesis' values by default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Velocity-field cell (thesis 2 mm).
    pub field_cell: f64,
    /// Profile window side (thesis 6 mm).
    pub profile_window: f64,
    /// Distance between profile windows (thesis 2 mm).
    pub profile_step: f64,
    /// Wall-force bin side (thesis 6 mm).
    pub wall_bin: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self { field_cell: 0.002, profile_window: 0.006, profile_step: 0.002, wall_bin: 0.006 }
    }
}

/// The headline numbers of an analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Snapshots analysed.
    pub snapshots: usize,
    /// Analysis window (s).
    pub window: (f64, f64),
    /// Power-law exponent of v_c and its error, over `fit_range`.
    pub centre_exponent: Option<fit::PowerLaw>,
    /// Power-law exponent of v_w and its error.
    pub wall_exponent: Option<fit::PowerLaw>,
    /// ρ range of the fits (m).
    pub fit_range: (f64, f64),
    /// Height of the free-surface crop (m): the field and the profile windows stay below it.
    pub z_crop: f64,
    /// Smallest and largest I_LMF over the fit range.
    pub i_lmf_range: (f64, f64),
    /// I_MF over the fit range.
    pub i_mf: f64,
    /// α averaged over the azimuths and over the upper half of the wall (the plateau).
    pub alpha_plateau: f64,
    /// Tail verdict of the pooled wall-force distribution.
    pub pooled_tail: Tail,
    /// Files written.
    pub files: Vec<PathBuf>,
}

const TRAJECTORY_SPAN: f64 = 0.15;

fn fmt(x: f64) -> String {
    if x.is_finite() { format!("{x:e}") } else { String::new() }
}

/// Time of the first snapshot of the trajectory span ending at `t_last` (s).
fn recent_start(chosen: &[&Entry], t_last: f64) -> f64 {
    chosen.iter().map(|e| e.time).find(|&t| t >= t_last - TRAJECTORY_SPAN - 1e-9).unwrap_or(t_last)
}

/// Analyse the run in `dir`; write `dir/analysis/*.csv` and `dir/analysis/report.md`.
pub fn analyze(dir: &Path, opt: &Options) -> Result<Summary, Error> {
    let scene = Scene::from_run_folder(dir)?;
    let c = scene.container();
    let r = scene.grains.radius;
    let d = scene.geometry.orifice_diameter;
    let path = WallPath::of(&c);
    let rho0 = path.rho0();
    let walls =
        std::fs::read_to_string(dir.join("walls.csv")).map_err(|e| crate::io::io_err(&dir.join("walls.csv"), e))?;
    // Wall index of the cone and, for a silo, of the cylinder (a hopper's guard is no wall of the study).
    let wall_index = |name: &str| {
        walls.lines().skip(1).find_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f.get(1) == Some(&name)).then(|| f[0].parse::<f64>().ok()).flatten()
        })
    };
    let cone = wall_index("cone").unwrap_or(0.0);
    let cylinder = match c.kind {
        crate::scene::GeometryKind::Silo => wall_index("cylinder"),
        crate::scene::GeometryKind::Hopper => None,
    };
    let chosen = steady_snapshots(dir, &scene)?;
    let chosen: Vec<&Entry> = chosen.iter().collect();
    let snap = |kind: &str, k: u64| dir.join("snapshots").join(format!("{kind}_{k:06}.parquet"));
    let z_crop = free_surface_crop(dir, &chosen.iter().map(|e| (*e).clone()).collect::<Vec<_>>(), &scene)?;
    // The wall point at the crop's height: the profiles and the wall bins end there. The centre
    // windows end at the crop itself (ρ = z on the axis), so a profile point needs both ρ ≤ z_crop
    // and ρ ≤ rho_top (less the window) to lie wholly below the free surface.
    let (rho_top, rho_star_top) = path.at_height(z_crop);

    let mut field = VelocityField::new(opt.field_cell, c.top_radius, c.z_orifice - 4.0 * r, z_crop);
    let mut prof = Profiles::new(path, opt.profile_window, opt.profile_step, rho_top.max(z_crop));
    let mut wf = WallForces::new(path, opt.wall_bin, rho_star_top);
    // Trajectories (thesis Fig. 29): the last 0.15 s of the window.
    let t_last = chosen[chosen.len() - 1].time;
    let mut recent: Vec<(Vec<u32>, Vec<Vec3>)> = Vec::new();
    for e in &chosen {
        let p = snap("grains", e.index);
        let (names, cols) = snapshot::read_table(&p)?;
        let x = vectors(&names, &cols, ["x_m", "y_m", "z_m"], &p)?;
        if e.time >= t_last - TRAJECTORY_SPAN - 1e-9 {
            let ids = column(&names, &cols, "id", &p)?.iter().map(|&v| v as u32).collect();
            recent.push((ids, x.clone()));
        }
        let v = vectors(&names, &cols, ["vx_m_s", "vy_m_s", "vz_m_s"], &p)?;
        field.add(&x, &v);
        prof.add(&x, &v);
        let p = snap("walls", e.index);
        let (names, cols) = snapshot::read_table(&p)?;
        let wall = column(&names, &cols, "wall", &p)?.to_vec();
        let pts = vectors(&names, &cols, ["px_m", "py_m", "pz_m"], &p)?;
        let frc = vectors(&names, &cols, ["fx_N", "fy_N", "fz_N"], &p)?;
        let segment = |w: f64| {
            if w == cone {
                Some(Segment::Cone)
            } else if Some(w) == cylinder {
                Some(Segment::Cylinder)
            } else {
                None
            }
        };
        let keep: Vec<(usize, Segment)> = (0..wall.len()).filter_map(|k| segment(wall[k]).map(|s| (k, s))).collect();
        wf.add(
            &keep.iter().map(|&(k, _)| pts[k]).collect::<Vec<_>>(),
            &keep.iter().map(|&(k, _)| frc[k]).collect::<Vec<_>>(),
            &keep.iter().map(|&(_, s)| s).collect::<Vec<_>>(),
        );
    }

    let out = dir.join("analysis");
    std::fs::create_dir_all(&out).map_err(|e| crate::io::io_err(&out, e))?;
    let mut files = Vec::new();
    let mut write = |name: &str, text: String| -> Result<(), Error> {
        let p = out.join(name);
        crate::io::write_atomic(&p, text.as_bytes())?;
        files.push(p);
        Ok(())
    };

    // 1. Velocity field.
    let mut s = String::from("r_m,z_m,mean_speed_m_s,log10_speed,samples\n");
    for cell in field.cells() {
        if c.radius_at(cell.z) + opt.field_cell < cell.r && cell.z > c.z_orifice {
            continue; // outside the container
        }
        let _ =
            writeln!(s, "{:.4},{:.4},{},{},{}", cell.r, cell.z, fmt(cell.speed), fmt(cell.speed.log10()), cell.samples);
    }
    write("velocity_field.csv", s)?;

    // 2. Profiles, I_LMF, fits, I_MF.
    let pts = prof.points();
    let lo = rho0 + 2.0 * r;
    let hi = rho_top.min(z_crop) - opt.profile_window;
    let valid = |rho: f64| rho >= lo && rho <= hi;
    let mut s = String::from("rho_m,rho_star_m,v_c_m_s,v_c_err_m_s,n_c,v_w_m_s,v_w_err_m_s,n_w,i_lmf,i_lmf_err\n");
    for p in &pts {
        let _ = writeln!(
            s,
            "{:.4},{:.4},{},{},{},{},{},{},{},{}",
            p.rho,
            p.rho - rho0,
            fmt(p.v_c),
            fmt(p.v_c_err),
            p.n_c,
            fmt(p.v_w),
            fmt(p.v_w_err),
            p.n_w,
            fmt(p.i_lmf),
            fmt(p.i_lmf_err)
        );
    }
    write("profiles.csv", s)?;
    let fitted: Vec<_> = pts.iter().filter(|p| valid(p.rho)).collect();
    let rho: Vec<f64> = fitted.iter().map(|p| p.rho).collect();
    let centre = fit::power_law(&rho, &fitted.iter().map(|p| p.v_c).collect::<Vec<_>>());
    let wall_fit = fit::power_law(&rho, &fitted.iter().map(|p| p.v_w).collect::<Vec<_>>());
    let ilmf: Vec<f64> = fitted.iter().map(|p| p.i_lmf).filter(|x| x.is_finite()).collect();
    let i_lmf_range =
        (ilmf.iter().cloned().fold(f64::INFINITY, f64::min), ilmf.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
    let i_mf = prof.mass_flow_index(lo, hi);
    let mut s = String::from("profile,exponent,exponent_error,prefactor,r2,rho_min_m,rho_max_m\n");
    for (name, f) in [("centre", centre), ("wall", wall_fit)] {
        if let Some(f) = f {
            let _ = writeln!(s, "{name},{},{},{},{},{lo:.4},{hi:.4}", f.exponent, f.exponent_error, f.prefactor, f.r2);
        }
    }
    let _ = writeln!(s, "# I_MF over rho in [{lo:.4}, {hi:.4}] m: {i_mf:.4}");
    write("fits.csv", s)?;

    // 3. Wall-force spectra: α per bin and azimuth.
    let dt = scene.output.snapshot_interval;
    let t_span = chosen.len() as f64 * dt;
    let (f_lo, f_hi) = (4.0 / t_span, 0.5 / dt);
    let mut alpha = vec![[f64::NAN; 4]; wf.bins];
    for (a, az) in wf.series.iter().enumerate() {
        for (j, x) in az.iter().enumerate() {
            if x.iter().filter(|&&f| f > 0.0).count() < x.len() / 10 {
                continue; // a bin almost never touched carries no spectrum
            }
            let (fr, pw) = spectrum::power_spectrum(x, dt);
            if let Some((al, _)) = spectrum::spectral_exponent(&fr, &pw, f_lo, f_hi) {
                alpha[j][a] = al;
            }
        }
    }
    let mean_alpha: Vec<f64> = alpha
        .iter()
        .map(|a| {
            let v: Vec<f64> = a.iter().copied().filter(|x| x.is_finite()).collect();
            if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
        })
        .collect();
    let smooth = fit::running_average(&mean_alpha, 5);
    let mut s = format!("# band {f_lo:.3}-{f_hi:.1} Hz, {} samples every {dt} s\nrho_star_m,rho_over_d,", chosen.len());
    s += "alpha_theta0,alpha_theta_pi_2,alpha_theta_pi,alpha_theta_3pi_2,alpha_mean,alpha_running5\n";
    for j in 0..wf.bins {
        let rs = wf.rho_star(j) + 0.5 * opt.wall_bin;
        let _ = writeln!(
            s,
            "{rs:.4},{:.3},{},{},{},{},{},{}",
            (rs + rho0) / d,
            fmt(alpha[j][0]),
            fmt(alpha[j][1]),
            fmt(alpha[j][2]),
            fmt(alpha[j][3]),
            fmt(mean_alpha[j]),
            fmt(smooth[j])
        );
    }
    write("alpha.csv", s)?;
    let upper: Vec<f64> = smooth[wf.bins / 2..].iter().copied().filter(|x| x.is_finite()).collect();
    let alpha_plateau = if upper.is_empty() { f64::NAN } else { upper.iter().sum::<f64>() / upper.len() as f64 };
    let mut s = String::from("time_s");
    for (a, _) in AZIMUTHS.iter().enumerate() {
        for j in 0..wf.bins {
            let _ = write!(s, ",az{a}_rs{:.3}", wf.rho_star(j));
        }
    }
    s.push('\n');
    for (k, e) in chosen.iter().enumerate() {
        let _ = write!(s, "{:.6}", e.time);
        for az in &wf.series {
            for b in az {
                let _ = write!(s, ",{:e}", b[k]);
            }
        }
        s.push('\n');
    }
    write("wall_force_series.csv", s)?;

    // 4. Force distributions per ring and pooled.
    let all: Vec<f64> = wf.rings.iter().flatten().copied().collect();
    let mean_all = all.iter().sum::<f64>() / all.len().max(1) as f64;
    let mut pdfs = String::from("ring,rho_star_m,f_over_mean,density\n");
    let mut rings = String::from(
        "rho_star_m,contacts,mean_force_N,tail,tail_bins,rss_line,rss_parabola,curvature,f_statistic,decay\n",
    );
    let tail_of = |label: String, rs: f64, values: &[f64], pdfs: &mut String, rings: &mut String| -> Tail {
        let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
        let norm: Vec<f64> = values.iter().map(|v| v / mean).collect();
        let (cx, dy, _) = pdf::density(&norm, 0.1, 10.0);
        for (x, y) in cx.iter().zip(&dy) {
            if *y > 0.0 {
                let _ = writeln!(pdfs, "{label},{rs:.4},{x:.2},{y:e}");
            }
        }
        let t = pdf::classify_tail(&norm, 1.5);
        let _ = writeln!(
            rings,
            "{},{},{},{:?},{},{},{},{},{},{}",
            if label == "all" { "all".to_string() } else { format!("{rs:.4}") },
            values.len(),
            fmt(mean),
            t.tail,
            t.bins,
            fmt(t.rss_line),
            fmt(t.rss_parabola),
            fmt(t.curvature),
            fmt(t.f_statistic),
            fmt(t.decay)
        );
        t.tail
    };
    let pooled_tail = tail_of("all".into(), f64::NAN, &all, &mut pdfs, &mut rings);
    let mut verdicts = Vec::new();
    for (j, ring) in wf.rings.iter().enumerate() {
        if ring.len() >= 100 {
            let v = tail_of(j.to_string(), wf.rho_star(j), ring, &mut pdfs, &mut rings);
            verdicts.push((wf.rho_star(j), v));
        }
    }
    write("force_pdf.csv", pdfs)?;
    write("force_rings.csv", rings)?;

    // Plots.
    let mut images: Vec<(String, String)> = Vec::new();
    let mut plot_files: Vec<PathBuf> = Vec::new();
    let plot_note = if plots::font_available() {
        let mut plot = |name: &str, caption: &str, r: Result<Vec<PathBuf>, String>| match r {
            Ok(f) => {
                plot_files.extend(f);
                images.push((caption.to_string(), format!("{name}.png")));
            }
            Err(e) => images.push((format!("{caption}: not drawn ({e})"), String::new())),
        };
        let cells: Vec<(f64, f64, f64)> = field
            .cells()
            .into_iter()
            .filter(|cell| cell.speed.is_finite())
            .filter(|cell| cell.z <= c.z_orifice || cell.r <= c.radius_at(cell.z) + opt.field_cell)
            .map(|cell| (cell.r, cell.z, cell.speed.log10()))
            .collect();
        plot(
            "velocity_field",
            "Velocity field, log10 of the mean speed (thesis Fig. 13)",
            plots::field(
                &out.join("velocity_field"),
                &format!("{}: log10 |v| (m/s)", scene.name),
                &cells,
                opt.field_cell,
            ),
        );
        let lg = |v: f64| if v > 0.0 { v.log10() } else { f64::NAN };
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
        plot(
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
        plot(
            "i_lmf",
            "Local mass flow index (thesis Fig. 14b)",
            plots::xy(&out.join("i_lmf"), "Local mass flow index", "ρ (m)", "I_LMF", &series),
        );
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
        plot(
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
        plot(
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
        plot(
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
        plot(
            "ring_force",
            "Mean force per ring (thesis Fig. 26)",
            plots::xy(&out.join("ring_force"), "Mean wall force per 6 mm ring", "ρ* (m)", "<F_n> (N)", &series),
        );
        // Trajectories of the grains in the slice |y| < R at the start of the last 0.15 s.
        if let Some((ids0, x0)) = recent.first() {
            let in_slice: std::collections::HashSet<u32> =
                ids0.iter().zip(x0).filter(|(_, x)| x.y.abs() < r).map(|(id, _)| *id).collect();
            let mut paths: std::collections::BTreeMap<u32, Vec<(f64, f64)>> = Default::default();
            for (ids, xs) in &recent {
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
            plot(
                "trajectories",
                &format!(
                    "Trajectories over the last {:.2} s in a slice 2R wide through the axis (thesis Fig. 29)",
                    t_last - recent_start(&chosen, t_last)
                ),
                plots::lines(&out.join("trajectories"), &format!("{}: trajectories", scene.name), &lines),
            );
        }
        // Force network of the last snapshot, when grain-grain contacts were written.
        let last = chosen[chosen.len() - 1];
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
            plot(
                "force_network",
                "Normal-force network in a slice 2R wide, width ∝ force (thesis Fig. 30)",
                plots::lines(
                    &out.join("force_network"),
                    &format!("{}: force network at t = {:.3} s", scene.name, last.time),
                    &segs,
                ),
            );
        } else {
            plot(
                "force_network",
                "Normal-force network (thesis Fig. 30)",
                Err("the run has no grain-grain contacts; set output.grain_contacts = true".into()),
            );
        }
        if let Ok(text) = std::fs::read_to_string(dir.join("discharge.csv")) {
            let rate: Vec<(f64, f64)> = text
                .lines()
                .skip(1)
                .filter_map(|l| {
                    let f: Vec<f64> = l.split(',').filter_map(|x| x.parse().ok()).collect();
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
            plot(
                "discharge",
                "Discharge rate against time and Beverloo",
                plots::xy(&out.join("discharge"), "Discharge rate", "t (s)", "mass rate (kg/s)", &series),
            );
        }
        String::new()
    } else {
        "No plots: no TrueType font found (set SABLIER_FONT to a .ttf file).\n\n".to_string()
    };

    // 5. The report.
    let get = |q: &str| summary_value(dir, q);
    let mut rep = format!(
        "# Analysis of the run `{}`\n\nScene `{}`: {} grains, Θ = {}°, D = {:.1} R, {}. Steady window \
         {:.3}-{:.3} s: {} snapshots every {} s. Free surface cropped at z = {:.4} m (ρ = {:.4} m at the wall). {}\n\n",
        dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned()),
        scene.name,
        scene.grains.count,
        scene.geometry.theta_deg,
        d / r,
        match &scene.model {
            crate::scene::Model::Thesis(k) => format!("k_t = {} N/m (thesis law)", k.k_t),
            other => format!("{} law", other.kind()),
        },
        chosen[0].time,
        chosen[chosen.len() - 1].time,
        chosen.len(),
        dt,
        z_crop,
        rho_top,
        match c.kind {
            crate::scene::GeometryKind::Hopper => "The wall is the cone.".to_string(),
            crate::scene::GeometryKind::Silo => format!(
                "The wall is the {} (ρ* from 0 to {:.4} m) and then the cylinder of radius {:.4} m; on the cylinder ρ is \
                 the distance √(R_c² + z²) of the wall point from the cone vertex and ρ* the length along the wall from \
                 the orifice edge.",
                if c.theta == 0.0 { "flat floor" } else { "cone" },
                path.at_height(c.z_cone_top).1,
                c.top_radius
            ),
        }
    );
    rep += "## Discharge rate\n\n";
    match (get("steady_mass_rate"), get("steady_mass_rate_error"), get("beverloo_mass_rate")) {
        (Some(w), Some(e), Some(b)) => {
            let _ = writeln!(
                rep,
                "{w:.4} ± {e:.4} kg/s (block averaging); Beverloo W = C ρ_b √g (D − k d)^(5/2) with C = 0.58, k = 1.5 and the \
                 measured packing fraction {:.3}: {b:.4} kg/s; ratio {:.3}. Time series: `../discharge.csv`.\n",
                get("packing_fraction_at_opening").unwrap_or(f64::NAN),
                w / b
            );
        }
        _ => rep += "No steady-state rate in `../summary.csv`.\n\n",
    }
    rep += "## Velocity profiles and mass flow indices (thesis 5.2)\n\n";
    let _ = writeln!(
        rep,
        "Windows of {:.0} mm every {:.0} mm; fits of v ∝ ρ^(−n) over ρ = {lo:.4}-{hi:.4} m (`fits.csv`, `profiles.csv`).\n",
        opt.profile_window * 1e3,
        opt.profile_step * 1e3
    );
    for (name, f) in [("centre v_c", centre), ("wall v_w", wall_fit)] {
        match f {
            Some(f) => {
                let _ = writeln!(rep, "- {name}: n = {:.3} ± {:.3} (R² = {:.3})", f.exponent, f.exponent_error, f.r2);
            }
            None => {
                let _ = writeln!(rep, "- {name}: not enough points to fit");
            }
        }
    }
    let _ = writeln!(
        rep,
        "- I_LMF over the fit range: {:.3}-{:.3}; I_MF (ratio of the mean wall and centre speeds over the same range): {i_mf:.3}\n\n\
         Thesis (D = 6R-24R, Θ = 45-75°): exponents 1.868(3)-2.176(5); I_LMF 0.6-1.0; I_MF 0.68-0.84.\n",
        i_lmf_range.0, i_lmf_range.1
    );
    rep += "## Wall-force spectra (thesis 6.1)\n\n";
    let _ = writeln!(
        rep,
        "Normal force on {:.0} mm bins at the azimuths 0, π/2, π, 3π/2; α of 1/f^α over {f_lo:.2}-{f_hi:.0} Hz (`alpha.csv`); \
         plateau (mean of the 5-point running average over the upper half of the wall): α = {alpha_plateau:.2}. Thesis: α rises \
         from 0 at the orifice to a plateau ≈ 1.8.\n",
        opt.wall_bin * 1e3
    );
    rep += "## Wall-force distributions (thesis 6.2)\n\n";
    let _ = writeln!(
        rep,
        "Pooled over the wall: {} contacts, mean {mean_all:.4e} N, tail (F/⟨F⟩ ≥ 1.5) {pooled_tail:?}. Per {:.0} mm ring \
         (`force_rings.csv`, `force_pdf.csv`):\n",
        all.len(),
        opt.wall_bin * 1e3
    );
    rep += "| ρ* (m) | tail |\n|---|---|\n";
    for (rs, v) in &verdicts {
        let _ = writeln!(rep, "| {rs:.3} | {v:?} |");
    }
    rep += "\nThesis: exponential tails next to the orifice and near the free surface, Gaussian-like between.\n\n";
    rep += "## Plots\n\n";
    rep += &plot_note;
    for (caption, file) in &images {
        if file.is_empty() {
            let _ = writeln!(rep, "- {caption}");
        } else {
            let _ = writeln!(rep, "### {caption}\n\n![{caption}]({file})\n");
        }
    }
    rep += "## Files\n\n`velocity_field.csv` (thesis 5.1: 2 mm cells, 6 mm extended cells), `profiles.csv`, `fits.csv`, `alpha.csv`, \
            `wall_force_series.csv`, `force_pdf.csv`, `force_rings.csv`.\n";
    write("report.md", rep)?;
    files.extend(plot_files);
    Ok(Summary {
        snapshots: chosen.len(),
        window: (chosen[0].time, chosen[chosen.len() - 1].time),
        centre_exponent: centre,
        wall_exponent: wall_fit,
        fit_range: (lo, hi),
        z_crop,
        i_lmf_range,
        i_mf,
        alpha_plateau,
        pooled_tail,
        files,
    })
}
