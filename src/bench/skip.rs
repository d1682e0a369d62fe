//! `sablier bench skip`: what each skipped piece of work saves (neighbour rebuilds, wall
//! contacts, contact history, kept pair forces, the AVX2 copies, the orientation update).

use super::*;

/// What skipping the orientation of spheres saves.
#[derive(Clone, Debug, PartialEq)]
pub struct SkipOrientation {
    /// Grain-steps per second without orientation (spheres, the default).
    pub without: f64,
    /// Grain-steps per second with quaternions integrated (as clumps or orientation output need).
    pub with: f64,
    /// Largest position difference between the two runs over the largest distance travelled.
    pub position_difference: f64,
    /// Largest angular-velocity difference over the largest angular velocity.
    pub spin_difference: f64,
}

/// The packed box of `grains` with and without orientation tracking, `steps` steps per round, 3
/// alternating rounds, on the current thread pool. With orientation, Gear-5 takes the predicted
/// angular velocity from the predicted quaternion (eq. 4.9) instead of its own Taylor series, so
/// the two agree to the integration error, not to the bit.
pub fn skip_orientation(grains: usize, steps: u64) -> Result<SkipOrientation, Error> {
    let plain = packed_world(grains)?;
    // The tracked world starts from the same grains with identity quaternions, initialised by its
    // own first step (a clone of the stepped world would carry uninitialised quaternion derivatives).
    let (mut p, walls) = packed_box(grains, 1);
    let n = p.len();
    let zero = sablier::Quat::new(0.0, 0.0, 0.0, 0.0);
    p.orientation = Some(sablier::particles::Orientation {
        q: vec![sablier::Quat::identity(); n],
        q1: vec![zero; n],
        q2: vec![zero; n],
        q3: vec![zero; n],
        q4: vec![zero; n],
    });
    let mut tracked =
        World::new(p, walls, ThesisContact::THESIS, Vec3::new(0.0, 0.0, -10.0), 1e-6, Integrator::default(), 1e-3)?;
    tracked.sort_grains = true;
    tracked.step()?;
    let mut worlds = [plain, tracked];
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in worlds.iter_mut().enumerate() {
            let start = Instant::now();
            w.run_steps(steps)?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    let [a, b] = &worlds;
    let index: std::collections::HashMap<u32, usize> =
        b.particles.id.iter().enumerate().map(|(k, &i)| (i, k)).collect();
    let (mut dx, mut dw, mut wmax) = (0.0f64, 0.0f64, 0.0f64);
    for (k, id) in a.particles.id.iter().enumerate() {
        let j = index[id];
        dx = dx.max((a.particles.position[k] - b.particles.position[j]).norm());
        dw = dw.max((a.particles.omega[k] - b.particles.omega[j]).norm());
        wmax = wmax.max(a.particles.omega[k].norm());
    }
    let travel = a.particles.velocity.iter().map(|v| v.norm()).fold(0.0, f64::max) * a.time;
    let work = 3.0 * steps as f64 * grains as f64;
    Ok(SkipOrientation {
        without: work / t[0],
        with: work / t[1],
        position_difference: dx / travel.max(1e-300),
        spin_difference: dw / wmax.max(1e-300),
    })
}

/// Rebuilding the neighbour list only when the skin is used up against rebuilding it at every
/// step ([`skip_rebuild`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SkipRebuild {
    /// Grain-steps per second rebuilding every step.
    pub every_step: f64,
    /// Grain-steps per second rebuilding when a grain has moved half the skin.
    pub when_needed: f64,
    /// Rebuilds in the second variant over its steps.
    pub rebuilds: u64,
    /// Steps run per variant.
    pub steps: u64,
    /// Whether the final positions and velocities are bitwise equal.
    pub identical: bool,
}

/// The packed box of `grains` (unsorted, so the grain order is the same in both) run `steps` steps
/// per round, 3 alternating rounds, rebuilding the neighbour list at every step and only when
/// needed. Candidates that do not touch add zero force, so the results are the same bits.
pub fn skip_rebuild(grains: usize, steps: u64) -> Result<SkipRebuild, Error> {
    let mut base = packed_world(grains)?;
    base.sort_grains = false;
    base.neighbours.stale = true;
    base.step()?;
    let mut worlds = [base.clone(), base];
    let builds0 = worlds[1].neighbours.builds;
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in worlds.iter_mut().enumerate() {
            let start = Instant::now();
            rayon::scope(|_| -> Result<(), Error> {
                for _ in 0..steps {
                    if k == 0 {
                        w.neighbours.stale = true;
                    }
                    w.step()?;
                }
                Ok(())
            })?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    let bits = |w: &World<ThesisContact>| -> Vec<u64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    };
    let work = 3.0 * steps as f64 * grains as f64;
    Ok(SkipRebuild {
        every_step: work / t[0],
        when_needed: work / t[1],
        rebuilds: worlds[1].neighbours.builds - builds0,
        steps: 3 * steps,
        identical: bits(&worlds[0]) == bits(&worlds[1]),
    })
}

