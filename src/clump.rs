//! Rigid clumps of spheres (thesis chapter 7, Fig. 31b-d): the mass properties of a template.
//!
//! A template lists its member spheres (centre in the template's own frame, radius). The clump is
//! one rigid body: its mass, centre of mass and inertia tensor come from the members, and its body
//! frame is the principal-axes frame (the eigenvectors of the inertia tensor, nalgebra's symmetric
//! eigen-decomposition), so that the inertia is diagonal as thesis 4.1.1 assumes.
//!
//! **Overlapping members** are counted once: the body is the union of the spheres, of uniform
//! density. Without overlaps the sums of the members' closed forms are exact (a solid sphere:
//! m = ρ 4/3 π R³, I = 2/5 m R² about its centre, moved to the centre of mass by the parallel-axis
//! theorem). With overlaps the union is integrated numerically on a regular grid of cell
//! `R_min / GRID_PER_RADIUS` over its bounding box, midpoint rule (the volume error is 1.8e-4
//! relative for the overlapping dimer of the tests).
//!
//! **Dynamics** ([`Clumps`]): each clump is one body of [`crate::Particles`] (centre of mass, mass,
//! principal moments, orientation quaternion), integrated like any grain by the Gear-5 rotation
//! scheme of thesis eq. 4.8-4.12. Its members are contact spheres held in [`Clumps::spheres`]: before
//! every force evaluation they are placed from their body's pose, `x_k = X + R(q) d_k`, with the
//! rigid-body velocity `v_k = V + ω × (x_k − X)` and the body's `ω`; the neighbour list, the contact
//! law and the wall tests then run on the members exactly as on spheres, except that two members
//! of one body are never a candidate pair. The members' forces and torques are summed into their
//! body, `F = Σ f_k`, `T = Σ [(x_k − X) × f_k + t_k]`, in member order (deterministic). The mass
//! in a member's contacts (the `m*` of the LIGGGHTS damping) is its body's mass, as LIGGGHTS'
//! `fix multisphere` does.

use crate::{Error, Particles, Quat, Vec3};
use nalgebra::{Matrix3, Rotation3, SymmetricEigen, UnitQuaternion};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Grid cells per smallest member radius for the union integration of overlapping members.
pub const GRID_PER_RADIUS: f64 = 60.0;

/// A clump template: member spheres in the template's frame.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ClumpTemplate {
    /// Member centres in the template frame (m).
    pub centres: Vec<Vec3>,
    /// Member radii (m).
    pub radii: Vec<f64>,
}

/// The mass properties of a clump of density `density`.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidBody {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the template frame (m).
    pub centre_of_mass: Vec3,
    /// Principal moments of inertia about the centre of mass (kg m²), ascending.
    pub principal_moments: Vec3,
    /// Rotation from the body (principal-axes) frame to the template frame: column k is principal
    /// axis k; right-handed.
    pub axes: UnitQuaternion<f64>,
    /// Member centres in the body frame, relative to the centre of mass (m).
    pub members: Vec<Vec3>,
    /// Member radii (m).
    pub radii: Vec<f64>,
    /// Whether some members overlap (the union was integrated numerically).
    pub overlapping: bool,
}

impl RigidBody {
    /// Radius of the smallest sphere about the centre of mass that holds every member (m).
    pub fn bounding_radius(&self) -> f64 {
        self.members.iter().zip(&self.radii).map(|(c, r)| c.norm() + r).fold(0.0, f64::max)
    }

    /// This body scaled by `s` in size at the same density: lengths × s, mass × s³, moments × s⁵
    /// (the size dispersion of thesis 4.3 applied to a whole clump).
    pub fn scaled(&self, s: f64) -> Self {
        Self {
            mass: self.mass * s.powi(3),
            centre_of_mass: self.centre_of_mass * s,
            principal_moments: self.principal_moments * s.powi(5),
            axes: self.axes,
            members: self.members.iter().map(|m| m * s).collect(),
            radii: self.radii.iter().map(|r| r * s).collect(),
            overlapping: self.overlapping,
        }
    }
}

