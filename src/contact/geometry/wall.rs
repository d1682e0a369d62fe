//! Sphere-wall contact geometry: a sphere of radius `radius` (m) centred at `c` (m) against a plane,
//! a disc, a cone frustum, the orifice edge (a ring of virtual grains, thesis Fig. 10b) and a
//! vertical cylinder. Each shape answers three pure queries: [`Plane::contact`] (overlap and
//! normal if they touch), `gap` (a lower bound on the surface-to-wall distance, for the wall
//! candidate lists) and `normal_rate` (how fast the contact normal turns, for the spring of thesis
//! Fig. 9). The shapes hold their trigonometry done once (`sin Θ`, `cos Θ`, the feet of the rims),
//! so a query takes no sine per contact; [`crate::walls::WallShape`] holds the angles and radii a
//! scene names and prepares them.
//!
//! Coordinates follow the thesis (Fig. 11): the cone vertex is the origin, the z axis is the
//! hopper axis. In a cross-section through the axis a point is `(r, z)`, `r` its distance from
//! the axis; the cone's wall line is `z = r tan Θ`, and a point's signed distance from it
//! (positive inside, towards the axis) is `s = −r sin Θ + z cos Θ`, its foot along it
//! `t = r cos Θ + z sin Θ`.

use crate::Vec3;

/// The geometry of one grain-wall contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallContact {
    /// Unit normal from the grain towards the wall.
    pub normal: Vec3,
    /// Overlap ξ > 0 (m).
    pub overlap: f64,
    /// Effective radius of the contact (m): `R` for a wall, `R R_G / (R + R_G)` at the orifice edge.
    pub r_eff: f64,
}

/// Horizontal unit vector from the z axis towards `p`, and the horizontal distance (m); on the
/// axis, the x direction and 0.
#[inline]
pub fn radial(p: &Vec3) -> (Vec3, f64) {
    let r = (p.x * p.x + p.y * p.y).sqrt();
    if r > 0.0 { (Vec3::new(p.x / r, p.y / r, 0.0), r) } else { (Vec3::new(1.0, 0.0, 0.0), 0.0) }
}

/// The rate of the radial unit vector of a point at `c` (m) moving at `v` (m/s):
/// `(v·e_φ / r) e_φ` (1/s); zero on the axis, where there is no azimuth.
#[inline]
fn radial_rate(c: &Vec3, v: &Vec3) -> Vec3 {
    let (er, r) = radial(c);
    let ephi = Vec3::new(-er.y, er.x, 0.0);
    if r > 0.0 { ephi * (v.dot(&ephi) / r) } else { Vec3::zeros() }
}

/// An infinite plane through `point` with unit `normal` towards the grains. A sphere touches it
/// while its centre is within one radius on either side (no far side beyond one radius: a grain
/// pushed through is not pulled back).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point of the plane (m).
    pub point: Vec3,
    /// Unit normal, towards the grains.
    pub normal: Vec3,
}

impl Plane {
    /// The contact of the sphere with the plane: overlap `R − s` with `s` the signed distance of the
    /// centre, normal `−n`.
    #[inline]
    pub fn contact(&self, c: &Vec3, radius: f64) -> Option<WallContact> {
        let s = (c - self.point).dot(&self.normal);
        (s < radius && s > -radius).then(|| WallContact { normal: -self.normal, overlap: radius - s, r_eff: radius })
    }

    /// `s − R` (m); infinite for a centre beyond the far side.
    #[inline]
    pub fn gap(&self, c: &Vec3, radius: f64) -> f64 {
        let s = (c - self.point).dot(&self.normal);
        if s < -radius { f64::INFINITY } else { s - radius }
    }
}

/// A horizontal disc at height `z` (m) of `radius` (m) about the axis, facing up: a plane for the
/// centres within its rim (the plate of a flat-bottomed orifice).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Height (m).
    pub z: f64,
    /// Radius (m).
    pub radius: f64,
}

