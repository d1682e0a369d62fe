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

/// Move the grains `which` (indices) onto the top surface of the others, as `at` says. `gap` (m)
/// is the clearance left below each placed grain and to the walls; `gravity` (m/s²) their
/// starting acceleration. Returns how many were placed; a grain that finds no place after many
/// attempts is left where it is (the caller retries at the next reinsertion).
#[allow(clippy::too_many_arguments)]
pub fn reinsert<G: Rng>(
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
    let cell = 2.0 * r_max;
    let key = |x: f64, y: f64| ((x / cell).floor() as i64, (y / cell).floor() as i64);
    let moving: std::collections::HashSet<usize> = which.iter().copied().collect();
    let mut columns: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let mut surface = c.z_orifice;
    for i in 0..p.len() {
        if moving.contains(&i) || p.position[i].z < c.z_orifice {
            continue;
        }
        let x = p.position[i];
        columns.entry(key(x.x, x.y)).or_default().push(i);
        surface = surface.max(x.z);
    }
    // The height at which a grain of radius `rk` rests on the column at (x, y).
    let column_top = |columns: &HashMap<(i64, i64), Vec<usize>>, p: &Particles, x: f64, y: f64, rk: f64| {
        let (kx, ky) = key(x, y);
        let mut z = c.z_orifice + rk + gap;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &o in columns.get(&(kx + dx, ky + dy)).map(|v| v.as_slice()).unwrap_or(&[]) {
                    let q = p.position[o];
                    let reach = rk + p.radius[o];
                    let d2 = (q.x - x).powi(2) + (q.y - y).powi(2);
                    if d2 < reach * reach {
                        z = z.max(q.z + (reach * reach - d2).sqrt() + gap);
                    }
                }
            }
        }
        z
    };
    let mut placed = Vec::with_capacity(which.len());
    for &k in which {
        let rk = p.radius[k];
        let disc = c.radius_at(surface.max(c.z_orifice + 2.0 * r_max)) - rk - gap;
        if disc <= 0.0 {
            continue;
        }
        for _ in 0..2000 {
            let (x, y) = (rng.gen_range(-disc..disc), rng.gen_range(-disc..disc));
            if x * x + y * y > disc * disc {
                continue;
            }
            let mut z = column_top(&columns, p, x, y, rk);
            match at {
                ReinsertAt::ColumnTop => {}
                ReinsertAt::SurfaceArea => {
                    // Slope of the column tops by central differences over one largest diameter
                    // each side (the roughness of a layer of touching grains averages out).
                    let h = 2.0 * r_max;
                    let gx =
                        (column_top(&columns, p, x + h, y, rk) - column_top(&columns, p, x - h, y, rk)) / (2.0 * h);
                    let gy =
                        (column_top(&columns, p, x, y + h, rk) - column_top(&columns, p, x, y - h, rk)) / (2.0 * h);
                    let factor = (1.0 + gx * gx + gy * gy).sqrt().min(MAX_AREA_FACTOR);
                    if rng.gen_range(0.0..MAX_AREA_FACTOR) >= factor {
                        continue;
                    }
                }
                ReinsertAt::Drop => z = z.max(surface + 2.0 * r_max),
            }
            let pos = Vec3::new(x, y, z);
            if c.clearance(&pos) < rk + gap {
                continue;
            }
            reset(p, k, pos, gravity);
            columns.entry(key(x, y)).or_default().push(k);
            if at != ReinsertAt::Drop {
                surface = surface.max(z);
            }
            placed.push(k);
            break;
        }
    }
    placed
}

/// Put grain `k` at rest at `pos` (m), falling with `gravity` (m/s²).
fn reset(p: &mut Particles, k: usize, pos: Vec3, gravity: Vec3) {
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
