//! Static walls: plane, disc, cone frustum, the orifice edge (a virtual grain), vertical cylinder.
//!
//! Each wall primitive answers two pure queries: [`WallShape::contact`] (overlap and normal of a
//! sphere touching it) and [`WallShape::gap`] (a lower bound on the surface-to-wall distance, for
//! the wall candidate lists). Coordinates follow the thesis (Fig. 11): the cone vertex is the
//! origin, the z axis is the hopper axis, gravity points along −z.
//!
//! Grain-wall contacts use the grain-grain laws with `R_eff = R` and `m_eff = m` (thesis 4.2.3),
//! except at the orifice edge, which is a virtual grain of radius `R_G` (thesis Fig. 10b), so
//! `R_eff = R R_G / (R + R_G)` there.

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// The geometry of one grain-wall contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallContact {
    /// Unit normal from the grain centre towards the wall.
    pub normal: Vec3,
    /// Overlap `ξ > 0` (m).
    pub overlap: f64,
    /// Effective radius of the contact (m).
    pub r_eff: f64,
}

/// A wall primitive.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallShape {
    /// A one-sided infinite plane through `point` (m) with unit `normal` pointing into the domain.
    Plane {
        /// A point of the plane (m).
        point: Vec3,
        /// Unit normal, towards the grains.
        normal: Vec3,
    },
    /// A horizontal disc at height `z` (m) about the z axis, facing up: a one-sided plane that acts
    /// only on grains whose centre lies within `radius` (m) of the axis. It closes the orifice of a
    /// flat-bottomed silo (Θ = 0), where an infinite plate would lie on the floor and push every
    /// grain twice.
    Disc {
        /// Height of the disc (m).
        z: f64,
        /// Radius (m).
        radius: f64,
    },
    /// The inner surface of a cone frustum with vertex at the origin and axis `+z`: the wall makes
    /// the angle `theta` (rad) with the horizontal, `r = z / tan Θ`, between the orifice radius and
    /// the top radius (m). At Θ = 0 it is the flat floor z = 0 of a silo, an annulus between the
    /// two radii (the limit of the formulas below, which hold there unchanged).
    Cone {
        /// Wall angle to the horizontal Θ (rad), in [0, π/2).
        theta: f64,
        /// Orifice radius D/2 (m).
        orifice_radius: f64,
        /// Radius of the top rim (m).
        top_radius: f64,
    },
    /// The orifice edge of a cone frustum (thesis 4.2.3, Fig. 10b): a virtual grain of radius
    /// `edge_radius` (m) whose centre lies in the plane of the z axis and the grain, capping the
    /// wall, which is `2 R_G` thick with its inner face on the cone surface. It acts only on grains
    /// whose foot on the cone line falls below the rim, where the cone surface stops acting, so a
    /// grain never feels both.
    OrificeEdge {
        /// Wall angle to the horizontal Θ (rad).
        theta: f64,
        /// Orifice radius D/2 (m), at the inner face of the wall.
        orifice_radius: f64,
        /// Radius of the virtual grain `R_G` (m); the thesis uses R/2.
        edge_radius: f64,
    },
    /// The inner surface of a vertical cylinder of `radius` (m) around the z axis, from `z_min` to
    /// `z_max` (m).
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Lower end (m).
        z_min: f64,
        /// Upper end (m).
        z_max: f64,
    },
}

/// A wall primitive that can be switched off (the plate closing the orifice).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Its shape.
    pub shape: WallShape,
    /// Whether it acts on grains; a removed plate is disabled.
    pub enabled: bool,
    /// A name for outputs ("cone", "edge", "plate", ...).
    pub name: String,
}

impl Wall {
    /// An enabled wall.
    pub fn new(name: &str, shape: WallShape) -> Self {
        Self { shape, enabled: true, name: name.to_string() }
    }
}

/// Horizontal unit vector from the z axis towards `p`, and the horizontal distance (m).
#[inline]
fn radial(p: &Vec3) -> (Vec3, f64) {
    let r = (p.x * p.x + p.y * p.y).sqrt();
    if r > 0.0 { (Vec3::new(p.x / r, p.y / r, 0.0), r) } else { (Vec3::new(1.0, 0.0, 0.0), 0.0) }
}

