//! Static walls: plane, disc, cone frustum, the orifice edge (a virtual grain), vertical cylinder.
//!
//! Each wall primitive answers two queries: [`WallShape::contact`] (overlap and normal of a
//! sphere touching it) and [`WallShape::gap`] (a lower bound on the surface-to-wall distance, for
//! the wall candidate lists), through the pure sphere-wall functions of
//! [`crate::contact::geometry::wall`], which the pair sweep, the walls' force pass and the tests
//! share. Coordinates follow the thesis (Fig. 11): the cone vertex is the
//! origin, the z axis is the hopper axis, gravity points along −z.
//!
//! Grain-wall contacts use the grain-grain laws with `R_eff = R` and `m_eff = m` (thesis 4.2.3),
//! except at the orifice edge, which is a virtual grain of radius `R_G` (thesis Fig. 10b), so
//! `R_eff = R R_G / (R + R_G)` there.

use crate::Vec3;
pub use crate::contact::geometry::wall::WallContact;
use crate::contact::geometry::wall::{Cone, Cylinder, Disc, Edge, Plane};
use serde::{Deserialize, Serialize};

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
    Plane(Plane),
    /// [`WallShape::Disc`].
    Disc(Disc),
    /// [`WallShape::Cone`].
    Cone(Cone),
    /// [`WallShape::OrificeEdge`].
    OrificeEdge(Edge),
    /// [`WallShape::Cylinder`].
    Cylinder(Cylinder),
}

impl PreparedShape {
    /// The walls prepared, in order; `None` for a disabled wall (it acts on no grain).
    pub fn of(walls: &[Wall]) -> impl Iterator<Item = Option<PreparedShape>> + '_ {
        walls.iter().map(|w| w.enabled.then(|| PreparedShape::new(&w.shape)))
    }

    /// Prepare `shape`.
    pub fn new(shape: &WallShape) -> Self {
        match *shape {
            WallShape::Plane { point, normal } => PreparedShape::Plane(Plane { point, normal }),
            WallShape::Disc { z, radius } => PreparedShape::Disc(Disc { z, radius }),
            WallShape::Cone { theta, orifice_radius, top_radius } => {
                let (sin, cos) = theta.sin_cos();
                PreparedShape::Cone(Cone { sin, cos, t_min: orifice_radius / cos, t_max: top_radius / cos })
            }
            WallShape::OrificeEdge { theta, orifice_radius, edge_radius } => {
                let (sin, cos) = theta.sin_cos();
                PreparedShape::OrificeEdge(Edge {
                    sin,
                    cos,
                    t_rim: orifice_radius / cos,
                    rc: orifice_radius + edge_radius * sin,
                    zc: orifice_radius * theta.tan() - edge_radius * cos,
                    radius: edge_radius,
                })
            }
            WallShape::Cylinder { radius, z_min, z_max } => PreparedShape::Cylinder(Cylinder { radius, z_min, z_max }),
        }
    }

    /// The contact of a sphere of `radius` (m) centred at `c` (m) with this wall, if they overlap.
    #[inline]
    pub fn contact(&self, c: &Vec3, radius: f64) -> Option<WallContact> {
        match self {
            PreparedShape::Plane(w) => w.contact(c, radius),
            PreparedShape::Disc(w) => w.contact(c, radius),
            PreparedShape::Cone(w) => w.contact(c, radius),
            PreparedShape::OrificeEdge(w) => w.contact(c, radius),
            PreparedShape::Cylinder(w) => w.contact(c, radius),
        }
    }

    /// The rate of change `ṅ` (1/s) of the contact normal [`Self::contact`] gives a grain centred at
    /// `c` (m) that moves at `v` (m/s), with `normal` that contact's normal: zero on a plane or a
    /// disc; on the cone and the cylinder the normal turns with the grain's azimuth; at the orifice
    /// edge it turns about the virtual grain's centre, which also follows the azimuth. Used by the
    /// spring of thesis Fig. 9 ([`crate::contact::SpringReference::ContactPoint`]).
    pub fn normal_rate(&self, c: &Vec3, v: &Vec3, normal: &Vec3) -> Vec3 {
        match self {
            PreparedShape::Plane(_) | PreparedShape::Disc(_) => Vec3::zeros(),
            PreparedShape::Cone(w) => w.normal_rate(c, v),
            PreparedShape::Cylinder(w) => w.normal_rate(c, v),
            PreparedShape::OrificeEdge(w) => w.normal_rate(c, v, normal),
        }
    }

    /// A lower bound on the distance from the surface of a sphere of `radius` (m) centred at `c`
    /// to this wall (m); negative when they overlap. Used to build the wall candidate lists.
    pub fn gap(&self, c: &Vec3, radius: f64) -> f64 {
        match self {
            PreparedShape::Plane(w) => w.gap(c, radius),
            PreparedShape::Disc(w) => w.gap(c, radius),
            PreparedShape::Cone(w) => w.gap(c, radius),
            PreparedShape::OrificeEdge(w) => w.gap(c, radius),
            PreparedShape::Cylinder(w) => w.gap(c, radius),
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
