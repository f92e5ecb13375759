//! Hot paths of the geometry: the profile-difference grid the non-Hertz solver samples at
//! every time step, and the Hertz-input chain (trajectory, mattress filter) over one
//! revolution at 0.25 mm.

use criterion::{Criterion, criterion_group, criterion_main};
use railimpact::Scenario;
use railimpact::geometry::trajectory::trajectory;
use railimpact::geometry::{ContactGeometry, MattressBed};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let s = Scenario::default();
    let g = ContactGeometry::from_scenario(&s).expect("default geometry");
    let xs: Vec<f64> = (0..64).map(|i| (i as f64 - 31.5) * 0.5e-3).collect();
    let ys: Vec<f64> = (0..32).map(|i| (i as f64 - 15.5) * 0.5e-3).collect();
    let mut out = vec![0.0; xs.len() * ys.len()];
    let centre = g.flat_centre_arc_m();
    c.bench_function("sample_grid 64x32 (synthetic map)", |b| {
        b.iter(|| g.sample_grid(black_box(centre), &xs, &ys, &mut out))
    });
    let n = s.wheel_surface.line_samples(g.circumference_m());
    let line = g.running_line(n);
    c.bench_function("trajectory 11562 samples", |b| {
        b.iter(|| trajectory(black_box(&line), 0.46).expect("trajectory"))
    });
    let bed = MattressBed::from_hertz(4.95e-3, 9.41e10, 33e3).expect("bed");
    let z = trajectory(&line, 0.46).expect("trajectory");
    c.bench_function("mattress filter 11562 samples", |b| {
        b.iter(|| bed.filter(black_box(&z)).expect("filter"))
    });
    c.bench_function("ContactGeometry::from_scenario (default)", |b| {
        b.iter(|| ContactGeometry::from_scenario(black_box(&s)).expect("geometry"))
    });
}

criterion_group! {
    name = geometry;
    config = Criterion::default().sample_size(20).without_plots();
    targets = benches
}
criterion_main!(geometry);
