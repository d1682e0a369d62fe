//! Tests of the neighbour list.

use super::*;
use crate::walls::WallShape;

/// A pair's spring is the displacement of its first grain relative to the second: when a
/// reordering swaps which grain comes first, the carried spring must change sign (found when
/// sorted runs discharged 15-25 % faster than unsorted ones: friction pointed the wrong way
/// for one step after each such rebuild).
#[test]
fn reordering_negates_the_spring_of_a_flipped_pair() {
    // Grain 0 rests on grain 1; grain 2, far away, puts the cell boundary (cells of 11 mm from
    // z = −6 mm) between them, so sorting puts grain 1 first.
    let mut p = Particles::new(false);
    p.push_sphere(Vec3::new(0.0, 0.0, 0.0099), Vec3::zeros(), Vec3::zeros(), 0.005, 8000.0).unwrap();
    p.push_sphere(Vec3::new(0.0, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), 0.005, 8000.0).unwrap();
    p.push_sphere(Vec3::new(0.1, 0.0, -0.006), Vec3::zeros(), Vec3::zeros(), 0.005, 8000.0).unwrap();
    let mut nl = NeighbourList::new(0.001);
    nl.rebuild(&p, &[]);
    assert_eq!(nl.pairs, vec![[0, 1]]);
    let spring = Vec3::new(1e-4, -2e-4, 0.0);
    nl.pair_history[0] = TangentialHistory::new(spring, true);
    nl.rebuild_sorted(&mut p, &[]);
    assert_eq!(p.id, vec![1, 2, 0], "sorted by z cell, then x cell");
    assert_eq!(nl.pairs, vec![[0, 2]], "the pair now starts with grain id 1");
    assert_eq!(nl.pair_history[0], TangentialHistory::new(-spring, true));
    // An unchanged order carries the spring as it is.
    nl.rebuild_sorted(&mut p, &[]);
    assert_eq!(nl.pair_history[0].spring, -spring);
}

/// Forgetting a grain resets every slot it is in, as `i` or as `j`, pair or wall, and no other;
/// the incidence lists it needs are built on demand after a rebuild emptied them.
/// A grain may move as far as its reach without the lists missing a contact. On a loose
/// random packing over a floor, with a tenth of the grains ten times faster (so that they get
/// reaches beyond half the skin), each such grain is pushed by its reach straight towards the
/// nearest grain not in its list while that grain is pushed towards it by its own reach, and
/// towards the floor: the pair must stay apart and the grain above the floor. Fails when the
/// reach is the whole margin instead of half of it, or twice the floor gap.
#[test]
fn a_grain_moved_within_its_reach_misses_no_contact() {
    let mut p = crate::testing::random_packing(512, 11.5e-3, 0.05, 3);
    for i in (0..p.len()).step_by(10) {
        p.velocity[i] *= 10.0;
    }
    let floor = Wall::new("floor", WallShape::Plane { point: Vec3::new(0.0, 0.0, -7.5e-3), normal: Vec3::z() });
    let walls = [floor];
    let skin = 1e-3;
    let mut nl = NeighbourList::new(skin);
    nl.rebuild(&p, &walls);
    let reach = nl.reach().to_vec();
    let listed: std::collections::HashSet<[u32; 2]> = nl.pairs.iter().copied().collect();
    let half = 0.25 * skin * skin;
    let far: Vec<usize> = (0..p.len()).filter(|&i| reach[i] > 1.5 * half).collect();
    assert!(far.len() > 10, "the test needs grains with a reach beyond half the skin: {}", far.len());
    assert!(reach.iter().all(|&r| r >= half), "no grain may have less than half the skin");
    let (mut pairs_tested, mut floor_tested) = (0, 0);
    for &i in &far {
        let nearest = (0..p.len())
            .filter(|&j| j != i && !listed.contains(&[i.min(j) as u32, i.max(j) as u32]))
            .min_by(|&a, &b| {
                let gap = |j: usize| (p.position[j] - p.position[i]).norm() - p.radius[i] - p.radius[j];
                gap(a).total_cmp(&gap(b))
            })
            .unwrap();
        let j = nearest;
        let u = (p.position[j] - p.position[i]).normalize();
        let xi = p.position[i] + u * reach[i].sqrt();
        let xj = p.position[j] - u * reach[j].sqrt();
        assert!((xj - xi).norm() >= p.radius[i] + p.radius[j], "grains {i} and {j} touch unlisted");
        pairs_tested += 1;
        if !nl.wall_pairs.contains(&[i as u32, 0]) {
            let z = p.position[i].z - reach[i].sqrt();
            assert!(z - p.radius[i] >= -7.5e-3, "grain {i} reaches the floor unlisted");
            floor_tested += 1;
        }
    }
    assert!(pairs_tested > 10 && floor_tested > 10);

    // A fast grain 2 mm above a floor, far from the only other grain: the floor bounds its
    // reach, to half the gap.
    let mut p = Particles::new(false);
    p.push_sphere(Vec3::new(0.0, 0.0, 7e-3), Vec3::new(0.0, 0.0, -3.0), Vec3::zeros(), 5e-3, 8000.0).unwrap();
    p.push_sphere(Vec3::new(0.03, 0.0, 7e-3), Vec3::zeros(), Vec3::zeros(), 5e-3, 8000.0).unwrap();
    let floor = Wall::new("floor", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() });
    let mut nl = NeighbourList::new(skin);
    nl.rebuild(&p, &[floor]);
    assert!(nl.wall_pairs.is_empty() && nl.pairs.is_empty());
    let reach = nl.reach()[0].sqrt();
    assert!(reach > 0.9e-3 && reach < 2e-3, "reach {reach:e} m for a floor gap of 2 mm");
}

#[test]
fn forgetting_a_grain_resets_its_slots_only() {
    // A row of four touching grains over a floor: pairs 0-1, 1-2, 2-3, each on the floor.
    let mut p = Particles::new(false);
    for k in 0..4 {
        p.push_sphere(Vec3::new(0.0099 * k as f64, 0.0, 0.005), Vec3::zeros(), Vec3::zeros(), 0.005, 8000.0).unwrap();
    }
    let floor = Wall::new("floor", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() });
    let walls = [floor];
    let mut nl = NeighbourList::new(0.001);
    nl.rebuild(&p, &walls);
    assert_eq!(nl.pairs, vec![[0, 1], [1, 2], [2, 3]]);
    assert_eq!(nl.wall_pairs.len(), 4);
    assert!(nl.incidence.is_empty(), "a rebuild leaves the incidence lists to be built on demand");
    let used = TangentialHistory::new(Vec3::new(1e-5, 0.0, 0.0), true);
    nl.pair_history.iter_mut().for_each(|h| *h = used);
    nl.wall_history.iter_mut().for_each(|h| *h = used);
    nl.forget_grain(2);
    assert_eq!(nl.pair_history, vec![used, TangentialHistory::NEW, TangentialHistory::NEW]);
    assert_eq!(nl.wall_history, vec![used, used, TangentialHistory::NEW, used]);
    assert!(nl.stale);
    nl.forget_grain(0);
    assert_eq!(nl.pair_history, vec![TangentialHistory::NEW; 3]);
    assert_eq!(nl.wall_history, vec![TangentialHistory::NEW, used, TangentialHistory::NEW, used]);
}