impl Disc {
    /// The contact of the sphere with the disc: a plane's, for centres within the rim.
    #[inline]
    pub fn contact(&self, c: &Vec3, radius: f64) -> Option<WallContact> {
        let s = c.z - self.z;
        (s < radius && s > -radius && c.x * c.x + c.y * c.y < self.radius * self.radius).then(|| WallContact {
            normal: -Vec3::z(),
            overlap: radius - s,
            r_eff: radius,
        })
    }

    /// `s − R` above the disc; beyond the rim, the distance to the rim circle (m).
    #[inline]
    pub fn gap(&self, c: &Vec3, radius: f64) -> f64 {
        let s = c.z - self.z;
        if s < -radius {
            return f64::INFINITY;
        }
        let (_, r) = radial(c);
        if r < self.radius { s - radius } else { ((r - self.radius).powi(2) + s * s).sqrt() - radius }
    }
}

/// The cone frustum of half-opening `π/2 − Θ` about the axis, vertex at the origin, between the feet
/// `t_min = r_o / cos Θ` and `t_max = r_top / cos Θ` (m) along its wall line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    /// sin Θ.
    pub sin: f64,
    /// cos Θ.
    pub cos: f64,
    /// Foot of the orifice rim along the wall line (m).
    pub t_min: f64,
    /// Foot of the top rim along the wall line (m).
    pub t_max: f64,
}

impl Cone {
    /// The contact of the sphere with the frustum: overlap `R − s`, normal `sin Θ e_r − cos Θ e_z`,
    /// for a foot within the rims.
    #[inline]
    pub fn contact(&self, c: &Vec3, radius: f64) -> Option<WallContact> {
        let (er, r) = radial(c);
        let s = -r * self.sin + c.z * self.cos;
        let t = r * self.cos + c.z * self.sin;
        // No far side beyond one radius, as for a plane: a grain pushed through is not pulled back.
        if s >= radius || s <= -radius || t < self.t_min || t > self.t_max {
            return None;
        }
        Some(WallContact { normal: er * self.sin - Vec3::z() * self.cos, overlap: radius - s, r_eff: radius })
    }

    /// `s − R` beside the frustum (negative for a grain pushed through); beyond a rim, the distance
    /// to that rim in the cross-section (m).
    #[inline]
    pub fn gap(&self, c: &Vec3, radius: f64) -> f64 {
        let (_, r) = radial(c);
        let s = -r * self.sin + c.z * self.cos;
        let t = r * self.cos + c.z * self.sin;
        let t_clamped = t.clamp(self.t_min, self.t_max);
        if t == t_clamped { s - radius } else { (s * s + (t - t_clamped).powi(2)).sqrt() - radius }
    }

    /// The normal turns with the grain's azimuth: `sin Θ ė_r` (1/s).
    #[inline]
    pub fn normal_rate(&self, c: &Vec3, v: &Vec3) -> Vec3 {
        radial_rate(c, v) * self.sin
    }
}

/// The orifice edge: a ring of virtual grains of radius `radius` (m) whose centres lie at
/// `(rc, zc)` in every cross-section, just outside the rim (thesis Fig. 10b). It acts on grains
/// whose foot along the wall line lies below the rim, `t < t_rim`, so that cone and edge never push
/// the same grain twice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// sin Θ.
    pub sin: f64,
    /// cos Θ.
    pub cos: f64,
    /// Foot of the orifice rim along the wall line (m).
    pub t_rim: f64,
    /// Distance of the virtual grain's centre from the axis (m).
    pub rc: f64,
    /// Height of the virtual grain's centre (m).
    pub zc: f64,
    /// Radius of the virtual grain (m).
    pub radius: f64,
}

impl Edge {
    /// The contact of the sphere with the nearest virtual grain: a sphere-sphere contact in the
    /// cross-section, `R_eff = R R_G / (R + R_G)`.
    #[inline]
    pub fn contact(&self, c: &Vec3, radius: f64) -> Option<WallContact> {
        let (er, r) = radial(c);
        if r * self.cos + c.z * self.sin >= self.t_rim {
            return None;
        }
        let d = Vec3::new(self.rc - r, 0.0, self.zc - c.z);
        let dist = (d.x * d.x + d.z * d.z).sqrt();
        let overlap = radius + self.radius - dist;
        (overlap > 0.0 && dist > 0.0).then(|| WallContact {
            normal: (er * d.x + Vec3::z() * d.z) / dist,
            overlap,
            r_eff: radius * self.radius / (radius + self.radius),
        })
    }

