//! `sablier analyze` on a small stored run (tests/data/small_run: 300 grains, D = 12R, 0.2 s of
//! steady discharge, snapshots every 5 ms). The summary numbers are an insta snapshot, rounded to
//! the digits shown, so that any change in an analysis shows up in review; the analyses themselves
//! are checked against synthetic data with known answers in their unit tests.

use super::{Options, analyze};

fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

#[test]
fn analyze_small_stored_run() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("small_run");
    copy_dir(std::path::Path::new("tests/data/small_run"), &run);
    let s = analyze(&run, &Options::default()).unwrap();
    for f in [
        "velocity_field.csv",
        "profiles.csv",
        "fits.csv",
        "alpha.csv",
        "wall_force_series.csv",
        "force_pdf.csv",
        "force_rings.csv",
        "report.md",
    ] {
        assert!(run.join("analysis").join(f).exists(), "missing {f}");
    }
    if crate::analyze::plots::font_available() {
        for f in ["velocity_field.png", "profiles.svg", "i_lmf.png", "alpha.png", "force_pdf.png", "discharge.png"] {
            assert!(run.join("analysis").join(f).exists(), "missing {f}");
        }
    }
    // Every profile window of the fits lies below the free-surface crop: the centre window at
    // ρ = z must, or the grains landing from the reinsertion enter v_c.
    assert!(s.fit_range.1 + Options::default().profile_window <= s.z_crop + 1e-12, "{:?} vs {}", s.fit_range, s.z_crop);
    let r3 = |x: f64| format!("{x:.3}");
    let exp = |f: Option<sablier::measure::fit::PowerLaw>| {
        f.map_or("none".into(), |f| format!("{:.3} ± {:.3}", f.exponent, f.exponent_error))
    };
    let text = format!(
        "snapshots {}\nwindow {} - {} s\ncentre exponent {}\nwall exponent {}\nfit range {} - {} m\nI_LMF {} - {}\nI_MF {}\nalpha plateau {:.2}\npooled tail {:?}\n",
        s.snapshots,
        r3(s.window.0),
        r3(s.window.1),
        exp(s.centre_exponent),
        exp(s.wall_exponent),
        r3(s.fit_range.0),
        r3(s.fit_range.1),
        r3(s.i_lmf_range.0),
        r3(s.i_lmf_range.1),
        r3(s.i_mf),
        s.alpha_plateau,
        s.pooled_tail
    );
    insta::assert_snapshot!(text);
}

/// The factor table on the stored run: four window placements, once (the 0.2 s run is shorter
/// than the 2 s span, so that span is the whole window and is not repeated), written to factors.csv; its
/// `today` row reports the I_MF of `analyze` (the same windows and range), and every value is
/// finite with a finite error.
#[test]
fn factor_table_of_the_small_stored_run() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("small_run");
    copy_dir(std::path::Path::new("tests/data/small_run"), &run);
    let s = analyze(&run, &Options::default()).unwrap();
    let o = Options::default();
    let rows =
        crate::analyze::factors::factors(&run, &[2.0, f64::INFINITY], o.profile_window, o.profile_step, o.field_cell)
            .unwrap();
    assert_eq!(rows.len(), 4);
    assert!(run.join("analysis").join("factors.csv").exists());
    let today = rows.iter().find(|r| r.variant == "today").unwrap();
    assert!((today.i_mf_rho_grains.value - s.i_mf).abs() < 1e-12, "{} {}", today.i_mf_rho_grains.value, s.i_mf);
    for r in &rows {
        for v in [r.i_lmf_lower, r.i_lmf_upper, r.i_mf_rho_grains, r.i_mf_rho_windows, r.i_mf_height, r.n_c, r.n_w] {
            assert!(v.value.is_finite() && v.error.is_finite(), "{}: {v:?}", r.variant);
        }
    }
}
