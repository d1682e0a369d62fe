//! Velocity profiles along the axis and along the wall, and the local mass flow index
//! (thesis 5.2, Fig. 14-18).
//!
//! ρ is the distance from the cone vertex (thesis Fig. 11). The centre profile v_c(ρ) averages
//! the speed of the grains within a square window of side `window` (thesis 6 mm) centred on the
//! axis at height z = ρ: r < window/2 and |z − ρ| < window/2. The wall profile v_w(ρ) uses windows
//! with sides parallel and perpendicular to the wall: the distance of the grain's foot on the wall
//! from the vertex within window/2 of ρ, and the distance from the wall s in [0, window]. On a cone
//! the foot's distance is t = r cos Θ + z sin Θ and s = z cos Θ − r sin Θ (thesis 5.2); on a silo's
//! cylinder they are √(R_c² + z²) and R_c − r ([`WallPath`]). The windows are evaluated every `step` (thesis 2 mm), so
//! neighbouring windows overlap as in the velocity field. Means are over grains and snapshots;
//! error bars are standard errors of 10 block means over consecutive snapshots (block averaging).
//!
//! `I_LMF(ρ) = v_w(ρ) / v_c(ρ)`. The mass flow index `I_MF` (Ketterhagen et al., Chem. Eng. Sci. 64,
//! 3352, 2009: the ratio of the mean speed near the wall to that at the centreline) is computed here
//! as the ratio of the grain-weighted mean speeds of the wall and centre windows over a stated range
//! of ρ.

use super::wallpath::WallPath;
use crate::Vec3;

/// Per-snapshot sums of the centre and wall windows.
#[derive(Clone, Debug)]
pub struct Profiles {
    /// The wall along which v_w is taken.
    pub path: WallPath,
    /// Window side (m).
    pub window: f64,
    /// Distance between window centres along ρ (m).
    pub step: f64,
    /// Number of windows; window k is centred at ρ = (k + 1/2) step.
    pub bins: usize,
    /// Radius of the centre windows about the axis (m); `window/2` by default.
    pub centre_radius: f64,
    /// Distances from the wall `[s_min, s_max]` of the wall windows (m); `[0, window]` by default.
    pub wall_band: (f64, f64),
    /// Per snapshot: per window speed sums (m/s) and counts, centre then wall.
    frames: Vec<[Vec<(f64, u32)>; 2]>,
}

/// A profile point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfilePoint {
    /// Distance from the vertex (m).
    pub rho: f64,
    /// Centre speed v_c (m/s) and its standard error.
    pub v_c: f64,
    /// See `v_c`.
    pub v_c_err: f64,
    /// Grain samples of the centre window.
    pub n_c: u64,
    /// Wall speed v_w (m/s) and its standard error.
    pub v_w: f64,
    /// See `v_w`.
    pub v_w_err: f64,
    /// Grain samples of the wall window.
    pub n_w: u64,
    /// I_LMF = v_w / v_c and its propagated error.
    pub i_lmf: f64,
    /// See `i_lmf`.
    pub i_lmf_err: f64,
}

impl Profiles {
    /// Profiles along `path` up to ρ = `rho_max` (m).
    pub fn new(path: WallPath, window: f64, step: f64, rho_max: f64) -> Self {
        Self {
            path,
            window,
            step,
            bins: (rho_max / step).ceil() as usize,
            centre_radius: 0.5 * window,
            wall_band: (0.0, window),
            frames: Vec::new(),
        }
    }

    /// The same profiles with centre windows of radius `centre_radius` (m) about the axis and wall
    /// windows at distances `wall_band` (m) from the wall (the windows' extent along ρ unchanged).
    pub fn with_bands(mut self, centre_radius: f64, wall_band: (f64, f64)) -> Self {
        self.centre_radius = centre_radius;
        self.wall_band = wall_band;
        self
    }