impl ClumpTemplate {
    /// A template from centres (m) and radii (m); checks the input.
    pub fn new(centres: Vec<Vec3>, radii: Vec<f64>) -> Result<Self, Error> {
        if centres.is_empty() || centres.len() != radii.len() {
            return Err(Error::invalid(
                "clump.members",
                format!("{} centres, {} radii", centres.len(), radii.len()),
                "at least one member, one radius per centre",
            ));
        }
        for (k, r) in radii.iter().enumerate() {
            if !(r.is_finite() && *r > 0.0) {
                return Err(Error::invalid(&format!("clump.radii[{k}]"), r, "a finite radius > 0 m"));
            }
        }
        if centres.iter().any(|c| !c.iter().all(|x| x.is_finite())) {
            return Err(Error::invalid("clump.centres", "a non-finite coordinate", "finite centres (m)"));
        }
        Ok(Self { centres, radii })
    }

    /// Two equal spheres of radius `r` (m) with centres `distance` (m) apart along x (thesis Fig.
    /// 31b: touching, distance = 2r; Fig. 31c: separated, distance > 2r, joined rigidly).
    pub fn dimer(r: f64, distance: f64) -> Result<Self, Error> {
        Self::new(vec![Vec3::new(-0.5 * distance, 0.0, 0.0), Vec3::new(0.5 * distance, 0.0, 0.0)], vec![r, r])
    }

    /// Three equal aligned spheres of radius `r` (m), neighbours `distance` (m) apart (Fig. 31d).
    pub fn trimer(r: f64, distance: f64) -> Result<Self, Error> {
        Self::new(vec![Vec3::new(-distance, 0.0, 0.0), Vec3::zeros(), Vec3::new(distance, 0.0, 0.0)], vec![r, r, r])
    }

    /// Whether two members overlap (centre distance below the sum of the radii).
    pub fn has_overlaps(&self) -> bool {
        let n = self.radii.len();
        (0..n).any(|i| (i + 1..n).any(|j| (self.centres[i] - self.centres[j]).norm() < self.radii[i] + self.radii[j]))
    }

    /// Mass, centre of mass and inertia tensor (about the template origin) of the members: exact
    /// sums without overlaps, the union integrated on a grid with them.
    fn moments(&self, density: f64) -> (f64, Vec3, Matrix3<f64>) {
        let pi = std::f64::consts::PI;
        // Second moments Σ m (r rᵀ) and Σ m r about the origin, then I = tr(S) 1 − S.
        let (mut m, mut first, mut second) = (0.0, Vec3::zeros(), Matrix3::zeros());
        if !self.has_overlaps() {
            for (c, &r) in self.centres.iter().zip(&self.radii) {
                let mk = density * 4.0 / 3.0 * pi * r.powi(3);
                m += mk;
                first += c * mk;
                // A solid sphere's own second moment: m r²/5 per axis (its I = 2/5 m r²).
                second += c * c.transpose() * mk + Matrix3::identity() * (mk * r * r / 5.0);
            }
        } else {
            let r_min = self.radii.iter().cloned().fold(f64::INFINITY, f64::min);
            let h = r_min / GRID_PER_RADIUS;
            let lo = self
                .centres
                .iter()
                .zip(&self.radii)
                .fold(Vec3::repeat(f64::INFINITY), |a, (c, r)| a.inf(&(c - Vec3::repeat(*r))));
            let hi = self
                .centres
                .iter()
                .zip(&self.radii)
                .fold(Vec3::repeat(f64::NEG_INFINITY), |a, (c, r)| a.sup(&(c + Vec3::repeat(*r))));
            let n = ((hi - lo) / h).map(|x| x.ceil() as usize);
            let dm = density * h * h * h;
            for k in 0..n.z {
                for j in 0..n.y {
                    for i in 0..n.x {
                        let p = lo + Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * h;
                        let inside = self.centres.iter().zip(&self.radii).any(|(c, r)| (p - c).norm_squared() < r * r);
                        if inside {
                            m += dm;
                            first += p * dm;
                            second += p * p.transpose() * dm;
                        }
                    }
                }
            }
        }
        let com = first / m;
        // Move the second moment to the centre of mass, then to the inertia tensor.
        let s = second - com * com.transpose() * m;
        let inertia = Matrix3::identity() * s.trace() - s;
        (m, com, inertia)
    }

