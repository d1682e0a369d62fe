//! The rules of the rows of thesis chapter 6: the spectral exponent α(ρ*) and the wall forces
//! (their PDFs per ring and pooled, the mean force per ring). Tolerances as in the parent module.

use super::{TOL_ALPHA, alpha_half_rise, cv, show, span, verdict, yes};
use crate::cli::thesis_report::{Case, exponential, gaussian_like, orifice_series_1e5, orifice_series_100};

/// Our value and verdict of a chapter-6 row, None for the rows of other chapters.
pub(super) fn rows(id: &str, cases: &[Case]) -> Option<(String, String)> {
    let pick = |f: &dyn Fn(&Case) -> bool| {
        let mut v = cases.iter().filter(|c| f(c)).collect::<Vec<_>>();
        v.sort_by(|a, b| a.d_over_r.total_cmp(&b.d_over_r).then(a.theta_deg.total_cmp(&b.theta_deg)));
        v
    };
    let named = |n: &str| cases.iter().find(|c| c.name == n);
    let none = || ("not yet run".to_string(), String::new());
    let s100 = pick(&orifice_series_100);
    let s1e5 = pick(&orifice_series_1e5);
    Some(match id {
        // --- results: α -------------------------------------------------------------------------
        "alpha_plateau" => {
            let r = span(cases.iter().map(|c| c.alpha_plateau()));
            (format!("plateau {}", show(r)), verdict(r, 1.8, 1.8, TOL_ALPHA))
        }
        "alpha_plateau_vs_d" => {
            let r = span(s100.iter().chain(&s1e5).map(|c| c.alpha_plateau()));
            (format!("plateau over the Θ = 60° cases {}", show(r)), verdict(r, 1.8, 1.8, TOL_ALPHA))
        }
        "alpha_fig22" => match named("d12r_theta60_kt1e5") {
            Some(c) => (
                format!("plateau {:.2}", c.alpha_plateau()),
                verdict(span([c.alpha_plateau()].into_iter()), 1.86, 1.86, TOL_ALPHA),
            ),
            None => none(),
        },
        "alpha_near_outlet" | "concl_alpha_zero" | "alpha_outlet_white" | "abs_alpha" => {
            let cs: Vec<&Case> = if id == "alpha_outlet_white" {
                named("d12r_theta60_kt1e5").into_iter().collect()
            } else {
                cases.iter().collect()
            };
            // White noise has α = 0; 3 × the α tolerance allows its estimate's scatter.
            let r = span(cs.iter().filter_map(|c| c.alpha.first().map(|a| a.1)));
            let near = r.map(|r| yes(r.0 >= -3.0 * TOL_ALPHA && r.1 <= 3.0 * TOL_ALPHA));
            if id == "abs_alpha" {
                let p = span(cases.iter().map(|c| c.alpha_plateau()));
                return Some((
                    format!("first bin {}; plateau {}", show(r), show(p)),
                    format!(
                        "near the outlet: {}, plateau: {}",
                        near.unwrap_or_default(),
                        verdict(p, 1.8, 1.8, TOL_ALPHA)
                    ),
                ));
            }
            (format!("α of the first bin {}", show(r)), near.unwrap_or_default())
        }
        "alpha_top_drop" => {
            let r = span(cases.iter().filter_map(|c| c.alpha.last().map(|a| c.alpha_plateau() - a.1)));
            (format!("plateau − α of the top bin {}", show(r)), r.map_or(String::new(), |r| yes(r.0 > 3.0 * TOL_ALPHA)))
        }
        "alpha_collapse_text" | "alpha_collapse_caption" | "concl_alpha_universal" => {
            // The half-rise of α(ρ*): a collapse when scaled by D means the half-rise position varies
            // across the orifices much less after dividing by D than before (half the coefficient of
            // variation).
            let mut parts = Vec::new();
            let mut verdicts = Vec::new();
            for (name, cs) in [("k_t = 100", &s100), ("k_t = 1e5", &s1e5)] {
                let h: Vec<(f64, f64, f64)> =
                    cs.iter().filter_map(|c| alpha_half_rise(c).map(|h| (c.d_over_r * c.radius, h.0, h.1))).collect();
                if h.len() < 3 {
                    continue;
                }
                let caption = id == "alpha_collapse_caption";
                let raw: Vec<f64> = h.iter().map(|x| if caption { x.2 * x.0 } else { x.1 }).collect();
                let scaled: Vec<f64> = h.iter().map(|x| if caption { x.2 } else { x.1 / x.0 }).collect();
                let ok = cv(&scaled) < 0.5 * cv(&raw);
                // ρ/D = ρ*/D + 1/(2 cos Θ): the orifice's own offset scales with D by construction.
                let var = if caption { "ρ (ρ/D holds the offset 1/(2 cos Θ))" } else { "ρ*" };
                parts.push(format!(
                    "{name}: half-rise {var} {} m, /D {}; CV {:.2} → {:.2}",
                    raw.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>().join(", "),
                    scaled.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(", "),
                    cv(&raw),
                    cv(&scaled)
                ));
                verdicts.push(format!("{name}: {}", yes(ok)));
            }
            if parts.is_empty() {
                return Some(none());
            }
            if id == "concl_alpha_universal" {
                let p = span(s100.iter().chain(&s1e5).map(|c| c.alpha_plateau()));
                return Some((
                    format!("plateau {}; {}", show(p), parts.join("; ")),
                    format!("plateau: {}; growth ∝ 1/D: {}", verdict(p, 1.8, 1.8, TOL_ALPHA), verdicts.join(", ")),
                ));
            }
            (parts.join("; "), verdicts.join(", "))
        }
        // --- results: wall forces -----------------------------------------------------------------
        "pdf_whole_hopper_tail" => {
            let tails: Vec<String> = cases.iter().map(|c| c.pooled_tail.clone()).filter(|t| !t.is_empty()).collect();
            if tails.is_empty() {
                return Some(none());
            }
            let exp = tails.iter().filter(|t| exponential(t)).count();
            (
                format!("pooled tail exponential in {exp} of {} cases (tail from 1.5 ⟨F⟩)", tails.len()),
                yes(exp == tails.len()),
            )
        }
        "pdf_n_rings" => {
            let cs: Vec<&Case> =
                ["d12r_theta60_kt100", "d12r_theta60_kt1e5", "d24r_theta60_kt100", "d24r_theta60_kt1e5"]
                    .iter()
                    .filter_map(|n| named(n))
                    .collect();
            let r = span(cs.iter().map(|c| c.rings.len() as f64));
            // "Around 50": within ±20 %; the count follows the wall length under the free surface.
            (format!("{} rings (D = 12R and 24R)", show(r).replace(".000", "")), verdict(r, 50.0, 50.0, 10.0))
        }
        "avg_force_profile" => {
            let mut parts = Vec::new();
            let mut ok = true;
            for c in cases {
                let m = &c.forces.ring_means;
                if m.len() < 3 {
                    continue;
                }
                let k = (0..m.len()).max_by(|&a, &b| m[a].1.total_cmp(&m[b].1)).unwrap_or(0);
                // A maximum inside the wall, and a drop below it at the outlet ring of at least 10 %.
                ok &= k > 0 && k + 1 < m.len() && m[0].1 < 0.9 * m[k].1;
                parts.push(format!("{}: max at ρ* = {:.3} m", c.name, m[k].0));
            }
            if parts.is_empty() {
                return Some(none());
            }
            (parts.join("; "), yes(ok))
        }
        "pdf_d12r_ring0_exp" | "pdf_d12r_top_exp" | "pdf_d24r_top_exp" => {
            let d = if id.contains("d24r") { 24.0 } else { 12.0 };
            let cs = pick(&|c| (c.d_over_r - d).abs() < 0.01 && c.theta_deg == 60.0);
            let top = id.ends_with("top_exp");
            let v: Vec<(String, String)> = cs
                .iter()
                .filter_map(|c| {
                    if top { c.rings.last() } else { c.rings.first() }.map(|r| (c.name.clone(), r.1.clone()))
                })
                .collect();
            if v.is_empty() {
                return Some(none());
            }
            let which = if top { "top ring" } else { "first ring" };
            (
                v.iter().map(|(n, t)| format!("{n}: {which} {t}")).collect::<Vec<_>>().join("; "),
                yes(v.iter().all(|x| exponential(&x.1))),
            )
        }
        "pdf_d12r_gaussian_range"
        | "pdf_d12r_gaussian_next"
        | "pdf_d24r_gaussian_most"
        | "pdf_d24r_outlet"
        | "pdf_d24r_similar"
        | "concl_pdf_exp"
        | "abs_pdf_gaussian" => {
            let d = if id.contains("d24r") {
                Some(24.0)
            } else if id.contains("d12r") {
                Some(12.0)
            } else {
                None
            };
            let cs = pick(&|c| d.is_none_or(|d| (c.d_over_r - d).abs() < 0.01) && c.theta_deg == 60.0);
            if cs.is_empty() {
                return Some(none());
            }
            // The rings each statement is about: the thesis' range for D = 12R, rings 1 on for "the
            // following rings", the middle of the wall (10-90 % of the top ring's ρ*) for the
            // conclusions, and every ring for D = 24R. Gaussian-like "over" them: at least half.
            let middle = matches!(id, "concl_pdf_exp" | "abs_pdf_gaussian");
            let mut parts = Vec::new();
            let mut majority = true;
            let mut ends_exp = true;
            for c in &cs {
                let top = c.rings.last().map_or(f64::NAN, |r| r.0);
                let (lo, hi) = match id {
                    "pdf_d12r_gaussian_range" => (0.018, 0.168),
                    "pdf_d12r_gaussian_next" => (0.006, 0.168),
                    _ if middle => (0.1 * top, 0.9 * top),
                    _ => (f64::NEG_INFINITY, f64::INFINITY),
                };
                let inner: Vec<_> = c.rings.iter().filter(|r| r.0 >= lo - 1e-9 && r.0 <= hi + 1e-9).collect();
                let g: Vec<f64> = inner.iter().filter(|r| gaussian_like(&r.1)).map(|r| r.0).collect();
                majority &= !inner.is_empty() && 2 * g.len() >= inner.len();
                ends_exp &= c.rings.first().is_some_and(|r| exponential(&r.1))
                    && c.rings.last().is_some_and(|r| exponential(&r.1));
                let at = span(g.iter().copied())
                    .map_or(String::new(), |r| format!(" at ρ* {:.3}-{:.3} m (top ring {top:.3} m)", r.0, r.1));
                parts.push(format!("{}: {} of {} rings Gaussian-like{at}", c.name, g.len(), inner.len()));
            }
            if id == "pdf_d24r_outlet" {
                // Above the outlet the thesis finds the tail "not clearly exponential".
                let first: Vec<_> =
                    cs.iter().filter_map(|c| c.rings.first().map(|r| (c.name.clone(), r.1.clone()))).collect();
                return Some((
                    first.iter().map(|(n, t)| format!("{n}: first ring {t}")).collect::<Vec<_>>().join("; "),
                    yes(first.iter().all(|r| !exponential(&r.1))),
                ));
            }
            let v = if id == "pdf_d24r_similar" {
                "see the classifier's power (docs/thesis-factors.md)".into()
            } else if middle {
                format!(
                    "middle Gaussian-like: {}, ends exponential: {} (classifier's power: docs/thesis-factors.md)",
                    yes(majority),
                    yes(ends_exp)
                )
            } else {
                format!("{} (classifier's power: docs/thesis-factors.md)", yes(majority))
            };
            (parts.join("; "), v)
        }
        _ => return None,
    })
}