impl WallShape {
    /// The conical hopper of the thesis: a cone frustum of angle `theta` (rad) and orifice
    /// diameter `orifice_diameter` (m) up to `top_radius` (m), its orifice edge as a virtual grain of
    /// radius `edge_radius` (m), and the plate that closes the orifice: an infinite plane through
    /// the orifice for Θ > 0 (the cone rises above it, so only grains over the orifice reach it),
    /// the disc of the orifice for the flat floor Θ = 0.
    pub fn hopper(theta: f64, orifice_diameter: f64, top_radius: f64, edge_radius: f64) -> [Wall; 3] {
        let r_o = 0.5 * orifice_diameter;
        let z_o = r_o * theta.tan();
        let plate = if theta == 0.0 {
            WallShape::Disc { z: z_o, radius: r_o }
        } else {
            WallShape::Plane { point: Vec3::new(0.0, 0.0, z_o), normal: Vec3::new(0.0, 0.0, 1.0) }
        };
        [
            Wall::new("cone", WallShape::Cone { theta, orifice_radius: r_o, top_radius }),
            Wall::new("edge", WallShape::OrificeEdge { theta, orifice_radius: r_o, edge_radius }),
            Wall::new("plate", plate),
        ]
    }

    /// The contact of a sphere of `radius` (m) centred at `c` (m) with this wall, if they overlap
    /// (through [`PreparedShape`], the same bits).
    #[inline]
    pub fn contact(&self, c: &Vec3, radius: f64) -> Option<WallContact> {
        PreparedShape::new(self).contact(c, radius)
    }

    /// A lower bound on the distance from the surface of a sphere of `radius` (m) centred at `c`
    /// to this wall (m); negative when they overlap. Used to build the wall candidate lists
    /// (through [`PreparedShape`], the same bits).
    pub fn gap(&self, c: &Vec3, radius: f64) -> f64 {
        PreparedShape::new(self).gap(c, radius)
    }
}

/// A [`WallShape`] with the trigonometry of its angle done once (the cone and the orifice edge
/// otherwise take a sine, a cosine and a tangent per contact test): the force evaluation prepares
/// its walls once per step. Every quantity is the expression [`WallShape`] documents, evaluated the
/// same way, so a prepared shape gives the same bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PreparedShape {
    /// [`WallShape::Plane`].
    Plane {
        /// A point of the plane (m).
        point: Vec3,
        /// Unit normal, towards the grains.
        normal: Vec3,
    },
    /// [`WallShape::Disc`].
    Disc {
        /// Height (m).
        z: f64,
        /// Radius (m).
        radius: f64,
    },
    /// [`WallShape::Cone`]: `sin Θ`, `cos Θ` and the range of the foot along the wall line
    /// `[r_o / cos Θ, r_top / cos Θ]` (m).
    Cone {
        /// sin Θ.
        sin: f64,
        /// cos Θ.
        cos: f64,
        /// Foot of the orifice rim along the wall line (m).
        t_min: f64,
        /// Foot of the top rim along the wall line (m).
        t_max: f64,
    },
    /// [`WallShape::OrificeEdge`]: `sin Θ`, `cos Θ`, the foot of the rim `r_o / cos Θ` (m) and
    /// the centre of the virtual grain (radial `rc`, height `zc`, m).
    OrificeEdge {
        /// sin Θ.
        sin: f64,
        /// cos Θ.
        cos: f64,
        /// Foot of the orifice rim along the wall line (m).
        t_rim: f64,
        /// Distance of the virtual grain's centre from the axis (m).
        rc: f64,
        /// Height of the virtual grain's centre (m).
        zc: f64,
        /// Radius of the virtual grain (m).
        edge_radius: f64,
    },
    /// [`WallShape::Cylinder`].
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Lower end (m).
        z_min: f64,
        /// Upper end (m).
        z_max: f64,
    },
}

