//! Probability density functions of normalised forces and the shape of their tails (thesis 6.2,
//! Fig. 25-28).
//!
//! The tail classifier fits ln p(F̄) over the tail F̄ ≥ `tail_start` (bins with at least 5 counts)
//! by a line (an exponential tail, p ∝ e^(−F̄/F₀)) and by a parabola (a Gaussian-like tail,
//! ln p ≈ a + b F̄ + c F̄² with c < 0), and calls the tail Gaussian-like when the parabola is
//! significantly better: c < 0 and the F statistic of the extra parameter,
//! `(RSS_line − RSS_parabola) / (RSS_parabola / (n − 3))`, exceeds 10 (above the 99 % point of
//! F(1, n − 3) for n ≥ 10). The numbers it decided on are returned with the verdict.

use nalgebra::{Matrix3, Vector3};

/// A histogram as probability density: bin centres and densities (1/unit of the values).
pub fn density(values: &[f64], bin: f64, max: f64) -> (Vec<f64>, Vec<f64>, Vec<u64>) {
    let n = (max / bin).ceil() as usize;
    let mut counts = vec![0u64; n];
    for &v in values {
        if v >= 0.0 && v < max {
            counts[(v / bin) as usize] += 1;
        }
    }
    let total = values.len().max(1) as f64;
    let centres = (0..n).map(|k| (k as f64 + 0.5) * bin).collect();
    let dens = counts.iter().map(|&c| c as f64 / (total * bin)).collect();
    (centres, dens, counts)
}

/// Tail shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tail {
    /// ln p linear in F̄.
    Exponential,
    /// ln p bending down like a parabola.
    GaussianLike,
    /// Too few populated tail bins to tell.
    Undetermined,
}

/// The classifier's verdict and what it is based on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TailFit {
    /// The verdict.
    pub tail: Tail,
    /// Tail bins used.
    pub bins: usize,
    /// Residual sum of squares of the line fit of ln p.
    pub rss_line: f64,
    /// Residual sum of squares of the parabola fit of ln p.
    pub rss_parabola: f64,
    /// Curvature c of the parabola.
    pub curvature: f64,
    /// F statistic of the parabola's extra parameter.
    pub f_statistic: f64,
    /// Decay length F₀ of the exponential fit (in units of the mean).
    pub decay: f64,
}