    /// The distance between the surfaces of the sphere and the nearest virtual grain (m).
    #[inline]
    pub fn gap(&self, c: &Vec3, radius: f64) -> f64 {
        let (_, r) = radial(c);
        ((self.rc - r).powi(2) + (self.zc - c.z).powi(2)).sqrt() - self.radius - radius
    }

    /// The normal turns about the virtual grain's centre, which follows the azimuth:
    /// `(w − n (n·w)) / |d|` with `w = rc ė_r − v` (1/s).
    #[inline]
    pub fn normal_rate(&self, c: &Vec3, v: &Vec3, normal: &Vec3) -> Vec3 {
        let (_, r) = radial(c);
        let dist = ((self.rc - r).powi(2) + (self.zc - c.z).powi(2)).sqrt();
        let w = radial_rate(c, v) * self.rc - v;
        (w - normal * normal.dot(&w)) / dist
    }
}

/// A vertical cylinder of `radius` (m) about the axis between `z_min` and `z_max` (m), the grains
/// inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Radius (m).
    pub radius: f64,
    /// Lower end (m).
    pub z_min: f64,
    /// Upper end (m).
    pub z_max: f64,
}

impl Cylinder {
    /// The contact of the sphere with the cylinder: overlap `R − (r_c − r)`, normal `e_r`.
    #[inline]
    pub fn contact(&self, c: &Vec3, radius: f64) -> Option<WallContact> {
        let (er, r) = radial(c);
        let s = self.radius - r;
        (s < radius && s > -radius && c.z >= self.z_min && c.z <= self.z_max).then_some(WallContact {
            normal: er,
            overlap: radius - s,
            r_eff: radius,
        })
    }

    /// The distance to the cylinder's surface in the cross-section, beyond an end to its rim (m).
    #[inline]
    pub fn gap(&self, c: &Vec3, radius: f64) -> f64 {
        let (_, r) = radial(c);
        let dz = if c.z < self.z_min {
            self.z_min - c.z
        } else if c.z > self.z_max {
            c.z - self.z_max
        } else {
            0.0
        };
        ((self.radius - r).powi(2) + dz * dz).sqrt() - radius
    }