    /// Windows (indices) whose centre lies within `window/2` of `coordinate`.
    fn windows(&self, coordinate: f64) -> std::ops::Range<usize> {
        let h = 0.5 * self.window;
        let lo = ((coordinate - h) / self.step - 0.5).ceil().max(0.0) as usize;
        let hi = (((coordinate + h) / self.step - 0.5).floor() + 1.0).max(0.0) as usize;
        lo.min(self.bins)..hi.min(self.bins)
    }

    /// Add one snapshot: grain centres (m) and velocities (m/s).
    pub fn add(&mut self, positions: &[Vec3], velocities: &[Vec3]) {
        let mut centre = vec![(0.0, 0u32); self.bins];
        let mut wall = vec![(0.0, 0u32); self.bins];
        for (p, v) in positions.iter().zip(velocities) {
            let r = (p.x * p.x + p.y * p.y).sqrt();
            let speed = v.norm();
            if r < self.centre_radius {
                for k in self.windows(p.z) {
                    centre[k].0 += speed;
                    centre[k].1 += 1;
                }
            }
            let foot = self.path.foot(r, p.z);
            if (self.wall_band.0..=self.wall_band.1).contains(&foot.s) {
                for k in self.windows(foot.rho) {
                    wall[k].0 += speed;
                    wall[k].1 += 1;
                }
            }
        }
        self.frames.push([centre, wall]);
    }

    /// Snapshots added.
    pub fn snapshots(&self) -> usize {
        self.frames.len()
    }

    /// Speed sums (m/s) and grain counts per window over the snapshots `frames` (indices in the
    /// order added), centre then wall.
    pub fn sums(&self, frames: std::ops::Range<usize>) -> [Vec<(f64, u64)>; 2] {
        let mut out = [vec![(0.0, 0u64); self.bins], vec![(0.0, 0u64); self.bins]];
        for f in &self.frames[frames] {
            for (w, o) in out.iter_mut().enumerate() {
                for (a, b) in o.iter_mut().zip(&f[w]) {
                    a.0 += b.0;
                    a.1 += b.1 as u64;
                }
            }
        }
        out
    }

    /// Mean and block-averaged standard error of profile `which` (0 centre, 1 wall) at window `k`.
    fn mean(&self, which: usize, k: usize) -> (f64, f64, u64) {
        let (s, n) = self.frames.iter().fold((0.0, 0u64), |(s, n), f| (s + f[which][k].0, n + f[which][k].1 as u64));
        if n == 0 {
            return (f64::NAN, f64::NAN, 0);
        }
        let mean = s / n as f64;
        let blocks = self.frames.len().min(10);
        let per = self.frames.len() / blocks.max(1);
        let means: Vec<f64> = (0..blocks)
            .filter_map(|b| {
                let (s, n) = self.frames[b * per..(b + 1) * per]
                    .iter()
                    .fold((0.0, 0u64), |(s, n), f| (s + f[which][k].0, n + f[which][k].1 as u64));
                (n > 0).then(|| s / n as f64)
            })
            .collect();
        let err = if means.len() >= 2 {
            let m = means.iter().sum::<f64>() / means.len() as f64;
            (means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (means.len() as f64 - 1.0) / means.len() as f64)
                .sqrt()
        } else {
            f64::NAN
        };
        (mean, err, n)
    }

    /// The profiles.
    pub fn points(&self) -> Vec<ProfilePoint> {
        (0..self.bins)
            .map(|k| {
                let (v_c, v_c_err, n_c) = self.mean(0, k);
                let (v_w, v_w_err, n_w) = self.mean(1, k);
                let i = v_w / v_c;
                ProfilePoint {
                    rho: (k as f64 + 0.5) * self.step,
                    v_c,
                    v_c_err,
                    n_c,
                    v_w,
                    v_w_err,
                    n_w,
                    i_lmf: i,
                    i_lmf_err: i * ((v_w_err / v_w).powi(2) + (v_c_err / v_c).powi(2)).sqrt(),
                }
            })
            .collect()
    }