/// Classify the tail of the normalised values `values` (mean 1) beyond `tail_start`.
pub fn classify_tail(values: &[f64], tail_start: f64) -> TailFit {
    let bin = 0.1;
    let max = values.iter().cloned().fold(0.0, f64::max) + bin;
    let (c, d, n) = density(values, bin, max);
    let pts: Vec<(f64, f64)> = c
        .iter()
        .zip(&d)
        .zip(&n)
        .filter(|((x, _), k)| **x >= tail_start && **k >= 5)
        .map(|((x, y), _)| (*x, y.ln()))
        .collect();
    let undetermined = TailFit {
        tail: Tail::Undetermined,
        bins: pts.len(),
        rss_line: f64::NAN,
        rss_parabola: f64::NAN,
        curvature: f64::NAN,
        f_statistic: f64::NAN,
        decay: f64::NAN,
    };
    if pts.len() < 6 {
        return undetermined;
    }
    let (xs, ys): (Vec<f64>, Vec<f64>) = pts.iter().cloned().unzip();
    let Some(line) = super::fit::line(&xs, &ys) else { return undetermined };
    let rss_line: f64 = pts.iter().map(|(x, y)| (y - line.intercept - line.slope * x).powi(2)).sum();
    // Parabola by the normal equations.
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for (x, y) in &pts {
        let v = Vector3::new(1.0, *x, x * x);
        a += v * v.transpose();
        b += v * *y;
    }
    let Some(coef) = a.lu().solve(&b) else { return undetermined };
    let rss_parabola: f64 = pts.iter().map(|(x, y)| (y - coef[0] - coef[1] * x - coef[2] * x * x).powi(2)).sum();
    let dof = pts.len() as f64 - 3.0;
    let f_statistic = (rss_line - rss_parabola) / (rss_parabola / dof).max(1e-300);
    let tail = if coef[2] < 0.0 && f_statistic > 10.0 { Tail::GaussianLike } else { Tail::Exponential };
    TailFit { tail, bins: pts.len(), rss_line, rss_parabola, curvature: coef[2], f_statistic, decay: -1.0 / line.slope }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Samples of an exponential distribution (mean 1) and of a Gaussian (mean 1, sd 0.35),
    /// 200,000 each (seeded): the classifier tells them apart.
    #[test]
    fn tells_exponential_from_gaussian_tails() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let exp: Vec<f64> = (0..200_000).map(|_| -(1.0 - rng.r#gen::<f64>()).ln()).collect();
        let gauss: Vec<f64> = (0..200_000)
            .map(|_| {
                let (u1, u2): (f64, f64) = (rng.r#gen::<f64>().max(1e-300), rng.r#gen());
                (1.0 + 0.35 * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()).max(0.0)
            })
            .collect();
        let e = classify_tail(&exp, 1.5);
        assert_eq!(e.tail, Tail::Exponential, "{e:?}");
        assert!((e.decay - 1.0).abs() < 0.1, "decay length of Exp(1): {}", e.decay);
        let g = classify_tail(&gauss, 1.2);
        assert_eq!(g.tail, Tail::GaussianLike, "{g:?}");
        let (_, d, _) = density(&exp, 0.1, 20.0);
        let integral: f64 = d.iter().sum::<f64>() * 0.1;
        assert!((integral - 1.0).abs() < 1e-3, "a density integrates to 1: {integral}");
    }
}

#[cfg(test)]
mod ring_size_tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// F/⟨F⟩ drawn from a Gamma(2, 1/2) law, p ∝ F̄ e^(−2F̄) (an exponential tail, mean 1, the
    /// usual shape of wall-force PDFs), or from a Gaussian of mean 1 and standard deviation `sd`
    /// clipped at 0 (a Gaussian tail).
    fn sample(rng: &mut impl Rng, n: usize, gaussian: Option<f64>) -> Vec<f64> {
        (0..n)
            .map(|_| match gaussian {
                None => -0.5 * ((1.0 - rng.r#gen::<f64>()) * (1.0 - rng.r#gen::<f64>())).ln(),
                Some(sd) => {
                    let (u1, u2): (f64, f64) = (rng.r#gen::<f64>().max(1e-300), rng.r#gen());
                    (1.0 + sd * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()).max(0.0)
                }
            })
            .collect()
    }

    /// The classifier's power at the sizes of the thesis runs' 6 mm rings (10,000 and 40,000
    /// contacts: about 14,000 per ring in the D = 12R run, 38,000 in the D = 8R one) and the
    /// analysis' tail start 1.5, over 20 seeds each. Measured (2026-12-18), Gaussian-like calls of 20:
    ///
    /// | samples | exponential | Gaussian sd 0.3 | sd 0.4 | sd 0.5 |
    /// |---|---|---|---|---|
    /// | 10,000 | 0 | 0 (19 undetermined) | 3 | 7 |
    /// | 40,000 | 0 | 10 | 16 | 20 |
    ///
    /// Asserted: an exponential tail is never called Gaussian-like, and a Gaussian of sd 0.5 is
    /// found in at least 18 of 20 at 40,000. Not asserted, and reported in docs/thesis-factors.md:
    /// at 10,000 most Gaussian tails are called exponential (the F test on the few populated tail
    /// bins has little power, and "not significantly curved" reads as exponential), so per-ring
    /// verdicts at ring sizes below about 40,000 cannot tell the two apart.
    #[test]
    fn classifies_tails_at_the_ring_sizes() {
        for n in [10_000, 40_000] {
            for (shape, gaussian) in [
                ("exponential", None),
                ("gaussian 0.3", Some(0.3)),
                ("gaussian 0.4", Some(0.4)),
                ("gaussian 0.5", Some(0.5)),
            ] {
                let mut right = 0;
                let mut verdicts = Vec::new();
                for seed in 0..20 {
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
                    let t = classify_tail(&sample(&mut rng, n, gaussian), 1.5).tail;
                    verdicts.push(t);
                    let expect = if gaussian.is_some() { Tail::GaussianLike } else { Tail::Exponential };
                    right += (t == expect) as usize;
                }
                match (gaussian, n) {
                    (None, _) => assert_eq!(right, 20, "{shape}, {n} samples: {verdicts:?}"),
                    (Some(sd), 40_000) if sd >= 0.5 => assert!(right >= 18, "{shape}, {n}: {right}/20, {verdicts:?}"),
                    _ => {}
                }
            }
        }
    }
}
