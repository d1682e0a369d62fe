//! Discharge rate: grains and mass leaving the container per unit time.
//!
//! A grain counts as discharged when its centre first passes below the counting plane, a set
//! distance below the orifice (the reinsertion threshold); it is counted again only after it has
//! been reinserted. Counts go into bins of fixed width from the opening time. The steady-state rate
//! is the mean over the bins after a transient, with the standard error of the means of (up to) ten
//! consecutive blocks (block averaging, Flyvbjerg & Petersen, J. Chem. Phys. 91, 461, 1989), which
//! accounts for the correlation between neighbouring bins.

use crate::Particles;
use serde::{Deserialize, Serialize};

/// Counts grains crossing a horizontal plane downwards, into time bins.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutflowCounter {
    /// Height of the counting plane (m).
    pub plane: f64,
    /// Time of the opening (s); bins start here.
    pub t_open: f64,
    /// Bin width (s).
    pub bin: f64,
    /// Grains counted in each bin.
    pub grains: Vec<u64>,
    /// Mass counted in each bin (kg).
    pub mass: Vec<f64>,
    /// Per grain id: already counted since its last (re)insertion.
    counted: Vec<bool>,
}

/// Steady-state mean rate with its error bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyRate {
    /// Mean mass rate (kg/s).
    pub mass_rate: f64,
    /// Standard error of `mass_rate` from block averaging (kg/s).
    pub mass_rate_error: f64,
    /// Mean grain rate (grains/s).
    pub grain_rate: f64,
    /// Standard error of `grain_rate` (grains/s).
    pub grain_rate_error: f64,
    /// Duration averaged over (s).
    pub window: f64,
    /// Number of blocks in the error estimate.
    pub blocks: usize,
}

impl OutflowCounter {
    /// A counter for grain ids `0..max_id` with the plane at `plane` (m), opening at `t_open` (s) and
    /// bins of `bin` (s).
    pub fn new(plane: f64, t_open: f64, bin: f64, max_id: usize) -> Self {
        Self { plane, t_open, bin, grains: Vec::new(), mass: Vec::new(), counted: vec![false; max_id] }
    }

    /// Count the grains below the plane at time `time` (s) that were not counted yet.
    pub fn observe(&mut self, p: &Particles, time: f64) {
        let crossed = self.crossings(p, 0..p.len());
        self.record(&crossed, time);
    }

    /// The grains of `p` in `range` below the plane and not counted yet, in their order: id and
    /// mass (kg). What [`OutflowCounter::observe`] counts; the ranks of a distributed run each
    /// list their own and the run records them all, in the single process's order.
    pub fn crossings(&self, p: &Particles, range: std::ops::Range<usize>) -> Vec<(u32, f64)> {
        range
            .filter(|&i| p.position[i].z < self.plane && !self.counted[p.id[i] as usize])
            .map(|i| (p.id[i], p.mass[i]))
            .collect()
    }

    /// Count the grains `crossed` (id, mass in kg; [`OutflowCounter::crossings`]) at time `time`
    /// (s), in their order.
    pub fn record(&mut self, crossed: &[(u32, f64)], time: f64) {
        let slot = ((time - self.t_open) / self.bin).floor().max(0.0) as usize;
        for &(id, mass) in crossed {
            self.counted[id as usize] = true;
            if self.grains.len() <= slot {
                self.grains.resize(slot + 1, 0);
                self.mass.resize(slot + 1, 0.0);
            }
            self.grains[slot] += 1;
            self.mass[slot] += mass;
        }
    }

    /// Grain `id` was reinserted: it may be counted again.
    pub fn forget(&mut self, id: u32) {
        self.counted[id as usize] = false;
    }

    /// Total grains counted.
    pub fn total(&self) -> u64 {
        self.grains.iter().sum()
    }