    /// The normal `e_r` turns with the grain's azimuth: `ė_r` (1/s).
    #[inline]
    pub fn normal_rate(&self, c: &Vec3, v: &Vec3) -> Vec3 {
        radial_rate(c, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    const R: f64 = 5e-3;

    /// The cone at Θ = 60°, r_o = 0.02 m, r_top = 0.2 m: a grain placed at foot `t` and signed
    /// distance `s` from the wall line (inverting `s = −r sin Θ + z cos Θ`, `t = r cos Θ + z sin Θ`)
    /// overlaps by exactly `R − s` with normal `sin Θ e_r − cos Θ e_z`, has `gap = s − R`, and beyond
    /// the top rim touches nothing while its gap is the distance to the rim. Rounding only: 1e-15 m.
    #[test]
    fn cone_overlap_normal_and_gap_are_the_cross_section_distances() {
        let theta = std::f64::consts::FRAC_PI_3;
        let (sin, cos) = theta.sin_cos();
        let cone = Cone { sin, cos, t_min: 0.02 / cos, t_max: 0.2 / cos };
        let az = 0.7f64;
        let at = |t: f64, s: f64| {
            let (r, z) = (t * cos - s * sin, t * sin + s * cos);
            Vec3::new(r * az.cos(), r * az.sin(), z)
        };
        let c = cone.contact(&at(0.1, 0.004), R).expect("touching");
        assert!((c.overlap - 1e-3).abs() < 1e-15 && c.r_eff == R, "{c:?}");
        let n = Vec3::new(sin * az.cos(), sin * az.sin(), -cos);
        assert!((c.normal - n).norm() < 1e-15, "{:?}", c.normal);
        assert!((cone.gap(&at(0.1, 0.012), R) - 0.007).abs() < 1e-15);
        let beyond = at(cone.t_max + 0.003, 0.004);
        assert!(cone.contact(&beyond, R).is_none());
        assert!((cone.gap(&beyond, R) - (0.003f64.hypot(0.004) - R)).abs() < 1e-15);
    }

    /// The orifice edge is a sphere-sphere contact with the virtual grain in the cross-section:
    /// a grain at distance `d` from the virtual centre overlaps by `R + R_G − d`, with
    /// `R_eff = R R_G / (R + R_G)` and the normal towards that centre.
    #[test]
    fn edge_is_a_virtual_grain() {
        let theta = std::f64::consts::FRAC_PI_3;
        let (sin, cos) = theta.sin_cos();
        let (r_o, rg) = (0.02, 2.5e-3);
        let edge =
            Edge { sin, cos, t_rim: r_o / cos, rc: r_o + rg * sin, zc: r_o * theta.tan() - rg * cos, radius: rg };
        // Straight below the virtual centre, inside the orifice: foot below the rim.
        let d = 7e-3;
        let c = Vec3::new(edge.rc, 0.0, edge.zc - d);
        let k = edge.contact(&c, R).expect("touching");
        assert!((k.overlap - (R + rg - d)).abs() < 1e-15 && (k.r_eff - R * rg / (R + rg)).abs() < 1e-18);
        assert!((k.normal - Vec3::z()).norm() < 1e-15, "{:?}", k.normal);
        assert!((edge.gap(&c, R) - (d - R - rg)).abs() < 1e-15);
    }

    /// The gaps are lower bounds on the distance from the sphere's surface to the wall, as the wall
    /// candidate lists need: against the nearest of 4·10^4 points sampled on the cone frustum and on
    /// the cylinder (a sampled minimum is never below the true one), for 2,000 random centres in and
    /// around each; 1e-12 m for rounding.
    #[test]
    fn gaps_never_exceed_the_distance_to_the_surface() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let theta = 1.0f64;
        let (sin, cos) = theta.sin_cos();
        let cone = Cone { sin, cos, t_min: 0.02 / cos, t_max: 0.1 / cos };
        let cyl = Cylinder { radius: 0.05, z_min: 0.0, z_max: 0.1 };
        let (nt, nphi) = (200, 200);
        let mut cone_points = Vec::new();
        let mut cyl_points = Vec::new();
        for i in 0..=nt {
            for j in 0..nphi {
                let phi = j as f64 / nphi as f64 * std::f64::consts::TAU;
                let t = cone.t_min + (cone.t_max - cone.t_min) * i as f64 / nt as f64;
                let (r, z) = (t * cos, t * sin);
                cone_points.push(Vec3::new(r * phi.cos(), r * phi.sin(), z));
                let z = cyl.z_min + (cyl.z_max - cyl.z_min) * i as f64 / nt as f64;
                cyl_points.push(Vec3::new(cyl.radius * phi.cos(), cyl.radius * phi.sin(), z));
            }
        }
        let nearest = |pts: &[Vec3], c: &Vec3| pts.iter().map(|p| (p - c).norm()).fold(f64::INFINITY, f64::min);
        for _ in 0..2_000 {
            let c = Vec3::new(rng.gen_range(-0.12..0.12), rng.gen_range(-0.12..0.12), rng.gen_range(-0.03..0.15));
            let g = cone.gap(&c, R);
            // A centre beyond the wall counts as overlapping (negative gap), so only the inside side
            // is bounded by the distance.
            let (_, r) = radial(&c);
            if -r * sin + c.z * cos > 0.0 {
                assert!(g <= nearest(&cone_points, &c) - R + 1e-12, "cone at {c:?}: {g}");
            }
            if r < cyl.radius {
                let g = cyl.gap(&c, R);
                assert!(g <= nearest(&cyl_points, &c) - R + 1e-12, "cylinder at {c:?}: {g}");
            }
        }
    }
}
