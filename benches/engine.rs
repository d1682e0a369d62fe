//! Criterion benchmarks of the engine's three hot pieces: the contact kernel, the neighbour build
//! and one full step, on a dense packing (`testing::packed_box`) that stands in for a settled
//! hopper. Run with `cargo bench --bench engine`; single-threaded unless RAYON_NUM_THREADS says
//! otherwise. Figures and their machine are in docs/performance.md.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sablier::contact::{ContactGeometry, ContactLaw, LiggghtsHertzHistory, TangentialHistory, ThesisContact};

use rand::{Rng, SeedableRng};
use sablier::integrate::Integrator;
use sablier::neighbour::{NeighbourList, build_pairs};
use sablier::testing::packed_box;
use sablier::{Vec3, World};
use std::hint::black_box;

/// 1024 contact geometries with overlaps of 0-30 µm in random directions, as in a packing.
fn geometries() -> Vec<ContactGeometry> {
    (0..1024)
        .map(|k| {
            let a = k as f64 * 0.618_033_988_75 * std::f64::consts::TAU;
            let b = (k as f64 * 0.414_213_562_37).fract() * std::f64::consts::PI;
            let normal = Vec3::new(b.sin() * a.cos(), b.sin() * a.sin(), b.cos());
            let t = normal.cross(&Vec3::new(0.3, 0.5, 0.8)).normalize();
            ContactGeometry::pair(
                normal,
                3e-5 * ((k % 97) as f64 + 1.0) / 97.0,
                0.01 * (((k % 13) as f64) - 6.0),
                t * (0.002 * ((k % 7) as f64)),
                2.5e-3,
                2.1e-3,
            )
        })
        .collect()
}

fn kernel<L: ContactLaw>(c: &mut Criterion, name: &str, law: L) {
    let geos = geometries();
    let mut hist = vec![TangentialHistory::NEW; geos.len()];
    let mut group = c.benchmark_group("contact_kernel");
    group.throughput(Throughput::Elements(geos.len() as u64));
    group.bench_function(name, |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for (g, h) in geos.iter().zip(hist.iter_mut()) {
                let f = law.force(black_box(g), h, 1e-6);
                sum += f.normal + f.tangential.x;
            }
            sum
        })
    });
    group.finish();
}

fn contact_kernel(c: &mut Criterion) {
    kernel(c, "thesis", ThesisContact::THESIS);
    kernel(c, "liggghts_hertz_history", LiggghtsHertzHistory::from_material(1.485e8, 0.1, 0.5, 0.6));
}

fn neighbour_build(c: &mut Criterion) {
    let mut group = c.benchmark_group("neighbour_build");
    for n in [2_000usize, 20_000] {
        let (p, _) = packed_box(n, 1);
        group.throughput(Throughput::Elements(n as u64));
        let mut bench = |id: BenchmarkId, p: &sablier::Particles| {
            group.bench_with_input(id, p, |b, p| b.iter(|| build_pairs(p, 1e-3).len()));
        };
        // The grains sorted by the search's cells, as every scene run keeps them: the search's
        // path for grains in cell order.
        let sorted = |mut p: sablier::Particles| {
            NeighbourList::new(1e-3).rebuild_sorted(&mut p, &[]);
            p
        };
        bench(BenchmarkId::from_parameter(n), &p);
        bench(BenchmarkId::new("sorted", n), &sorted(p.clone()));
        // The lattice's regular pattern of hits and misses is one a branch predictor learns; a
        // settled hopper's is not. Each grain moved by up to ±0.25 R (1.25 mm) along each axis
        // (about the spread of the neighbour distances of a random packing around the cut-off),
        // then sorted: the search as a scene run meets it.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut jittered = p.clone();
        for x in jittered.position.iter_mut() {
            *x += Vec3::from_fn(|_, _| 1.25e-3 * (2.0 * rng.r#gen::<f64>() - 1.0));
        }
        bench(BenchmarkId::new("jittered_sorted", n), &sorted(jittered));
    }
    group.finish();
}

fn one_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(20);
    for n in [2_000usize, 20_000] {
        let (p, walls) = packed_box(n, 1);
        for (name, integrator) in [("gear5", Integrator::default()), ("verlet", Integrator::VelocityVerlet)] {
            let mut world = World::new(
                p.clone(),
                walls.clone(),
                ThesisContact::THESIS,
                Vec3::zeros(), // no gravity: the packing stays as it is over the many steps criterion takes
                1e-6,
                integrator,
                1e-3,
            )
            .expect("valid world");
            world.sort_grains = true;
            world.step().expect("stable");
            group.throughput(Throughput::Elements(n as u64));
            group.bench_function(BenchmarkId::new(format!("thesis_{name}"), n), |b| {
                b.iter(|| world.step().expect("stable"))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, contact_kernel, neighbour_build, one_step);
criterion_main!(benches);