    /// The time series as CSV: bin start and end (s), grains, mass (kg), rates (1/s, kg/s), over the
    /// complete bins up to `time` (s).
    pub fn csv(&self, time: f64) -> String {
        let mut s = crate::io::table::CsvTable::new(&[
            "t_start_s",
            "t_end_s",
            "grains",
            "mass_kg",
            "grain_rate_per_s",
            "mass_rate_kg_per_s",
        ]);
        for k in 0..self.complete_bins(time) {
            let (g, m) = (self.grains.get(k).copied().unwrap_or(0), self.mass.get(k).copied().unwrap_or(0.0));
            let t0 = self.t_open + k as f64 * self.bin;
            s.row([
                format!("{t0:.6}"),
                format!("{:.6}", t0 + self.bin),
                g.to_string(),
                format!("{m:e}"),
                format!("{:e}", g as f64 / self.bin),
                format!("{:e}", m / self.bin),
            ]);
        }
        s.finish()
    }

    fn complete_bins(&self, time: f64) -> usize {
        (((time - self.t_open) / self.bin) + 1e-9).floor().max(0.0) as usize
    }

    /// The mean rate over the complete bins that start at least `transient` (s) after the opening
    /// and end by `time` (s), or `None` with fewer than two such bins.
    pub fn steady(&self, time: f64, transient: f64) -> Option<SteadyRate> {
        let first = (transient / self.bin - 1e-9).ceil().max(0.0) as usize;
        let last = self.complete_bins(time);
        if last < first + 2 {
            return None;
        }
        let n = last - first;
        let blocks = n.min(10);
        let per = n / blocks;
        let series = |v: &dyn Fn(usize) -> f64| -> (f64, f64) {
            let means: Vec<f64> = (0..blocks)
                .map(|b| (0..per).map(|k| v(first + b * per + k)).sum::<f64>() / (per as f64 * self.bin))
                .collect();
            let all = (first..first + blocks * per).map(v).sum::<f64>() / ((blocks * per) as f64 * self.bin);
            let var = means.iter().map(|m| (m - all).powi(2)).sum::<f64>() / (blocks as f64 - 1.0);
            (all, (var / blocks as f64).sqrt())
        };
        let (mass_rate, mass_rate_error) = series(&|k| self.mass.get(k).copied().unwrap_or(0.0));
        let (grain_rate, grain_rate_error) = series(&|k| self.grains.get(k).copied().unwrap_or(0) as f64);
        Some(SteadyRate {
            mass_rate,
            mass_rate_error,
            grain_rate,
            grain_rate_error,
            window: (blocks * per) as f64 * self.bin,
            blocks,
        })
    }
}

/// Beverloo's law for the mass discharge rate (kg/s), Beverloo, Leniger & van de Velde, Chem. Eng.
/// Sci. 15, 260 (1961): `W = C ρ_b sqrt(g) (D − k d)^{5/2}`, with the bulk density `ρ_b` (kg/m³),
/// gravity `g` (m/s²), orifice diameter `D` and grain diameter `d` (m). The usual constants are
/// [`BEVERLOO_C`] and [`BEVERLOO_K`]. Returns 0 when `D ≤ k d`.
pub fn beverloo(bulk_density: f64, gravity: f64, orifice_diameter: f64, grain_diameter: f64, c: f64, k: f64) -> f64 {
    let w = orifice_diameter - k * grain_diameter;
    if w <= 0.0 { 0.0 } else { c * bulk_density * gravity.sqrt() * w.powf(2.5) }
}

/// Beverloo's discharge coefficient C (dimensionless), 0.55-0.65 for most grains; 0.58 is the
/// value commonly used (Nedderman, *Statics and Kinematics of Granular Materials*, 1992, ch. 10).
pub const BEVERLOO_C: f64 = 0.58;
/// Beverloo's empty-annulus coefficient k (dimensionless), about 1.5 for spheres (Nedderman 1992).
pub const BEVERLOO_K: f64 = 1.5;