/// A saving measured by [`skip_pair`]: two worlds from one state, one doing the work a scene may
/// skip and one skipping it.
#[derive(Clone, Debug, PartialEq)]
pub struct Skip {
    /// Grain-steps per second doing the work.
    pub doing: f64,
    /// Grain-steps per second skipping it.
    pub skipping: f64,
    /// Steps run per variant.
    pub steps: u64,
    /// Whether the final positions, velocities and angular velocities are equal (`==`, which
    /// takes −0 for +0: adding a zero force can only turn one into the other).
    pub identical: bool,
}

/// Run `doing` and `skipping` (two copies of one state) `steps` steps per round, 3 alternating
/// rounds, on the current thread pool; their throughput and whether they end equal.
pub fn skip_pair<L: sablier::contact::ContactLaw>(
    mut doing: World<L>,
    mut skipping: World<L>,
    steps: u64,
) -> Result<Skip, Error> {
    let grains = doing.particles.len();
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in [&mut doing, &mut skipping].into_iter().enumerate() {
            let start = Instant::now();
            w.run_steps(steps)?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    let state = |w: &World<L>| -> Vec<f64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).chain(&p.omega).flat_map(|v| [v.x, v.y, v.z]).collect()
    };
    let work = 3.0 * steps as f64 * grains as f64;
    Ok(Skip {
        doing: work / t[0],
        skipping: work / t[1],
        steps: 3 * steps,
        identical: state(&doing) == state(&skipping),
    })
}

/// Grains far from every wall test no wall: the wall candidate list (gap below the skin) against
/// testing every grain against every wall, on the packed box of `grains` (six plane walls).
pub fn skip_walls(grains: usize, steps: u64) -> Result<Skip, Error> {
    let skipping = packed_world(grains)?;
    let mut doing = skipping.clone();
    doing.neighbours.all_wall_candidates = true;
    doing.neighbours.stale = true;
    skip_pair(doing, skipping, steps)
}

/// Frictionless contacts carry no history: Hertz without friction on the packed box of `grains`,
/// its history arrays empty (the default for a law without history) against kept and carried
/// through every rebuild as a law with friction would. The packed box is loosened (grains at 1
/// m/s) so that the neighbour list is rebuilt often, which is where a history costs.
pub fn skip_history(grains: usize, steps: u64) -> Result<(Skip, f64), Error> {
    let (mut p, walls) = packed_box(grains, 1);
    for v in &mut p.velocity {
        *v *= 10.0;
    }
    let law = sablier::contact::HertzFrictionless { e: sablier::contact::HertzCoefficient(1e8) };
    let mut skipping = World::new(p, walls, law, Vec3::zeros(), 1e-6, Integrator::VelocityVerlet, 1e-4)?;
    skipping.sort_grains = true;
    skipping.step()?;
    let mut doing = skipping.clone();
    doing.neighbours.keep_history = true;
    doing.neighbours.stale = true;
    doing.step()?;
    skipping.neighbours.stale = true;
    skipping.step()?;
    let bytes = (doing.heap_bytes() as f64 - skipping.heap_bytes() as f64) / grains as f64;
    Ok((skip_pair(doing, skipping, steps)?, bytes))
}

/// Observers not asked for cost nothing: the per-contact forces kept at every step for a
/// grain-contact output (`output.grain_contacts`) against not kept, on one thread.
pub fn skip_pair_forces(grains: usize, steps: u64) -> Result<Skip, Error> {
    let skipping = packed_world(grains)?;
    let mut doing = skipping.clone();
    doing.keep_pair_forces = true;
    pool(1)?.install(|| skip_pair(doing, skipping, steps))
}

/// The AVX2 copies of the contact sweeps (same bits) against the SSE2 baseline, on the packed box
/// of `grains`: `doing` is the baseline, `skipping` the AVX2 copy. `None` without AVX2.
pub fn skip_avx2(grains: usize, steps: u64) -> Result<Option<Skip>, Error> {
    sablier::world::set_avx2(true);
    if !sablier::world::uses_avx2() {
        return Ok(None);
    }
    let mut worlds = [packed_world(grains)?, packed_world(grains)?];
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in worlds.iter_mut().enumerate() {
            sablier::world::set_avx2(k == 1);
            let start = Instant::now();
            w.run_steps(steps)?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    sablier::world::set_avx2(true);
    let bits = |w: &World<ThesisContact>| -> Vec<u64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    };
    let work = 3.0 * steps as f64 * grains as f64;
    Ok(Some(Skip {
        doing: work / t[0],
        skipping: work / t[1],
        steps: 3 * steps,
        identical: bits(&worlds[0]) == bits(&worlds[1]),
    }))
}

#[cfg(test)]
mod tests {
    /// Spheres integrate no quaternions unless asked (`Particles::new(false)`): that skip must not change
    /// the results. The same packed box with and without orientation, 300 steps: with orientation,
    /// Gear-5 predicts ω from the quaternion (eq. 4.9) instead of its own series, so the two paths
    /// agree to their truncation error and rounding (measured 3e-13 of the travel, 5e-12 of the spin);
    /// 1e-9 would be far below any physical effect and far above that.
    #[test]
    fn skipping_orientation_of_spheres_changes_nothing() {
        let s = super::skip_orientation(500, 100).unwrap();
        println!("position difference {:.2e}, spin difference {:.2e}", s.position_difference, s.spin_difference);
        assert!(s.position_difference < 1e-9 && s.spin_difference < 1e-9, "{s:?}");
    }
}