    /// The rigid body of this template at density `density` (kg/m³).
    pub fn rigid_body(&self, density: f64) -> Result<RigidBody, Error> {
        if !(density.is_finite() && density > 0.0) {
            return Err(Error::invalid("density", density, "a finite value > 0 kg/m³"));
        }
        let (mass, com, inertia) = self.moments(density);
        let eig = SymmetricEigen::new(inertia);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let mut axes = Matrix3::from_columns(&[
            eig.eigenvectors.column(order[0]).into_owned(),
            eig.eigenvectors.column(order[1]).into_owned(),
            eig.eigenvectors.column(order[2]).into_owned(),
        ]);
        if axes.determinant() < 0.0 {
            axes.set_column(2, &(-axes.column(2)));
        }
        let rotation = Rotation3::from_matrix_unchecked(axes);
        let moments = Vec3::new(eig.eigenvalues[order[0]], eig.eigenvalues[order[1]], eig.eigenvalues[order[2]]);
        let members = self.centres.iter().map(|c| rotation.inverse_transform_vector(&(c - com))).collect();
        Ok(RigidBody {
            mass,
            centre_of_mass: com,
            principal_moments: moments,
            axes: UnitQuaternion::from_rotation_matrix(&rotation),
            members,
            radii: self.radii.clone(),
            overlapping: self.has_overlaps(),
        })
    }
}

/// The member spheres of every clump of a world: the contact layer between clump bodies and the
/// sphere contact machinery. Members of body `b` are `start[b]..start[b + 1]`, in template order.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Clumps {
    /// First member of each body, and one past the last (length bodies + 1).
    pub start: Vec<u32>,
    /// Member centre relative to its body's centre of mass, body frame (m).
    pub offset: Vec<Vec3>,
    /// Stable id of each member's body (the body's grain id).
    pub body_id: Vec<u32>,
    /// The members as contact spheres: position (m), velocity (m/s), angular velocity (rad/s),
    /// radius (m), mass (kg, the body's), a stable member id; force (N) and torque (N m) scratch.
    pub spheres: Particles,
}

impl Clumps {
    /// No members yet.
    pub fn new() -> Self {
        Self { start: vec![0], ..Default::default() }
    }

    /// Number of bodies.
    pub fn bodies(&self) -> usize {
        self.start.len() - 1
    }

    /// Append the members of the next body (its grain id `body_id`, mass `mass` kg): body-frame
    /// offsets from its centre of mass (m) and radii (m). Call in body order, once per body.
    pub fn push(&mut self, body_id: u32, mass: f64, offsets: &[Vec3], radii: &[f64]) {
        for (d, &r) in offsets.iter().zip(radii) {
            let k = self.spheres.push_body(
                Vec3::zeros(),
                Vec3::zeros(),
                Vec3::zeros(),
                r,
                mass,
                Vec3::zeros(),
                Quat::identity(),
            );
            debug_assert_eq!(k, self.offset.len());
            self.offset.push(*d);
            self.body_id.push(body_id);
        }
        self.start.push(self.offset.len() as u32);
    }

    /// Add the clump `body` as a new grain of `p` (created with orientation tracking) and its
    /// members: centre of mass at `centre` (m), velocity (m/s), angular velocity `omega` (rad/s,
    /// world frame), and `template_to_world`, the rotation of the template frame into the world
    /// (the body frame is the template's principal axes). The grain's radius is the bounding
    /// radius (m), which the fill and the reinsertion use. Returns the grain index.
    #[allow(clippy::too_many_arguments)]
    pub fn add(
        &mut self,
        p: &mut Particles,
        body: &RigidBody,
        centre: Vec3,
        velocity: Vec3,
        omega: Vec3,
        template_to_world: UnitQuaternion<f64>,
    ) -> usize {
        let q = template_to_world * body.axes;
        let g = p.push_body(
            centre,
            velocity,
            omega,
            body.bounding_radius(),
            body.mass,
            body.principal_moments,
            *q.quaternion(),
        );
        self.push(p.id[g], body.mass, &body.members, &body.radii);
        g
    }

    /// Body index of member `k`.
    pub fn body_of(&self, k: usize) -> usize {
        self.start.partition_point(|&s| s as usize <= k) - 1
    }

    /// Place every member from its body's pose and give it the rigid-body velocity.
    pub fn update(&mut self, bodies: &Particles) {
        let q = &bodies.orientation.as_ref().expect("clumps track orientation").q;
        let Particles { position, velocity, omega, mass, .. } = &mut self.spheres;
        let (start, offset) = (&self.start, &self.offset);
        position
            .par_iter_mut()
            .zip(velocity.par_iter_mut())
            .zip(omega.par_iter_mut())
            .zip(mass.par_iter_mut())
            .enumerate()
            .with_min_len(1024)
            .for_each(|(k, (((x, v), w), m))| {
                let b = start.partition_point(|&s| s as usize <= k) - 1;
                let arm = UnitQuaternion::new_unchecked(q[b]).transform_vector(&offset[k]);
                *x = bodies.position[b] + arm;
                *v = bodies.velocity[b] + bodies.omega[b].cross(&arm);
                *w = bodies.omega[b];
                *m = bodies.mass[b];
            });
    }

