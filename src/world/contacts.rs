//! What the last force evaluation left for the outputs: the contacts with their points and
//! forces, the wall loads, the contact count, the slot histories; and the slot forces a world
//! gathered from the ranks of a distributed run is given back.

use super::*;

impl<L: ContactLaw> World<L> {
    /// Total force (N) that the grains exert on the wall with index `w`, summed over contacts at
    /// the last force evaluation.
    pub fn wall_force(&self, w: usize) -> Vec3 {
        self.neighbours
            .wall_pairs
            .iter()
            .zip(&self.wall_out)
            .filter(|(p, _)| p[1] as usize == w)
            .map(|(_, o)| -o.force)
            .sum()
    }

    /// The force of each wall slot at the last evaluation (N, on the grain), in slot order.
    pub(crate) fn wall_slot_forces(&self) -> Vec<Vec3> {
        self.wall_out.iter().map(|o| o.force).collect()
    }

    /// The force on the first grain of each pair slot at the last evaluation (N), when kept
    /// ([`World::keep_pair_forces`]; empty otherwise).
    pub(crate) fn pair_slot_forces(&self) -> Vec<Vec3> {
        self.pair_out.iter().map(|o| o.force).collect()
    }

    /// Set the slot forces of the last evaluation (N): a world gathered from the ranks of a
    /// distributed run, for its contact outputs ([`World::wall_contacts`], [`World::grain_contacts`]).
    pub(crate) fn set_slot_forces(&mut self, wall: &[Vec3], pair: &[Vec3]) {
        self.wall_out = wall.iter().map(|&force| SlotOut { force, ..SlotOut::default() }).collect();
        self.pair_out = pair.iter().map(|&force| PairOut { force }).collect();
    }

    /// Every grain-wall contact at the last force evaluation: grain id, wall index, contact point
    /// (m) and the force the grain exerts on the wall (N).
    pub fn wall_contacts(&self) -> Vec<ContactRecord> {
        let p = self.contact_spheres();
        self.neighbours
            .wall_pairs
            .iter()
            .zip(&self.wall_out)
            .filter(|(_, o)| o.force != Vec3::zeros())
            .filter_map(|(pair, o)| {
                let (i, w) = (pair[0] as usize, pair[1] as usize);
                let c = self.walls[w].shape.contact(&p.position[i], p.radius[i])?;
                Some(ContactRecord {
                    a: self.grain_id_of(i),
                    b: w as u32,
                    point: p.position[i] + c.normal * (p.radius[i] - 0.5 * c.overlap),
                    force: -o.force,
                })
            })
            .collect()
    }

    /// Every grain-grain contact at the last force evaluation: the two grain ids, the contact
    /// point (m) and the force on the first grain (N). Needs [`World::keep_pair_forces`] (otherwise
    /// the pair forces were added to the grains and not kept, and this is empty).
    pub fn grain_contacts(&self) -> Vec<ContactRecord> {
        let p = self.contact_spheres();
        self.neighbours
            .pairs
            .iter()
            .zip(&self.pair_out)
            .filter(|(_, o)| o.force != Vec3::zeros())
            .map(|(pair, o)| {
                let (i, j) = (pair[0] as usize, pair[1] as usize);
                let d = p.position[j] - p.position[i];
                let dist = d.norm();
                let overlap = p.radius[i] + p.radius[j] - dist;
                ContactRecord {
                    a: self.grain_id_of(i),
                    b: self.grain_id_of(j),
                    point: p.position[i] + d / dist * (p.radius[i] - 0.5 * overlap),
                    force: o.force,
                }
            })
            .collect()
    }

    /// Number of sphere pairs in contact at the last force evaluation (for clumps, member pairs:
    /// two clumps may touch at two places).
    pub fn contact_count(&self) -> usize {
        overlapping_pairs(self.contact_spheres(), &self.neighbours.pairs)
    }

    /// Every pair slot of the list: the two grain ids (of contact spheres: members for clumps,
    /// their indices' ids) and the slot's tangential history (a fresh one without history).
    pub fn pair_histories(&self) -> Vec<(u32, u32, TangentialHistory)> {
        let p = self.contact_spheres();
        let nl = &self.neighbours;
        nl.pairs
            .iter()
            .enumerate()
            .map(|(s, &[i, j])| {
                (p.id[i as usize], p.id[j as usize], nl.pair_history.get(s).copied().unwrap_or(TangentialHistory::NEW))
            })
            .collect()
    }
}

/// How many of the pairs `pairs` (indices into `p`) overlap: the grain-grain contacts among them.
pub(crate) fn overlapping_pairs(p: &Particles, pairs: &[[u32; 2]]) -> usize {
    pairs
        .iter()
        .filter(|pr| {
            let (i, j) = (pr[0] as usize, pr[1] as usize);
            let s = p.radius[i] + p.radius[j];
            (p.position[j] - p.position[i]).norm_squared() < s * s
        })
        .count()
}
