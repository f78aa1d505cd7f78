//! The closed-loop step functions do not allocate: `PlantSide::observe`,
//! `ControllerSide::compute` (sliding mode + fuzzy αΓ scheduler) and `PlantSide::advance`
//! (RK4 over the plant's derivative), also on the realistic plant (encoders, actuators,
//! friction, delay, a payload, failing end stops and a safety supervisor) and with spring
//! end stops. A global allocator that counts the allocations of the
//! test's own thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use stewart_experiment::experiment::Experiment;
use stewart_sim::sim::{ControllerSide, PlantSide};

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
fn closed_loop_steps_do_not_allocate() {
    let exp = Experiment::paper();
    let sta = stewart_config::config::RunConfig::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/super-twisting.toml"),
    )
    .unwrap();
    let configs_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let realistic = Experiment::load(&configs_dir.join("realistic-experiment.toml")).unwrap();
    let springs = {
        let mut table = exp.runs[0].table().clone();
        let plant = table
            .get_mut("plant")
            .and_then(toml::Value::as_table_mut)
            .unwrap();
        let stroke: toml::Table =
            "min = 0.15\nmax = 0.45\nstop = \"spring\"\nstiffness = 1e5\ndamping = 50.0"
                .parse()
                .unwrap();
        plant.insert("stroke".into(), toml::Value::Table(stroke));
        stewart_config::config::RunConfig::from_table(table, &configs_dir).unwrap()
    };
    let mut configs: Vec<(&str, &stewart_config::config::RunConfig)> = vec![
        ("super_twisting", &sta),
        ("realistic SMC", &realistic.runs[0].config),
        ("spring stops", &springs),
    ];
    for controller in ["SMC", "alphaGamma", "alphaGamma-tuned"] {
        let run = exp
            .runs
            .iter()
            .find(|r| r.scenario == "rotational" && r.controller == controller)
            .unwrap();
        configs.push((controller, &run.config));
    }
    for (controller, config) in configs {
        let mut plant = PlantSide::new(config).unwrap();
        let mut ctrl = ControllerSide::new(config).unwrap();
        // One step to warm up anything lazily sized.
        let s = plant.observe().unwrap();
        let c = ctrl.compute(&s).unwrap();
        plant.advance(&c).unwrap();
        let before = ALLOCS.with(|c| c.get());
        for _ in 0..3000 {
            let s = plant.observe().unwrap();
            let c = ctrl.compute(&s).unwrap();
            std::hint::black_box(plant.advance(&c).unwrap());
        }
        let after = ALLOCS.with(|c| c.get());
        assert_eq!(after - before, 0, "{controller}: allocations in 3000 steps");
    }
}
