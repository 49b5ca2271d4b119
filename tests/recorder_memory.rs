//! The rerun recorder's memory stays flat while its file is open: hundreds of episodes
//! recorded to one `.rrd` file, with rerun's chunk manifest (the footer), and the heap this
//! process holds counted by a global allocator after every episode. rerun's own file sink
//! keeps every chunk's manifest entry in memory until the file closes, about 55 KiB per
//! episode of this recorder; a regression to that is what this catches.
//!
//! One test in its own binary, so that nothing else allocates meanwhile.
#![cfg(feature = "rerun")]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};
use std::time::Duration;

use nalgebra::Vector3;
use rotorgym::log::{EpisodeMeta, Frame, Recorder, RerunRecorder};
use rotorgym::model::{QuadParams, State, Thrust};

/// The system allocator, counting the bytes it has handed out and not yet taken back.
struct Counting;

static LIVE: AtomicIsize = AtomicIsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded unchanged to the system allocator.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            LIVE.fetch_add(layout.size() as isize, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `alloc` above with this layout.
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size() as isize, Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: forwarded unchanged to the system allocator.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            LIVE.fetch_add(
                new_size as isize - layout.size() as isize,
                Ordering::Relaxed,
            );
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Episodes recorded before the first sample (the writer's buffers reach their size).
const WARM_UP: usize = 50;
/// Episodes sampled after the warm-up.
const SAMPLED: usize = 300;
/// Steps per episode: about as long as the soak benchmark's crashing Hover episodes.
const STEPS: u64 = 60;

/// Records one episode of `STEPS` steps with a moving state and varying thrusts.
fn record_episode(
    rec: &mut RerunRecorder,
    params: &QuadParams,
    reference: &[Vector3<f64>],
    k: u64,
) {
    rec.begin(&EpisodeMeta {
        scenario: "memory",
        controller: "none",
        seed: k,
        params,
        reference_path: reference,
    });
    for step in 0..STEPS {
        let mut state = State::zeros();
        state[0] = 0.01 * step as f64;
        state[2] = -1.0 + 0.001 * (k % 7) as f64;
        let thrust = Thrust::from_fn(|i, _| params.hover_thrust() + 0.01 * i as f64);
        rec.record(&Frame {
            step,
            t: step as f64 * params.dt,
            state: &state,
            reference: &reference[step as usize],
            thrust: &thrust,
            reward: 1.0,
            solve_time: Some(1e-4),
        });
    }
    rec.finish().unwrap();
}

/// Least-squares slope of `y` over its index.
fn slope(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    let mx = (n - 1.0) / 2.0;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, v) in y.iter().enumerate() {
        let dx = i as f64 - mx;
        sxy += dx * (v - my);
        sxx += dx * dx;
    }
    sxy / sxx
}

#[test]
fn heap_stays_flat_over_hundreds_of_recorded_episodes() {
    let dir = std::env::temp_dir().join(format!("rotorgym-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("memory.rrd");
    let params = QuadParams::default();
    let reference: Vec<Vector3<f64>> = (0..STEPS)
        .map(|k| Vector3::new(0.01 * k as f64, 0.0, -1.0))
        .collect();
    let mut rec = RerunRecorder::to_file(&path).unwrap();
    let mut live = Vec::new();
    for k in 0..(WARM_UP + SAMPLED) as u64 {
        record_episode(&mut rec, &params, &reference, k);
        // Sampled with the writer's queue empty.
        rec.flush(Duration::from_secs(60)).unwrap();
        if k as usize >= WARM_UP {
            live.push(LIVE.load(Ordering::Relaxed) as f64);
        }
    }
    drop(rec);
    let size = std::fs::metadata(&path).unwrap().len();
    std::fs::remove_dir_all(&dir).ok();
    let per_episode = slope(&live);
    let (first, last) = (live[0], live[live.len() - 1]);
    println!(
        "live heap {:.0} KiB after {WARM_UP} episodes, {:.0} KiB after {}; \
         slope {per_episode:.0} B/episode; file {} KiB",
        first / 1024.0,
        last / 1024.0,
        WARM_UP + SAMPLED,
        size / 1024
    );
    // Measured here: a slope of XXX B/episode; rerun's own file sink held about 55 KiB.
    assert!(
        per_episode < 1024.0,
        "heap grows {per_episode:.0} B per episode"
    );
    assert!(
        last - first < 0.05 * first.max(1.0) + 256.0 * 1024.0,
        "heap grew from {first} to {last} bytes"
    );
    assert!(size > (WARM_UP + SAMPLED) as u64 * 10_000, "{size} bytes");
}