/// Packing fraction of the grains whose centres lie between heights `z_low` and `z_high` (m) inside
/// a container whose interior radius at height z is `radius_at(z)` (m): the grains' volume over
/// the volume of that slab (numerical integration over 200 slices). Centre counting is unbiased
/// on average at the cut planes and exact at the walls (grains do not cross them). A grain's volume
/// is its mass over `density` (kg/m³), so that clumps count their solid volume.
pub fn packing_fraction(
    p: &Particles,
    density: f64,
    z_low: f64,
    z_high: f64,
    radius_at: impl Fn(f64) -> f64,
) -> Option<f64> {
    packing_fraction_of(slab_volumes(p, 0..p.len(), density, z_low, z_high), z_low, z_high, radius_at)
}

/// The volumes (m³) of the grains `range` of `p` whose centres lie between heights `z_low` and
/// `z_high` (m), in their order: each one's mass over `density` (kg/m³).
pub fn slab_volumes(
    p: &Particles,
    range: std::ops::Range<usize>,
    density: f64,
    z_low: f64,
    z_high: f64,
) -> impl Iterator<Item = f64> + '_ {
    range.filter(move |&i| (z_low..z_high).contains(&p.position[i].z)).map(move |i| p.mass[i] / density)
}

/// [`packing_fraction`] from the grains' volumes (m³, [`slab_volumes`]), added in their order: the
/// same bits from the volumes of every rank of a distributed run, joined in the order.
pub fn packing_fraction_of(
    volumes: impl Iterator<Item = f64>,
    z_low: f64,
    z_high: f64,
    radius_at: impl Fn(f64) -> f64,
) -> Option<f64> {
    if z_high <= z_low {
        return None;
    }
    let slices = 200;
    let h = (z_high - z_low) / slices as f64;
    let volume: f64 =
        (0..slices).map(|k| std::f64::consts::PI * radius_at(z_low + (k as f64 + 0.5) * h).powi(2) * h).sum();
    let grains: f64 = volumes.sum();
    (volume > 0.0).then(|| grains / volume)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    /// A synthetic outflow: one grain every 1/50 s falls through the plane; the counter must find
    /// 50 grains/s exactly (each bin holds the same count) with zero error.
    #[test]
    fn counts_a_synthetic_steady_stream() {
        let mut p = Particles::new(false);
        for _ in 0..100 {
            p.push_sphere(Vec3::new(0.0, 0.0, 1.0), Vec3::zeros(), Vec3::zeros(), 0.005, 8000.0).unwrap();
        }
        let mass = p.mass[0];
        let mut c = OutflowCounter::new(0.0, 0.0, 0.1, 100);
        let dt = 1e-3;
        for step in 0..2000 {
            let t = step as f64 * dt;
            // Grain k crosses at t = (k + 0.5) / 50.
            for k in 0..100 {
                if t >= (k as f64 + 0.5) / 50.0 {
                    p.position[k].z = -0.01;
                }
            }
            c.observe(&p, t);
        }
        assert_eq!(c.total(), 100, "each grain counted once");
        let s = c.steady(2.0, 0.0).unwrap();
        assert!((s.grain_rate - 50.0).abs() < 1e-9, "{}", s.grain_rate);
        assert!(s.grain_rate_error < 1e-9);
        assert!((s.mass_rate - 50.0 * mass).abs() < 1e-12);
        // A reinserted grain may be counted again.
        p.position[0].z = 1.0;
        c.forget(p.id[0]);
        c.observe(&p, 2.05);
        p.position[0].z = -1.0;
        c.observe(&p, 2.05);
        assert_eq!(c.total(), 101);
    }

    /// Beverloo with the thesis default: D = 8R = 0.04 m, d = 0.01 m, ρ_b = 0.6 × 8000 kg/m³, g = 10.
    /// Hand computation: 0.58 × 4800 × sqrt(10) × 0.025^{2.5} = 0.8700 kg/s.
    #[test]
    fn beverloo_by_hand() {
        let w = beverloo(4800.0, 10.0, 0.04, 0.01, BEVERLOO_C, BEVERLOO_K);
        assert!((w - 0.8700).abs() < 1e-3, "{w}");
        assert_eq!(beverloo(4800.0, 10.0, 0.01, 0.01, BEVERLOO_C, BEVERLOO_K), 0.0);
    }
}