    /// Sum the members' forces (N) and torques (N m) into their bodies' `force` and `torque`, in
    /// member order. Uses the member positions of the last [`Clumps::update`].
    pub fn reduce(&self, bodies: &mut Particles) {
        let s = &self.spheres;
        let start = &self.start;
        let Particles { position, force, torque, .. } = bodies;
        force
            .par_iter_mut()
            .zip(torque.par_iter_mut())
            .zip(position.par_iter())
            .enumerate()
            .with_min_len(512)
            .for_each(|(b, ((f, t), x))| {
                let (mut fs, mut ts) = (Vec3::zeros(), Vec3::zeros());
                for k in start[b] as usize..start[b + 1] as usize {
                    fs += s.force[k];
                    ts += (s.position[k] - x).cross(&s.force[k]) + s.torque[k];
                }
                *f = fs;
                *t = ts;
            });
    }

    /// The member flags of the bodies flagged in `remove_bodies`, and the new `start` once they are
    /// gone (the caller removes the member spheres through the neighbour list, keeping history).
    pub fn removal(&self, remove_bodies: &[bool]) -> (Vec<bool>, Vec<u32>) {
        let mut flags = vec![false; self.offset.len()];
        let mut start = vec![0u32];
        for (b, &gone) in remove_bodies.iter().enumerate() {
            let members = self.start[b] as usize..self.start[b + 1] as usize;
            if gone {
                flags[members].iter_mut().for_each(|f| *f = true);
            } else {
                start.push(start.last().expect("non-empty") + members.len() as u32);
            }
        }
        (flags, start)
    }

    /// Apply a removal computed by [`Clumps::removal`] to the offsets and body ids (the spheres are
    /// removed by the neighbour list).
    pub fn finish_removal(&mut self, flags: &[bool], start: Vec<u32>) {
        let mut k = 0;
        self.offset.retain(|_| {
            k += 1;
            !flags[k - 1]
        });
        let mut k = 0;
        self.body_id.retain(|_| {
            k += 1;
            !flags[k - 1]
        });
        self.start = start;
    }

    /// Members of body `b` (indices into [`Clumps::spheres`]).
    pub fn members_of(&self, b: usize) -> std::ops::Range<usize> {
        self.start[b] as usize..self.start[b + 1] as usize
    }
}

