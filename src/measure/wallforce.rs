//! Normal forces of the grains on the wall: time series on small wall bins, ring statistics
//! (thesis 6.1-6.2, Fig. 21-28).
//!
//! A contact on the cone at point p exerts on the wall the force f; its normal part is
//! `F_n = f · n_out` with the outward normal `n_out = (cos φ sin Θ, sin φ sin Θ, −cos Θ)` at azimuth
//! φ. Positions along the wall are `ρ* = ρ − D/(2 cos Θ)`, the distance from the orifice edge,
//! with ρ = r cos Θ + z sin Θ the distance from the vertex along the wall. A silo's cylinder
//! continues the wall: there `n_out = (cos φ, sin φ, 0)` and ρ* is the arc length from the orifice
//! edge along the cone and up the cylinder ([`WallPath`]).
//!
//! - Time series (6.1): square bins of side `bin` (thesis 6 mm) on the wall, centred on the four
//!   azimuths φ = 0, π/2, π, 3π/2 (arc length within ±bin/2) and spanning [ρ*_j, ρ*_j + bin); the
//!   sum of F_n over the contacts in a bin at each snapshot (0 when none).
//! - Rings (6.2): all contacts with ρ* in [j bin, (j + 1) bin), every azimuth, every snapshot.

use super::wallpath::{Segment, WallPath};
use crate::Vec3;

/// The four azimuths of the thesis' time series (rad).
pub const AZIMUTHS: [f64; 4] = [0.0, std::f64::consts::FRAC_PI_2, std::f64::consts::PI, 1.5 * std::f64::consts::PI];

/// Accumulates wall forces over snapshots.
#[derive(Clone, Debug)]
pub struct WallForces {
    /// The wall.
    pub path: WallPath,
    /// ρ of the orifice edge, D/(2 cos Θ) (m).
    pub rho0: f64,
    /// Bin side (m).
    pub bin: f64,
    /// Number of bins along the wall.
    pub bins: usize,
    /// `series[azimuth][bin][snapshot]`: summed normal force (N).
    pub series: [Vec<Vec<f64>>; 4],
    /// `rings[bin]`: every contact's normal force (N).
    pub rings: Vec<Vec<f64>>,
}

impl WallForces {
    /// Bins of side `bin` (m) along `path` from the orifice up to ρ* = `rho_star_max` (m).
    pub fn new(path: WallPath, bin: f64, rho_star_max: f64) -> Self {
        let bins = (rho_star_max / bin).ceil() as usize;
        Self {
            path,
            rho0: path.rho0(),
            bin,
            bins,
            series: std::array::from_fn(|_| vec![Vec::new(); bins]),
            rings: vec![Vec::new(); bins],
        }
    }

    /// The normal force on the wall (N, positive pressing outward), the azimuth (rad, in [0, 2π)),
    /// ρ* (m) and the horizontal radius (m) of a contact on `segment` at `point` (m) with force on the
    /// wall `force` (N).
    pub fn normal_force(&self, point: &Vec3, force: &Vec3, segment: Segment) -> (f64, f64, f64, f64) {
        let phi = point.y.atan2(point.x).rem_euclid(2.0 * std::f64::consts::PI);
        let n = self.path.outward_normal(segment, phi);
        let (rho_star, r) = match segment {
            Segment::Cone => {
                let (sin, cos) = self.path.theta.sin_cos();
                let r = (point.x * point.x + point.y * point.y).sqrt();
                let rho_star = r * cos + point.z * sin - self.rho0;
                (rho_star, (rho_star + self.rho0) * cos)
            }
            Segment::Cylinder => {
                let rc = self.path.cylinder_radius.unwrap_or(f64::NAN);
                (self.path.at_height(point.z).1, rc)
            }
        };
        (force.dot(&n), phi, rho_star, r)
    }

    /// Add one snapshot of wall contacts: points (m), forces on the wall (N) and their segments.
    pub fn add(&mut self, points: &[Vec3], forces: &[Vec3], segments: &[Segment]) {
        for az in self.series.iter_mut() {
            for b in az.iter_mut() {
                b.push(0.0);
            }
        }
        for ((p, f), &seg) in points.iter().zip(forces).zip(segments) {
            let (fn_, phi, rho_star, r) = self.normal_force(p, f, seg);
            if rho_star < 0.0 {
                continue;
            }
            let j = (rho_star / self.bin) as usize;
            if j >= self.bins {
                continue;
            }
            self.rings[j].push(fn_);
            for (a, &az) in AZIMUTHS.iter().enumerate() {
                let mut d = (phi - az).abs();
                d = d.min(2.0 * std::f64::consts::PI - d);
                if d * r <= 0.5 * self.bin {
                    *self.series[a][j].last_mut().expect("pushed above") += fn_;
                }
            }
        }
    }

    /// ρ* (m) at the start of bin `j`.
    pub fn rho_star(&self, j: usize) -> f64 {
        j as f64 * self.bin
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A contact at azimuth π/2, 1 cm above the orifice edge along the wall, pressing with 2 N along
    /// the outward normal plus 0.5 N along the wall: F_n = 2 N, in bin 1 (6 mm bins) of the π/2
    /// series and of ring 1, and in no other series.
    #[test]
    fn bins_a_contact_by_hand() {
        let theta = 60f64.to_radians();
        let (sin, cos) = theta.sin_cos();
        let mut w = WallForces::new(WallPath::hopper(theta, 0.02), 0.006, 0.1);
        let rho = w.rho0 + 0.01;
        let point = Vec3::new(0.0, rho * cos, rho * sin);
        let normal = Vec3::new(0.0, sin, -cos);
        let along = Vec3::new(0.0, cos, sin);
        w.add(&[point], &[normal * 2.0 + along * 0.5], &[Segment::Cone]);
        let (fn_, phi, rs, _) = w.normal_force(&point, &(normal * 2.0), Segment::Cone);
        assert!(
            (fn_ - 2.0).abs() < 1e-12 && (phi - std::f64::consts::FRAC_PI_2).abs() < 1e-12 && (rs - 0.01).abs() < 1e-12
        );
        assert!((w.series[1][1][0] - 2.0).abs() < 1e-12);
        assert_eq!(w.series[0][1][0], 0.0);
        assert_eq!(w.rings[1].len(), 1);
        assert!(w.rings[0].is_empty());
    }

    /// A silo (Θ = 30°, D/2 = 0.03 m, R_c = 0.08 m): a contact on the cylinder 5 cm above the cone's
    /// top at azimuth π pressing 3 N outward is in the π series and the ring at ρ* = cone length +
    /// 0.05 m; the cylinder's outward normal is horizontal.
    #[test]
    fn bins_a_cylinder_contact_by_hand() {
        let theta = 30f64.to_radians();
        let path = WallPath::silo(theta, 0.03, 0.08);
        let mut w = WallForces::new(path, 0.006, 0.2);
        let z = 0.08 * theta.tan() + 0.05;
        let point = Vec3::new(-0.08, 0.0, z);
        w.add(&[point], &[Vec3::new(-3.0, 0.0, 0.7)], &[Segment::Cylinder]);
        let rho_star = 0.05 / theta.cos() + 0.05;
        let j = (rho_star / 0.006) as usize;
        assert_eq!(w.rings[j], vec![3.0]);
        assert!((w.series[2][j][0] - 3.0).abs() < 1e-12);
        assert_eq!(w.series[0][j][0], 0.0);
    }
}