impl PreparedShape {
    /// The walls prepared, in order; `None` for a disabled wall (it acts on no grain).
    pub fn of(walls: &[Wall]) -> impl Iterator<Item = Option<PreparedShape>> + '_ {
        walls.iter().map(|w| w.enabled.then(|| PreparedShape::new(&w.shape)))
    }

    /// Prepare `shape`.
    pub fn new(shape: &WallShape) -> Self {
        match *shape {
            WallShape::Plane { point, normal } => PreparedShape::Plane { point, normal },
            WallShape::Disc { z, radius } => PreparedShape::Disc { z, radius },
            WallShape::Cone { theta, orifice_radius, top_radius } => {
                let (sin, cos) = theta.sin_cos();
                PreparedShape::Cone { sin, cos, t_min: orifice_radius / cos, t_max: top_radius / cos }
            }
            WallShape::OrificeEdge { theta, orifice_radius, edge_radius } => {
                let (sin, cos) = theta.sin_cos();
                PreparedShape::OrificeEdge {
                    sin,
                    cos,
                    t_rim: orifice_radius / cos,
                    rc: orifice_radius + edge_radius * sin,
                    zc: orifice_radius * theta.tan() - edge_radius * cos,
                    edge_radius,
                }
            }
            WallShape::Cylinder { radius, z_min, z_max } => PreparedShape::Cylinder { radius, z_min, z_max },
        }
    }

    /// The contact of a sphere of `radius` (m) centred at `c` (m) with this wall, if they overlap.
    #[inline]
    pub fn contact(&self, c: &Vec3, radius: f64) -> Option<WallContact> {
        match *self {
            PreparedShape::Plane { point, normal } => {
                let s = (c - point).dot(&normal);
                (s < radius && s > -radius).then(|| WallContact { normal: -normal, overlap: radius - s, r_eff: radius })
            }
            PreparedShape::Disc { z, radius: rd } => {
                let s = c.z - z;
                (s < radius && s > -radius && c.x * c.x + c.y * c.y < rd * rd).then(|| WallContact {
                    normal: -Vec3::z(),
                    overlap: radius - s,
                    r_eff: radius,
                })
            }
            PreparedShape::Cone { sin, cos, t_min, t_max } => {
                let (er, r) = radial(c);
                // Signed distance from the wall line (positive inside) and position of the foot along it.
                let s = -r * sin + c.z * cos;
                let t = r * cos + c.z * sin;
                // No far side beyond one radius, as for a plane: a grain pushed through is not pulled back.
                if s >= radius || s <= -radius || t < t_min || t > t_max {
                    return None;
                }
                Some(WallContact { normal: er * sin - Vec3::z() * cos, overlap: radius - s, r_eff: radius })
            }
            PreparedShape::OrificeEdge { sin, cos, t_rim, rc, zc, edge_radius } => {
                let (er, r) = radial(c);
                if r * cos + c.z * sin >= t_rim {
                    return None;
                }
                let d = Vec3::new(rc - r, 0.0, zc - c.z);
                let dist = (d.x * d.x + d.z * d.z).sqrt();
                let overlap = radius + edge_radius - dist;
                (overlap > 0.0 && dist > 0.0).then(|| WallContact {
                    normal: (er * d.x + Vec3::z() * d.z) / dist,
                    overlap,
                    r_eff: radius * edge_radius / (radius + edge_radius),
                })
            }
            PreparedShape::Cylinder { radius: rc, z_min, z_max } => {
                let (er, r) = radial(c);
                let s = rc - r;
                (s < radius && s > -radius && c.z >= z_min && c.z <= z_max).then_some(WallContact {
                    normal: er,
                    overlap: radius - s,
                    r_eff: radius,
                })
            }
        }
    }

    /// The rate of change `ṅ` (1/s) of the contact normal [`Self::contact`] gives a grain centred at
    /// `c` (m) that moves at `v` (m/s), with `normal` that contact's normal: zero on a plane or a
    /// disc; on the cone and the cylinder the normal turns with the grain's azimuth; at the orifice
    /// edge it turns about the virtual grain's centre, which also follows the azimuth. Used by the
    /// spring of thesis Fig. 9 ([`crate::contact::SpringReference::ContactPoint`]).
    pub fn normal_rate(&self, c: &Vec3, v: &Vec3, normal: &Vec3) -> Vec3 {
        let (er, r) = radial(c);
        // The rate of the radial unit vector, (v·e_φ / r) e_φ; zero on the axis (no azimuth there).
        let er_rate = || {
            let ephi = Vec3::new(-er.y, er.x, 0.0);
            if r > 0.0 { ephi * (v.dot(&ephi) / r) } else { Vec3::zeros() }
        };
        match *self {
            PreparedShape::Plane { .. } | PreparedShape::Disc { .. } => Vec3::zeros(),
            PreparedShape::Cone { sin, .. } => er_rate() * sin,
            PreparedShape::Cylinder { .. } => er_rate(),
            PreparedShape::OrificeEdge { rc, zc, .. } => {
                let dist = ((rc - r).powi(2) + (zc - c.z).powi(2)).sqrt();
                let w = er_rate() * rc - v;
                (w - normal * normal.dot(&w)) / dist
            }
        }
    }

    /// A lower bound on the distance from the surface of a sphere of `radius` (m) centred at `c`
    /// to this wall (m); negative when they overlap. Used to build the wall candidate lists.
    pub fn gap(&self, c: &Vec3, radius: f64) -> f64 {
        match *self {
            PreparedShape::Plane { point, normal } => {
                let s = (c - point).dot(&normal);
                if s < -radius { f64::INFINITY } else { s - radius }
            }
            PreparedShape::Disc { z, radius: rd } => {
                let s = c.z - z;
                if s < -radius {
                    return f64::INFINITY;
                }
                // Beyond the rim, the distance to the rim circle (the disc acts on centres within it).
                let (_, r) = radial(c);
                if r < rd { s - radius } else { ((r - rd).powi(2) + s * s).sqrt() - radius }
            }
            PreparedShape::Cone { sin, cos, t_min, t_max } => {
                let (_, r) = radial(c);
                let s = -r * sin + c.z * cos;
                let t = r * cos + c.z * sin;
                let t_clamped = t.clamp(t_min, t_max);
                if t == t_clamped {
                    // Beside the frustum: the signed distance (negative for a grain pushed through).
                    s - radius
                } else {
                    (s * s + (t - t_clamped).powi(2)).sqrt() - radius
                }
            }
            PreparedShape::OrificeEdge { rc, zc, edge_radius, .. } => {
                let (_, r) = radial(c);
                ((rc - r).powi(2) + (zc - c.z).powi(2)).sqrt() - edge_radius - radius
            }
            PreparedShape::Cylinder { radius: rc, z_min, z_max } => {
                let (_, r) = radial(c);
                let dz = if c.z < z_min {
                    z_min - c.z
                } else if c.z > z_max {
                    c.z - z_max
                } else {
                    0.0
                };
                ((rc - r).powi(2) + dz * dz).sqrt() - radius
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `normal_rate` is the time derivative of the contact normal: against a central finite
    /// difference of [`PreparedShape::contact`]'s normal over ±1e-7 s along an oblique velocity, on
    /// every curved wall of a hopper and a silo and at the edge (the difference's error is O(dt²),
    /// ~1e-9 of ṅ here, so 1e-6 relative leaves room for rounding).
    #[test]
    fn normal_rate_is_the_derivative_of_the_normal() {
        let r = 5e-3;
        let v = Vec3::new(0.3, -0.7, -0.4);
        let [cone, edge, _] = WallShape::hopper(std::f64::consts::FRAC_PI_3, 0.04, 0.2, 2.5e-3);
        let (sin, cos) = std::f64::consts::FRAC_PI_3.sin_cos();
        // A grain on the cone: foot at t = 0.08 m, 1 mm overlap, at azimuth 40°.
        let (t, s) = (0.08, r - 1e-3);
        let (rr, z) = (t * cos - s * sin, t * sin + s * cos);
        let az = 40f64.to_radians();
        let on_cone = Vec3::new(rr * az.cos(), rr * az.sin(), z);
        // A grain touching the edge from inside the orifice, just below the rim.
        let on_edge = Vec3::new(0.017 * az.cos(), 0.017 * az.sin(), 0.02 * std::f64::consts::FRAC_PI_3.tan() - 0.004);
        let cylinder = WallShape::Cylinder { radius: 0.05, z_min: 0.0, z_max: 1.0 };
        let on_cylinder = Vec3::new(0.046 * az.cos(), 0.046 * az.sin(), 0.3);
        for (shape, c) in [(cone.shape, on_cone), (edge.shape, on_edge), (cylinder, on_cylinder)] {
            let w = PreparedShape::new(&shape);
            let n = |x: &Vec3| w.contact(x, r).expect("in contact").normal;
            let h = 1e-7;
            let fd = (n(&(c + v * h)) - n(&(c - v * h))) / (2.0 * h);
            let rate = w.normal_rate(&c, &v, &n(&c));
            assert!(fd.norm() > 1.0, "{shape:?}: a turning normal ({})", fd.norm());
            assert!((rate - fd).norm() <= 1e-6 * fd.norm(), "{shape:?}: {rate:?} against {fd:?}");
        }
        let plane = PreparedShape::new(&WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() });
        assert_eq!(plane.normal_rate(&Vec3::new(0.1, 0.2, 1e-3), &v, &-Vec3::z()), Vec3::zeros());
    }

    /// The disc of a flat-bottomed silo's orifice pushes a grain resting on it up with the overlap
    /// of a plane, and ignores a grain of the same height beside the orifice, which the floor (the
    /// cone at Θ = 0) carries alone: no grain is pushed twice.
    #[test]
    fn flat_floor_and_disc_share_the_bottom() {
        let [floor, _edge, plate] = WallShape::hopper(0.0, 0.06, 0.1, 2.5e-3);
        assert!(matches!(plate.shape, WallShape::Disc { .. }));
        let r = 5e-3;
        let over = Vec3::new(0.01, 0.01, r - 1e-5);
        let beside = Vec3::new(0.05, 0.0, r - 1e-5);
        let c = plate.shape.contact(&over, r).expect("on the disc");
        assert!((c.overlap - 1e-5).abs() < 1e-15 && c.normal == -Vec3::z());
        assert!(floor.shape.contact(&over, r).is_none());
        assert!(plate.shape.contact(&beside, r).is_none());
        let c = floor.shape.contact(&beside, r).expect("on the floor");
        assert!((c.overlap - 1e-5).abs() < 1e-15 && (c.normal + Vec3::z()).norm() < 1e-15);
    }
}
