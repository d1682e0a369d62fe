//! Reinsertion of fallen grains on the top surface of the packing, for a steady discharge with a
//! constant grain count (thesis 4.4: every 0.1 s, grains below the orifice "are reinserted at
//! randomly chosen positions at the top surface of the material").
//!
//! The thesis does not say how the positions are drawn; [`ReinsertAt`] gives three readings. In
//! each, a reinserted grain gets a random horizontal position inside the container's cross-section
//! at the height of the packing's highest grain, and a height at or above the column beneath it:
//! resting on the column means the highest `z_o + sqrt((R + R_o)² − d²) + gap` over the grains `o`
//! within horizontal distance `d < R + R_o`. So it overlaps no grain, by construction, and no wall
//! (checked). It starts at rest, with the acceleration of gravity.

use super::Container;
use crate::{Particles, Quat, Vec3};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Where a reinserted grain goes: readings of thesis 4.4's "randomly chosen positions at the top
/// surface".
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReinsertAt {
    /// At rest on the column beneath a point drawn uniformly over the cross-section (uniform per
    /// unit of horizontal area). The default.
    #[default]
    ColumnTop,
    /// At rest on the column, the point drawn uniformly over the free surface's own area: a
    /// point of the cross-section is kept with probability `sqrt(1 + |∇h|²) / 2`, `h` the height of
    /// the column tops and `∇h` its central differences over one largest grain diameter each side
    /// (slopes steeper than 60° count as 60°), so sloping parts of the surface get more grains than
    /// flat ones.
    SurfaceArea,
    /// Dropped: at rest 2 R_max above the packing's highest grain (or on the column, if higher),
    /// over a point drawn uniformly over the cross-section; it falls onto the surface and rolls
    /// where the surface leads it.
    Drop,
}

/// Largest area factor `sqrt(1 + tan² 60°)` counted by [`ReinsertAt::SurfaceArea`].
const MAX_AREA_FACTOR: f64 = 2.0;

/// The grains of the packing a reinsertion rests the fallen ones on: centre (m) and radius (m)
/// of each grain at or above the orifice that does not move, or of those of them at or above a
/// height (a distributed run's top layers: [`place`]'s `complete_above`).
pub type Tops = Vec<(Vec3, f64)>;

/// Where [`place`] put the fallen grains: each one's position (m), or none when it found no place
/// after many attempts (the caller retries it at the next reinsertion).
pub type Places = Vec<Option<Vec3>>;

/// The grains `range` of `p` at or above the height `above` (m), as [`place`] reads them.
pub fn tops(p: &Particles, range: std::ops::Range<usize>, above: f64) -> Tops {
    range.filter(|&i| p.position[i].z >= above).map(|i| (p.position[i], p.radius[i])).collect()
}

/// Move the grains `which` (indices) onto the top surface of the others, as `at` says. `gap` (m)
/// is the clearance left below each placed grain and to the walls; `gravity` (m/s²) their
/// starting acceleration. Returns how many were placed; a grain that finds no place after many
/// attempts is left where it is (the caller retries at the next reinsertion).
#[allow(clippy::too_many_arguments)]
pub fn reinsert<G: Rng + Clone>(
    p: &mut Particles,
    which: &[usize],
    c: &Container,
    gap: f64,
    gravity: Vec3,
    at: ReinsertAt,
    rng: &mut G,
) -> Vec<usize> {
    if which.is_empty() {
        return Vec::new();
    }
    let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
    let moving: std::collections::HashSet<usize> = which.iter().copied().collect();
    let tops: Tops = (0..p.len())
        .filter(|&i| !moving.contains(&i) && p.position[i].z >= c.z_orifice)
        .map(|i| (p.position[i], p.radius[i]))
        .collect();
    let radii: Vec<f64> = which.iter().map(|&k| p.radius[k]).collect();
    let places = place(&tops, &radii, r_max, f64::NEG_INFINITY, c, gap, at, rng).expect("complete tops are certain");
    let mut placed = Vec::with_capacity(which.len());
    for (&k, pos) in which.iter().zip(places) {
        if let Some(pos) = pos {
            reset(p, k, pos, gravity);
            placed.push(k);
        }
    }
    placed
}

