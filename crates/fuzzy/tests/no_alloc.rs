//! `evaluate_into` does not allocate once the scratch exists (a global allocator that counts
//! the allocations of the test's own thread).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use stewart_fuzzy::{Defuzz, Fis, FuzzyInferenceSystem, paper};

struct Counting;

thread_local! {
    /// Allocations of the current thread only: the test harness's own threads may allocate
    /// while a test runs.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn evaluation_does_not_allocate() {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/");
    let g = paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap();
    let mut systems = vec![
        g.clone(),
        g.clone().with_defuzz(Defuzz::CentroidExact).unwrap(),
        g.with_defuzz(Defuzz::Mom { points: 301 }).unwrap(),
    ];
    for name in ["general_mamdani", "general_sugeno", "paper_alpha"] {
        systems.push(Fis::read_file(std::path::Path::new(&format!("{data}{name}.fis"))).unwrap());
    }
    for fis in &systems {
        let mut scratch = fis.new_scratch();
        let mut out = vec![0.0; fis.num_outputs()];
        let pts: Vec<Vec<f64>> = (0..400)
            .map(|k| {
                fis.inputs()
                    .iter()
                    .enumerate()
                    .map(|(i, v)| {
                        let t = ((k * (7 + 3 * i)) % 41) as f64 / 40.0;
                        v.range.0 - 0.1 + t * (v.range.1 - v.range.0 + 0.2)
                    })
                    .collect()
            })
            .collect();
        let before = ALLOCS.with(|c| c.get());
        for x in &pts {
            fis.evaluate_into(x, &mut out, &mut scratch).unwrap();
            fis.evaluate_general_into(x, &mut out, &mut scratch)
                .unwrap();
        }
        let after = ALLOCS.with(|c| c.get());
        assert_eq!(after, before, "{}: evaluate_into allocated", fis.name());
    }
}
