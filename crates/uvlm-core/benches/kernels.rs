//! Criterion benches of the aerodynamic core (filled in with the kernels).
use criterion::{criterion_group, criterion_main, Criterion};

fn placeholder(c: &mut Criterion) {
    c.bench_function("noop", |b| b.iter(|| std::hint::black_box(1.0f64).sqrt()));
}

criterion_group!(benches, placeholder);
criterion_main!(benches);