/// Positions on the top surface of the packing `tops` for fallen grains of radii `radii` (m), in
/// their order, as `at` says, `r_max` (m) the largest radius of all grains (fallen ones
/// included), `gap` (m) the clearance left below each grain and to the walls. The draws come from
/// `rng`, which is left as it was when the answer is none.
///
/// `tops` need only hold the grains at or above `complete_above` (m; −∞: all of them): a grain
/// `o` below it lifts a column no higher than `z_o + R + R_o + gap`, so every column height
/// found at or above `complete_above + R + 2 R_max + gap` (one radius of margin) is the height
/// over all grains, bit for bit (a maximum, whatever set holds it). When a height falls below
/// that, the answer is none: the caller gathers more of the packing and asks again. So a
/// distributed run places the grains as the single process does from the top layers alone.
#[allow(clippy::too_many_arguments)]
pub fn place<G: Rng + Clone>(
    tops: &[(Vec3, f64)],
    radii: &[f64],
    r_max: f64,
    complete_above: f64,
    c: &Container,
    gap: f64,
    at: ReinsertAt,
    rng: &mut G,
) -> Option<Places> {
    let mut draws = rng.clone();
    let cell = 2.0 * r_max;
    let key = |x: f64, y: f64| ((x / cell).floor() as i64, (y / cell).floor() as i64);
    let mut columns: HashMap<(i64, i64), Vec<(Vec3, f64)>> = HashMap::new();
    let mut surface = c.z_orifice;
    for &(x, r) in tops {
        columns.entry(key(x.x, x.y)).or_default().push((x, r));
        surface = surface.max(x.z);
    }
    // The height at which a grain of radius `rk` rests on the column at (x, y).
    let column_top = |columns: &HashMap<(i64, i64), Vec<(Vec3, f64)>>, x: f64, y: f64, rk: f64| {
        let (kx, ky) = key(x, y);
        let mut z = c.z_orifice + rk + gap;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &(q, ro) in columns.get(&(kx + dx, ky + dy)).map(|v| v.as_slice()).unwrap_or(&[]) {
                    let reach = rk + ro;
                    let d2 = (q.x - x).powi(2) + (q.y - y).powi(2);
                    if d2 < reach * reach {
                        z = z.max(q.z + (reach * reach - d2).sqrt() + gap);
                    }
                }
            }
        }
        z
    };
    let mut places = Vec::with_capacity(radii.len());
    for &rk in radii {
        let certain = |z: f64| z >= complete_above + rk + 2.0 * r_max + gap;
        let disc = c.radius_at(surface.max(c.z_orifice + 2.0 * r_max)) - rk - gap;
        let mut found = None;
        if disc > 0.0 {
            for _ in 0..2000 {
                let (x, y) = (draws.gen_range(-disc..disc), draws.gen_range(-disc..disc));
                if x * x + y * y > disc * disc {
                    continue;
                }
                let mut z = column_top(&columns, x, y, rk);
                match at {
                    ReinsertAt::ColumnTop => {}
                    ReinsertAt::SurfaceArea => {
                        // Slope of the column tops by central differences over one largest
                        // diameter each side (the roughness of a layer of touching grains
                        // averages out).
                        let h = 2.0 * r_max;
                        let sides = [(x + h, y), (x - h, y), (x, y + h), (x, y - h)]
                            .map(|(a, b)| column_top(&columns, a, b, rk));
                        if !sides.into_iter().all(certain) || !certain(z) {
                            return None;
                        }
                        let gx = (sides[0] - sides[1]) / (2.0 * h);
                        let gy = (sides[2] - sides[3]) / (2.0 * h);
                        let factor = (1.0 + gx * gx + gy * gy).sqrt().min(MAX_AREA_FACTOR);
                        if draws.gen_range(0.0..MAX_AREA_FACTOR) >= factor {
                            continue;
                        }
                    }
                    ReinsertAt::Drop => z = z.max(surface + 2.0 * r_max),
                }
                if !certain(z) {
                    return None;
                }
                let pos = Vec3::new(x, y, z);
                if c.clearance(&pos) < rk + gap {
                    continue;
                }
                columns.entry(key(x, y)).or_default().push((pos, rk));
                if at != ReinsertAt::Drop {
                    surface = surface.max(z);
                }
                found = Some(pos);
                break;
            }
        }
        places.push(found);
    }
    *rng = draws;
    Some(places)
}

/// Put grain `k` at rest at `pos` (m), falling with `gravity` (m/s²).
pub(crate) fn reset(p: &mut Particles, k: usize, pos: Vec3, gravity: Vec3) {
    p.position[k] = pos;
    p.velocity[k] = Vec3::zeros();
    p.acceleration[k] = gravity;
    p.jerk[k] = Vec3::zeros();
    p.snap[k] = Vec3::zeros();
    p.omega[k] = Vec3::zeros();
    p.omega_d1[k] = Vec3::zeros();
    p.omega_d2[k] = Vec3::zeros();
    p.omega_d3[k] = Vec3::zeros();
    if let Some(o) = &mut p.orientation {
        let zero = Quat::new(0.0, 0.0, 0.0, 0.0);
        (o.q1[k], o.q2[k], o.q3[k], o.q4[k]) = (zero, zero, zero, zero);
    }
}
