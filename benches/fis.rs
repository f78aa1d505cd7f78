//! Fuzzy inference benchmarks: the paper's Γ system with MATLAB's 101-point centroid and with
//! the exact centroid, the general path, and batch throughput over a grid of inputs.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use stewart::fuzzy::{Defuzz, Fis, FuzzyInferenceSystem, paper};

/// Inputs spread over (and a little beyond) the input square, so every rule cell is visited.
fn inputs(n: usize) -> Vec<[f64; 2]> {
    let mut v = Vec::with_capacity(n);
    let mut s = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..n {
        let mut r = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.4 - 1.2
        };
        v.push([r(), r()]);
    }
    v
}

fn gamma() -> Fis {
    paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).expect("paper system")
}

fn single(c: &mut Criterion, name: &str, fis: &Fis, general: bool) {
    let pts = inputs(1024);
    let mut scratch = fis.new_scratch();
    let mut out = [0.0];
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let x = &pts[k & 1023];
            k += 1;
            if general {
                fis.evaluate_general_into(black_box(x), &mut out, &mut scratch)
                    .expect("finite inputs");
            } else {
                fis.evaluate_into(black_box(x), &mut out, &mut scratch)
                    .expect("finite inputs");
            }
            black_box(out[0])
        })
    });
}

fn benches(c: &mut Criterion) {
    let g = gamma();
    let exact = g
        .clone()
        .with_defuzz(Defuzz::CentroidExact)
        .expect("trimf outputs");
    single(c, "fis/gamma_sampled101", &g, false);
    single(c, "fis/gamma_exact", &exact, false);
    single(c, "fis/gamma_general_path", &g, true);

    let pts = inputs(10_000);
    let mut group = c.benchmark_group("fis/batch");
    group.throughput(Throughput::Elements(pts.len() as u64));
    for (name, fis) in [("gamma_sampled101_10k", &g), ("gamma_exact_10k", &exact)] {
        let mut scratch = fis.new_scratch();
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut acc = 0.0;
                let mut out = [0.0];
                for x in &pts {
                    fis.evaluate_into(x, &mut out, &mut scratch)
                        .expect("finite inputs");
                    acc += out[0];
                }
                black_box(acc)
            })
        });
    }
    group.finish();
}

criterion_group!(fis_benches, benches);
criterion_main!(fis_benches);