    /// I_MF over ρ in [rho_lo, rho_hi] (m): the ratio of the grain-weighted mean wall and centre
    /// speeds of the windows centred in that range.
    pub fn mass_flow_index(&self, rho_lo: f64, rho_hi: f64) -> f64 {
        let mut acc = [(0.0, 0u64); 2];
        for k in 0..self.bins {
            let rho = (k as f64 + 0.5) * self.step;
            if rho < rho_lo || rho > rho_hi {
                continue;
            }
            for f in &self.frames {
                for (w, a) in acc.iter_mut().enumerate() {
                    a.0 += f[w][k].0;
                    a.1 += f[w][k].1 as u64;
                }
            }
        }
        (acc[1].0 / acc[1].1 as f64) / (acc[0].0 / acc[0].1 as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::fit;
    use rand::{Rng, SeedableRng};

    /// A synthetic hopper flow with v = v0 (ρ/ρ0)^(−2) on the axis and 0.7 times that at the wall:
    /// the fitted exponents are 2 and I_LMF is 0.7 everywhere. Grains are scattered uniformly in the
    /// windows, so a window's mean differs from the law at its centre by the variation of ρ^(−2)
    /// across its ±3 mm: < 1 % at ρ ≥ 0.05 m, hence the tolerances (2 % on n, 1 % on I_LMF).
    #[test]
    fn synthetic_power_law_and_ratio_come_back() {
        let theta = 60f64.to_radians();
        let (sin, cos) = theta.sin_cos();
        let law = |rho: f64| 0.5 * (rho / 0.05).powf(-2.0);
        let mut prof = Profiles::new(WallPath::hopper(theta, 0.02), 0.006, 0.002, 0.2);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..20 {
            let mut pos = Vec::new();
            let mut vel = Vec::new();
            for _ in 0..20_000 {
                // On the axis.
                let (rho, phi, r) =
                    (rng.gen_range(0.04..0.2), rng.gen_range(0.0..std::f64::consts::TAU), rng.gen_range(0.0..0.003f64));
                pos.push(Vec3::new(r * phi.cos(), r * phi.sin(), rho));
                vel.push(Vec3::new(0.0, 0.0, -law(rho)));
                // At the wall, at along-wall distance t and distance s from it.
                let (t, s, phi): (f64, f64, f64) =
                    (rng.gen_range(0.04..0.2), rng.gen_range(0.0..0.006), rng.gen_range(0.0..std::f64::consts::TAU));
                let (r, z) = (t * cos - s * sin, t * sin + s * cos);
                pos.push(Vec3::new(r * phi.cos(), r * phi.sin(), z));
                vel.push(Vec3::new(0.0, 0.0, -0.7 * law(t)));
            }
            prof.add(&pos, &vel);
        }
        let pts: Vec<ProfilePoint> = prof.points().into_iter().filter(|p| p.rho >= 0.05 && p.rho <= 0.19).collect();
        let rho: Vec<f64> = pts.iter().map(|p| p.rho).collect();
        let fc = fit::power_law(&rho, &pts.iter().map(|p| p.v_c).collect::<Vec<_>>()).unwrap();
        let fw = fit::power_law(&rho, &pts.iter().map(|p| p.v_w).collect::<Vec<_>>()).unwrap();
        assert!((fc.exponent - 2.0).abs() < 0.04, "centre exponent {}", fc.exponent);
        assert!((fw.exponent - 2.0).abs() < 0.04, "wall exponent {}", fw.exponent);
        for p in &pts {
            assert!((p.i_lmf - 0.7).abs() < 0.007, "I_LMF {} at ρ = {}", p.i_lmf, p.rho);
            assert!(p.i_lmf_err.is_finite());
        }
        let imf = prof.mass_flow_index(0.05, 0.19);
        assert!((imf - 0.7).abs() < 0.01, "I_MF {imf}");
    }

    /// Window membership by hand: step 2 mm, window 6 mm; a grain at ρ = 0.0101 m belongs to the
    /// windows centred at 9, 11 and 13 mm (indices 4, 5, 6) only.
    #[test]
    fn window_membership_by_hand() {
        let p = Profiles::new(WallPath::hopper(1.0, 0.02), 0.006, 0.002, 0.1);
        assert_eq!(p.windows(0.0101), 4..7);
        assert_eq!(p.windows(0.0), 0..2);
    }
}