/// A rotation drawn uniformly over SO(3) (Shoemake, *Graphics Gems III*, 1992: a unit quaternion
/// from three uniform numbers).
pub fn random_orientation<G: rand::Rng>(rng: &mut G) -> UnitQuaternion<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.r#gen(), rng.r#gen(), rng.r#gen());
    let tau = 2.0 * std::f64::consts::PI;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::new_normalize(Quat::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 5e-3;
    const RHO: f64 = 8000.0;

    fn sphere_mass(r: f64) -> f64 {
        RHO * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
    }

    /// Dimer of two touching equal spheres (Fig. 31b): m = 2 m₁; about the axis 2 · 2/5 m₁ R²;
    /// across it 2 (2/5 m₁ R² + m₁ R²) = 14/5 m₁ R² (parallel axes at distance R). Exact sums, so
    /// to rounding (1e-12).
    #[test]
    fn touching_dimer_has_its_closed_form_inertia() {
        let b = ClumpTemplate::dimer(R, 2.0 * R).unwrap().rigid_body(RHO).unwrap();
        let m1 = sphere_mass(R);
        assert!(!b.overlapping);
        assert!((b.mass - 2.0 * m1).abs() < 1e-12 * b.mass);
        assert!(b.centre_of_mass.norm() < 1e-15);
        let expect = [0.8 * m1 * R * R, 2.8 * m1 * R * R, 2.8 * m1 * R * R];
        for k in 0..3 {
            assert!((b.principal_moments[k] - expect[k]).abs() < 1e-12 * expect[2], "{k}: {:?}", b.principal_moments);
        }
        // The smallest moment's axis is the dimer axis: members at ±R along body x.
        for (m, s) in b.members.iter().zip([-1.0, 1.0]) {
            assert!((m.x.abs() - R).abs() < 1e-12 * R && m.yz().norm() < 1e-12 * R, "{m:?} {s}");
        }
    }

    /// Three aligned touching spheres (Fig. 31d): m = 3 m₁; about the axis 3 · 2/5 m₁ R²; across it
    /// 3 · 2/5 m₁ R² + 2 m₁ (2R)² = 46/5 m₁ R².
    #[test]
    fn aligned_trimer_has_its_closed_form_inertia() {
        let b = ClumpTemplate::trimer(R, 2.0 * R).unwrap().rigid_body(RHO).unwrap();
        let m1 = sphere_mass(R);
        let expect = [1.2 * m1 * R * R, 9.2 * m1 * R * R, 9.2 * m1 * R * R];
        for k in 0..3 {
            assert!((b.principal_moments[k] - expect[k]).abs() < 1e-12 * expect[2], "{:?}", b.principal_moments);
        }
    }

    /// A template given off-centre and rotated comes back with the same moments, its centre of mass
    /// found, and members that the axes map back onto the template (body → template).
    #[test]
    fn principal_frame_is_found_for_a_rotated_shifted_template() {
        let rot = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1);
        let shift = Vec3::new(0.01, -0.02, 0.005);
        let base = ClumpTemplate::new(
            vec![Vec3::new(-R, 0.0, 0.0), Vec3::new(R, 0.0, 0.0), Vec3::new(0.0, 2.0 * R, 0.0)],
            vec![R, R, 0.8 * R],
        )
        .unwrap();
        let moved =
            ClumpTemplate::new(base.centres.iter().map(|c| rot * c + shift).collect(), base.radii.clone()).unwrap();
        let (a, b) = (base.rigid_body(RHO).unwrap(), moved.rigid_body(RHO).unwrap());
        assert!((a.principal_moments - b.principal_moments).norm() < 1e-12 * a.principal_moments.norm());
        assert!((b.centre_of_mass - (rot * a.centre_of_mass + shift)).norm() < 1e-12);
        for (m, c) in b.members.iter().zip(&moved.centres) {
            assert!((b.axes * m + b.centre_of_mass - c).norm() < 1e-12, "{m:?} {c:?}");
        }
    }

    /// Overlapping dimer (centres R apart): the union's volume is two spheres less the lens,
    /// V = 2 · 4/3 π R³ − π (4R + d)(2R − d)²/12; the grid integration within 1e-3 relative (60 cells
    /// per radius: the boundary cells' error averages out to ~1e-4), and its moments exceed none of
    /// the two-spheres sum.
    #[test]
    fn overlapping_dimer_counts_the_lens_once() {
        let d = R;
        let b = ClumpTemplate::dimer(R, d).unwrap().rigid_body(RHO).unwrap();
        assert!(b.overlapping);
        let pi = std::f64::consts::PI;
        let v = 2.0 * 4.0 / 3.0 * pi * R.powi(3) - pi * (4.0 * R + d) * (2.0 * R - d).powi(2) / 12.0;
        println!("union mass {:.6e} vs {:.6e} ({:.1e} relative)", b.mass, RHO * v, b.mass / (RHO * v) - 1.0);
        assert!((b.mass - RHO * v).abs() < 1e-3 * RHO * v, "{} vs {}", b.mass, RHO * v);
        assert!(b.centre_of_mass.norm() < 1e-3 * R);
        // The plain sum counts the lens twice: every moment of the union is below it.
        let m1 = sphere_mass(R);
        let sum = [0.8 * m1 * R * R, 2.0 * (0.4 * m1 * R * R + m1 * 0.25 * d * d)];
        assert!(
            b.principal_moments[0] < sum[0] && b.principal_moments[2] < sum[1],
            "{:?} {sum:?}",
            b.principal_moments
        );
    }

    #[test]
    fn bad_templates_are_errors() {
        assert!(ClumpTemplate::new(vec![], vec![]).is_err());
        assert!(ClumpTemplate::new(vec![Vec3::zeros()], vec![-1.0]).is_err());
        assert!(ClumpTemplate::new(vec![Vec3::zeros()], vec![1.0, 2.0]).is_err());
        assert!(ClumpTemplate::dimer(R, 2.0 * R).unwrap().rigid_body(f64::NAN).is_err());
    }
}
